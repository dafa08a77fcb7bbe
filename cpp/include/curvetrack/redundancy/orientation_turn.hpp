// The controller's orientation turn budget as a path-speed limit of the resolved path.
//
// A program of linear moves interpolates the tool orientation at a constant rate g (rad per mm of
// path) within each move, so where the path's rotation rate changes the rate jumps by
// dk = |g_out - g_in| at every waypoint.  The ABB controller turns the tool through that jump within the
// junction's orientation window (half-width w) and slows there to v <= (a + b w) / dk (the profile's
// blend.orientation_turn_rate_deg_s a and blend.orientation_turn_rate_per_mm_deg_s b; measured on the
// RobotStudio recordings, see docs/emulator_model.md).  Part pose and configuration do not change dk
// (a rigid motion of the whole path turns g_in and g_out alike); the tool roll along the path does:
// its second derivative adds to the jumps, so the placement search is given this limit to choose the
// roll against (curve 1 on the IRB 6640 in 5 mm moves: the roll searched without the budget jumps
// enough to cap the path at 460 mm/s where its joint limits allow 549; searched with it, 516 / 533).
//
// Moves of length L are assumed to start anywhere: at each point s of the path the jump is that of
// two moves s - L -> s -> s + L, with the orientations at s +- L interpolated (slerp) between the
// path's points, and the limit (a + b w) / dk holds at s; points closer than L to an end get none.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/redundancy/speed_limits.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::redundancy {

struct OrientationTurnBudget {
  double rate_deg_s = 0;         ///< a: the turn rate the controller allows at any window (deg/s)
  double rate_per_mm_deg_s = 0;  ///< b: its growth with the window's half-width (deg/s per mm)
  double segment_length_mm = 0;  ///< L: length of the program's moves; 0 = no budget
  double window_mm = 0;          ///< w: half-width of the orientation window at a junction, 0..L/2 (mm)
  /// True when the budget limits anything (L > 0 and a + b w > 0).
  bool active() const { return segment_length_mm > 0 && rate_deg_s + rate_per_mm_deg_s * window_mm > 0; }
  void validate() const;  ///< InvalidInputError naming a negative, non-finite or too wide value
};

/// Per point of the path (orientations along the arc length s, mm, strictly increasing): the speed
/// (mm/s) at which moves of budget.segment_length_mm turn the tool within the budget there; +inf where
/// the rotation rate does not change, within L of either end, or for an inactive budget.
Eigen::VectorXd orientation_turn_speed_limits(const std::vector<Eigen::Quaterniond>& orientations,
                                              const Eigen::Ref<const Eigen::VectorXd>& s,
                                              const OrientationTurnBudget& budget);

/// The same for a joint path (N x 6, rad): the flange orientations from `kinematics` (the tool's fixed
/// rotation does not change the jumps).
Eigen::VectorXd orientation_turn_speed_limits(const PoeKinematics& kinematics, const Eigen::Ref<const JointArray>& Q,
                                              const Eigen::Ref<const Eigen::VectorXd>& s,
                                              const OrientationTurnBudget& budget);

/// Lowers `profile`'s speed limit to `cap` (mm/s, one per point) where the cap is lower, keeps the cap
/// in profile.orientation_turn_limit_mm_s and updates min_speed_limit_mm_s / min_index.
void cap_speed_limits(SpeedLimitProfile& profile, const Eigen::Ref<const Eigen::VectorXd>& cap);

}  // namespace curvetrack::redundancy
