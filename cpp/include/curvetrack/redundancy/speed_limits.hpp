// Path-speed limits of a joint path traversed along the TCP arc length s (mm):
//  * the per-point limit from the joint velocity limits,
//  * the per-point path-speed limit under joint velocity and configuration-dependent joint
//    acceleration limits (J1-J3 from the (q2, q3) table, per direction): the highest speed at which
//    any admissible traversal (free start and end speeds) can pass each point, from the backward
//    pass (controllable sets) and the forward pass (reachable sets) of time-optimal path
//    parameterisation by reachability analysis (TOPP-RA, Pham & Pham 2018), and its minimum;
//  * the exact bound for traversal at one uniform speed:
//        v* = min_{s, j} min( v_j / |dq_j/ds|, sqrt(a_j(q) / |d2q_j/ds2|) ).
// Speeds in mm/s.  The path variable is x = sdot^2, the control u = sddot; the discretisation is
// x_{i+1} = x_i + 2 (s_{i+1} - s_i) u_i with the constraints collocated at s_i (as in toppra).
#pragma once

#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::redundancy {

struct SpeedLimitProfile {
  Eigen::VectorXd s_mm;                   ///< arc length at each point
  Eigen::VectorXd velocity_limit_mm_s;    ///< min_j v_j / |dq_j/ds| (joint velocity limits only)
  Eigen::VectorXd max_velocity_curve_mm_s;  ///< velocity and acceleration limits, pointwise
  Eigen::VectorXd controllable_mm_s;      ///< backward pass: the largest speed from which the rest is feasible
  /// sqrt(min(controllable, reachable)): the highest speed of any admissible traversal at each point
  Eigen::VectorXd speed_limit_mm_s;
  /// The orientation turn budget's cap per point when one was applied (orientation_turn.hpp), which
  /// then also bounds speed_limit_mm_s; empty otherwise.
  Eigen::VectorXd orientation_turn_limit_mm_s;
  double min_speed_limit_mm_s = 0;        ///< min of speed_limit_mm_s
  int min_index = 0;                      ///< where it is reached
  double uniform_speed_mm_s = 0;          ///< v*
  int uniform_index = 0, uniform_joint = 0;  ///< where v* is set, and by which joint
  bool uniform_by_acceleration = false;      ///< v* set by an acceleration (else a velocity) limit
};

/// Cumulative chord length of N x 3 positions (mm), starting at 0.
Eigen::VectorXd arc_length(const Eigen::Ref<const Points3>& positions);

/// dq/ds and d2q/ds2 at every point by 3-point Lagrange differences on the (non-uniform) grid s.
/// InvalidInputError when s is not strictly increasing (naming the row) or N < 3.
void path_derivatives(const Eigen::Ref<const JointArray>& Q, const Eigen::Ref<const Eigen::VectorXd>& s,
                      JointArray& dQ, JointArray& ddQ);

/// Speed limits from the joint path and its s-derivatives (all N x 6, s strictly increasing).
SpeedLimitProfile path_speed_limits(const RobotModel& robot, const Eigen::Ref<const JointArray>& Q,
                                    const Eigen::Ref<const JointArray>& dQ, const Eigen::Ref<const JointArray>& ddQ,
                                    const Eigen::Ref<const Eigen::VectorXd>& s);

/// Speed limits of a joint path with the derivatives from path_derivatives(Q, s).
SpeedLimitProfile path_speed_limits(const RobotModel& robot, const Eigen::Ref<const JointArray>& Q,
                                    const Eigen::Ref<const Eigen::VectorXd>& s);

}  // namespace curvetrack::redundancy
