#include "curvetrack/adjustment/speed_search.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "curvetrack/error.hpp"

namespace curvetrack::adjustment {

void SpeedSearchOptions::check() const {
  if (!(std::isfinite(min_mm_s) && min_mm_s > 0))
    throw InvalidInputError("speed search: min_mm_s must be a positive number");
  if (!(std::isfinite(max_mm_s) && max_mm_s > min_mm_s))
    throw InvalidInputError("speed search: max_mm_s must be a number above min_mm_s");
  if (!(std::isfinite(tolerance_mm_s) && tolerance_mm_s > 0))
    throw InvalidInputError("speed search: tolerance_mm_s must be a positive number");
  adjustment.check();
}

Program with_tcp_speed(const Program& program, double v_mm_s) {
  if (program.primitives.size() < 2) throw InvalidInputError("speed search: the program needs a move after the approach");
  const Vendor vendor = program.primitives[1].speed.vendor;
  const Speed s = vendor == Vendor::Fanuc ? fanuc_speed(v_mm_s) : abb_custom_speed(v_mm_s);
  return program.with_speed(s, 1);
}

SpeedSearchResult fastest_passing_speed(const WaypointAdjuster& adjuster, const Program& program,
                                        const SpeedSearchOptions& options) {
  options.check();
  SpeedSearchResult out;
  AdjustmentOptions ao = options.adjustment;
  if (!options.adjust) ao.max_iterations = 0;
  // Stop adjusting once the spec holds: the trial only asks whether it can.
  ao.target_needs_spec = true;
  if (ao.target_position_error_mm <= 0) ao.target_position_error_mm = adjuster.spec().max_position_error_mm;
  auto trial = [&](double v, AdjustmentResult& r) {
    r = adjuster.run(with_tcp_speed(program, v), ao);
    SpeedTrial t;
    t.speed_mm_s = v;
    const TrackingSummary& sm = r.tracking.summary;
    t.passed = sm.passed;
    t.max_position_error_mm = sm.max_position_error_mm;
    t.max_normal_error_rad = sm.max_normal_error_rad;
    t.speed_cv = sm.speed_cv;
    t.mean_speed_mm_s = sm.mean_speed_mm_s;
    t.iterations = static_cast<int>(r.history.size()) - 1;
    for (const AdjustmentIteration& h : r.history) t.executions += h.executions;
    out.trials.push_back(t);
    return t.passed;
  };
  // The controller's own ceiling: a FANUC speed is at most kFanucMaxSpeedMmS.
  double top = options.max_mm_s;
  if (program.primitives.size() > 1 && program.primitives[1].speed.vendor == Vendor::Fanuc)
    top = std::min(top, kFanucMaxSpeedMmS);
  if (!(top > options.min_mm_s)) throw InvalidInputError("speed search: min_mm_s is at or above the controller's maximum speed");
  AdjustmentResult r;
  if (!trial(options.min_mm_s, r)) {
    out.best = r;
    return out;
  }
  out.found = true;
  out.speed_mm_s = options.min_mm_s;
  out.best = r;
  if (trial(top, r)) {
    out.speed_mm_s = top;
    out.best = r;
    return out;
  }
  double lo = options.min_mm_s, hi = top;
  while (hi - lo > options.tolerance_mm_s) {
    const double mid = 0.5 * (lo + hi);
    if (trial(mid, r)) {
      lo = mid;
      out.speed_mm_s = mid;
      out.best = r;
    } else {
      hi = mid;
    }
  }
  return out;
}

}  // namespace curvetrack::adjustment
