#include "curvetrack/redundancy/orientation_turn.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "curvetrack/error.hpp"

namespace curvetrack::redundancy {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Rotation vector (rad) of a unit quaternion, the short way round (Eigen keeps the angle in [0, pi]).
Eigen::Vector3d rotation_vector(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.axis() * aa.angle();
}

// Orientation at arc length x by slerp between the path's points; `k` is a cursor that only moves
// forward (the queries come in increasing x).
Eigen::Quaterniond orientation_at(const std::vector<Eigen::Quaterniond>& R, const Eigen::Ref<const Eigen::VectorXd>& s,
                                  double x, Eigen::Index& k) {
  const Eigen::Index n = s.size();
  while (k + 2 < n && s[k + 1] <= x) ++k;
  const double t = std::clamp((x - s[k]) / (s[k + 1] - s[k]), 0.0, 1.0);
  return R[k].slerp(t, R[k + 1]);
}

}  // namespace

void OrientationTurnBudget::validate() const {
  const auto bad = [](const char* what, double v, const char* need) {
    throw InvalidInputError(std::string("orientation turn budget: ") + what + " = " + std::to_string(v) + " " + need);
  };
  if (!(std::isfinite(rate_deg_s) && rate_deg_s >= 0)) bad("rate_deg_s", rate_deg_s, "must be finite and >= 0");
  if (!(std::isfinite(rate_per_mm_deg_s) && rate_per_mm_deg_s >= 0))
    bad("rate_per_mm_deg_s", rate_per_mm_deg_s, "must be finite and >= 0");
  if (!(std::isfinite(segment_length_mm) && segment_length_mm >= 0))
    bad("segment_length_mm", segment_length_mm, "must be finite and >= 0 (0 = no budget)");
  if (!(std::isfinite(window_mm) && window_mm >= 0 && window_mm <= 0.5 * segment_length_mm + 1e-12))
    bad("window_mm", window_mm, ("must lie in 0..segment_length_mm / 2 = " + std::to_string(0.5 * segment_length_mm)).c_str());
}

Eigen::VectorXd orientation_turn_speed_limits(const std::vector<Eigen::Quaterniond>& R,
                                              const Eigen::Ref<const Eigen::VectorXd>& s,
                                              const OrientationTurnBudget& budget) {
  budget.validate();
  const Eigen::Index n = s.size();
  if (static_cast<Eigen::Index>(R.size()) != n)
    throw InvalidInputError("orientation turn limits: " + std::to_string(R.size()) + " orientations but " +
                            std::to_string(n) + " arc-length values");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(s[i]) || !R[i].coeffs().allFinite())
      throw InvalidInputError("orientation turn limits: point " + std::to_string(i) + " is not finite");
    if (i > 0 && !(s[i] > s[i - 1]))
      throw InvalidInputError("orientation turn limits: arc length is not strictly increasing at point " +
                              std::to_string(i));
  }
  Eigen::VectorXd v = Eigen::VectorXd::Constant(n, kInf);
  if (!budget.active() || n < 2) return v;
  const double L = budget.segment_length_mm;
  const double rate = (budget.rate_deg_s + budget.rate_per_mm_deg_s * budget.window_mm) * M_PI / 180.0;  // rad/s
  Eigen::Index k_before = 0, k_after = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (s[i] - L < s[0] || s[i] + L > s[n - 1]) continue;
    const Eigen::Quaterniond r0 = R[i].normalized();
    const Eigen::Quaterniond rb = orientation_at(R, s, s[i] - L, k_before).normalized();
    const Eigen::Quaterniond ra = orientation_at(R, s, s[i] + L, k_after).normalized();
    // Both rates in the frame at s (as the controller compares them at the waypoint), rad/mm.
    const Eigen::Vector3d g_in = rotation_vector(rb.conjugate() * r0) / L;
    const Eigen::Vector3d g_out = rotation_vector(r0.conjugate() * ra) / L;
    const double dk = (g_out - g_in).norm();
    if (dk > 1e-15) v[i] = rate / dk;
  }
  return v;
}

Eigen::VectorXd orientation_turn_speed_limits(const PoeKinematics& kinematics, const Eigen::Ref<const JointArray>& Q,
                                              const Eigen::Ref<const Eigen::VectorXd>& s,
                                              const OrientationTurnBudget& budget) {
  if (Q.rows() != s.size())
    throw InvalidInputError("orientation turn limits: " + std::to_string(Q.rows()) + " joint rows but " +
                            std::to_string(s.size()) + " arc-length values");
  if (!budget.active()) {
    budget.validate();
    return Eigen::VectorXd::Constant(s.size(), kInf);
  }
  std::vector<Eigen::Quaterniond> R(static_cast<size_t>(Q.rows()));
  Eigen::Vector3d p;
  Eigen::Matrix3d m;
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    if (!Q.row(i).allFinite())
      throw InvalidInputError("orientation turn limits: joint row " + std::to_string(i) + " is not finite");
    kinematics.fk(Q.row(i).transpose(), p, m);
    R[static_cast<size_t>(i)] = Eigen::Quaterniond(m);
  }
  return orientation_turn_speed_limits(R, s, budget);
}

void cap_speed_limits(SpeedLimitProfile& profile, const Eigen::Ref<const Eigen::VectorXd>& cap) {
  const Eigen::Index n = profile.speed_limit_mm_s.size();
  if (cap.size() != n)
    throw InvalidInputError("cap_speed_limits: " + std::to_string(cap.size()) + " caps for a profile of " +
                            std::to_string(n) + " points");
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isnan(cap[i]) || cap[i] < 0)
      throw InvalidInputError("cap_speed_limits: cap " + std::to_string(i) + " is NaN or negative");
  profile.orientation_turn_limit_mm_s = cap;
  profile.min_speed_limit_mm_s = kInf;
  for (Eigen::Index i = 0; i < n; ++i) {
    profile.speed_limit_mm_s[i] = std::min(profile.speed_limit_mm_s[i], cap[i]);
    if (profile.speed_limit_mm_s[i] < profile.min_speed_limit_mm_s) {
      profile.min_speed_limit_mm_s = profile.speed_limit_mm_s[i];
      profile.min_index = static_cast<int>(i);
    }
  }
}

}  // namespace curvetrack::redundancy
