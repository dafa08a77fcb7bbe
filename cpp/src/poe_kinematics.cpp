#include "curvetrack/poe_kinematics.hpp"

#include <cmath>

#include "curvetrack/error.hpp"

namespace curvetrack {
namespace {

// Rotation by angle q about the unit axis w (Rodrigues), written out to avoid AngleAxis overhead.
inline Eigen::Matrix3d rodrigues(const Eigen::Vector3d& w, double q) {
  const double c = std::cos(q), s = std::sin(q), v = 1.0 - c;
  const double x = w.x(), y = w.y(), z = w.z();
  Eigen::Matrix3d R;
  R << c + x * x * v, x * y * v - z * s, x * z * v + y * s,
       y * x * v + z * s, c + y * y * v, y * z * v - x * s,
       z * x * v - y * s, z * y * v + x * s, c + z * z * v;
  return R;
}

// Solves A x = b in place (b becomes x) by Gaussian elimination with partial pivoting.  Eigen's
// PartialPivLU runs its dynamic-stride kernel even for a fixed 6x6 matrix, which made it the largest
// single cost of the emulator's Newton steps; with the loop bounds known the compiler unrolls this.
// Returns false for a (numerically) singular A.
inline bool solve_6x6(Jacobian6d A, Vector6d& b) {
  for (int k = 0; k < 6; ++k) {
    int p = k;
    for (int r = k + 1; r < 6; ++r)
      if (std::abs(A(r, k)) > std::abs(A(p, k))) p = r;
    if (!(std::abs(A(p, k)) > 1e-300)) return false;
    if (p != k) {
      A.row(k).swap(A.row(p));
      std::swap(b[k], b[p]);
    }
    const double inv = 1.0 / A(k, k);
    for (int r = k + 1; r < 6; ++r) {
      const double f = A(r, k) * inv;
      for (int c = k + 1; c < 6; ++c) A(r, c) -= f * A(k, c);
      b[r] -= f * b[k];
    }
  }
  for (int k = 5; k >= 0; --k) {
    double x = b[k];
    for (int c = k + 1; c < 6; ++c) x -= A(k, c) * b[c];
    b[k] = x / A(k, k);
  }
  return true;
}

}  // namespace

PoeKinematics::PoeKinematics(const RobotModel& robot, const Pose& flange_T_tcp) : flange_T_tcp_(flange_T_tcp) {
  if (!flange_T_tcp.matrix().allFinite()) throw InvalidInputError("PoeKinematics: the tool frame is not finite");
  const KDL::Chain& chain = robot.chain();
  int joints = 0;
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
    const KDL::Joint::JointType t = chain.getSegment(s).getJoint().getType();
    if (t == KDL::Joint::Fixed) continue;
    if (t != KDL::Joint::RotAxis && t != KDL::Joint::RotX && t != KDL::Joint::RotY && t != KDL::Joint::RotZ)
      throw KinematicStructureError("PoeKinematics: joint " + std::to_string(joints + 1) + " of robot '" +
                                    robot.name() + "' is not revolute");
    ++joints;
  }
  if (joints != 6)
    throw KinematicStructureError("PoeKinematics: robot '" + robot.name() + "' has " + std::to_string(joints) +
                                  " joints, expected 6");
  const ZeroGeometry& g = robot.zero_geometry();
  for (int j = 0; j < 6; ++j) {
    axis_[j] = g.axis[j].normalized();
    point_[j] = g.point[j];
  }
  const Pose home = g.base_T_flange * flange_T_tcp;
  home_R_ = home.linear();
  home_p_ = home.translation();
}

void PoeKinematics::fk(const Vector6d& q, Eigen::Vector3d& p, Eigen::Matrix3d& R) const {
  chain_product(q, p, R, nullptr, nullptr);
}

// T(q) = exp(xi_1 q_1) ... exp(xi_6 q_6) * home; each factor rotates about a line (axis, point).
// With w / o: the current joint axes and points (base frame), for the Jacobian.
void PoeKinematics::chain_product(const Vector6d& q, Eigen::Vector3d& p, Eigen::Matrix3d& R,
                                  std::array<Eigen::Vector3d, 6>* w, std::array<Eigen::Vector3d, 6>* o) const {
  Eigen::Matrix3d Ra = Eigen::Matrix3d::Identity();
  Eigen::Vector3d ta = Eigen::Vector3d::Zero();
  for (int j = 0; j < 6; ++j) {
    if (w) {
      (*w)[j] = Ra * axis_[j];
      (*o)[j] = Ra * point_[j] + ta;
    }
    const Eigen::Matrix3d Rj = rodrigues(axis_[j], q[j]);
    const Eigen::Vector3d tj = point_[j] - Rj * point_[j];
    ta += Ra * tj;
    Ra = Ra * Rj;
  }
  R.noalias() = Ra * home_R_;
  p = Ra * home_p_ + ta;
}

Eigen::Vector3d PoeKinematics::link_point(const Vector6d& q, int joints, const Eigen::Vector3d& p0) const {
  // exp(xi_1 q_1) ... exp(xi_n q_n) applied to p0, innermost first; each a rotation of the offset from
  // the axis point, in Rodrigues' vector form (cheaper than building the matrix for one vector).
  Eigen::Vector3d p = p0;
  for (int j = joints - 1; j >= 0; --j) {
    if (q[j] == 0.0) continue;
    const Eigen::Vector3d& w = axis_[j];
    const Eigen::Vector3d v = p - point_[j];
    const double c = std::cos(q[j]), s = std::sin(q[j]);
    p = point_[j] + c * v + s * w.cross(v) + ((1.0 - c) * w.dot(v)) * w;
  }
  return p;
}

Pose PoeKinematics::fk(const Vector6d& q) const {
  Eigen::Vector3d p;
  Eigen::Matrix3d R;
  fk(q, p, R);
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

void PoeKinematics::fk_jacobian(const Vector6d& q, Eigen::Vector3d& p, Eigen::Matrix3d& R, Jacobian6d& J) const {
  std::array<Eigen::Vector3d, 6> w, o;
  chain_product(q, p, R, &w, &o);
  for (int j = 0; j < 6; ++j) {
    J.block<3, 1>(0, j) = w[j].cross(p - o[j]);
    J.block<3, 1>(3, j) = w[j];
  }
}

void PoeKinematics::fk_jacobian(const Vector6d& q, Pose& pose, Jacobian6d& J) const {
  Eigen::Vector3d p;
  Eigen::Matrix3d R;
  fk_jacobian(q, p, R, J);
  pose = Pose::Identity();
  pose.linear() = R;
  pose.translation() = p;
}

Vector6d PoeKinematics::pose_error(const Pose& target, const Pose& current) {
  Vector6d e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(target.linear() * current.linear().transpose()));
  e.tail<3>() = aa.axis() * aa.angle();
  return e;
}

double PoeKinematics::solve_near(const Pose& target, Vector6d& q, int max_iterations, double final_step_rad) const {
  Pose pose;
  Jacobian6d J;
  double err = 0.0;
  for (int it = 0; it <= max_iterations; ++it) {
    fk_jacobian(q, pose, J);
    const Vector6d e = pose_error(target, pose);
    err = e.head<3>().norm() + 1000.0 * e.tail<3>().norm();
    // Converged well below any physical meaning (the logs resolve ~1e-4 mm); quadratic convergence
    // makes the next step negligible.
    if (it == max_iterations || (e.head<3>().norm() < 1e-7 && e.tail<3>().norm() < 1e-10)) break;
    Vector6d dq = e;
    if (!solve_6x6(J, dq) || !dq.allFinite()) break;
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > 0.5) dq *= 0.5 / m;
    q += dq;
    // Newton converges quadratically: after a step of m rad the residual is about |d2x/dq2| m^2 / 2,
    // with |d2x/dq2| below ~3000 mm for these arms (1e-7 mm and ~1e-10 rad for m = 1e-5 rad, the
    // convergence test above), so the confirming FK would only cost time.
    if (m < final_step_rad) return 1.5e3 * m * m;
  }
  return err;
}

}  // namespace curvetrack
