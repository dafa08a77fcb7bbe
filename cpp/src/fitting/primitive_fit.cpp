#include "curvetrack/fitting/primitive_fit.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "curvetrack/curve.hpp"
#include "curvetrack/error.hpp"

namespace curvetrack::fitting {
namespace {

// Below this many points the moments are summed directly: the prefix-sum differences lose digits
// when a short stretch is taken from sums over the whole path.
constexpr Eigen::Index kDirectSumBelow = 64;
// A MoveC whose circle point is closer to the chord than this fraction of the chord is not an arc
// (100 x the program's collinear tolerance, so that fitted circles always pass Program::validate).
constexpr double kMinRelativeSagitta = 1e-4;

std::string range_text(Eigen::Index b, Eigen::Index e) {
  return "points [" + std::to_string(b) + ", " + std::to_string(e) + "]";
}

// Orientation interpolation R(t) = R0 exp(t log(R0^T R1)); only the tool z axis is needed.
struct Slerp {
  Eigen::Matrix3d R0;
  Eigen::Vector3d axis_local = Eigen::Vector3d::UnitZ();  // in the R0 frame
  double angle = 0.0;
  Slerp(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) : R0(a) {
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(a.transpose() * b));
    angle = aa.angle();
    if (angle > 1e-15) axis_local = aa.axis();
    else angle = 0.0;
  }
  Eigen::Vector3d z(double t) const {
    const double phi = t * angle;
    if (phi == 0.0) return R0.col(2);
    const double c = std::cos(phi), s = std::sin(phi);
    const Eigen::Vector3d& w = axis_local;
    // Rodrigues applied to e_z: c e_z + s (w x e_z) + (1 - c) w_z w.
    const Eigen::Vector3d local(s * w.y() + (1 - c) * w.z() * w.x(), -s * w.x() + (1 - c) * w.z() * w.y(),
                                c + (1 - c) * w.z() * w.z());
    return R0 * local;
  }
  Eigen::Matrix3d rotation(double t) const {
    return R0 * Eigen::AngleAxisd(t * angle, axis_local).toRotationMatrix();
  }
};

// Unit vectors e1, e2 completing the unit k to a right-handed basis.
void plane_basis(const Eigen::Vector3d& k, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d a = std::abs(k.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  e1 = (a - a.dot(k) * k).normalized();
  e2 = k.cross(e1);
}

// Distance from p to segment [a, b] and the parameter of the nearest point.
inline double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double& t) {
  const Eigen::Vector3d d = b - a;
  const double l2 = d.squaredNorm();
  t = l2 > 0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - a - t * d).norm();
}

}  // namespace

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void FitThresholds::validate() const {
  if (!(std::isfinite(max_position_error_mm) && max_position_error_mm > 0))
    throw InvalidInputError("FitThresholds.max_position_error_mm must be finite and > 0, got " +
                            std::to_string(max_position_error_mm));
  if (!(std::isfinite(max_normal_error_rad) && max_normal_error_rad > 0))
    throw InvalidInputError("FitThresholds.max_normal_error_rad must be finite and > 0, got " +
                            std::to_string(max_normal_error_rad));
  if (!(max_orientation_rate_deviation_rad_mm > 0))  // also false for NaN
    throw InvalidInputError("FitThresholds.max_orientation_rate_deviation_rad_mm must be > 0 (infinity: no limit), got " +
                            std::to_string(max_orientation_rate_deviation_rad_mm));
}

ResolvedPath ResolvedPath::read(const std::string& folder) {
  const std::string curve_file = folder + "/curve.csv", joints_file = folder + "/curve_js.csv";
  CurveOptions co;
  co.drop_repeated = false;          // rows must stay aligned with curve_js.csv
  co.normal_tangent_warn_deg = 90.0;  // a recorded path: no advice on its normals
  const Curve c = Curve::read_csv(curve_file, co);
  std::ifstream in(joints_file);
  if (!in) throw InvalidInputError(joints_file + ": cannot read the joint path");
  std::vector<Vector6d> rows;
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::stringstream ss(line);
    std::string cell;
    Vector6d q;
    int k = 0;
    bool numeric = true;
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) {
        numeric = false;
        break;
      }
      if (k < 6) q[k] = v;
      ++k;
    }
    if (!numeric) {
      if (lineno == 1) continue;  // the header q1..q6
      throw InvalidInputError(joints_file + ":" + std::to_string(lineno) + ": a value is not a number");
    }
    if (k != 6)
      throw InvalidInputError(joints_file + ":" + std::to_string(lineno) + ": expected 6 joint values (rad), got " +
                              std::to_string(k));
    rows.push_back(q);
  }
  if (static_cast<Eigen::Index>(rows.size()) != c.size())
    throw InvalidInputError(folder + ": curve.csv has " + std::to_string(c.size()) + " points but curve_js.csv " +
                            std::to_string(rows.size()) + " joint rows");
  ResolvedPath rp{c.positions(), c.normals(), JointArray(static_cast<Eigen::Index>(rows.size()), 6)};
  for (std::size_t i = 0; i < rows.size(); ++i) rp.joints_rad.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  rp.validate();
  return rp;
}

void ResolvedPath::validate() const {
  const Eigen::Index n = positions_mm.rows();
  if (n < 2) throw InvalidInputError("resolved path: needs at least 2 points, got " + std::to_string(n));
  if (normals.rows() != n || joints_rad.rows() != n)
    throw InvalidInputError("resolved path: positions (" + std::to_string(n) + " rows), normals (" +
                            std::to_string(normals.rows()) + ") and joints (" + std::to_string(joints_rad.rows()) +
                            ") must have the same number of rows");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!positions_mm.row(i).allFinite())
      throw InvalidInputError("resolved path: position row " + std::to_string(i) + " is not finite");
    if (!normals.row(i).allFinite() || !(normals.row(i).norm() > 1e-12))
      throw InvalidInputError("resolved path: normal row " + std::to_string(i) + " is zero or not finite");
    if (!joints_rad.row(i).allFinite())
      throw InvalidInputError("resolved path: joint row " + std::to_string(i) + " is not finite");
    if (i > 0 && !((positions_mm.row(i) - positions_mm.row(i - 1)).norm() > 1e-9))
      throw InvalidInputError("resolved path: position row " + std::to_string(i) +
                              " repeats the previous point (drop repeated points first, e.g. via Curve)");
  }
}

Pose PathState::pose() const {
  Pose T = Pose::Identity();
  T.linear() = rotation;
  T.translation() = position_mm;
  return T;
}

PathFitter::PathFitter(const RobotModel& robot, const Pose& flange_T_tcp, ResolvedPath path)
    : robot_(robot), kin_(robot, flange_T_tcp), path_(std::move(path)) {
  path_.validate();
  for (Eigen::Index i = 0; i < path_.normals.rows(); ++i) path_.normals.row(i).normalize();
  if (InverseKinematics::structure_problem(robot).empty())
    ik_ = std::make_shared<const InverseKinematics>(robot, flange_T_tcp);
  const Eigen::Index n = size();
  s_.resize(n);
  s_[0] = 0;
  for (Eigen::Index i = 1; i < n; ++i) s_[i] = s_[i - 1] + (path_.positions_mm.row(i) - path_.positions_mm.row(i - 1)).norm();
  R_.resize(static_cast<std::size_t>(n));
  Eigen::Vector3d p;
  for (Eigen::Index i = 0; i < n; ++i) kin_.fk(path_.joints_rad.row(i).transpose(), p, R_[static_cast<std::size_t>(i)]);
  W_.assign(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  for (Eigen::Index i = 0, lo = 0, hi = 0; i < n; ++i) {
    while (lo < i && s_[i] - s_[lo + 1] >= kPathRateHalfWindowMm) ++lo;
    if (hi < i) hi = i;
    while (hi < n - 1 && s_[hi] - s_[i] < kPathRateHalfWindowMm) ++hi;
    const double ds = s_[hi] - s_[lo];
    if (!(ds > 0)) continue;
    const Eigen::Matrix3d& Ra = R_[static_cast<std::size_t>(lo)];
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(Ra.transpose() * R_[static_cast<std::size_t>(hi)]));
    W_[static_cast<std::size_t>(i)] = Ra * (aa.angle() * aa.axis()) / ds;
  }
  ref_ = path_.positions_mm.colwise().mean().transpose();
  P1_.setZero(n + 1, 3);
  P2_.setZero(n + 1, 6);
  S1_.setZero(n + 1);
  S2_.setZero(n + 1);
  Q1_.setZero(n + 1, 6);
  SQ_.setZero(n + 1, 6);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x = path_.positions_mm.row(i).transpose() - ref_;
    P1_.row(i + 1) = P1_.row(i) + x.transpose();
    Eigen::Matrix<double, 1, 6> m;
    m << x.x() * x.x(), x.x() * x.y(), x.x() * x.z(), x.y() * x.y(), x.y() * x.z(), x.z() * x.z();
    P2_.row(i + 1) = P2_.row(i) + m;
    S1_[i + 1] = S1_[i] + s_[i];
    S2_[i + 1] = S2_[i] + s_[i] * s_[i];
    Q1_.row(i + 1) = Q1_.row(i) + path_.joints_rad.row(i);
    SQ_.row(i + 1) = SQ_.row(i) + s_[i] * path_.joints_rad.row(i);
  }
}

Eigen::Vector3d PathFitter::orientation_rate(const PrimitiveFit& f) {
  // The slerp R0 exp(t log(R0^T R1)) turns at a constant angular velocity R0 log(R0^T R1) per unit t;
  // for a MoveJ (not slerped) the same expression is its mean rate.
  if (!(f.length_mm > 0)) return Eigen::Vector3d::Zero();
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(f.start.rotation.transpose() * f.finish.rotation));
  return f.start.rotation * (aa.angle() * aa.axis()) / f.length_mm;
}

PathState PathFitter::state_at(Eigen::Index i) const {
  if (i < 0 || i >= size()) throw InvalidInputError("state_at: index " + std::to_string(i) + " outside the path of " +
                                                    std::to_string(size()) + " points");
  PathState st;
  st.position_mm = path_.positions_mm.row(i).transpose();
  st.rotation = R_[static_cast<std::size_t>(i)];
  st.joints_rad = path_.joints_rad.row(i).transpose();
  return st;
}

Vector6d PathFitter::joints_for(const Pose& pose, const Vector6d& seed) const {
  if (!ik_) return seed;
  try {
    return ik_->nearest(pose, seed).q;
  } catch (const UnreachableError&) {
    return seed;
  }
}

Eigen::Matrix3d PathFitter::scatter_about(Eigen::Index b, Eigen::Index e, const Eigen::Vector3d& point) const {
  const Eigen::Index n = e - b + 1;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  if (n < kDirectSumBelow) {
    for (Eigen::Index i = b; i <= e; ++i) {
      const Eigen::Vector3d v = path_.positions_mm.row(i).transpose() - point;
      M.noalias() += v * v.transpose();
    }
    return M;
  }
  // sum (x - y)(x - y)^T with x = p - ref, y = point - ref.
  const Eigen::Vector3d y = point - ref_;
  const Eigen::Vector3d S = (P1_.row(e + 1) - P1_.row(b)).transpose();
  const Eigen::Matrix<double, 1, 6> Q = P2_.row(e + 1) - P2_.row(b);
  M << Q[0], Q[1], Q[2], Q[1], Q[3], Q[4], Q[2], Q[4], Q[5];
  M -= S * y.transpose() + y * S.transpose();
  M += static_cast<double>(n) * y * y.transpose();
  return M;
}

PrimitiveFit PathFitter::fit(MotionType type, Eigen::Index begin, Eigen::Index end, const PathState* start) const {
  if (begin < 0 || end >= size() || end <= begin)
    throw InvalidInputError("fit: need 0 <= begin < end < " + std::to_string(size()) + ", got begin " +
                            std::to_string(begin) + ", end " + std::to_string(end));
  if (start && !(start->position_mm.allFinite() && start->rotation.allFinite() && start->joints_rad.allFinite()))
    throw InvalidInputError("fit: the start state of " + range_text(begin, end) + " is not finite");
  switch (type) {
    case MotionType::MoveL: return fit_movel(begin, end, start);
    case MotionType::MoveC: return fit_movec(begin, end, start);
    case MotionType::MoveJ: return fit_movej(begin, end, start);
  }
  throw InvalidInputError("fit: unknown motion type");
}

PrimitiveFit PathFitter::fit_movel(Eigen::Index b, Eigen::Index e, const PathState* start) const {
  PrimitiveFit f;
  f.type = MotionType::MoveL;
  f.begin = b;
  f.end = e;
  const Eigen::Index n = e - b + 1;
  const Eigen::Vector3d pb = path_.positions_mm.row(b).transpose(), pe = path_.positions_mm.row(e).transpose();
  Eigen::Vector3d anchor;
  if (start) {
    anchor = start->position_mm;
  } else {
    anchor = ((P1_.row(e + 1) - P1_.row(b)).transpose() / static_cast<double>(n)) + ref_;
    if (n < kDirectSumBelow) anchor = path_.positions_mm.middleRows(b, n).colwise().mean().transpose();
  }
  const Eigen::Matrix3d M = scatter_about(b, e, anchor);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(M);
  Eigen::Vector3d d = es.eigenvectors().col(2);
  if (!d.allFinite() || d.norm() < 0.5) d = pe - (start ? anchor : pb);
  if (d.dot(pe - (start ? anchor : pb)) < 0) d = -d;
  d.normalize();
  if (start) {
    f.start = *start;
  } else {
    f.start = state_at(b);
    f.start.position_mm = anchor + d * (pb - anchor).dot(d);
  }
  const double len = (pe - f.start.position_mm).dot(d);
  if (!(len > 1e-9)) {
    f.reason = "MoveL on " + range_text(b, e) + ": the last point does not lie ahead of the start";
    return f;
  }
  f.finish = state_at(e);
  f.finish.position_mm = f.start.position_mm + len * d;
  f.length_mm = len;
  f.valid = true;
  return f;
}

PrimitiveFit PathFitter::line_through(Eigen::Index b, Eigen::Index e) const {
  if (b < 0 || e >= size() || e <= b)
    throw InvalidInputError("line_through: need 0 <= begin < end < " + std::to_string(size()) + ", got begin " +
                            std::to_string(b) + ", end " + std::to_string(e));
  PrimitiveFit f;
  f.type = MotionType::MoveL;
  f.begin = b;
  f.end = e;
  f.start = state_at(b);
  f.finish = state_at(e);
  f.length_mm = (f.finish.position_mm - f.start.position_mm).norm();
  f.valid = f.length_mm > 1e-9;
  if (!f.valid) f.reason = "MoveL on " + range_text(b, e) + ": coincident end points";
  return f;
}

PrimitiveFit PathFitter::fit_movec(Eigen::Index b, Eigen::Index e, const PathState* start) const {
  PrimitiveFit f;
  f.type = MotionType::MoveC;
  f.begin = b;
  f.end = e;
  const Eigen::Index n = e - b + 1;
  if (n < 3) {
    f.reason = "MoveC on " + range_text(b, e) + ": a circle needs at least 3 points";
    return f;
  }
  Eigen::Vector3d origin;
  if (start) {
    origin = start->position_mm;
  } else if (n < kDirectSumBelow) {
    origin = path_.positions_mm.middleRows(b, n).colwise().mean().transpose();
  } else {
    origin = ((P1_.row(e + 1) - P1_.row(b)).transpose() / static_cast<double>(n)) + ref_;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(scatter_about(b, e, origin));
  const Eigen::Vector3d k0 = es.eigenvectors().col(0).normalized();
  Eigen::Vector3d e1, e2;
  plane_basis(k0, e1, e2);
  // Algebraic circle fit in the plane: x^2 + y^2 + D x + E y + F = 0 (F = 0 through the fixed start).
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (Eigen::Index i = b; i <= e; ++i) {
    const Eigen::Vector3d v = path_.positions_mm.row(i).transpose() - origin;
    const double x = v.dot(e1), y = v.dot(e2), r2 = x * x + y * y;
    const Eigen::Vector3d a(x, y, 1.0);
    A.noalias() += a * a.transpose();
    rhs -= r2 * a;
  }
  double D, E, F = 0.0;
  if (start) {
    const Eigen::Matrix2d A2 = A.topLeftCorner<2, 2>();
    const double det = A2.determinant();
    if (!(std::abs(det) > 1e-12 * A2.squaredNorm())) {
      f.reason = "MoveC on " + range_text(b, e) + ": the points are collinear";
      return f;
    }
    const Eigen::Vector2d sol = A2.inverse() * rhs.head<2>();
    D = sol[0];
    E = sol[1];
  } else {
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
    if (lu.rank() < 3) {
      f.reason = "MoveC on " + range_text(b, e) + ": the points are collinear";
      return f;
    }
    const Eigen::Vector3d sol = lu.solve(rhs);
    D = sol[0];
    E = sol[1];
    F = sol[2];
  }
  const double r2 = 0.25 * (D * D + E * E) - F;
  if (!(std::isfinite(r2) && r2 > 0)) {
    f.reason = "MoveC on " + range_text(b, e) + ": degenerate circle";
    return f;
  }
  const double r = std::sqrt(r2);
  const Eigen::Vector3d c = origin - 0.5 * D * e1 - 0.5 * E * e2;
  auto on_circle = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3d v = p - c;
    v -= v.dot(k0) * k0;
    const double nv = v.norm();
    return Eigen::Vector3d(nv > 0 ? Eigen::Vector3d(c + r * v / nv) : Eigen::Vector3d(c + r * e1));
  };
  const Eigen::Vector3d pb = path_.positions_mm.row(b).transpose(), pe = path_.positions_mm.row(e).transpose();
  const Eigen::Vector3d pm = path_.positions_mm.row((b + e) / 2).transpose();
  if (start) {
    f.start = *start;
  } else {
    f.start = state_at(b);
    f.start.position_mm = on_circle(pb);
  }
  const Eigen::Vector3d u = (f.start.position_mm - c).normalized();
  Eigen::Vector3d k = k0;
  if (u.cross(pm - c).dot(k) < 0) k = -k;
  const Eigen::Vector3d w = k.cross(u);
  auto angle_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d v = p - c;
    double a = std::atan2(v.dot(w), v.dot(u));
    return a < 0 ? a + 2 * M_PI : a;
  };
  const Eigen::Vector3d end_point = on_circle(pe);
  const double sweep = angle_of(end_point);
  if (!(sweep > 1e-9) || angle_of(pm) > sweep) {
    f.reason = "MoveC on " + range_text(b, e) + ": the fitted arc does not pass its points in order";
    return f;
  }
  const double chord = (end_point - f.start.position_mm).norm();
  const double sagitta = r * (1.0 - std::cos(0.5 * sweep));
  if (!(sagitta > kMinRelativeSagitta * chord)) {
    f.reason = "MoveC on " + range_text(b, e) + ": the arc is too flat for a circle point";
    return f;
  }
  f.centre_mm = c;
  f.axis = k;
  f.radius_mm = r;
  f.sweep_rad = sweep;
  f.length_mm = r * sweep;
  f.finish = state_at(e);
  f.finish.position_mm = end_point;
  const Slerp sl(f.start.rotation, f.finish.rotation);
  f.via = state_at((b + e) / 2);
  f.via.position_mm = c + r * (std::cos(0.5 * sweep) * u + std::sin(0.5 * sweep) * w);
  f.via.rotation = sl.rotation(0.5);
  f.valid = true;
  return f;
}

PrimitiveFit PathFitter::fit_movej(Eigen::Index b, Eigen::Index e, const PathState* start) const {
  PrimitiveFit f;
  f.type = MotionType::MoveJ;
  f.begin = b;
  f.end = e;
  const double ls = s_[e] - s_[b];
  if (!(ls > 0)) {
    f.reason = "MoveJ on " + range_text(b, e) + ": zero path length";
    return f;
  }
  // Least squares of q(lambda) = q0 + lambda B in the arc-length fraction lambda (summed directly: the
  // measurement that follows costs more anyway, and short stretches keep their digits).
  Vector6d q0, B;
  if (start) {
    q0 = start->joints_rad;
    Vector6d num = Vector6d::Zero();
    double den = 0;
    for (Eigen::Index i = b; i <= e; ++i) {
      const double lam = (s_[i] - s_[b]) / ls;
      num += lam * (path_.joints_rad.row(i).transpose() - q0);
      den += lam * lam;
    }
    B = num / den;
  } else {
    const double n = static_cast<double>(e - b + 1);
    double lm = 0;
    Vector6d qm = Vector6d::Zero();
    for (Eigen::Index i = b; i <= e; ++i) {
      lm += (s_[i] - s_[b]) / ls;
      qm += path_.joints_rad.row(i).transpose();
    }
    lm /= n;
    qm /= n;
    Vector6d num = Vector6d::Zero();
    double den = 0;
    for (Eigen::Index i = b; i <= e; ++i) {
      const double dl = (s_[i] - s_[b]) / ls - lm;
      num += dl * (path_.joints_rad.row(i).transpose() - qm);
      den += dl * dl;
    }
    B = num / den;
    q0 = qm - lm * B;
  }
  if (!B.allFinite() || !q0.allFinite()) {
    f.reason = "MoveJ on " + range_text(b, e) + ": degenerate joint fit";
    return f;
  }
  if (start) {
    f.start = *start;
  } else {
    f.start.joints_rad = q0;
    kin_.fk(q0, f.start.position_mm, f.start.rotation);
  }
  f.finish.joints_rad = q0 + B;
  kin_.fk(f.finish.joints_rad, f.finish.position_mm, f.finish.rotation);
  f.length_mm = ls;  // refined by measure() (TCP polyline length)
  f.valid = true;
  return f;
}

bool PathFitter::measure(PrimitiveFit& f, const FitThresholds* abort_above, Eigen::VectorXd* pos_out,
                         Eigen::VectorXd* nrm_out) const {
  if (!f.valid) throw InvalidInputError("measure: the fit is invalid (" + f.reason + ")");
  if (f.begin < 0 || f.end >= size() || f.end <= f.begin)
    throw InvalidInputError("measure: the fit's points [" + std::to_string(f.begin) + ", " + std::to_string(f.end) +
                            "] lie outside the path of " + std::to_string(size()) + " points");
  if (pos_out && pos_out->size() != size()) pos_out->resize(size());
  if (nrm_out && nrm_out->size() != size()) nrm_out->resize(size());
  const double pos_lim = abort_above ? abort_above->max_position_error_mm : INFINITY;
  const double nrm_lim = abort_above ? abort_above->max_normal_error_rad : INFINITY;
  f.orientation_rate_deviation_rad_mm = 0.0;
  // A primitive shorter than the path rate's differentiation window has no rate to compare: over a
  // few dense points the slerp's rate is the resolved roll's point-to-point jitter.
  if (s_[f.end] - s_[f.begin] >= 2 * kPathRateHalfWindowMm) {
    const Eigen::Vector3d w = orientation_rate(f);
    f.orientation_rate_deviation_rad_mm =
        std::max((w - path_orientation_rate(f.begin)).norm(), (w - path_orientation_rate(f.end)).norm());
    if (abort_above && f.orientation_rate_deviation_rad_mm > abort_above->max_orientation_rate_deviation_rad_mm) {
      f.measured = false;  // cheap to know before the points: skip them
      return false;
    }
  }
  double max_p = 0, max_n = 0, sum_p = 0, sum_n = 0;
  Eigen::Index worst = f.begin;
  bool within = true;
  Eigen::Index measured_points = 0;
  auto record = [&](Eigen::Index i, double ep, double en) {
    if (pos_out) (*pos_out)[i] = ep;
    if (nrm_out) (*nrm_out)[i] = en;
    sum_p += ep;
    sum_n += en;
    ++measured_points;
    if (ep > max_p) {
      max_p = ep;
      worst = i;
    }
    max_n = std::max(max_n, en);
    if (ep > pos_lim || en > nrm_lim) within = false;
    return within;
  };
  const auto& P = path_.positions_mm;
  const auto& Nn = path_.normals;

  if (f.type == MotionType::MoveL) {
    const Slerp sl(f.start.rotation, f.finish.rotation);
    const Eigen::Vector3d a = f.start.position_mm, b = f.finish.position_mm;
    for (Eigen::Index i = f.begin; i <= f.end; ++i) {
      double t;
      const double ep = segment_distance(P.row(i).transpose(), a, b, t);
      const double en = angle_between(sl.z(t), Nn.row(i).transpose());
      if (!record(i, ep, en)) break;
    }
  } else if (f.type == MotionType::MoveC) {
    const Slerp sl(f.start.rotation, f.finish.rotation);
    const Eigen::Vector3d c = f.centre_mm, k = f.axis;
    const Eigen::Vector3d u = (f.start.position_mm - c).normalized(), w = k.cross(u);
    const double r = f.radius_mm, sweep = f.sweep_rad;
    for (Eigen::Index i = f.begin; i <= f.end; ++i) {
      const Eigen::Vector3d v = P.row(i).transpose() - c;
      const double h = v.dot(k);
      const double x = v.dot(u), y = v.dot(w);
      double phi = std::atan2(y, x);
      if (phi < 0) phi += 2 * M_PI;
      double ep, t;
      if (phi <= sweep) {
        const double rho = std::hypot(x, y);
        ep = std::hypot(h, rho - r);
        t = phi / sweep;
      } else {
        // Outside the arc's wedge the nearest arc point is an end point.
        const double ds = (P.row(i).transpose() - f.start.position_mm).norm();
        const double de = (P.row(i).transpose() - f.finish.position_mm).norm();
        ep = std::min(ds, de);
        t = ds <= de ? 0.0 : 1.0;
      }
      const double en = angle_between(sl.z(t), Nn.row(i).transpose());
      if (!record(i, ep, en)) break;
    }
  } else {
    // TCP path of the joint interpolation as a polyline fine enough that its chord sag is negligible.
    const double approx_len = std::max(s_[f.end] - s_[f.begin], (f.finish.position_mm - f.start.position_mm).norm());
    const Eigen::Index K = std::min<Eigen::Index>(
        1000000, std::max<Eigen::Index>(f.end - f.begin, static_cast<Eigen::Index>(std::ceil(approx_len / kMoveJSampleSpacingMm))));
    Points3 X(K + 1, 3), Z(K + 1, 3);
    const Vector6d dq = f.finish.joints_rad - f.start.joints_rad;
    Eigen::Vector3d p;
    Eigen::Matrix3d R;
    double length = 0;
    for (Eigen::Index k = 0; k <= K; ++k) {
      kin_.fk(f.start.joints_rad + (static_cast<double>(k) / K) * dq, p, R);
      X.row(k) = p.transpose();
      Z.row(k) = R.col(2).transpose();
      if (k > 0) length += (X.row(k) - X.row(k - 1)).norm();
    }
    f.length_mm = length;
    Eigen::Index j = 0;  // nearest polyline segment of the previous point (points and path run the same way)
    for (Eigen::Index i = f.begin; i <= f.end; ++i) {
      const Eigen::Vector3d q = P.row(i).transpose();
      Eigen::Index best = -1;
      double best_d = INFINITY, best_t = 0;
      Eigen::Index since_best = 0;
      for (Eigen::Index m = std::max<Eigen::Index>(0, j - 2); m < K; ++m) {
        double t;
        const double d = segment_distance(q, X.row(m).transpose(), X.row(m + 1).transpose(), t);
        if (d < best_d) {
          best_d = d;
          best = m;
          best_t = t;
          since_best = 0;
        } else if (++since_best > 8) {
          break;  // moving away: the path does not come back within a few samples
        }
      }
      j = best;
      const Eigen::Vector3d z = ((1 - best_t) * Z.row(best) + best_t * Z.row(best + 1)).transpose().normalized();
      if (!record(i, best_d, angle_between(z, Nn.row(i).transpose()))) break;
    }
  }
  f.max_position_error_mm = max_p;
  f.max_normal_error_rad = max_n;
  f.mean_position_error_mm = measured_points ? sum_p / measured_points : 0.0;
  f.mean_normal_error_rad = measured_points ? sum_n / measured_points : 0.0;
  f.worst_position_point = worst;
  f.measured = measured_points == f.end - f.begin + 1;
  return within;
}

}  // namespace curvetrack::fitting
