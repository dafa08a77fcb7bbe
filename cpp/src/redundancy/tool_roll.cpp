#include "curvetrack/redundancy/tool_roll.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/SVD>

#include "curvetrack/error.hpp"
#include "curvetrack/redundancy/box_qp.hpp"

namespace curvetrack::redundancy {
namespace {

inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

const char* to_string(TrackFailure f) {
  switch (f) {
    case TrackFailure::None: return "none";
    case TrackFailure::JointLimit: return "joint limit";
    case TrackFailure::Singularity: return "singularity";
    case TrackFailure::Unreachable: return "unreachable";
    case TrackFailure::NoConvergence: return "no convergence";
  }
  return "unknown";
}

void ToolRollOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInputError(std::string("ToolRollOptions: ") + name + " must be finite and > 0");
  };
  positive(position_tolerance_mm, "position_tolerance_mm");
  positive(normal_tolerance_rad, "normal_tolerance_rad");
  positive(joint_regularization, "joint_regularization");
  positive(normal_weight_mm, "normal_weight_mm");
  positive(max_joint_step_rad, "max_joint_step_rad");
  for (int j = 0; j < 6; ++j)
    if (!(joint_weights[j] > 0) || !std::isfinite(joint_weights[j]))
      throw InvalidInputError("ToolRollOptions: joint_weights[" + std::to_string(j) + "] must be finite and > 0");
  if (!(limit_margin_rad >= 0) || !std::isfinite(limit_margin_rad))
    throw InvalidInputError("ToolRollOptions: limit_margin_rad must be finite and >= 0");
  if (!(singular_value_threshold >= 0) || !std::isfinite(singular_value_threshold))
    throw InvalidInputError("ToolRollOptions: singular_value_threshold must be finite and >= 0");
  for (Eigen::Index j = 0; j < roll_bias_rad_per_mm.size(); ++j)
    if (!std::isfinite(roll_bias_rad_per_mm[j]))
      throw InvalidInputError("ToolRollOptions: roll_bias_rad_per_mm[" + std::to_string(j) + "] is not finite");
  if (max_iterations < 1 || max_iterations > 10000)
    throw InvalidInputError("ToolRollOptions: max_iterations must be in 1..10000");
  if (max_backtracks < 0 || max_backtracks > 60)
    throw InvalidInputError("ToolRollOptions: max_backtracks must be in 0..60");
}

Pose tool_pose_at(const Eigen::Vector3d& position, const Eigen::Vector3d& normal, const Eigen::Vector3d& tangent,
                  double roll) {
  if (!position.allFinite() || !normal.allFinite() || !tangent.allFinite() || !std::isfinite(roll))
    throw InvalidInputError("tool_pose_at: position, normal, tangent and roll must be finite");
  const double nn = normal.norm();
  if (!(nn > 1e-12)) throw InvalidInputError("tool_pose_at: the normal is zero");
  const Eigen::Vector3d z = normal / nn;
  Eigen::Vector3d x0 = tangent - tangent.dot(z) * z;
  if (!(x0.norm() > 1e-9 * std::max(1.0, tangent.norm())))
    throw InvalidInputError("tool_pose_at: the tangent is zero or parallel to the normal");
  x0.normalize();
  const Eigen::Vector3d x = std::cos(roll) * x0 + std::sin(roll) * z.cross(x0);
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = position;
  return T;
}

ToolRollSolver::ToolRollSolver(const RobotModel& robot, const Pose& flange_T_tcp, ToolRollOptions options)
    : robot_(robot), kin_(robot, flange_T_tcp), options_(options) {
  options_.validate();
  if (InverseKinematics::structure_problem(robot).empty())
    ik_ = std::make_shared<const InverseKinematics>(robot, flange_T_tcp);
  has_coupled_ = !robot.coupled_limits().empty();
}

void ToolRollSolver::check_curve(const Eigen::Ref<const Points3>& P, const Eigen::Ref<const Points3>& N) const {
  if (P.rows() < 2) throw InvalidInputError("tool-roll resolution: the curve needs at least 2 points");
  if (N.rows() != P.rows())
    throw InvalidInputError("tool-roll resolution: " + std::to_string(P.rows()) + " positions but " +
                            std::to_string(N.rows()) + " normals");
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    if (!P.row(i).allFinite()) throw InvalidInputError("tool-roll resolution: position row " + std::to_string(i) + " is not finite");
    if (!N.row(i).allFinite()) throw InvalidInputError("tool-roll resolution: normal row " + std::to_string(i) + " is not finite");
    if (!(N.row(i).norm() > 1e-9)) throw InvalidInputError("tool-roll resolution: normal row " + std::to_string(i) + " is zero");
  }
}

TrackFailure ToolRollSolver::classify(const Vector6d& q, const Eigen::Vector3d& p_d, const Eigen::Vector3d& n_d,
                                      const Eigen::Matrix3d& R, const Jacobian6d& J, bool bound_active,
                                      int bound_joint, std::string& detail) const {
  if (bound_active) {
    Vector6d lo, hi;
    robot_.bounds_at(q, lo, hi);
    const bool upper = std::abs(hi[bound_joint] - q[bound_joint]) < std::abs(q[bound_joint] - lo[bound_joint]);
    detail = "joint " + std::to_string(bound_joint + 1) + " is at its " + (upper ? "upper" : "lower") + " limit (" +
             fmt(q[bound_joint]) + " rad)";
    return TrackFailure::JointLimit;
  }
  if (ik_) {
    // Target pose: the current orientation turned by the smallest rotation taking z onto n_d.
    Pose T = Pose::Identity();
    T.linear() = Eigen::Quaterniond::FromTwoVectors(R.col(2), n_d).toRotationMatrix() * R;
    T.translation() = p_d;
    std::vector<IkSolution> sols;
    if (ik_->solve(T, sols) == 0) {
      detail = "no IK solution within the joint limits at this pose";
      return TrackFailure::Unreachable;
    }
  }
  Jacobian6d Js = J;
  Js.topRows<3>() /= 1000.0;
  const double smin = Eigen::JacobiSVD<Jacobian6d>(Js).singularValues()[5];
  if (smin < options_.singular_value_threshold) {
    detail = "smallest singular value of the Jacobian is " + fmt(smin);
    return TrackFailure::Singularity;
  }
  detail = "the error did not reach the tolerance";
  return TrackFailure::NoConvergence;
}

ToolRollResult ToolRollSolver::solve(const Eigen::Ref<const Points3>& P, const Eigen::Ref<const Points3>& Nrm,
                                     const Vector6d& q0, const Eigen::VectorXd* roll_bias) const {
  check_curve(P, Nrm);
  check_finite(q0, "tool-roll resolution: initial joints");
  robot_.check_limits(q0, "tool-roll resolution: initial joints");
  const ToolRollOptions& o = options_;
  const Eigen::Index n = P.rows();
  ToolRollResult res;
  res.joints.resize(n, 6);
  res.position_error_mm.resize(n);
  res.normal_error_rad.resize(n);
  res.min_limit_distance_rad = std::numeric_limits<double>::infinity();

  const double wn2 = o.normal_weight_mm * o.normal_weight_mm;
  Vector6d lo = robot_.limits().lower, hi = robot_.limits().upper;
  Vector6d q = q0, q_prev = q0;
  Eigen::Vector3d p, pn;
  Eigen::Matrix3d R, Rn;
  Jacobian6d J, Jnext;
  kin_.fk_jacobian(q, p, R, J);
  // Roll bias per point (rad per mm) from the knots, by arc-length fraction.
  const Eigen::VectorXd& bias = roll_bias ? *roll_bias : o.roll_bias_rad_per_mm;
  if (roll_bias && !roll_bias->allFinite())
    throw InvalidInputError("tool-roll resolution: the roll bias holds NaN or inf");
  const Eigen::Index knots = bias.size();
  Eigen::VectorXd bias_step;  // rad of extra roll on the way to point k
  if (knots > 0) {
    bias_step = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
    for (Eigen::Index k = 1; k < n; ++k) s[k] = s[k - 1] + (P.row(k) - P.row(k - 1)).norm();
    const double total = s[n - 1] > 0 ? s[n - 1] : 1.0;
    for (Eigen::Index k = 1; k < n; ++k) {
      double rate = bias[0];
      if (knots > 1) {
        const double u = std::clamp(s[k] / total, 0.0, 1.0) * static_cast<double>(knots - 1);
        const Eigen::Index i = std::min<Eigen::Index>(static_cast<Eigen::Index>(u), knots - 2);
        const double w = u - static_cast<double>(i);
        rate = (1 - w) * bias[i] + w * bias[i + 1];
      }
      bias_step[k] = rate * (s[k] - s[k - 1]);
    }
  }

  auto fail = [&](Eigen::Index k, TrackFailure why, const std::string& detail) {
    res.success = false;
    res.failed_point = static_cast<int>(k);
    res.reason = why;
    res.message = "point " + std::to_string(k) + ": " + to_string(why) + " (" + detail + ")";
    res.joints.conservativeResize(k, 6);
    res.position_error_mm.conservativeResize(k);
    res.normal_error_rad.conservativeResize(k);
    return res;
  };

  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d pd = P.row(k).transpose();
    const Eigen::Vector3d nd = Nrm.row(k).transpose().normalized();
    bool converged = false, bound_active = false;
    int bound_joint = -1;
    double perr = 0, nerr = 0;
    for (int it = 0;; ++it) {
      const Eigen::Vector3d z = R.col(2);
      const Eigen::Vector3d ep = pd - p, en = nd - z;
      perr = ep.norm();
      nerr = angle_between(z, nd);
      if (perr <= o.position_tolerance_mm && nerr <= o.normal_tolerance_rad) {
        converged = true;
        break;
      }
      if (it >= o.max_iterations) break;
      // Rows of J_r: dz = w x z = -[z]x J_w dq, dp = J_v dq.
      Eigen::Matrix<double, 3, 6> Jz;
      for (int j = 0; j < 6; ++j) Jz.col(j) = J.block<3, 1>(3, j).cross(z);
      const Eigen::Matrix<double, 3, 6> Jv = J.topRows<3>();
      Matrix6d H = wn2 * (Jz.transpose() * Jz);
      H.noalias() += Jv.transpose() * Jv;
      H.diagonal() += o.joint_regularization * o.joint_weights;
      const Vector6d f = -(wn2 * (Jz.transpose() * en) + Jv.transpose() * ep);
      if (has_coupled_) robot_.bounds_at(q, lo, hi);
      // Box for dq keeping q inside the (margin-shrunk) range; a q already at the margin keeps dq = 0
      // feasible so that the QP always has a solution.
      const Vector6d lower = ((lo.array() + o.limit_margin_rad) - q.array()).min(0.0).matrix();
      const Vector6d upper = ((hi.array() - o.limit_margin_rad) - q.array()).max(0.0).matrix();
      BoxQpResult qp = solve_box_qp_unchecked(H, f, lower, upper);
      ++res.iterations;
      if (knots > 0 && it == 0 && k > 0 && bias_step[k] != 0) {
        // Second solve with a roll row, weighted as the normal rows: the first step's roll (about the
        // tool z) plus the bias.
        Vector6d r;
        for (int j = 0; j < 6; ++j) r[j] = J.block<3, 1>(3, j).dot(z);
        const double target = r.dot(qp.x) + bias_step[k];
        Matrix6d H2 = H;
        H2.noalias() += wn2 * (r * r.transpose());
        const Vector6d f2 = f - wn2 * target * r;
        qp = solve_box_qp_unchecked(H2, f2, lower, upper);
        ++res.iterations;
      }
      // Of the joints held at a bound, report the one nearest its limit (others may be held only
      // because the QP wanted a large compensating step).
      bound_active = false;
      double nearest = std::numeric_limits<double>::infinity();
      for (int j = 0; j < 6; ++j)
        if (qp.active[j] != 0) {
          const double dist = qp.active[j] < 0 ? q[j] - lo[j] : hi[j] - q[j];
          bound_active = true;
          if (dist < nearest) {
            nearest = dist;
            bound_joint = j;
          }
        }
      const double merit0 = ep.squaredNorm() + wn2 * en.squaredNorm();
      double alpha = 1.0;
      bool accepted = false;
      for (int b = 0; b <= o.max_backtracks; ++b, alpha *= 0.5) {
        const Vector6d qn = q + alpha * qp.x;
        if (has_coupled_ && !robot_.within_limits(qn, 1e-9)) continue;
        kin_.fk_jacobian(qn, pn, Rn, Jnext);
        const double merit1 = (pd - pn).squaredNorm() + wn2 * (nd - Rn.col(2)).squaredNorm();
        if (merit1 < merit0) {
          q = qn;
          p = pn;
          R = Rn;
          J = Jnext;
          accepted = true;
          break;
        }
      }
      if (!accepted) break;
    }
    if (!converged) {
      std::string detail;
      const TrackFailure why = classify(q, pd, nd, R, J, bound_active, bound_joint, detail);
      return fail(k, why, detail + "; position error " + fmt(perr) + " mm, normal error " + fmt(nerr) + " rad");
    }
    if (k > 0) {
      const Vector6d dq = (q - q_prev).cwiseAbs();
      int j;
      const double step = dq.maxCoeff(&j);
      if (step > o.max_joint_step_rad)
        return fail(k, TrackFailure::Singularity,
                    "joint " + std::to_string(j + 1) + " moved " + fmt(step) + " rad from the previous point (limit " +
                        fmt(o.max_joint_step_rad) + " rad)");
    }
    res.joints.row(k) = q.transpose();
    res.position_error_mm[k] = perr;
    res.normal_error_rad[k] = nerr;
    res.max_position_error_mm = std::max(res.max_position_error_mm, perr);
    res.max_normal_error_rad = std::max(res.max_normal_error_rad, nerr);
    double dist;
    if (has_coupled_) {
      dist = robot_.distance_to_limits(q);
    } else {
      dist = std::min((q - robot_.limits().lower).minCoeff(), (robot_.limits().upper - q).minCoeff());
    }
    res.min_limit_distance_rad = std::min(res.min_limit_distance_rad, dist);
    q_prev = q;
  }
  res.success = true;
  return res;
}

Vector6d ToolRollSolver::initial_joints(const Eigen::Ref<const Points3>& P, const Eigen::Ref<const Points3>& N,
                                        double roll, const IkBranch& branch) const {
  if (!ik_)
    throw KinematicStructureError("tool-roll resolution: robot '" + robot_.name() +
                                  "' has no analytic IK: " + InverseKinematics::structure_problem(robot_));
  check_curve(P, N);
  const Eigen::Vector3d p0 = P.row(0).transpose();
  Eigen::Vector3d t0 = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 1; i < P.rows() && !(t0.norm() > 1e-9); ++i) t0 = P.row(i).transpose() - p0;
  if (!(t0.norm() > 1e-9)) throw InvalidInputError("tool-roll resolution: all curve points coincide");
  const Pose T = tool_pose_at(p0, N.row(0).transpose(), t0, roll);
  return ik_->on_branch(T, branch).q;
}

ToolRollResult ToolRollSolver::resolve(const Eigen::Ref<const Points3>& P, const Eigen::Ref<const Points3>& N,
                                       double roll, const IkBranch& branch, const Eigen::VectorXd* roll_bias) const {
  Vector6d q0;
  try {
    q0 = initial_joints(P, N, roll, branch);
  } catch (const UnreachableError& e) {
    ToolRollResult r;
    r.success = false;
    r.failed_point = 0;
    r.reason = TrackFailure::Unreachable;
    r.message = std::string("point 0: unreachable on branch ") + branch.label() + " (" + e.what() + ")";
    r.joints.resize(0, 6);
    return r;
  }
  return solve(P, N, q0, roll_bias);
}

}  // namespace curvetrack::redundancy
