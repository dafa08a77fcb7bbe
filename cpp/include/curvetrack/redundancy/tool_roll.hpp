// Tool-roll resolution: the joint path that puts the TCP on every point of a placed curve with the
// tool z axis along the curve normal, leaving the roll about z free (5 task DOF, 6 joints).
//
// At each point the solver starts from the previous joints and iterates
//     minimize || W (J_r(q) dq - nu) ||^2 + W_q ||dq||^2   s.t.  q_min <= q + dq <= q_max
// with J_r = [[-[z]x J_w], [J_v]] (tool-z and position increments), nu = [n_d - z; p_d - p] and
// W = diag(w_n, w_n, w_n, 1, 1, 1), solving this 6-variable box QP exactly (box_qp.hpp), then a
// backtracking line search on q + alpha dq, until the position and normal errors are within
// tolerance.  The roll follows from the minimum-joint-motion regularisation, plus an optional roll
// bias along the curve (a second solve with a roll row on the first iteration at each point).
#pragma once

#include <memory>
#include <string>

#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::redundancy {

/// Why a point could not be tracked.
enum class TrackFailure {
  None = 0,
  JointLimit,     ///< the error cannot be reduced without leaving a joint's range
  Singularity,    ///< the Jacobian lost rank (or the joints jumped, as near a wrist singularity)
  Unreachable,    ///< the pose is outside the workspace (no IK solution)
  NoConvergence,  ///< iteration cap hit without a specific cause
};
const char* to_string(TrackFailure f);

struct ToolRollOptions {
  double position_tolerance_mm = 1e-3;
  double normal_tolerance_rad = 1e-5;
  double joint_regularization = 0.01;  ///< W_q, in units of the weighted residual squared per rad^2
  /// Per-joint factors of W_q (W_q diag(joint_weights)): they steer the free roll towards the joints
  /// with the most velocity/acceleration headroom.  All ones = the plain minimum-norm step.
  Vector6d joint_weights = Vector6d::Ones();
  double normal_weight_mm = 100.0;     ///< w_n: weight of the normal rows (mm of position per rad)
  /// Roll bias (rad per mm of arc), piecewise linear over the curve's arc-length fraction at these
  /// knots (evenly spaced, first at the start and last at the end; one value = constant): at each
  /// point the roll turns by the minimum-norm step's roll plus bias x arc step.  Empty = the plain
  /// minimum-norm roll.  The placement search makes these decision variables: the minimum-norm
  /// choice minimises joint motion locally, not the acceleration that bounds the speed.
  Eigen::VectorXd roll_bias_rad_per_mm;
  int max_iterations = 30;             ///< per point
  int max_backtracks = 10;             ///< line-search halvings (alpha >= 2^-max_backtracks)
  double limit_margin_rad = 1e-7;      ///< the QP keeps q this far inside the joint range
  double max_joint_step_rad = 0.5;     ///< a larger joint change between neighbouring points = singularity
  double singular_value_threshold = 1e-3;  ///< on the Jacobian with linear rows scaled by 1/1000 mm
  void validate() const;                   ///< InvalidInputError naming a bad option
};

struct ToolRollResult {
  bool success = false;
  JointArray joints;  ///< one row per tracked point (all N on success; the tracked prefix on failure)
  Eigen::VectorXd position_error_mm;  ///< per tracked point, after convergence
  Eigen::VectorXd normal_error_rad;
  int failed_point = -1;  ///< index of the first point that failed, -1 on success
  TrackFailure reason = TrackFailure::None;
  std::string message;    ///< names the point, the cause and (for limits) the joint
  long iterations = 0;    ///< QP solves in total
  double max_position_error_mm = 0, max_normal_error_rad = 0;
  double min_limit_distance_rad = 0;  ///< smallest distance of the path to a joint bound
};

/// Tool pose at a curve point: z along the normal, x along the tangent (projected orthogonal to z)
/// rotated by `roll_rad` about z.  InvalidInputError when the normal or tangent is degenerate.
Pose tool_pose_at(const Eigen::Vector3d& position_mm, const Eigen::Vector3d& normal, const Eigen::Vector3d& tangent,
                  double roll_rad);

/// Constant solver (thread-safe const methods) for one robot and TCP.
class ToolRollSolver {
 public:
  ToolRollSolver(const RobotModel& robot, const Pose& flange_T_tcp, ToolRollOptions options = {});

  const RobotModel& robot() const { return robot_; }
  const ToolRollOptions& options() const { return options_; }
  const PoeKinematics& kinematics() const { return kin_; }
  /// Null when the robot has no analytic IK (then initial_joints() throws).
  const InverseKinematics* ik() const { return ik_.get(); }

  /// Tracks positions/normals (N x 3, base frame, mm) from q0, which should put the TCP on the
  /// first point.  Never throws for unreachable input: the result names the failing point.
  /// Throws InvalidInputError for malformed input (sizes, NaN, zero normals, q0 outside limits).
  /// `roll_bias` (rad per mm at evenly spaced knots, see ToolRollOptions::roll_bias_rad_per_mm)
  /// overrides the options' bias when given.
  ToolRollResult solve(const Eigen::Ref<const Points3>& positions, const Eigen::Ref<const Points3>& normals,
                       const Vector6d& q0, const Eigen::VectorXd* roll_bias = nullptr) const;

  /// IK at the first point with the tool x axis along the curve tangent rotated by `roll_rad`, on
  /// `branch` (joints nearest 0 on that branch).  Throws UnreachableError when that branch has none.
  Vector6d initial_joints(const Eigen::Ref<const Points3>& positions, const Eigen::Ref<const Points3>& normals,
                          double roll_rad, const IkBranch& branch) const;

  /// initial_joints + solve; an unreachable start is reported as failure at point 0 (no throw).
  ToolRollResult resolve(const Eigen::Ref<const Points3>& positions, const Eigen::Ref<const Points3>& normals,
                         double roll_rad, const IkBranch& branch, const Eigen::VectorXd* roll_bias = nullptr) const;

 private:
  RobotModel robot_;
  PoeKinematics kin_;
  std::shared_ptr<const InverseKinematics> ik_;
  ToolRollOptions options_;
  bool has_coupled_ = false;
  void check_curve(const Eigen::Ref<const Points3>& positions, const Eigen::Ref<const Points3>& normals) const;
  TrackFailure classify(const Vector6d& q, const Eigen::Vector3d& p_d, const Eigen::Vector3d& n_d,
                        const Eigen::Matrix3d& R, const Jacobian6d& J, bool bound_active, int bound_joint,
                        std::string& detail) const;
};

}  // namespace curvetrack::redundancy
