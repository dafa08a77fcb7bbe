// Waypoint adjustment, error-direction stage: the executed error falls, the breakpoints move against
// it and only they move, the loop keeps the best program, and bad input gives clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <memory>
#include <random>

#include "curvetrack/adjustment/error_compensation.hpp"
#include "curvetrack/adjustment/speed_search.hpp"
#include "curvetrack/fitting/equal_spacing.hpp"
#include "curvetrack/fitting/extension.hpp"
#include "curvetrack/fitting/greedy_fitting.hpp"

#include "test_paths.hpp"
#include "test_support.hpp"

using namespace curvetrack;
using namespace curvetrack::adjustment;
using curvetrack::testing::message_of;

namespace {

const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};

const RobotModel& abb() {
  static const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  return r;
}
Pose gun() { return abb().tool("paint_gun").flange_T_tcp; }

const fitting::ResolvedPath& curve1() {
  static const fitting::ResolvedPath p = curvetrack::testing::curve1_baseline_like(abb(), gun(), 5000);
  return p;
}

// The greedy program of curve 1 (threshold in mm) at `speed` / `zone`, extended at both ends.
Program fitted_program(double threshold_mm, const std::string& speed, const std::string& zone, double extension_mm) {
  const fitting::PathFitter F(abb(), gun(), curve1());
  fitting::GreedyOptions o;
  o.thresholds.max_position_error_mm = threshold_mm;
  o.program.speed = abb_speed(speed);
  o.program.zone = abb_zone(zone);
  const fitting::FitResult r = fitting::fit_greedy(F, o);
  return fitting::extend_program(r.program, abb(), gun(), fitting::ExtensionOptions{extension_mm, extension_mm});
}

// `n` equally spaced MoveL of curve 1 at z10 (and `speed_mm_s` when given), extended 100 mm at both ends.
Program equal_movel_program(int n, double speed_mm_s = 0.0) {
  const fitting::PathFitter F(abb(), gun(), curve1());
  fitting::ProgramOptions po;
  po.zone = abb_zone("z10");
  if (speed_mm_s > 0) po.speed = abb_custom_speed(speed_mm_s);
  return fitting::extend_program(fitting::fit_equal_spacing(F, n, po).program, abb(), gun(),
                                 fitting::ExtensionOptions{100.0, 100.0});
}

}  // namespace

// The rule itself, on a synthetic execution: a TCP path running parallel to the curve at a constant
// offset moves every breakpoint by -gain * offset (twice that at the first and last), and the targets
// far from the curve (the approach) stay.
TEST(WaypointAdjustment, ErrorDirectionStepMovesBreakpointsAgainstTheError) {
  const Program p = fitted_program(0.1, "v500", "z10", 100.0);
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const Eigen::Vector3d offset(0.3, -0.2, 0.1);
  const Eigen::Index n = curve1().positions_mm.rows();
  Points3 tcp = curve1().positions_mm.rowwise() + offset.transpose();
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 2.0);
  const TrackingReport rep = ev.evaluate(t, tcp, curve1().normals);
  ASSERT_TRUE(rep.samples.counted.any());
  CompensationOptions o;
  o.position_gain = 0.5;
  o.orientation_gain = 0.0;
  o.adjust_via = false;
  o.update_smoothing_mm = 0.0;  // the published rule: each breakpoint by its own error
  std::vector<WaypointUpdate> ups;
  const InverseKinematics ik(abb(), gun());
  const Program q = compensate_errors(p, ik, rep, ev.curve(), o, &ups);
  const std::vector<std::size_t> bps = breakpoint_primitives(p, ev.curve(), o.breakpoint_gate_mm);
  ASSERT_GE(bps.size(), 5u);
  ASSERT_EQ(ups.size(), bps.size());
  for (std::size_t k = 0; k < bps.size(); ++k) {
    const std::size_t i = bps[k];
    const Eigen::Vector3d moved = q.primitives[i].target.pose->position_mm - p.primitives[i].target.pose->position_mm;
    // The error seen is the offset's component normal to the curve at the matched sample.
    const Eigen::Vector3d err = rep.samples.error_mm.row(ups[k].sample).transpose();
    const double factor = (k == 0 || k + 1 == bps.size()) ? 2.0 : 1.0;
    EXPECT_LT((moved + factor * 0.5 * err).norm(), 1e-9) << "primitive " << i;
    EXPECT_GT(err.norm(), 0.05) << "primitive " << i;
    EXPECT_LE(err.norm(), offset.norm() + 1e-9) << "primitive " << i;
    // The joints follow the moved pose on the same arm configuration.
    const Pose T = Kinematics(abb(), gun()).fk(*q.primitives[i].target.joints_rad);
    EXPECT_LT((T.translation() - q.primitives[i].target.pose->position_mm).norm(), 1e-6);
    EXPECT_EQ(ik.branch_of(*q.primitives[i].target.joints_rad), ik.branch_of(*p.primitives[i].target.joints_rad));
  }
  // With adjust_via the MoveC circle points move by the same rule (gain 1 at every one).
  o.adjust_via = true;
  const Program qv = compensate_errors(p, ik, rep, ev.curve(), o, &ups);
  int vias = 0;
  for (const WaypointUpdate& u : ups) {
    if (!u.via) continue;
    ++vias;
    const Eigen::Vector3d moved = qv.primitives[u.primitive].via->pose->position_mm - p.primitives[u.primitive].via->pose->position_mm;
    EXPECT_LT((moved + 0.5 * rep.samples.error_mm.row(u.sample).transpose()).norm(), 1e-9) << u.primitive;
  }
  int movec = 0;
  for (std::size_t i : bps) movec += p.primitives[i].type == MotionType::MoveC;
  EXPECT_EQ(vias, movec);
  EXPECT_GT(movec, 0);
  o.adjust_via = false;
  // The approach MoveJ (to the extension start, 100 mm off the curve) is a breakpoint only within the gate.
  o.breakpoint_gate_mm = 50.0;
  const std::vector<std::size_t> near = breakpoint_primitives(p, ev.curve(), o.breakpoint_gate_mm);
  EXPECT_LT(near.size(), bps.size());
  const Program r = compensate_errors(p, ik, rep, ev.curve(), o);
  for (std::size_t i = 0; i < p.primitives.size(); ++i)
    if (std::find(near.begin(), near.end(), i) == near.end()) EXPECT_EQ(r.primitives[i], p.primitives[i]) << i;
}

// The smoothed update: on 5 mm moves each target moves by the Gaussian-weighted mean of its neighbours'
// errors (arc-length distance, sigma update_smoothing_mm), which takes the sample-to-sample jitter of
// the measured error out of the moves; breakpoints more than 4.3 sigma apart keep their own error.
TEST(WaypointAdjustment, SmoothedUpdateAveragesTheNeighbouringBreakpointsErrors) {
  const Program p = equal_movel_program(200);
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const Eigen::Index n = curve1().positions_mm.rows();
  // A synthetic execution: a slowly varying offset plus a seeded per-sample jitter of 0.1 mm.
  std::mt19937 rng(11);
  std::normal_distribution<double> jitter(0.0, 0.1);
  Points3 tcp = curve1().positions_mm;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) / static_cast<double>(n);
    tcp.row(i) += Eigen::RowVector3d(0.4 * std::sin(6.0 * x) + jitter(rng), 0.3 * std::cos(4.0 * x) + jitter(rng),
                                     jitter(rng));
  }
  const TrackingReport rep = ev.evaluate(Eigen::VectorXd::LinSpaced(n, 0.0, 2.0), tcp, curve1().normals);
  const InverseKinematics ik(abb(), gun());
  CompensationOptions own;
  own.orientation_gain = 0.0;
  own.update_smoothing_mm = 0.0;
  CompensationOptions smooth = own;
  smooth.update_smoothing_mm = 8.0;
  std::vector<WaypointUpdate> u0, u1;
  const Program q0 = compensate_errors(p, ik, rep, ev.curve(), own, &u0);
  const Program q1 = compensate_errors(p, ik, rep, ev.curve(), smooth, &u1);
  const std::vector<std::size_t> bps = breakpoint_primitives(p, ev.curve(), own.breakpoint_gate_mm);
  ASSERT_EQ(u0.size(), bps.size());
  ASSERT_EQ(u1.size(), bps.size());
  const auto factor = [&](std::size_t k) { return (k == 0 || k + 1 == bps.size()) ? own.endpoint_gain_factor : 1.0; };
  double kink0 = 0, kink1 = 0;
  for (std::size_t k = 0; k < bps.size(); ++k) {
    // Same samples and errors measured; the move is the weighted mean of the own-error moves.
    ASSERT_EQ(u1[k].sample, u0[k].sample);
    EXPECT_EQ(u1[k].position_error_mm, u0[k].position_error_mm);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double sum = 0;
    for (std::size_t m = 0; m < bps.size(); ++m) {
      const double d = (u0[m].s_mm - u0[k].s_mm) / 8.0;
      if (std::abs(d) > 4.3) continue;
      const double g = std::exp(-0.5 * d * d);
      mean += g * u0[m].delta_position_mm / factor(m);
      sum += g;
    }
    EXPECT_LT((u1[k].delta_position_mm - factor(k) * mean / sum).norm(), 1e-12) << k;
    const std::size_t i = bps[k];
    EXPECT_LT((q1.primitives[i].target.pose->position_mm - p.primitives[i].target.pose->position_mm -
               u1[k].delta_position_mm).norm(), 1e-9) << k;
    if (k > 0 && k + 1 < bps.size() && k > 1 && k + 2 < bps.size()) {
      // Kinks between the moves: the second difference of the moves along the program.
      kink0 += (u0[k + 1].delta_position_mm - 2.0 * u0[k].delta_position_mm + u0[k - 1].delta_position_mm).norm();
      kink1 += (u1[k + 1].delta_position_mm - 2.0 * u1[k].delta_position_mm + u1[k - 1].delta_position_mm).norm();
    }
  }
  EXPECT_LT(kink1, 0.2 * kink0);
  // The greedy fit's breakpoints lie more than 4.3 sigma apart for a 1 mm sigma: the published moves.
  const Program g = fitted_program(0.1, "v500", "z10", 100.0);
  CompensationOptions narrow = own;
  narrow.update_smoothing_mm = 1.0;
  std::vector<WaypointUpdate> g0, g1;
  compensate_errors(g, ik, rep, ev.curve(), own, &g0);
  compensate_errors(g, ik, rep, ev.curve(), narrow, &g1);
  ASSERT_EQ(g0.size(), g1.size());
  // (The run-outs' targets match the curve's end samples, as the targets at its ends do.)
  for (std::size_t k = 0; k + 1 < g0.size(); ++k)
    if (g0[k + 1].sample != g0[k].sample) ASSERT_GT(std::abs(g0[k + 1].s_mm - g0[k].s_mm), 4.3) << k;
  for (std::size_t k = 0; k < g0.size(); ++k) EXPECT_EQ(g1[k].delta_position_mm, g0[k].delta_position_mm) << k;
}

// The loop on the emulator (servo model on): curve 1 fitted at 0.02 mm, run at v50 / z1, where the
// servo's deflection under the path's own joint accelerations triples the fit's error.
TEST(WaypointAdjustment, LoopLowersTheExecutedErrorAndKeepsTheBestProgram) {
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const WaypointAdjuster adj(ctl, ev);
  const Program p = fitted_program(0.02, "v50", "z1", 20.0);
  AdjustmentOptions o;
  o.max_iterations = 12;
  const AdjustmentResult r = adj.run(p, o);
  ASSERT_GE(r.history.size(), 2u);
  const double first = r.history.front().max_position_error_mm, last = r.tracking.summary.max_position_error_mm;
  EXPECT_GT(first, 0.05);  // there is an executed error to compensate
  EXPECT_LT(last, 0.75 * first);
  EXPECT_LT(r.tracking.summary.mean_position_error_mm, 0.75 * r.history.front().mean_position_error_mm);
  // Both stages ran, the best is the minimum of the history, and the best program re-executes to it.
  EXPECT_EQ(r.history[1].stage, 1);
  EXPECT_EQ(r.history.back().stage, 2);
  EXPECT_GT(r.history.back().executions, 3);
  double mn = 1e9;
  for (const auto& h : r.history) mn = std::min(mn, h.max_position_error_mm);
  EXPECT_DOUBLE_EQ(last, mn);
  // Where each step started: the error-direction steps from the lowest mean error so far, the gradient
  // steps from the lowest max error since that stage began (its first step from the stage-1 base).
  std::size_t first_gradient = r.history.size();
  for (std::size_t k = 1; k < r.history.size(); ++k) {
    const AdjustmentIteration& h = r.history[k];
    if (h.stage == 2 && first_gradient == r.history.size()) first_gradient = k;
    // The lowest mean error before the gradient stage (or before k).
    std::size_t expect = 0;
    for (std::size_t j = 0; j < std::min(k, first_gradient); ++j)
      if (r.history[j].mean_position_error_mm < r.history[expect].mean_position_error_mm) expect = j;
    if (h.stage == 2)
      for (std::size_t j = first_gradient; j < k; ++j)
        if (r.history[j].max_position_error_mm < r.history[expect].max_position_error_mm) expect = j;
    EXPECT_EQ(h.from_iteration, static_cast<int>(expect)) << "iteration " << k << ", stage " << h.stage;
  }
  EXPECT_EQ(r.history[0].from_iteration, -1);
  EXPECT_DOUBLE_EQ(r.history[static_cast<std::size_t>(r.best_iteration)].max_position_error_mm, last);
  controller::EmulationResult exe;
  TrackingReport rep;
  adj.measure(r.program, o.emulation, exe, rep);
  EXPECT_DOUBLE_EQ(rep.summary.max_position_error_mm, last);
  // Sub-millimetre moves; the speed stays uniform.
  EXPECT_LT(r.history.back().max_waypoint_shift_mm, 1.0);
  EXPECT_LT(r.tracking.summary.speed_cv, 0.01);
  // Deterministic.
  const AdjustmentResult again = adj.run(p, o);
  EXPECT_EQ(again.program, r.program);
  // A target reached early stops the loop there.
  o.target_position_error_mm = 0.11;
  const AdjustmentResult early = adj.run(p, o);
  EXPECT_TRUE(early.reached_target);
  EXPECT_LT(early.tracking.summary.max_position_error_mm, 0.11);
  EXPECT_LT(early.history.size(), r.history.size());
}

// The gradient stage's residual window: fitted to the peaks alone, a step pushes the error into their
// neighbourhood; holding +-10 mm around each peak down too ends lower.  One gradient step at a time,
// from the error-direction step's program (where the loop hands over to the gradient): on equal-MoveL
// programs of curve 1 at 250 mm/s (50 / 100 / 150 / 200 moves) the step with the window leaves
// 1.61 / 0.39 / 0.61 / 0.79 mm against 1.67 / 0.42 / 0.62 / 0.74 without (2 % lower in all; 18 % before
// the emulator's curvature smoothing spread the junctions' deflection pulses, which the error-direction
// step then compensates better: 1.63 / 0.39 / 0.57 / 0.47 against 1.67 / 0.72 / 0.67 / 0.68).  At
// 350 / 450 mm/s the programs slow at the junctions where their rotation rate jumps (the orientation
// turn budget, docs/emulator_model.md): lower on 5 of the 8, 1 % lower in total (3 % higher before
// the smoothing; before the budget it was lower on 7 to 9 of all 12 and 9-12 % in total).  Step by
// step, because a whole loop's outcome hinges on which steps it accepts, and that can flip between
// errors a few um apart (as between the emulator's two IK routes, which agree to 1e-7 rad).  The loop
// itself, with the window, at least halves the error at 250 mm/s and 100 moves at 350 mm/s, and lowers
// it by a third on 200 moves at 350 (2.31 -> 1.42 mm, its junction dips).
TEST(WaypointAdjustment, ResidualWindowHoldsThePeaksNeighbourhoodDown) {
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const WaypointAdjuster adj(ctl, ev);
  const InverseKinematics ik(abb(), gun());
  const AdjustmentOptions defaults;
  int slow_lower = 0, fast_lower = 0;
  double slow[2] = {0, 0}, fast[2] = {0, 0};
  for (int n : {50, 100, 150, 200})
    for (double v : {250.0, 350.0, 450.0}) {
      const Program p0 = equal_movel_program(n, v);
      controller::EmulationResult exe;
      TrackingReport rep0, rep1;
      adj.measure(p0, defaults.emulation, exe, rep0);
      const Program p1 = compensate_errors(p0, ik, rep0, ev.curve(), defaults.compensation);
      adj.measure(p1, defaults.emulation, exe, rep1);
      double after[2];
      for (int k = 0; k < 2; ++k) {
        GradientOptions g;
        g.residual_window_mm = k == 0 ? 0.0 : 10.0;
        TrackingReport rep2;
        adj.measure(adj.gradient_step(p1, rep1, g, defaults.emulation), defaults.emulation, exe, rep2);
        after[k] = rep2.summary.max_position_error_mm;
      }
      double* total = v < 300.0 ? slow : fast;
      for (int k = 0; k < 2; ++k) total[k] += after[k];
      (v < 300.0 ? slow_lower : fast_lower) += after[1] < after[0];
    }
  EXPECT_GE(slow_lower, 3) << "of 4 at 250 mm/s";
  EXPECT_LT(slow[1], slow[0]);
  EXPECT_LT(fast[1], 1.1 * fast[0]) << fast_lower << " of 8 lower at 350 / 450 mm/s";
  for (int n : {100, 200})
    for (double v : {250.0, 350.0}) {
      const AdjustmentResult r = adj.run(equal_movel_program(n, v));
      const double gain = n == 200 && v > 300.0 ? 0.67 : 0.5;
      EXPECT_LT(r.tracking.summary.max_position_error_mm, gain * r.history.front().max_position_error_mm)
          << n << " moves at " << v << " mm/s";
      EXPECT_EQ(r.history.back().stage, 2);
    }
}

TEST(WaypointAdjustment, BadInputIsNamed) {
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const WaypointAdjuster adj(ctl, ev);
  const Program p = fitted_program(0.1, "v50", "z1", 20.0);
  AdjustmentOptions o;
  o.compensation.position_gain = 0.0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "position_gain");
  o = AdjustmentOptions();
  o.compensation.orientation_gain = NAN;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "orientation_gain");
  o = AdjustmentOptions();
  o.gradient.step = 1.5;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "gradient step");
  o = AdjustmentOptions();
  o.patience = 0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "patience");
  o = AdjustmentOptions();
  o.stage1_min_improvement = 1.0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "stage1_min_improvement");
  o = AdjustmentOptions();
  o.compensation.update_smoothing_mm = -2.0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "update_smoothing_mm");
  o = AdjustmentOptions();
  o.gradient.residual_window_mm = -1.0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "residual_window_mm");
  o = AdjustmentOptions();
  o.gradient.residual_spacing_mm = 0.0;
  EXPECT_CONTAINS(message_of([&] { adj.run(p, o); }), "residual_spacing_mm");
  // A program for another place: no target near the curve.
  controller::EmulationResult exe;
  TrackingReport rep;
  adj.measure(p, o.emulation, exe, rep);
  Program far = p;
  for (Primitive& pr : far.primitives)
    if (pr.target.pose) pr.target.pose->position_mm.z() += 1000.0;
  const InverseKinematics ik(abb(), gun());
  EXPECT_CONTAINS(message_of([&] { compensate_errors(far, ik, rep, ev.curve()); }), "no target of the program lies within");
  // A report without counted samples.
  TrackingReport empty = rep;
  empty.samples.counted.setConstant(false);
  EXPECT_CONTAINS(message_of([&] { compensate_errors(p, ik, empty, ev.curve()); }), "no counted samples");
  EXPECT_CONTAINS(message_of([&] { adj.gradient_step(p, empty, GradientOptions(), o.emulation); }), "no counted samples");
}

// Speed search: bisection brackets the pass/fail boundary within the tolerance, adjustment raises the
// speed, and the result is a passing trial.
TEST(SpeedSearch, BisectionBracketsTheFastestPassingSpeed) {
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  const TrackingEvaluator ev(curve1().positions_mm, curve1().normals);
  const WaypointAdjuster adj(ctl, ev);
  const Program p = equal_movel_program(100);
  SpeedSearchOptions o;
  o.min_mm_s = 50.0;
  o.max_mm_s = 400.0;
  o.tolerance_mm_s = 10.0;
  std::vector<double> found;
  for (bool adjust : {false, true}) {
    o.adjust = adjust;
    const SpeedSearchResult r = fastest_passing_speed(adj, p, o);
    ASSERT_TRUE(r.found) << "adjust " << adjust;
    ASSERT_GE(r.trials.size(), 3u);
    double lowest_fail = 1e9;
    for (const SpeedTrial& t : r.trials) {
      if (t.passed) EXPECT_LE(t.speed_mm_s, r.speed_mm_s + 1e-9);
      else lowest_fail = std::min(lowest_fail, t.speed_mm_s);
      // Without adjustment every trial is one execution; with it, a trial ends as soon as it passes.
      if (!adjust) EXPECT_EQ(t.iterations, 0);
      if (adjust && t.iterations == 0) EXPECT_TRUE(t.passed);
    }
    EXPECT_LE(lowest_fail - r.speed_mm_s, o.tolerance_mm_s + 1e-9) << "adjust " << adjust;
    EXPECT_GT(lowest_fail, r.speed_mm_s);
    EXPECT_TRUE(r.best.tracking.summary.passed);
    EXPECT_NEAR(r.best.tracking.summary.mean_speed_mm_s, r.speed_mm_s, 0.03 * r.speed_mm_s);
    for (std::size_t i = 1; i < r.best.program.primitives.size(); ++i)
      EXPECT_DOUBLE_EQ(r.best.program.primitives[i].speed.v_tcp_mm_s, r.speed_mm_s) << i;
    EXPECT_EQ(r.best.program.primitives[0].speed, p.primitives[0].speed);
    found.push_back(r.speed_mm_s);
  }
  EXPECT_GT(found[1], 1.5 * found[0]);
  // Nothing passes a spec no program meets.
  TrackingSpec tight;
  tight.max_position_error_mm = 1e-4;
  const TrackingEvaluator strict(curve1().positions_mm, curve1().normals, tight);
  const WaypointAdjuster adj2(ctl, strict);
  o.adjust = false;
  const SpeedSearchResult none = fastest_passing_speed(adj2, p, o);
  EXPECT_FALSE(none.found);
  EXPECT_EQ(none.speed_mm_s, 0.0);
  EXPECT_EQ(none.trials.size(), 1u);
  // Bad options.
  o.min_mm_s = 0.0;
  EXPECT_CONTAINS(message_of([&] { fastest_passing_speed(adj, p, o); }), "min_mm_s");
  o.min_mm_s = 100.0;
  o.max_mm_s = 100.0;
  EXPECT_CONTAINS(message_of([&] { fastest_passing_speed(adj, p, o); }), "max_mm_s");
  o.max_mm_s = 200.0;
  o.tolerance_mm_s = NAN;
  EXPECT_CONTAINS(message_of([&] { fastest_passing_speed(adj, p, o); }), "tolerance_mm_s");
  Program one = p;
  one.primitives.resize(1);
  EXPECT_CONTAINS(message_of([&] { with_tcp_speed(one, 100.0); }), "needs a move after the approach");
}

// Issue 6's low-speed check, after adjustment: greedy programs of curve 1 (50,000 points) at v50 / z1
// execute, with the servo model, 0.02-0.04 mm further off the curve than fitted (deflection under the
// path's own joint accelerations, whatever the fit: 0.056 / 0.121 mm for thresholds 0.02 / 0.1);
// adjusted, they are within 0.05 mm of the fit's predicted error.
TEST(WaypointAdjustment, AdjustedGreedyProgramsShowThePredictedErrorAtLowSpeed) {
  const fitting::ResolvedPath path = curvetrack::testing::curve1_baseline_like(abb(), gun(), 50000);
  const fitting::PathFitter F(abb(), gun(), path);
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  const TrackingEvaluator ev(path.positions_mm, path.normals);
  const WaypointAdjuster adj(ctl, ev);
  for (double thr : {0.02, 0.1}) {
    fitting::GreedyOptions o;
    o.thresholds.max_position_error_mm = thr;
    o.program.speed = abb_speed("v50");
    o.program.zone = abb_zone("z1");
    const fitting::FitResult fit = fitting::fit_greedy(F, o);
    const Program p = fitting::extend_program(fit.program, abb(), gun(), fitting::ExtensionOptions{20.0, 20.0});
    const AdjustmentResult r = adj.run(p, AdjustmentOptions());
    const double executed = r.history.front().max_position_error_mm, adjusted = r.tracking.summary.max_position_error_mm;
    EXPECT_GT(executed - fit.report.max_position_error_mm, 0.02) << "threshold " << thr << ", executed " << executed;  // the servo's floor
    EXPECT_NEAR(adjusted, fit.report.max_position_error_mm, 0.05) << "threshold " << thr << ", executed " << executed;
    EXPECT_NEAR(r.tracking.summary.mean_speed_mm_s, 50.0, 2.5);
  }
}
