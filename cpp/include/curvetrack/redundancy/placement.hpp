// Placement and configuration search: evaluation of candidate curve poses for the optimiser.
//
// A candidate is the decision vector x = [r (rotation vector, rad, 3), t (mm, 3), theta (rad),
// b_1..b_K (roll bias, rad/mm, K = PlacementOptions::roll_bias_knots, usually 0 or 4)] and an IK
// branch.  The curve (in its own frame, usually downsampled to ~500 points) is placed by
//     p_base = exp([r]x) (p_curve - c) + t,   c = the curve's centroid,
// so t is where the centroid lands in the base frame; theta is the initial tool roll; the bias knots
// turn the roll along the curve beyond the minimum-norm choice (ToolRollOptions::roll_bias_rad_per_mm:
// that choice minimises joint motion step by step, not the joint accelerations that bound the
// speed; on curve 1 the M-710iC/70's optimum goes from 341 to 363 mm/s with 4 knots).  Evaluation =
// tool-roll resolution + path-speed limits; the objective (minimised) is -min speed limit (mm/s) for a
// feasible candidate and a positive, graded penalty otherwise:
//     below the floor                      3000 + min(1000, depth below the floor in mm)
//     tracking fails at point k of N       1000 + 1000 (1 - k / N)
//     path within `limit_margin` of a limit   1 + 999 (margin - distance) / margin
//     wrist within `wrist_margin` of singular 1 + 999 (margin - angle) / margin
// so any feasible candidate beats any penalised one, and the penalties still point the search
// towards feasibility.  All methods are const and thread-safe.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "curvetrack/redundancy/orientation_turn.hpp"
#include "curvetrack/redundancy/speed_limits.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

namespace curvetrack::redundancy {

using Decision = Eigen::VectorXd;  ///< 7 + roll_bias_knots entries
using DecisionArray = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct PlacementOptions {
  ToolRollOptions tool_roll;
  double limit_margin_rad = 0.2;  ///< candidates whose path comes closer to a joint bound are penalised
  /// ... or whose wrist comes closer to singular (angle between the J4 and J6 axes, rad).  The tool-roll
  /// resolution passes a wrist singularity smoothly, but a program's linear moves between waypoints
  /// there need the wrist to spin: the controller slows down (the blade's optimum without this margin
  /// crossed q5 = 0 and its speed stopped being uniform at any programmed speed).
  double wrist_margin_rad = 0.1;
  double floor_z_mm = 0.0;        ///< every placed curve point must have z >= floor_z_mm
  int roll_bias_knots = 0;        ///< K roll-bias decision variables (0 = the minimum-norm roll only), 0..16
  double roll_bias_bound_rad_per_mm = 0.03;  ///< their search box: |b_k| <= this
  /// The controller's orientation turn budget for the program's moves (orientation_turn.hpp): when
  /// active, it caps the path-speed limit the search maximises (inactive by default).
  OrientationTurnBudget orientation_turn;
  void validate() const;
};

/// Box of the search space: rotation vector in [-pi, pi]^3, the centroid within the robot's reach
/// (from the IK structure parameters and the tool length), theta in [-pi, pi], the roll-bias knots
/// within +-roll_bias_bound_rad_per_mm.
struct SearchBox {
  Decision lower, upper;
};

struct CandidateResult {
  double objective = 0;      ///< minimised: -min speed limit (mm/s), or a positive penalty
  bool feasible = false;
  double min_speed_mm_s = 0;     ///< min of the maximal feasible speed profile (feasible only)
  double uniform_speed_mm_s = 0; ///< v* (feasible only)
  int failed_point = -1;
  TrackFailure reason = TrackFailure::None;
  double limit_distance_rad = 0;
  double wrist_angle_rad = 0;  ///< smallest angle between the J4 and J6 axes along the path (tracked candidates)
  std::string message;       ///< why it was penalised ("" when feasible)
};

struct CandidateDetail {
  CandidateResult result;
  Pose part_pose;             ///< curve frame -> base
  Points3 positions, normals; ///< placed curve (base frame)
  ToolRollResult tool_roll;
  SpeedLimitProfile speed;    ///< empty unless tracking succeeded
};

struct RefineResult {
  Decision x;
  double objective = 0;
  int evaluations = 0;
  std::string stop_reason;
};

class PlacementProblem {
 public:
  /// `positions`/`normals` (N x 3, N >= 3) in the curve frame; `flange_T_tcp` the tool (mm).
  PlacementProblem(const RobotModel& robot, const Pose& flange_T_tcp, const Points3& positions,
                   const Points3& normals, PlacementOptions options = {});

  const ToolRollSolver& solver() const { return solver_; }
  const PlacementOptions& options() const { return options_; }
  const Eigen::Vector3d& centroid() const { return centroid_; }
  Eigen::Index size() const { return positions_.rows(); }
  /// Entries of a decision vector: 7 + roll_bias_knots.
  Eigen::Index decision_size() const { return 7 + options_.roll_bias_knots; }
  /// Default reachable box for this robot and tool.
  SearchBox search_box() const;

  /// curve frame -> base pose of a decision vector.
  Pose part_pose(const Decision& x) const;
  /// Decision vector (with theta, zero roll bias) of a part pose; inverse of part_pose up to the
  /// rotation-vector branch.
  Decision decision_of(const Pose& part_pose, double theta) const;

  CandidateResult evaluate(const Decision& x, const IkBranch& branch) const;
  CandidateDetail evaluate_detail(const Decision& x, const IkBranch& branch) const;
  /// Evaluates M candidates (rows of X, branch indices 0..7 per row) on `threads` threads
  /// (0 = hardware concurrency).  Deterministic: the result does not depend on the thread count.
  std::vector<CandidateResult> evaluate_population(const Eigen::Ref<const DecisionArray>& X,
                                                   const std::vector<int>& branches, int threads) const;

  /// Local refinement from x0 with NLopt (algorithm "bobyqa", "cobyla", "neldermead", "sbplx" on the
  /// objective, or "minimax": COBYLA on the epigraph, max t subject to speed limit >= t at every
  /// station, which follows the several stations that bind together at an optimum where a search on
  /// their minimum stalls at the kink) inside `box`, with branch fixed, over all decision_size() variables: at most max_evaluations, relative x tolerance 1e-6.  Returns
  /// the best point seen (never worse than x0).  `initial_step` is per decision variable.
  RefineResult refine(const Decision& x0, const IkBranch& branch, const SearchBox& box, int max_evaluations,
                      const std::string& algorithm, const Decision& initial_step) const;

 private:
  ToolRollSolver solver_;
  Points3 positions_, normals_;  // curve frame
  Eigen::Vector3d centroid_;
  Eigen::VectorXd s_;  // arc length (pose-independent)
  PlacementOptions options_;
  RobotModel robot_;
  Pose flange_T_tcp_;
  void place(const Decision& x, Points3& P, Points3& N) const;
  void check_decision(const Decision& x, const char* what) const;  // InvalidInputError on a wrong size
  void refine_minimax(const IkBranch& branch, const SearchBox& box, int max_evaluations, const Decision& initial_step,
                      RefineResult& best) const;
  CandidateResult evaluate_into(const Decision& x, const IkBranch& branch, CandidateDetail* detail) const;
};

}  // namespace curvetrack::redundancy
