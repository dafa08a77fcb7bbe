// Commanded-speed search: the highest programmed TCP speed at which the (adjusted) program meets the
// tracking spec (max position error, max normal error, speed uniformity).
//
// Bisection on the programmed speed between min_mm_s and max_mm_s: every trial sets the speed of all
// moves after the first (the approach move keeps its own), runs the waypoint adjustment from the given
// program (or just executes it, adjust = false: the industry-practice baseline, speed bisection only),
// and passes when the evaluator's spec holds.  Errors grow with speed and the speed stops being uniform
// beyond the path's speed limits, so the pass/fail boundary is one speed; the bisection assumes that and
// records every trial, so a non-monotone case shows in the trials.
#pragma once

#include <vector>

#include "curvetrack/adjustment/error_compensation.hpp"

namespace curvetrack::adjustment {

struct SpeedSearchOptions {
  double min_mm_s = 50.0;        ///< lowest speed tried (> 0); if it fails, the search reports no speed
  double max_mm_s = 2000.0;      ///< highest (> min; FANUC: at most kFanucMaxSpeedMmS); if it passes, the result
  double tolerance_mm_s = 5.0;   ///< stop when the bracket is this narrow (> 0)
  bool adjust = true;            ///< adjust the waypoints at every trial speed
  AdjustmentOptions adjustment;  ///< for the trials (its target: the evaluator's spec, set by the search)
  void check() const;
};

/// One trial speed.
struct SpeedTrial {
  double speed_mm_s = 0.0;
  bool passed = false;
  double max_position_error_mm = 0.0, max_normal_error_rad = 0.0, speed_cv = 0.0, mean_speed_mm_s = 0.0;
  int iterations = 0;   ///< adjustment iterations (0 without adjustment)
  int executions = 0;   ///< emulator runs
};

struct SpeedSearchResult {
  double speed_mm_s = 0.0;      ///< highest passing speed (0: none passed)
  bool found = false;
  AdjustmentResult best;        ///< the passing trial's program, execution and tracking (or the slowest trial's)
  std::vector<SpeedTrial> trials;
};

/// The programmed speed `v` (mm/s) of the program's vendor for every primitive from index 1 on.
Program with_tcp_speed(const Program& program, double v_mm_s);

/// Bisection on the programmed speed of `program` with `adjuster` (see above).
SpeedSearchResult fastest_passing_speed(const WaypointAdjuster& adjuster, const Program& program,
                                        const SpeedSearchOptions& options = SpeedSearchOptions());

}  // namespace curvetrack::adjustment
