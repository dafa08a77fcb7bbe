#include "curvetrack/adjustment/error_compensation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "curvetrack/error.hpp"

namespace curvetrack::adjustment {
namespace {

std::string where_of(const Program& program, std::size_t i) {
  return "primitive " + std::to_string(i) + " (" + to_string(program.primitives[i].type) + ")";
}

void check_range(double v, double lo, double hi, bool lo_open, bool hi_open, const char* name) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    std::ostringstream os;
    os << "waypoint adjustment: " << name << " = " << v << " must be in " << (lo_open ? "(" : "[") << lo << ", " << hi
       << (hi_open ? ")" : "]");
    throw InvalidInputError(os.str());
  }
}

// The counted sample nearest to p (mm), or -1 when nothing is counted.
Eigen::Index nearest_counted_sample(const TrackingSamples& s, const Eigen::Vector3d& p) {
  Eigen::Index best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < s.tcp_mm.rows(); ++i) {
    if (!s.counted[i]) continue;
    const double d2 = (s.tcp_mm.row(i).transpose() - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  return best;
}

// Rotation vector (base frame) taking the unit vector a onto the unit vector b.
Eigen::Vector3d rotation_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d c = a.cross(b);
  const double sn = c.norm(), cs = a.dot(b);
  if (sn < 1e-15) return Eigen::Vector3d::Zero();  // aligned (opposite normals are rejected upstream)
  return c / sn * std::atan2(sn, cs);
}

// Error vector (executed TCP - desired point, mm) at arc length s of the curve: linear between the two
// counted samples whose nearest points bracket s (the nearest one alone at the ends).
Eigen::Vector3d error_at(const TrackingSamples& smp, double s) {
  Eigen::Index best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < smp.s_mm.size(); ++i) {
    if (!smp.counted[i]) continue;
    const double d = std::abs(smp.s_mm[i] - s);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  if (best < 0) throw InvalidInputError("waypoint adjustment: an execution has no counted samples");
  const Eigen::Vector3d e0 = smp.error_mm.row(best).transpose();
  for (Eigen::Index j : {best - 1, best + 1}) {
    if (j < 0 || j >= smp.s_mm.size() || !smp.counted[j]) continue;
    const double s0 = smp.s_mm[best], s1 = smp.s_mm[j];
    if ((s - s0) * (s1 - s) >= 0 && s1 != s0) {
      const double f = (s - s0) / (s1 - s0);
      return (1 - f) * e0 + f * smp.error_mm.row(j).transpose();
    }
  }
  return e0;
}

// Target `i` of `program` moved by dp (mm), orientation kept, joints by IK nearest its own.
void shift_target(Program& program, std::size_t i, const Eigen::Vector3d& dp, const InverseKinematics& ik) {
  Target& t = program.primitives[i].target;
  Pose T = t.pose->to_pose();
  T.translation() += dp;
  try {
    t = retarget(t, T, ik, t.joints_rad ? *t.joints_rad : program.start_joints());
  } catch (const UnreachableError& e) {
    throw UnreachableError("waypoint adjustment: " + where_of(program, i) + " target moved by " +
                           std::to_string(dp.norm()) + " mm is unreachable: " + e.what());
  }
}

}  // namespace

void GradientOptions::check() const {
  if (max_peaks < 1) throw InvalidInputError("waypoint adjustment: gradient max_peaks must be >= 1");
  if (breakpoints_per_peak < 1) throw InvalidInputError("waypoint adjustment: gradient breakpoints_per_peak must be >= 1");
  check_range(peak_fraction, 0.0, 1.0, true, false, "gradient peak_fraction");
  check_range(perturbation_mm, 0.0, 10.0, true, false, "gradient perturbation_mm");
  check_range(step, 0.0, 1.0, true, false, "gradient step");
  check_range(damping, 0.0, 1.0, false, false, "gradient damping");
  check_range(breakpoint_gate_mm, 0.0, std::numeric_limits<double>::max(), true, false, "gradient breakpoint_gate_mm");
  check_range(residual_window_mm, 0.0, 1000.0, false, false, "gradient residual_window_mm");
  check_range(residual_spacing_mm, 0.0, 1000.0, true, false, "gradient residual_spacing_mm");
}

void CompensationOptions::check() const {
  check_range(position_gain, 0.0, 2.0, true, true, "position_gain");
  check_range(orientation_gain, 0.0, 2.0, false, true, "orientation_gain");
  check_range(endpoint_gain_factor, 1.0, 2.0, false, false, "endpoint_gain_factor");
  check_range(breakpoint_gate_mm, 0.0, std::numeric_limits<double>::max(), true, false, "breakpoint_gate_mm");
  check_range(update_smoothing_mm, 0.0, std::numeric_limits<double>::max(), false, false, "update_smoothing_mm");
}

void AdjustmentOptions::check() const {
  compensation.check();
  gradient.check();
  if (max_iterations < 0) throw InvalidInputError("waypoint adjustment: max_iterations must be >= 0");
  check_range(stage1_min_improvement, 0.0, 1.0, false, true, "stage1_min_improvement");
  if (patience < 1) throw InvalidInputError("waypoint adjustment: patience must be >= 1");
  check_range(target_position_error_mm, 0.0, std::numeric_limits<double>::max(), false, false,
              "target_position_error_mm");
}

std::vector<std::size_t> breakpoint_primitives(const Program& program, const CurveDistance& curve, double gate_mm) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < program.primitives.size(); ++i) {
    const Target& t = program.primitives[i].target;
    if (!t.pose) continue;  // a MoveJ to joints only: no Cartesian target to move
    if (curve.nearest(t.pose->position_mm).distance_mm <= gate_mm) out.push_back(i);
  }
  return out;
}

Program compensate_errors(const Program& program, const InverseKinematics& ik, const TrackingReport& executed,
                          const CurveDistance& curve, const CompensationOptions& options,
                          std::vector<WaypointUpdate>* updates) {
  options.check();
  const TrackingSamples& s = executed.samples;
  if (s.tcp_mm.rows() == 0 || s.counted.size() != s.tcp_mm.rows() || !s.counted.any())
    throw InvalidInputError("waypoint adjustment: the tracking report has no counted samples (was the curve run?)");
  const std::vector<std::size_t> bps = breakpoint_primitives(program, curve, options.breakpoint_gate_mm);
  if (bps.empty()) {
    std::ostringstream os;
    os << "waypoint adjustment: no target of the program lies within " << options.breakpoint_gate_mm
       << " mm of the curve (is the program for this curve, in the same frame?)";
    throw InvalidInputError(os.str());
  }
  if (updates) updates->clear();
  Program out = program;
  // The error (position, normal rotation vector) at the counted sample nearest to a point.
  struct Measured {
    Eigen::Index sample;
    Eigen::Vector3d v, w;
  };
  auto measure_at = [&](const Target& tgt) {
    const Eigen::Index k = nearest_counted_sample(s, tgt.pose->position_mm);
    return Measured{k, s.nearest_mm.row(k).transpose() - s.tcp_mm.row(k).transpose(),
                    rotation_between(s.tool_z.row(k).transpose().normalized(),
                                     s.desired_normal.row(k).transpose().normalized())};
  };
  // The targets' errors, and what each moves by: their Gaussian-weighted mean over the neighbouring
  // targets by arc length (update_smoothing_mm; the weights fall below 1e-4 beyond 4.3 sigma).
  std::vector<Measured> measured;
  measured.reserve(bps.size());
  for (std::size_t i : bps) measured.push_back(measure_at(program.primitives[i].target));
  std::vector<Eigen::Vector3d> move_v(bps.size()), move_w(bps.size());
  const double sigma = options.update_smoothing_mm;
  for (std::size_t n = 0; n < bps.size(); ++n) {
    if (!(sigma > 0)) {
      move_v[n] = measured[n].v;
      move_w[n] = measured[n].w;
      continue;
    }
    Eigen::Vector3d sv = Eigen::Vector3d::Zero(), sw = Eigen::Vector3d::Zero();
    double sum = 0.0;
    const double s_n = s.s_mm[measured[n].sample];
    for (std::size_t m = 0; m < bps.size(); ++m) {
      const double d = (s.s_mm[measured[m].sample] - s_n) / sigma;
      if (std::abs(d) > 4.3) continue;
      const double g = std::exp(-0.5 * d * d);
      sv += g * measured[m].v;
      sw += g * measured[m].w;
      sum += g;
    }
    move_v[n] = sv / sum;
    move_w[n] = sw / sum;
  }
  // One point (target or circle point) of primitive i, moved by (v, w) times the gains and `factor`.
  auto move_point = [&](std::size_t i, bool via, double factor, const Measured& e, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& w) {
    Target& tgt = via ? *out.primitives[i].via : out.primitives[i].target;
    const Pose T0 = tgt.pose->to_pose();
    WaypointUpdate u;
    u.primitive = i;
    u.via = via;
    u.sample = e.sample;
    u.s_mm = s.s_mm[e.sample];
    u.position_error_mm = e.v.norm();
    u.normal_error_rad = e.w.norm();
    u.delta_position_mm = factor * options.position_gain * v;
    u.delta_rotation_rad = factor * options.orientation_gain * w;
    Pose T = T0;
    T.translation() += u.delta_position_mm;
    if (u.delta_rotation_rad.norm() > 0)
      T.linear() = Eigen::AngleAxisd(u.delta_rotation_rad.norm(), u.delta_rotation_rad.normalized()).toRotationMatrix() *
                   T0.linear();
    // Seed: the point's own joints when it has them (the intended configuration), else the previous target's.
    Vector6d seed;
    if (tgt.joints_rad) {
      seed = *tgt.joints_rad;
    } else if (i > 0 && out.primitives[i - 1].target.joints_rad) {
      seed = *out.primitives[i - 1].target.joints_rad;
    } else {
      seed = program.start_joints();
    }
    try {
      tgt = retarget(tgt, T, ik, seed);
    } catch (const UnreachableError& e) {
      throw UnreachableError("waypoint adjustment: " + where_of(program, i) + (via ? " circle point" : " target") +
                             " moved by " + std::to_string(u.delta_position_mm.norm()) + " mm is unreachable: " + e.what());
    }
    if (updates) updates->push_back(u);
  };
  for (std::size_t n = 0; n < bps.size(); ++n) {
    const std::size_t i = bps[n];
    const double factor = (n == 0 || n + 1 == bps.size()) ? options.endpoint_gain_factor : 1.0;
    if (options.adjust_via && out.primitives[i].type == MotionType::MoveC && out.primitives[i].via &&
        out.primitives[i].via->pose) {
      const Measured e = measure_at(*program.primitives[i].via);
      move_point(i, true, 1.0, e, e.v, e.w);
    }
    move_point(i, false, factor, measured[n], move_v[n], move_w[n]);
  }
  return out;
}

WaypointAdjuster::WaypointAdjuster(const controller::Controller& controller, const TrackingEvaluator& evaluator)
    : controller_(controller), evaluator_(evaluator), ik_(controller.robot(), controller.flange_T_tcp()) {}

void WaypointAdjuster::measure(const Program& program, const controller::EmulationOptions& emulation,
                               controller::EmulationResult& execution, TrackingReport& tracking) const {
  execution = controller_.run(program, emulation);
  Eigen::VectorXd t(static_cast<Eigen::Index>(execution.t.size()));
  for (Eigen::Index i = 0; i < t.size(); ++i) t[i] = execution.t[static_cast<std::size_t>(i)];
  Kinematics kin(controller_.robot(), controller_.flange_T_tcp());
  evaluator_.evaluate(kin, t, execution.q, tracking);
}

Program WaypointAdjuster::gradient_step(const Program& program, const TrackingReport& tracking,
                                       const GradientOptions& options, const controller::EmulationOptions& emulation,
                                       std::vector<WaypointUpdate>* updates, int* executions) const {
  options.check();
  const TrackingSamples& smp = tracking.samples;
  if (smp.s_mm.size() == 0 || !smp.counted.any())
    throw InvalidInputError("waypoint adjustment: the tracking report has no counted samples (was the curve run?)");
  const CurveDistance& curve = evaluator_.curve();
  // Breakpoints (every target with a pose near the curve) and their arc lengths.
  const std::vector<std::size_t> bps = breakpoint_primitives(program, curve, options.breakpoint_gate_mm);
  if (bps.empty()) throw InvalidInputError("waypoint adjustment: the program has no target near the curve");
  std::vector<double> bs(bps.size());
  for (std::size_t n = 0; n < bps.size(); ++n) bs[n] = curve.nearest(program.primitives[bps[n]].target.pose->position_mm).s_mm;
  // Peaks: the worst counted sample between consecutive breakpoints (in arc length).
  std::vector<std::pair<double, Eigen::Index>> worst(bps.size() + 1, {-1.0, -1});
  std::vector<double> sorted_bs = bs;
  std::sort(sorted_bs.begin(), sorted_bs.end());
  double global = 0.0;
  for (Eigen::Index i = 0; i < smp.s_mm.size(); ++i) {
    if (!smp.counted[i]) continue;
    const std::size_t cell = static_cast<std::size_t>(std::upper_bound(sorted_bs.begin(), sorted_bs.end(), smp.s_mm[i]) - sorted_bs.begin());
    const double e = smp.position_error_mm[i];
    if (e > worst[cell].first) worst[cell] = {e, i};
    global = std::max(global, e);
  }
  std::vector<std::pair<double, Eigen::Index>> peaks;
  for (const auto& w : worst)
    if (w.second >= 0 && w.first >= options.peak_fraction * global) peaks.push_back(w);
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (static_cast<int>(peaks.size()) > options.max_peaks) peaks.resize(static_cast<std::size_t>(options.max_peaks));
  // Breakpoints moved: for each peak the nearest ones by arc length (indices into bps).
  std::vector<std::size_t> moved;
  for (const auto& pk : peaks) {
    std::vector<std::size_t> order(bps.size());
    for (std::size_t n = 0; n < order.size(); ++n) order[n] = n;
    const double sp = smp.s_mm[pk.second];
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::abs(bs[a] - sp) < std::abs(bs[b] - sp);
    });
    for (int k = 0; k < options.breakpoints_per_peak && k < static_cast<int>(order.size()); ++k) moved.push_back(order[k]);
  }
  std::sort(moved.begin(), moved.end());
  moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
  // Residual points (arc lengths): the peaks and, within the window, their neighbourhoods.
  double s_lo = std::numeric_limits<double>::infinity(), s_hi = -s_lo;
  for (Eigen::Index i = 0; i < smp.s_mm.size(); ++i)
    if (smp.counted[i]) s_lo = std::min(s_lo, smp.s_mm[i]), s_hi = std::max(s_hi, smp.s_mm[i]);
  std::vector<double> res_s;
  const int half = static_cast<int>(std::floor(options.residual_window_mm / options.residual_spacing_mm));
  for (const auto& pk : peaks)
    for (int k = -half; k <= half; ++k) {
      const double sk = smp.s_mm[pk.second] + k * options.residual_spacing_mm;
      if (k == 0 || (sk >= s_lo && sk <= s_hi)) res_s.push_back(sk);
    }
  std::sort(res_s.begin(), res_s.end());
  {
    std::vector<double> kept;
    for (double x : res_s)
      if (kept.empty() || x - kept.back() >= 0.5 * options.residual_spacing_mm) kept.push_back(x);
    res_s.swap(kept);
  }
  const Eigen::Index P = static_cast<Eigen::Index>(res_s.size()), B = static_cast<Eigen::Index>(moved.size());
  Eigen::VectorXd e(3 * P);
  for (Eigen::Index p = 0; p < P; ++p) e.segment<3>(3 * p) = error_at(smp, res_s[static_cast<std::size_t>(p)]);
  // Forward differences through the emulator.
  Eigen::MatrixXd J(3 * P, 3 * B);
  controller::EmulationResult exe;
  TrackingReport rep;
  for (Eigen::Index b = 0; b < B; ++b) {
    for (int d = 0; d < 3; ++d) {
      Program pp = program;
      shift_target(pp, bps[moved[b]], options.perturbation_mm * Eigen::Vector3d::Unit(d), ik_);
      measure(pp, emulation, exe, rep);
      for (Eigen::Index p = 0; p < P; ++p)
        J.block<3, 1>(3 * p, 3 * b + d) =
            (error_at(rep.samples, res_s[static_cast<std::size_t>(p)]) - e.segment<3>(3 * p)) / options.perturbation_mm;
    }
  }
  if (executions) *executions = static_cast<int>(3 * B);
  // Damped least squares (Levenberg-Marquardt): breakpoints that barely affect the peaks would get huge
  // moves from a plain pseudo-inverse; then no breakpoint moves further than the worst peak error.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double lambda = options.damping * (sv.size() > 0 ? sv[0] : 0.0);
  Eigen::VectorXd coef = svd.matrixU().transpose() * e;
  for (Eigen::Index k = 0; k < sv.size(); ++k) coef[k] *= sv[k] / (sv[k] * sv[k] + lambda * lambda + 1e-300);
  Eigen::VectorXd dp = -options.step * (svd.matrixV() * coef);
  double longest = 0.0;
  for (Eigen::Index b = 0; b < B; ++b) longest = std::max(longest, dp.segment<3>(3 * b).norm());
  const double limit = peaks.empty() ? 0.0 : peaks.front().first;
  if (longest > limit && longest > 0) dp *= limit / longest;
  if (updates) updates->clear();
  Program out = program;
  for (Eigen::Index b = 0; b < B; ++b) {
    const std::size_t i = bps[moved[b]];
    const Eigen::Vector3d d = dp.segment<3>(3 * b);
    if (!d.allFinite()) throw Error("waypoint adjustment: the gradient step is not finite (internal error)");
    shift_target(out, i, d, ik_);
    if (updates) {
      WaypointUpdate u;
      u.primitive = i;
      u.s_mm = bs[moved[b]];
      u.delta_position_mm = d;
      updates->push_back(u);
    }
  }
  return out;
}

AdjustmentResult WaypointAdjuster::run(const Program& program, const AdjustmentOptions& options) const {
  options.check();
  AdjustmentResult best;
  // Start targets, for the accumulated shift of each one.
  std::vector<Eigen::Vector3d> start_pos(program.primitives.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < program.primitives.size(); ++i)
    if (program.primitives[i].target.pose) start_pos[i] = program.primitives[i].target.pose->position_mm;

  Program current = program;
  controller::EmulationResult exe;
  TrackingReport rep;
  std::vector<WaypointUpdate> updates;
  // Where the next step starts: the error-direction steps from the program of lowest mean error (they
  // reduce the error everywhere; a step can lower the mean while a local peak grows, and that peak is the
  // gradient stage's job), the gradient steps from the program of lowest max error.
  Program base_program = program;
  TrackingReport base_tracking;
  double base_key = 0.0;
  int since_base = 0, stage = 0, next_stage = 1, executions = 1, base_iteration = 0, from_iteration = -1;
  double scale = 1.0;  // gain (stage 1) or step (stage 2) factor, halved after a step that did not help
  for (int it = 0;; ++it) {
    measure(current, options.emulation, exe, rep);
    const TrackingSummary& sm = rep.summary;
    AdjustmentIteration h;
    h.iteration = it;
    h.stage = stage;
    h.executions = executions;
    h.from_iteration = from_iteration;
    h.max_position_error_mm = sm.max_position_error_mm;
    h.mean_position_error_mm = sm.mean_position_error_mm;
    h.max_normal_error_rad = sm.max_normal_error_rad;
    h.mean_speed_mm_s = sm.mean_speed_mm_s;
    h.speed_cv = sm.speed_cv;
    h.cycle_time_s = exe.cycle_time_s;
    h.passed = sm.passed;
    for (std::size_t i = 0; i < current.primitives.size(); ++i)
      if (current.primitives[i].target.pose)
        h.max_waypoint_shift_mm = std::max(h.max_waypoint_shift_mm, (current.primitives[i].target.pose->position_mm - start_pos[i]).norm());
    best.history.push_back(h);
    const bool on_target = options.target_position_error_mm > 0 &&
                           sm.max_position_error_mm < options.target_position_error_mm &&
                           (!options.target_needs_spec || (sm.normal_ok && sm.speed_ok));
    // The result: the lowest max error; the program that reaches the target is the result even if an
    // earlier one had a lower error without meeting the rest of the spec.
    if (it == 0 || on_target || sm.max_position_error_mm < best.tracking.summary.max_position_error_mm) {
      best.program = current;
      best.execution = exe;
      best.tracking = rep;
      best.best_iteration = it;
      best.last_updates = updates;
    }
    if (on_target) {
      best.reached_target = true;
      break;
    }
    // Progress: a lower key; in the error-direction stage, lower by a fraction at least (the mean
    // creeps down by ever smaller amounts long after the steps stopped helping the max).
    const double key = next_stage == 1 ? sm.mean_position_error_mm : sm.max_position_error_mm;
    const double needed = next_stage == 1 ? (1.0 - options.stage1_min_improvement) * base_key : base_key;
    const bool progress = it == 0 || key < needed;
    if (it == 0 || key < base_key) {
      base_program = current;
      base_tracking = rep;
      base_key = key;
      base_iteration = it;
    }
    since_base = progress ? 0 : since_base + 1;
    if (it >= options.max_iterations) break;
    if (since_base >= options.patience) {
      if (next_stage != 1 || !options.use_gradient) break;
      next_stage = 2;  // the error-direction steps stalled: differentiate the peaks instead
      since_base = 0;
      scale = 1.0;
      base_key = base_tracking.summary.max_position_error_mm;
    }
    // A step that made things worse is undone and retried at half the gain (the same step again would
    // give the same execution).
    if (since_base > 0) scale *= 0.5;
    stage = next_stage;
    from_iteration = base_iteration;
    if (stage == 1) {
      CompensationOptions step = options.compensation;
      step.position_gain *= scale;
      step.orientation_gain *= scale;
      current = compensate_errors(base_program, ik_, base_tracking, evaluator_.curve(), step, &updates);
      executions = 1;
    } else {
      GradientOptions step = options.gradient;
      step.step *= scale;
      int runs = 0;
      current = gradient_step(base_program, base_tracking, step, options.emulation, &updates, &runs);
      executions = runs + 1;
    }
  }
  return best;
}

}  // namespace curvetrack::adjustment
