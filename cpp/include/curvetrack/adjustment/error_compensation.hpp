// Waypoint adjustment: execute the program, measure where the executed path leaves the desired curve,
// move the waypoints against the error, repeat.
//
// The controller's deviations (corner cuts, servo deflection under the path's joint accelerations)
// repeat from one execution to the next at the same speed and zone, so moving the commanded waypoints
// by (a fraction of) the opposite of the error they caused pre-compensates them.
//
// Error-direction stage: the published method's first stage (He et al., ILC/ilc_toolbox.py;
// ../shared/method/README.md, 4.7):
//   * breakpoint b: a target (and a MoveC's circle point, adjust_via) within breakpoint_gate_mm of the
//     curve; the approach from far away keeps its target, the extensions (~100 mm) are breakpoints;
//   * executed sample i(b) = the counted sample of the execution nearest to p_b (mm);
//   * v_b = nearest desired-curve point - executed TCP at i(b) (mm);
//     w_b = axis * angle of the rotation taking the executed tool z at i(b) onto the desired normal there;
//   * p_b += gamma_v v_b and R_b <- Rot(gamma_w w_b) R_b (base frame), both gains x endpoint_gain_factor at
//     the first and the last breakpoint (the published code applies the update twice there: the ends have
//     a neighbour on one side only); ours moves each target by the Gaussian-weighted mean of v and w
//     over the targets within a few update_smoothing_mm of arc length (8 mm; the published rule for
//     breakpoints further apart than that, as the greedy fits' are), which keeps the measured error's
//     sample-to-sample jitter from turning into kinks between dense moves;
//   * the joints follow by IK nearest the previous joints (the arm configuration stays).
// Gradient stage (GradientOptions): the worst error peaks, differentiated through the emulator itself;
// the residual holds each peak's +-residual_window_mm neighbourhood too.
//
// WaypointAdjuster runs the loop: execute (controller emulator) -> evaluate (TrackingEvaluator) -> step.
// The error-direction steps start from the program of lowest mean error so far (they lower the error
// everywhere, and a peak one of them raises is left to the gradient stage), the gradient steps from the
// program of lowest max error; a step that did not help is undone and retried at half the gain.  After
// `patience` steps without progress the error-direction stage hands over to the gradient stage, and
// after `patience` more the loop ends (or at max_iterations, or once the target is met).  The result
// is the program of lowest max error.  Deterministic: same inputs, same programs.
//
// Dense programs adjust best: on curve 1 (IRB 6640, optimized placement, v300 z10) 100 MoveL go from
// 2.8 to 0.49 mm max error, the greedy MoveC program (30 arcs) only from 3.0 to 1.1 mm: waypoints
// 35 mm apart cannot shape the servo's deflection between them.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "curvetrack/controller/controller.hpp"
#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/metrics.hpp"
#include "curvetrack/program.hpp"

namespace curvetrack::adjustment {

/// Gains and rules of one error-direction step.
struct CompensationOptions {
  double position_gain = 0.8;         ///< gamma_v, in (0, 2): fraction of the position error applied (published 0.8)
  double orientation_gain = 0.1;      ///< gamma_w, in [0, 2): fraction of the normal error applied (published 0.1)
  double endpoint_gain_factor = 2.0;  ///< gain multiplier at the first and last breakpoint, in [1, 2]
  double breakpoint_gate_mm = 200.0;  ///< targets farther from the curve are not breakpoints (> 0): the
                                      ///< approach from far away; extensions (~100 mm) are breakpoints
  /// Also move MoveC circle points (the published method keeps them fixed).  On by default: on curve 1
  /// (greedy MoveC program, v300 z10) the adjusted max error is 1.08 mm with it, 2.64 mm without.
  bool adjust_via = true;
  /// Each target moves by the Gaussian-weighted mean (this sigma, mm of arc length) of the errors
  /// measured at the neighbouring target breakpoints, itself included; 0 = its own error only (the
  /// published rule).  Why: one sample per breakpoint measures the error with the executed path's
  /// sample-to-sample jitter, and waypoints a few mm apart moved by their own errors turn it into
  /// kinks between the moves, which the controller slows at and deflects in: curve 1 in 5 mm MoveL
  /// (IRB 6640, z10, speeds 460 to 556 mm/s in steps of 12) passes up to 484 and then speckled (496-520
  /// fail, 532 passes) with 0, every speed up to 520 with 8 mm.  Breakpoints much further apart than sigma (the greedy fits' 20-40 mm
  /// moves) keep the published update.  Circle points keep their own error.
  double update_smoothing_mm = 8.0;
  void check() const;                 ///< InvalidInputError naming the field
};

/// What one step did to one breakpoint.
struct WaypointUpdate {
  std::size_t primitive = 0;     ///< program index
  bool via = false;              ///< the MoveC circle point rather than the target
  Eigen::Index sample = -1;      ///< execution sample matched to the breakpoint
  double s_mm = 0.0;             ///< arc length along the curve at that sample's nearest point
  double position_error_mm = 0;  ///< |v_b| before the update
  double normal_error_rad = 0;   ///< |w_b| before the update
  Eigen::Vector3d delta_position_mm = Eigen::Vector3d::Zero();   ///< applied to the target position
  Eigen::Vector3d delta_rotation_rad = Eigen::Vector3d::Zero();  ///< applied rotation vector (base frame)
};

/// One error-direction step on `program` from the tracking report of its execution (samples of the
/// whole log, `counted` marking the part on the curve) against `curve`.  `ik` is the program's robot
/// and tool.  Throws InvalidInputError when the report has no counted samples or the program no
/// breakpoint, UnreachableError (naming the primitive) when a moved target has no IK solution.
Program compensate_errors(const Program& program, const InverseKinematics& ik, const TrackingReport& executed,
                          const CurveDistance& curve, const CompensationOptions& options = CompensationOptions(),
                          std::vector<WaypointUpdate>* updates = nullptr);

/// Indices of the primitives whose target lies within `gate_mm` of the curve (the breakpoints).
std::vector<std::size_t> breakpoint_primitives(const Program& program, const CurveDistance& curve, double gate_mm);

/// The multi-peak gradient stage (after the error-direction steps stop improving).  The published
/// method differentiates a geometric stand-in of the controller (a blended joint path); here the
/// emulator is fast enough to be differentiated itself, so the gradient includes the time law and the
/// servo: for the worst error peaks e_p (3-vectors: executed TCP - desired point at the peak's arc
/// length) and the breakpoints nearest to each peak, J = d e / d p_b by forward differences (one
/// execution per breakpoint and axis), then p_b -= step * (J^T J + lambda^2)^-1 J^T e, no breakpoint
/// moving further than the worst peak's error.
struct GradientOptions {
  int max_peaks = 8;              ///< peaks per step: the worst sample between consecutive breakpoints (>= 1)
  double peak_fraction = 0.5;     ///< ... when at least this fraction of the worst error, in (0, 1]
  int breakpoints_per_peak = 2;   ///< nearest breakpoints (by arc length) moved for each peak (>= 1)
  double perturbation_mm = 0.1;   ///< finite-difference step (> 0)
  double step = 0.5;              ///< fraction of the Gauss-Newton step applied, in (0, 1]
  double damping = 0.1;           ///< Levenberg-Marquardt lambda as a fraction of J's largest singular value, [0, 1]
  double breakpoint_gate_mm = 200.0;  ///< as CompensationOptions::breakpoint_gate_mm
  /// The residual: the error vectors at the peaks and, every residual_spacing_mm of arc length, within
  /// +-residual_window_mm of each (0: at the peaks only).  A step fitted to the peaks alone tends to push
  /// the error into their neighbourhood; the window holds the neighbourhood down too.
  double residual_window_mm = 10.0;
  double residual_spacing_mm = 1.0;  ///< (> 0)
  void check() const;
};

/// The loop's settings.
struct AdjustmentOptions {
  CompensationOptions compensation;
  GradientOptions gradient;
  bool use_gradient = true;               ///< switch to the gradient stage when the error-direction steps stall
  int max_iterations = 20;                ///< executions after the first (>= 0)
  /// Stop a stage after this many steps without progress (>= 1): the error-direction stage steps from the
  /// program of lowest mean error and progresses when a step lowers it by stage1_min_improvement (a
  /// fraction, [0, 1)); the gradient stage steps from the program of lowest max error and progresses when
  /// a step lowers it.  The result is always the program of lowest max error.
  int patience = 3;
  double stage1_min_improvement = 0.01;
  double target_position_error_mm = 0.0;  ///< stop once the max position error is below this (0: never)
  /// ... and, when set, only once the normal error and speed uniformity pass the evaluator's spec too.
  bool target_needs_spec = true;
  controller::EmulationOptions emulation; ///< dynamics on by default: the servo's errors are the point
  void check() const;
};

/// One execution of the loop.
struct AdjustmentIteration {
  int iteration = 0;                      ///< 0 = the program as given
  int stage = 0;                          ///< step that produced it: 0 none, 1 error direction, 2 gradient
  int executions = 1;                     ///< emulator runs it took (the gradient's differences included)
  int from_iteration = -1;                ///< the iteration whose program the step started from (-1: none)
  double max_position_error_mm = 0.0, mean_position_error_mm = 0.0;
  double max_normal_error_rad = 0.0;
  double mean_speed_mm_s = 0.0, speed_cv = 0.0;
  double cycle_time_s = 0.0;
  double max_waypoint_shift_mm = 0.0;     ///< largest accumulated target move from the start program
  bool passed = false;                    ///< the evaluator's spec (position, normal, speed)
};

struct AdjustmentResult {
  Program program;                        ///< the best program (lowest max position error)
  controller::EmulationResult execution;  ///< its execution
  TrackingReport tracking;                ///< its tracking report
  std::vector<AdjustmentIteration> history;
  int best_iteration = 0;
  bool reached_target = false;
  std::vector<WaypointUpdate> last_updates;  ///< the step that produced the best program (empty for 0)
};

/// Error-direction waypoint adjustment on the controller emulator against one desired curve.
/// Holds references: the controller and evaluator must outlive it.
class WaypointAdjuster {
 public:
  WaypointAdjuster(const controller::Controller& controller, const TrackingEvaluator& evaluator);

  /// Runs the loop from `program` (must be for the controller's robot; its tool the controller's TCP).
  AdjustmentResult run(const Program& program, const AdjustmentOptions& options = AdjustmentOptions()) const;

  const TrackingSpec& spec() const { return evaluator_.spec(); }

  /// Executes and evaluates `program` once (the loop's measurement).
  void measure(const Program& program, const controller::EmulationOptions& emulation,
               controller::EmulationResult& execution, TrackingReport& tracking) const;

  /// One multi-peak gradient step from `program` and its tracking report; `executions` (if given)
  /// receives the number of emulator runs the differences took.
  Program gradient_step(const Program& program, const TrackingReport& tracking, const GradientOptions& options,
                        const controller::EmulationOptions& emulation, std::vector<WaypointUpdate>* updates = nullptr,
                        int* executions = nullptr) const;

 private:
  const controller::Controller& controller_;
  const TrackingEvaluator& evaluator_;
  InverseKinematics ik_;
};

}  // namespace curvetrack::adjustment
