// Analytic inverse kinematics of ortho-parallel arms with a spherical wrist.
//
// Everything is derived from the chain's product-of-exponentials zero geometry, in the base frame:
//   T(q) = exp(xi1 q1) ... exp(xi6 q6) M,   xi_i = rotation about the unit axis h_i through P_i.
// The wrist centre Pw (common point of axes 4-6) is fixed by exp(xi4..xi6), so its position depends
// on q1..q3 only; the rotation left to the wrist is then decomposed about h4, h5, h6.
//
// The solver works in an orthonormal basis B = [u, w, h1] anchored at P1 (a point of the J1 axis):
// u is the arm's forward direction at q1 = 0 and w = h1 x u is parallel to J2 (and J3).  In that basis
// J1 is a rotation about the third axis and J2/J3 act in the (u, h1) plane, which turns the position
// problem into a 1R problem (q1, with the arm's lateral offset) and a planar 2R problem (q2, q3).
// Sines and cosines are carried algebraically from one step to the next, so the hot path calls atan2
// once per returned angle and no other transcendental function.
#include "curvetrack/inverse_kinematics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <Eigen/LU>
#include <kdl/chain.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

#include "curvetrack/error.hpp"

namespace curvetrack {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kRadToDeg = 180.0 / kPi;

// A chain passes the structure check when its deviations from the ideal layout stay below these
// (URDF files often round pi/2 to 1.5708, i.e. 4e-6 rad); solutions are then polished numerically.
constexpr double kDirectionTol = 1e-5;  // rad
constexpr double kDistanceTol = 1e-3;   // mm
// Below these deviations the analytic solution is exact up to rounding and is returned unchecked.
constexpr double kExactDirectionTol = 1e-12;
constexpr double kExactDistanceTol = 1e-9;
// Poses this far (mm) beyond the reachable boundary are still solved (at the boundary), so that a
// pose computed by FK at a stretched-out configuration does not become "unreachable" by rounding.
constexpr double kReachSlackMm = 1e-7;
// Slack on joint limits (rad): analytic angles of a configuration exactly at a limit may land a few
// ulps outside; such values are clamped onto the limit.
constexpr double kLimitTol = 1e-10;
// A solution checked by FK (approximate structure, clamped reach) is kept within these residuals.
constexpr double kAcceptPositionMm = 1e-6;
constexpr double kAcceptRotationRad = 1e-9;
// |sin q5| below this: the wrist is singular, q4 is set to 0 and q6 carries the whole rotation.
constexpr double kWristSingular = 1e-13;

// atan2 for the hot path.  glibc's atan2 costs ~50 ns here, a third of a whole solve().  Octant
// reduction to t = lo / hi in [0, 1]; above tan(pi/12), atan(t) = pi/6 + atan((sqrt(3) t - 1) /
// (t + sqrt(3))), folded into the same single division.  That leaves |u| <= 0.268, where the
// alternating series u - u^3/3 + u^5/5 - ... cut after u^25/25 is off by less than u^27/27 < 2e-17.
// Overall error ~4e-16 rad (two ulps of pi).  Selects instead of branches: the octant of IK angles
// is unpredictable.  Zeros, infinities and NaN go to std::atan2 so that its conventions hold there.
inline double fast_atan2(double y, double x) {
  constexpr double kSqrt3 = 1.7320508075688772935;
  constexpr double kTanPi12 = 0.26794919243112270647;
  const double ax = std::abs(x), ay = std::abs(y);
  const bool swap = ay > ax;
  const double hi = swap ? ay : ax;
  const double lo = swap ? ax : ay;
  if (!(hi > 0.0) || !(hi <= std::numeric_limits<double>::max())) return std::atan2(y, x);
  const bool reduce = lo > kTanPi12 * hi;
  const double num = reduce ? kSqrt3 * lo - hi : lo;
  const double den = reduce ? lo + kSqrt3 * hi : hi;
  const double t = num / den;
  const double u2 = t * t;
  double p = 1.0 / 25.0;
  p = p * u2 - 1.0 / 23.0;
  p = p * u2 + 1.0 / 21.0;
  p = p * u2 - 1.0 / 19.0;
  p = p * u2 + 1.0 / 17.0;
  p = p * u2 - 1.0 / 15.0;
  p = p * u2 + 1.0 / 13.0;
  p = p * u2 - 1.0 / 11.0;
  p = p * u2 + 1.0 / 9.0;
  p = p * u2 - 1.0 / 7.0;
  p = p * u2 + 1.0 / 5.0;
  p = p * u2 - 1.0 / 3.0;
  double a = (reduce ? kPi / 6.0 : 0.0) + (t + t * u2 * p);
  a = swap ? 0.5 * kPi - a : a;
  a = x < 0 ? kPi - a : a;
  return std::copysign(a, y);
}

// (-pi, pi] for angles at most one turn outside it (atan2 sums and differences).
inline double wrap_near(double a) {
  if (a > kPi) return a - kTwoPi;
  if (a <= -kPi) return a + kTwoPi;
  return a;
}

// (-pi, pi] for any finite angle.
inline double wrap_any(double a) {
  double r = std::remainder(a, kTwoPi);
  if (r <= -kPi) r += kTwoPi;
  return r;
}

std::string fmt(double v, int precision = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

// Tool-independent structure of the arm (see the file comment for the basis).
struct ArmGeometry {
  std::array<Eigen::Vector3d, 6> h, p;
  Pose base_T_flange = Pose::Identity();
  Eigen::Matrix3d basis;  // columns u, w, h1
  Eigen::Vector3d p1;
  Eigen::Vector3d wrist_centre;  // at q = 0
  Eigen::Matrix3d wrist_frame;   // columns h4, h5 (orthogonalised), h4 x h5
  double lateral = 0;            // wrist centre along w
  double shoulder_x = 0, shoulder_z = 0;  // P2 in the (u, h1) plane, from P1
  double ax = 0, az = 0;         // P2 -> P3 in the (u, h1) plane
  double bx = 0, bz = 0;         // P3 -> wrist centre in the (u, h1) plane
  double sigma2 = 1, sigma3 = 1, sigma6 = 1;  // h2.w, h3.w, h6.h4
  bool exact = true;
  OrthoParallelParameters params;
};

// Empty string when `robot` has the structure the solver needs; fills `g` when given.
std::string analyse(const RobotModel& robot, ArmGeometry* g) {
  int movable = 0;
  for (const KDL::Segment& seg : robot.chain().segments) {
    const KDL::Joint::JointType t = seg.getJoint().getType();
    if (t == KDL::Joint::Fixed) continue;
    if (t == KDL::Joint::TransAxis || t == KDL::Joint::TransX || t == KDL::Joint::TransY ||
        t == KDL::Joint::TransZ)
      return "joint " + std::to_string(movable + 1) + " is prismatic; analytic IK needs 6 revolute joints";
    ++movable;
  }
  if (movable != 6)
    return "the chain has " + std::to_string(movable) + " movable joints; analytic IK needs 6 revolute joints";

  const ZeroGeometry& z = robot.zero_geometry();
  std::array<Eigen::Vector3d, 6> h, p;
  for (int i = 0; i < 6; ++i) {
    const double n = z.axis[i].norm();
    if (!(n > 0.5) || !z.point[i].allFinite())
      return "joint " + std::to_string(i + 1) + " has no valid axis in the zero geometry";
    h[i] = z.axis[i] / n;
    p[i] = z.point[i];
  }

  double deviation_dir = 0, deviation_dist = 0;
  auto perpendicular = [&](int i, int j, std::string* why) {
    const double c = std::abs(h[i].dot(h[j]));
    deviation_dir = std::max(deviation_dir, c);
    if (c > kDirectionTol) {
      *why = "J" + std::to_string(i + 1) + " and J" + std::to_string(j + 1) +
             " axes are not perpendicular (angle " + fmt(angle_between_deg(h[i], h[j]), 6) + " deg)";
      return false;
    }
    return true;
  };
  auto parallel = [&](int i, int j, std::string* why) {
    const double s = h[i].cross(h[j]).norm();
    deviation_dir = std::max(deviation_dir, s);
    if (s > kDirectionTol) {
      *why = "J" + std::to_string(i + 1) + " and J" + std::to_string(j + 1) +
             " axes are not parallel (angle " + fmt(angle_between_deg(h[i], h[j]), 6) + " deg)";
      return false;
    }
    return true;
  };

  std::string why;
  if (!perpendicular(0, 1, &why)) return why;
  if (!parallel(1, 2, &why)) return why;
  if (!perpendicular(3, 4, &why)) return why;
  if (!perpendicular(4, 5, &why)) return why;
  if (!parallel(3, 5, &why)) return why;

  // Spherical wrist: J4 and J5 meet in a point that J6 passes through.
  Eigen::Vector3d pw;
  const double d45 = line_distance(p[3], h[3], p[4], h[4], &pw);
  const Eigen::Vector3d r6 = pw - p[5];
  const double d6 = (r6 - r6.dot(h[5]) * h[5]).norm();
  const double dw = std::max(d45, d6);
  deviation_dist = std::max(deviation_dist, dw);
  if (dw > kDistanceTol)
    return "J4, J5, J6 axes do not intersect (distance " + fmt(dw, 6) + " mm)";

  // Forward direction: perpendicular to J1 and J2, pointing at the wrist centre at q = 0.
  const Eigen::Vector3d p1 = p[0];
  Eigen::Vector3d u = h[1].cross(h[0]);
  u -= u.dot(h[0]) * h[0];
  u.normalize();
  const Eigen::Vector3d to_wrist = pw - p1;
  const double fw = to_wrist.dot(u);
  const double fs = (p[1] - p1).dot(u);
  if (fw < -kDistanceTol || (std::abs(fw) <= kDistanceTol && fs < 0)) u = -u;
  const Eigen::Vector3d w = h[0].cross(u);

  auto plane_x = [&](const Eigen::Vector3d& v) { return v.dot(u); };
  auto plane_z = [&](const Eigen::Vector3d& v) { return v.dot(h[0]); };
  const Eigen::Vector3d v23 = p[2] - p[1];
  const Eigen::Vector3d v3w = pw - p[2];
  const double la = std::hypot(plane_x(v23), plane_z(v23));
  const double lb = std::hypot(plane_x(v3w), plane_z(v3w));
  if (la <= kDistanceTol) return "J2 and J3 axes coincide (no upper arm in the arm plane)";
  if (lb <= kDistanceTol) return "the wrist centre lies on the J3 axis (no forearm in the arm plane)";

  if (!g) return "";

  g->h = h;
  g->p = p;
  g->base_T_flange = z.base_T_flange;
  g->basis.col(0) = u;
  g->basis.col(1) = w;
  g->basis.col(2) = h[0];
  g->p1 = p1;
  g->wrist_centre = pw;
  g->lateral = to_wrist.dot(w);
  g->shoulder_x = plane_x(p[1] - p1);
  g->shoulder_z = plane_z(p[1] - p1);
  g->ax = plane_x(v23);
  g->az = plane_z(v23);
  g->bx = plane_x(v3w);
  g->bz = plane_z(v3w);
  g->sigma2 = h[1].dot(w) >= 0 ? 1.0 : -1.0;
  g->sigma3 = h[2].dot(w) >= 0 ? 1.0 : -1.0;
  g->sigma6 = h[5].dot(h[3]) >= 0 ? 1.0 : -1.0;
  Eigen::Vector3d h5 = h[4] - h[4].dot(h[3]) * h[3];
  h5.normalize();
  g->wrist_frame.col(0) = h[3];
  g->wrist_frame.col(1) = h5;
  g->wrist_frame.col(2) = h[3].cross(h5);

  g->exact = deviation_dir <= kExactDirectionTol && deviation_dist <= kExactDistanceTol;

  g->params.shoulder_offset_mm = g->shoulder_x;
  g->params.lateral_offset_mm = g->lateral;
  g->params.shoulder_height_mm = p[1].dot(h[0]);
  g->params.upper_arm_mm = la;
  g->params.forearm_mm = lb;
  g->params.wrist_to_flange_mm = std::abs((z.base_T_flange.translation() - pw).dot(h[5]));
  return "";
}

// Everything solve() needs, precomputed for one robot and TCP.
struct Core {
  Eigen::Matrix3d Bt;     // base -> basis coordinates
  Eigen::Vector3d p1;
  double lateral = 0, sx = 0, sz = 0;
  double ax = 0, az = 0, bx = 0, bz = 0;
  double sum_sq = 0, two_ab = 0, l_max = 0, l_min = 0;
  double cdel = 1, sdel = 0;  // delta = angle(A) - angle(B)
  double sigma2 = 1, sigma3 = 1, sigma6 = 1;
  Eigen::Matrix3d FBt;    // (B^T F)^T
  Eigen::Matrix3d G;      // R_M^T F, R_M = TCP rotation at q = 0
  Eigen::Vector3d tcp_wc; // wrist centre in the TCP frame
  bool exact = true;
  // Product-of-exponentials data for FK checks and Newton polishing.
  std::array<Eigen::Vector3d, 6> h, p;
  Eigen::Matrix3d m_rot;
  Eigen::Vector3d m_pos;
  // Limits.
  Vector6d lower, upper;
  int turn_min[6], turn_max[6];  // turns k that can bring an angle of (-pi, pi] into the limits
  bool coupled = false;
  bool coupled_joint[6] = {false, false, false, false, false, false};
};

struct BaseSolution {
  Vector6d q;
  IkBranch branch;
  bool check = false;       // residual must be verified by FK
  bool degenerate = false;  // at a shoulder, elbow or wrist singularity: a conventional choice of angles
};

// Why a side (front/back) of the arm has no analytic solution.
enum class Reach { Ok, InsideOffset, TooFar, TooClose };

struct BaseSet {
  int n = 0;
  BaseSolution s[8];
  Reach side_reach[2] = {Reach::Ok, Reach::Ok};
  double side_shortfall_mm[2] = {0, 0};
};

void poe_fk(const Core& c, const Vector6d& q, Eigen::Matrix3d& R, Eigen::Vector3d& pos, Jacobian6d* J) {
  Eigen::Matrix3d racc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pacc = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 6> axis, point;
  for (int i = 0; i < 6; ++i) {
    axis[i] = racc * c.h[i];
    point[i] = racc * c.p[i] + pacc;
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(q[i], c.h[i]).toRotationMatrix();
    pacc += racc * (c.p[i] - rot * c.p[i]);
    racc = racc * rot;
  }
  R = racc * c.m_rot;
  pos = racc * c.m_pos + pacc;
  if (J) {
    for (int i = 0; i < 6; ++i) {
      J->block<3, 1>(0, i) = axis[i].cross(pos - point[i]);
      J->block<3, 1>(3, i) = axis[i];
    }
  }
}

void residual(const Core& c, const Pose& target, const Vector6d& q, double* pos_err, double* rot_err,
              Vector6d* e, Jacobian6d* J) {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  poe_fk(c, q, R, p, J);
  const Eigen::Vector3d dp = target.translation() - p;
  const Eigen::AngleAxisd aa(target.linear() * R.transpose());
  *pos_err = dp.norm();
  *rot_err = std::abs(aa.angle());
  if (e) {
    e->head<3>() = dp;
    e->tail<3>() = aa.angle() * aa.axis();
  }
}

// Damped Newton on the POE model; returns false when the residual stays above the acceptance
// thresholds (only possible for a pose just outside the workspace or a badly approximate chain).
bool polish(const Core& c, const Pose& target, Vector6d& q) {
  double pe, re;
  Vector6d e;
  Jacobian6d J;
  residual(c, target, q, &pe, &re, &e, &J);
  // Linear rows in mm, angular in rad: scale lengths by 1 m so both weigh alike in the damping.
  const double scale = 1e-3;
  for (int it = 0; it < 10 && (pe > 1e-10 || re > 1e-13); ++it) {
    Jacobian6d Js = J;
    Js.topRows<3>() *= scale;
    Vector6d es = e;
    es.head<3>() *= scale;
    const Matrix6d JJt = Js * Js.transpose() + 1e-18 * Matrix6d::Identity();
    const Vector6d dq = Js.transpose() * JJt.partialPivLu().solve(es);
    Vector6d qn = q + dq;
    double pn, rn;
    Vector6d en;
    Jacobian6d Jn;
    residual(c, target, qn, &pn, &rn, &en, &Jn);
    if (pn * scale + rn >= pe * scale + re) break;
    q = qn;
    pe = pn;
    re = rn;
    e = en;
    J = Jn;
  }
  for (int i = 0; i < 6; ++i) q[i] = wrap_any(q[i]);
  return pe <= kAcceptPositionMm && re <= kAcceptRotationRad;
}

// An angle difference brought into [-pi, pi].  Within three half-turns one turn off is the same value
// as wrap_any's remainder (the subtraction is exact there, by Sterbenz's lemma) without its libm call,
// which the branch comparisons along a path paid on every front/back pair.
inline double turn_difference(double d) {
  const double m = std::abs(d);
  if (m <= kPi) return d;
  if (m <= 3.0 * kPi) {
    double r = d > 0 ? d - kTwoPi : d + kTwoPi;
    if (r <= -kPi) r += kTwoPi;
    return r;
  }
  return wrap_any(d);
}
// |a - b| modulo one turn, in [0, pi].
inline double turn_distance(double a, double b) { return std::abs(turn_difference(a - b)); }

// Analytic solutions of every branch (angles in (-pi, pi]), before limits and turn variants.  With
// `near`, the arm solutions (q1..q3) farther than `near_rad` from it, turns aside, are dropped before
// their wrists are computed (path tracking needs the branch it is on).
void solve_base(const Core& c, const Pose& target, BaseSet& set, const Vector6d* near = nullptr,
                double near_rad = 0.0) {
  set.n = 0;
  const Eigen::Matrix3d RT = target.linear();
  const Eigen::Vector3d pw = RT * c.tcp_wc + target.translation();
  const Eigen::Vector3d pb = c.Bt * (pw - c.p1);
  const double px = pb.x(), py = pb.y(), pz = pb.z();
  const Eigen::Matrix3d K = c.Bt * (RT * c.G);

  const double rho2 = px * px + py * py;
  double rf2 = rho2 - c.lateral * c.lateral;
  bool clamped_side = false;
  if (rf2 < 0) {
    const double short_mm = std::abs(c.lateral) - std::sqrt(rho2);
    if (short_mm > kReachSlackMm) {
      for (int side = 0; side < 2; ++side) {
        set.side_reach[side] = Reach::InsideOffset;
        set.side_shortfall_mm[side] = short_mm;
      }
      return;
    }
    rf2 = 0;
    clamped_side = true;
  }
  const double rf = std::sqrt(rf2);

  for (int side = 0; side < 2; ++side) {
    const bool front = side == 0;
    const double r = front ? rf : -rf;
    // q1 = angle(px, py) - angle(r, lateral), as a normalised (cos, sin) pair.
    double c1 = px * r + py * c.lateral;
    double s1 = py * r - px * c.lateral;
    const double n1 = std::sqrt(c1 * c1 + s1 * s1);
    const bool shoulder_singular = !(n1 > 1e-24);
    if (n1 > 1e-24) {
      c1 /= n1;
      s1 /= n1;
    } else {
      // Wrist centre on the J1 axis (shoulder singularity): any q1 works; keep 0 (front) / pi (back).
      c1 = front ? 1.0 : -1.0;
      s1 = 0.0;
    }
    const double q1 = fast_atan2(s1, c1);
    if (near && turn_distance(q1, (*near)[0]) > near_rad) continue;

    const double X = r - c.sx, Z = pz - c.sz;
    const double d2 = X * X + Z * Z;
    double kappa = (d2 - c.sum_sq) / c.two_ab;
    bool clamped = clamped_side;
    if (kappa > 1.0) {
      const double beyond = std::sqrt(d2) - c.l_max;
      if (beyond > kReachSlackMm) {
        set.side_reach[side] = Reach::TooFar;
        set.side_shortfall_mm[side] = beyond;
        continue;
      }
      kappa = 1.0;
      clamped = true;
    } else if (kappa < -1.0) {
      const double inside = c.l_min - std::sqrt(d2);
      if (inside > kReachSlackMm) {
        set.side_reach[side] = Reach::TooClose;
        set.side_shortfall_mm[side] = inside;
        continue;
      }
      kappa = -1.0;
      clamped = true;
    }
    const double sg = std::sqrt(std::max(0.0, 1.0 - kappa * kappa));

    // Rows of Rz(q1)^T K, shared by both elbows.
    const Eigen::RowVector3d k0 = c1 * K.row(0) + s1 * K.row(1);
    const Eigen::RowVector3d k1 = -s1 * K.row(0) + c1 * K.row(1);
    const Eigen::RowVector3d k2 = K.row(2);

    for (int elbow = 0; elbow < 2; ++elbow) {
      const bool up = elbow == 0;
      // Wrist centre forward of the lower arm <=> negative elbow angle; that is "up" in front of J1
      // and "down" behind it (the arm seen from the other side).
      const bool forward = up == front;
      const double sgam = forward ? -sg : sg;
      const double c3 = kappa * c.cdel - sgam * c.sdel;
      const double s3 = sgam * c.cdel + kappa * c.sdel;
      const double ex = c.ax + c3 * c.bx - s3 * c.bz;
      const double ez = c.az + s3 * c.bx + c3 * c.bz;
      double c2 = X * ex + Z * ez;
      double s2 = ex * Z - ez * X;
      const double n2 = std::sqrt(c2 * c2 + s2 * s2);
      const bool elbow_singular = !(n2 > 1e-24);
      if (n2 > 1e-24) {
        c2 /= n2;
        s2 /= n2;
      } else {
        c2 = 1.0;
        s2 = 0.0;
      }
      const double phi2 = fast_atan2(s2, c2);
      const double phi3 = fast_atan2(s3, c3);
      if (near && (turn_distance(wrap_near(-c.sigma2 * phi2), (*near)[1]) > near_rad ||
                   turn_distance(wrap_near(-c.sigma3 * phi3), (*near)[2]) > near_rad))
        continue;
      const double c23 = c2 * c3 - s2 * s3;
      const double s23 = s2 * c3 + c2 * s3;

      // Wrist rotation in the wrist frame: R' = F_B^T Ry'(phi23)^T Rz(q1)^T K.
      Eigen::Matrix3d T3;
      T3.row(0) = c23 * k0 + s23 * k2;
      T3.row(1) = k1;
      T3.row(2) = -s23 * k0 + c23 * k2;
      const Eigen::Matrix3d Rp = c.FBt * T3;

      // R' = Rx(q4) Ry(q5) Rx(sigma6 q6).  q4 from the first column; q5, q6 from Rx(q4)^T R', which
      // stays well conditioned near the wrist singularity (errors in q4 are absorbed by q6).
      const double hyp = std::sqrt(Rp(1, 0) * Rp(1, 0) + Rp(2, 0) * Rp(2, 0));
      double sa = 0.0, ca = 1.0;
      if (hyp > kWristSingular) {
        sa = Rp(1, 0) / hyp;
        ca = -Rp(2, 0) / hyp;
      }
      const double m00 = Rp(0, 0);
      const double m11 = ca * Rp(1, 1) + sa * Rp(2, 1);
      const double m12 = ca * Rp(1, 2) + sa * Rp(2, 2);
      const double m20 = -sa * Rp(1, 0) + ca * Rp(2, 0);
      const double q4 = fast_atan2(sa, ca);
      const double q5 = fast_atan2(-m20, m00);
      const double cq = fast_atan2(-m12, m11);

      Vector6d q;
      q << q1, wrap_near(-c.sigma2 * phi2), wrap_near(-c.sigma3 * phi3), q4, q5, wrap_near(c.sigma6 * cq);
      BaseSolution& a = set.s[set.n++];
      a.q = q;
      a.branch.front = front;
      a.branch.elbow_up = up;
      a.branch.wrist_flip = false;
      a.check = clamped || !c.exact;
      a.degenerate = shoulder_singular || elbow_singular || !(hyp > kWristSingular);

      BaseSolution& b = set.s[set.n++];
      b = a;
      b.branch.wrist_flip = true;
      if (hyp > kWristSingular) {
        // The other wrist: q4 + pi, -q5, q6 + pi.
        b.q[3] = wrap_near(q4 + kPi);
        b.q[4] = -q5;
        b.q[5] = wrap_near(c.sigma6 * (cq + kPi));
      }
    }
  }
}

// Appends the turn variants of `base` that satisfy the limits.
void expand(const Core& c, const RobotModel& robot, const BaseSolution& base, std::vector<IkSolution>& out) {
  constexpr int kMaxVariants = 8;
  double cand[6][kMaxVariants];
  int count[6];
  bool coupled_varies = false;
  for (int j = 0; j < 6; ++j) {
    count[j] = 0;
    const double lo = c.lower[j], hi = c.upper[j];
    for (int k = c.turn_min[j]; k <= c.turn_max[j] && count[j] < kMaxVariants; ++k) {
      const double v = base.q[j] + k * kTwoPi;
      if (v >= lo - kLimitTol && v <= hi + kLimitTol) cand[j][count[j]++] = std::min(hi, std::max(lo, v));
    }
    if (count[j] == 0) return;
    coupled_varies |= c.coupled_joint[j] && count[j] > 1;
  }
  IkSolution sol;
  sol.branch = base.branch;
  for (int j = 0; j < 6; ++j) sol.q[j] = cand[j][0];
  // Coupled limits only read their own joints: unless those have several variants, one check does.
  if (c.coupled && !coupled_varies && !robot.within_limits(sol.q, kLimitTol)) return;
  const bool check_each = c.coupled && coupled_varies;
  int idx[6] = {0, 0, 0, 0, 0, 0};
  while (true) {
    if (!check_each || robot.within_limits(sol.q, kLimitTol)) out.push_back(sol);
    int j = 5;
    while (j >= 0 && ++idx[j] == count[j]) {
      idx[j] = 0;
      sol.q[j] = cand[j][0];
      --j;
    }
    if (j < 0) break;
    sol.q[j] = cand[j][idx[j]];
  }
}

void check_pose(const Pose& pose, const char* what) {
  const auto& m = pose.matrix();
  if (!m.topRows<3>().allFinite())
    throw InvalidInputError(std::string(what) + " has non-finite entries (NaN or infinity)");
  const Eigen::Matrix3d R = pose.linear();
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  // Lenient: rotations read from files with a few decimals are fine; this catches scaled or
  // mirrored matrices, for which no joint vector could match the pose.
  if (orth > 1e-4 || R.determinant() < 0)
    throw InvalidInputError(std::string(what) + " rotation is not a proper rotation matrix (|R^T R - I| = " +
                            fmt(orth, 9) + ")");
}

std::string position_text(const Pose& pose) {
  const Eigen::Vector3d t = pose.translation();
  return "(" + fmt(t.x()) + ", " + fmt(t.y()) + ", " + fmt(t.z()) + ") mm";
}

}  // namespace

struct InverseKinematics::Derived {
  Core core;
};

std::string IkBranch::label() const {
  std::string s = front ? "front" : "back";
  s += elbow_up ? "/up" : "/down";
  s += wrist_flip ? "/flip" : "/noflip";
  return s;
}

std::string InverseKinematics::structure_problem(const RobotModel& robot) { return analyse(robot, nullptr); }

InverseKinematics::InverseKinematics(const RobotModel& robot, const std::string& tool)
    : InverseKinematics(robot, robot.tool(tool).flange_T_tcp) {}

InverseKinematics::InverseKinematics(const RobotModel& robot, const Pose& flange_T_tcp)
    : robot_(robot), flange_T_tcp_(flange_T_tcp) {
  check_pose(flange_T_tcp, "flange_T_tcp");
  tcp_T_flange_ = flange_T_tcp.inverse(Eigen::Isometry);
  ArmGeometry g;
  const std::string problem = analyse(robot, &g);
  if (!problem.empty())
    throw KinematicStructureError("robot '" + robot.name() +
                                  "': analytic IK needs an ortho-parallel arm with a spherical wrist: " + problem);
  params_ = g.params;

  auto d = std::make_shared<Derived>();
  Core& c = d->core;
  c.Bt = g.basis.transpose();
  c.p1 = g.p1;
  c.lateral = g.lateral;
  c.sx = g.shoulder_x;
  c.sz = g.shoulder_z;
  c.ax = g.ax;
  c.az = g.az;
  c.bx = g.bx;
  c.bz = g.bz;
  const double la = std::hypot(g.ax, g.az), lb = std::hypot(g.bx, g.bz);
  c.sum_sq = la * la + lb * lb;
  c.two_ab = 2.0 * la * lb;
  c.l_max = la + lb;
  c.l_min = std::abs(la - lb);
  const double delta = std::atan2(g.az, g.ax) - std::atan2(g.bz, g.bx);
  c.cdel = std::cos(delta);
  c.sdel = std::sin(delta);
  c.sigma2 = g.sigma2;
  c.sigma3 = g.sigma3;
  c.sigma6 = g.sigma6;
  c.exact = g.exact;

  const Pose m_tcp = g.base_T_flange * flange_T_tcp;
  c.FBt = (g.basis.transpose() * g.wrist_frame).transpose();
  c.G = m_tcp.linear().transpose() * g.wrist_frame;
  c.tcp_wc = m_tcp.inverse(Eigen::Isometry) * g.wrist_centre;
  c.h = g.h;
  c.p = g.p;
  c.m_rot = m_tcp.linear();
  c.m_pos = m_tcp.translation();
  c.lower = robot.limits().lower;
  c.upper = robot.limits().upper;
  for (int j = 0; j < 6; ++j) {
    c.turn_min[j] = static_cast<int>(std::ceil((c.lower[j] - kLimitTol - kPi) / kTwoPi));
    c.turn_max[j] = static_cast<int>(std::floor((c.upper[j] + kLimitTol + kPi) / kTwoPi));
  }
  c.coupled = !robot.coupled_limits().empty();
  for (const CoupledLimit& cl : robot.coupled_limits()) {
    if (cl.joint >= 0 && cl.joint < 6) c.coupled_joint[cl.joint] = true;
    if (cl.if_joint >= 0 && cl.if_joint < 6) c.coupled_joint[cl.if_joint] = true;
  }
  derived_ = std::move(d);
}

int InverseKinematics::solve(const Pose& base_T_tcp, std::vector<IkSolution>& out) const {
  out.clear();
  check_pose(base_T_tcp, "IK target pose");
  const Core& c = derived_->core;
  BaseSet set;
  solve_base(c, base_T_tcp, set);
  for (int i = 0; i < set.n; ++i) {
    BaseSolution& b = set.s[i];
    if (b.check && !polish(c, base_T_tcp, b.q)) continue;
    expand(c, robot_, b, out);
  }
  return static_cast<int>(out.size());
}

bool InverseKinematics::track_near(const Pose& base_T_tcp, Vector6d& q, double max_step_rad) const {
  const Core& c = derived_->core;
  if (!c.exact || !base_T_tcp.matrix().allFinite() || !q.allFinite()) return false;
  BaseSet set;
  solve_base(c, base_T_tcp, set, &q, max_step_rad);
  const BaseSolution* best = nullptr;
  double bd = max_step_rad;
  for (int i = 0; i < set.n; ++i) {
    double d = 0.0;
    for (int j = 0; j < 6 && d <= bd; ++j) d = std::max(d, turn_distance(set.s[i].q[j], q[j]));
    if (d <= bd) {
      bd = d;
      best = &set.s[i];
    }
  }
  // A clamped or singular solution is a convention, not the continuation of the path: Newton decides.
  if (!best || best->check || best->degenerate) return false;
  for (int j = 0; j < 6; ++j) q[j] += turn_difference(best->q[j] - q[j]);
  return true;
}

std::vector<IkSolution> InverseKinematics::solve(const Pose& base_T_tcp) const {
  std::vector<IkSolution> out;
  out.reserve(16);
  solve(base_T_tcp, out);
  return out;
}

namespace {

// The turn variant of q closest to the limits, for explaining why a solution was rejected.
Vector6d least_violating_variant(const Core& c, const Vector6d& q) {
  Vector6d best = q;
  for (int j = 0; j < 6; ++j) {
    double bv = std::numeric_limits<double>::infinity();
    for (int k = -3; k <= 3; ++k) {
      const double v = q[j] + k * kTwoPi;
      const double viol = std::max({0.0, c.lower[j] - v, v - c.upper[j]});
      if (viol < bv - 1e-15 || (viol <= bv + 1e-15 && std::abs(v) < std::abs(best[j]))) {
        bv = viol;
        best[j] = v;
      }
    }
  }
  return best;
}

std::string explain(const Core& c, const RobotModel& robot, const Pose& target, const IkBranch* only) {
  BaseSet set;
  solve_base(c, target, set);
  std::ostringstream msg;
  msg << "robot '" << robot.name() << "': no IK solution";
  if (only) msg << " on branch " << only->label();
  msg << " for the TCP at " << position_text(target) << ": ";
  bool any = false;
  auto sep = [&]() {
    if (any) msg << "; ";
    any = true;
  };
  for (int side = 0; side < 2; ++side) {
    const bool front = side == 0;
    if (only && only->front != front) continue;
    const double mm = set.side_shortfall_mm[side];
    const char* name = front ? "front" : "back";
    switch (set.side_reach[side]) {
      case Reach::Ok:
        break;
      case Reach::InsideOffset:
        sep();
        msg << name << ": the wrist centre is " << fmt(mm) << " mm too close to the J1 axis (lateral offset "
            << fmt(std::abs(c.lateral)) << " mm)";
        break;
      case Reach::TooFar:
        sep();
        msg << name << ": out of reach by " << fmt(mm) << " mm";
        break;
      case Reach::TooClose:
        sep();
        msg << name << ": the wrist centre is " << fmt(mm) << " mm too close to the shoulder";
        break;
    }
  }
  for (int i = 0; i < set.n; ++i) {
    BaseSolution b = set.s[i];
    if (only && !(b.branch == *only)) continue;
    sep();
    if (b.check && !polish(c, target, b.q)) {
      msg << b.branch.label() << ": no exact solution (numerical refinement did not converge)";
      continue;
    }
    const Vector6d v = least_violating_variant(c, b.q);
    std::string reason = "outside joint limits";
    try {
      robot.check_limits(v);
    } catch (const Error& e) {
      reason = std::string("outside joint limits (") + e.what() + ")";
    }
    msg << b.branch.label() << ": " << reason;
  }
  if (!any) msg << "no analytic solution";
  return msg.str();
}

double max_abs_diff(const Vector6d& a, const Vector6d& b) { return (a - b).cwiseAbs().maxCoeff(); }

}  // namespace

IkSolution InverseKinematics::nearest(const Pose& base_T_tcp, const Vector6d& seed) const {
  check_finite(seed, "IK seed");
  std::vector<IkSolution> sols;
  sols.reserve(32);
  solve(base_T_tcp, sols);
  if (sols.empty()) throw UnreachableError(explain(derived_->core, robot_, base_T_tcp, nullptr));
  const IkSolution* best = &sols.front();
  double bd = max_abs_diff(best->q, seed);
  for (const IkSolution& s : sols) {
    const double d = max_abs_diff(s.q, seed);
    if (d < bd) {
      bd = d;
      best = &s;
    }
  }
  IkSolution r = *best;
  // At an exact wrist singularity only q4 + sigma6 q6 is determined: move that freedom to the seed.
  // (With |q5| <= 1e-12 the pose changes by at most |q5| * |dq4| < 1e-11 rad.)
  if (std::abs(r.q[4]) <= 1e-12) {
    const Core& c = derived_->core;
    IkSolution alt = r;
    alt.q[3] = std::min(c.upper[3], std::max(c.lower[3], seed[3]));
    const double q6 = r.q[5] + c.sigma6 * (r.q[3] - alt.q[3]);
    alt.q[5] = q6 + kTwoPi * std::round((seed[5] - q6) / kTwoPi);
    if (robot_.within_limits(alt.q, kLimitTol) && max_abs_diff(alt.q, seed) < bd) r = alt;
  }
  return r;
}

IkSolution InverseKinematics::on_branch(const Pose& base_T_tcp, const IkBranch& branch, const Vector6d* seed) const {
  if (seed) check_finite(*seed, "IK seed");
  std::vector<IkSolution> sols;
  sols.reserve(32);
  solve(base_T_tcp, sols);
  const Vector6d ref = seed ? *seed : Vector6d::Zero();
  const IkSolution* best = nullptr;
  double bd = std::numeric_limits<double>::infinity();
  for (const IkSolution& s : sols) {
    if (!(s.branch == branch)) continue;
    const double d = max_abs_diff(s.q, ref);
    if (d < bd) {
      bd = d;
      best = &s;
    }
  }
  if (!best) throw UnreachableError(explain(derived_->core, robot_, base_T_tcp, &branch));
  return *best;
}

IkBranch InverseKinematics::branch_of(const Vector6d& q) const {
  check_finite(q, "joints");
  const Core& c = derived_->core;
  const double phi2 = -c.sigma2 * q[1];
  const double phi3 = -c.sigma3 * q[2];
  const double c3 = std::cos(phi3), s3 = std::sin(phi3);
  // Forearm vector (J3 -> wrist centre) after J3, and its side of the lower arm.
  const double fx = c3 * c.bx - s3 * c.bz, fz = s3 * c.bx + c3 * c.bz;
  const double side = c.ax * fz - c.az * fx;
  const double ex = c.ax + fx, ez = c.az + fz;
  const double r = c.sx + std::cos(phi2) * ex - std::sin(phi2) * ez;
  IkBranch b;
  b.front = r >= 0;
  const bool forward = side <= 0;
  b.elbow_up = forward == b.front;
  b.wrist_flip = q[4] < 0;
  return b;
}

}  // namespace curvetrack
