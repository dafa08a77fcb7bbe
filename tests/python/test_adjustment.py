"""Waypoint adjustment and the speed search from Python: the loop lowers the executed error on curve 1,
the speed search brackets the fastest passing speed (adjusted above unadjusted), the main job chains
every stage, and bad options raise ValueError naming the field."""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

import curvetrack as ct
from curvetrack import adjustment as A
from curvetrack import pipeline


@pytest.fixture(scope="module")
def curve1_baseline(abb):
    curve = ct.builtin_curve("curve1", points=5000)
    placement = ct.baseline_placement(abb, curve, "paint_gun")
    _, program = pipeline.make_program(abb, placement, "paint_gun", segment_length_mm=10.0)
    return placement, program


def adjuster_for(abb, placement):
    return A.WaypointAdjuster(ct._core.Controller(abb, "paint_gun"),
                              ct.TrackingEvaluator(placement.positions, placement.normals))


def test_adjustment_lowers_the_executed_error(abb, curve1_baseline):
    placement, program = curve1_baseline
    adj = adjuster_for(abb, placement)
    prog = A.with_tcp_speed(program, 200.0)
    options = A.AdjustmentOptions()
    options.max_iterations = 8
    result = adj.run(prog, options)
    rows = A.history_rows(result)
    assert rows[0]["stage"] == "start" and rows[1]["stage"] == "error direction"
    assert result.tracking.summary.max_position_error_mm < 0.75 * rows[0]["max_position_error_mm"]
    assert result.tracking.summary.max_position_error_mm == min(r["max_position_error_mm"] for r in rows)
    # The best program re-executes to the reported error; moves keep their type, speed and zone.
    exe, rep = adj.measure(result.program)
    assert rep.summary.max_position_error_mm == pytest.approx(result.tracking.summary.max_position_error_mm, abs=1e-12)
    for a, b in zip(result.program.primitives, prog.primitives):
        assert (a.type, a.speed.v_tcp_mm_s, a.zone.name) == (b.type, b.speed.v_tcp_mm_s, b.zone.name)
    text = A.format_history(result)
    assert "error direction" in text and text.count("\n") == len(rows)
    # One step by hand: every breakpoint moves, the distance is a fraction of the errors seen within the
    # update's smoothing reach (4.3 sigma of arc length; the published rule: its own error).
    exe, rep = adj.measure(prog)
    ik = ct.InverseKinematics(abb, "paint_gun")
    ev = ct.TrackingEvaluator(placement.positions, placement.normals)
    stepped, updates = A.compensate_errors(prog, ik, rep, ev)
    targets = [u for u in updates if not u.via]
    assert [u.primitive for u in targets] == list(A.breakpoint_primitives(prog, ev))
    for u in targets:
        moved = np.asarray(stepped.primitives[u.primitive].target.pose)[:3, 3] - \
            np.asarray(prog.primitives[u.primitive].target.pose)[:3, 3]
        assert np.linalg.norm(moved) == pytest.approx(np.linalg.norm(u.delta_position_mm), abs=1e-9)
        reach = 4.3 * A.CompensationOptions().update_smoothing_mm
        seen = max(w.position_error_mm for w in targets if abs(w.s_mm - u.s_mm) <= reach + 1e-9)
        assert np.linalg.norm(u.delta_position_mm) <= 2.0 * 0.8 * seen + 1e-9


def test_speed_search_brackets_the_fastest_passing_speed(abb, curve1_baseline):
    placement, program = curve1_baseline
    plain = pipeline.fastest_speed(abb, placement, program, adjust=False, max_speed_mm_s=400.0, tolerance_mm_s=20.0)
    adjusted = pipeline.fastest_speed(abb, placement, program, adjust=True, max_speed_mm_s=400.0, tolerance_mm_s=20.0)
    for r in (plain, adjusted):
        assert r.found
        passed = [t.speed_mm_s for t in r.trials if t.passed]
        failed = [t.speed_mm_s for t in r.trials if not t.passed]
        assert max(passed) == r.speed_mm_s
        assert not failed or 0 < min(failed) - r.speed_mm_s <= 20.0
        assert r.best.tracking.summary.passed
        assert r.best.program.primitives[1].speed.v_tcp_mm_s == pytest.approx(r.speed_mm_s)
    assert adjusted.speed_mm_s > 1.5 * plain.speed_mm_s
    assert "passed" in A.format_trials(adjusted)


def test_main_job_chains_every_stage(abb):
    job = pipeline.run_job(abb, ct.builtin_curve("curve1", points=3000), generations=3, segment_length_mm=(10.0, 20.0),
                           tolerance_mm_s=25.0)
    assert job.speed.found and job.baseline_speed.found
    assert job.program is job.speed.best.program or job.program == job.speed.best.program
    text = job.summary()
    assert "baseline (baseline placement" in text and "curvetrack (optimized placement" in text
    assert "program forms" in text and "10 mm MoveL" in text and "20 mm MoveL" in text
    assert "greedy MoveL 0.02 mm" in text
    assert job.speed.best.tracking.summary.passed
    # Every form ran on both sides; each side keeps its fastest, and the plan carries our form's program.
    assert [(f.primitives, f.segment_length_mm) for f in job.forms] == [("movel", 10.0), ("movel", 20.0),
                                                                       ("greedy_movel", None)]
    greedy = job.forms[2].fit.program.primitives
    assert all(p.type == ct.MotionType.MoveL for p in greedy[1:]) and job.forms[2].fit.report.max_position_error_mm <= 0.02 + 1e-9
    assert job.speed.speed_mm_s == max(f.speed.speed_mm_s for f in job.forms)
    assert job.baseline_speed.speed_mm_s == max(f.baseline_speed.speed_mm_s for f in job.forms)
    assert job.plan.program == job.form.program and job.baseline_program == job.baseline_form.baseline_program
    assert len(job.forms[1].program.primitives) < len(job.forms[0].program.primitives)
    with pytest.raises(ValueError, match="segment_length_mm"):
        pipeline.run_job(abb, ct.builtin_curve("curve1", points=3000), generations=1, segment_length_mm=())
    with pytest.raises(ValueError, match="primitives"):
        pipeline.run_job(abb, ct.builtin_curve("curve1", points=3000), generations=1, primitives="splines")


def test_bad_options_are_named(abb, curve1_baseline):
    placement, program = curve1_baseline
    adj = adjuster_for(abb, placement)
    o = A.AdjustmentOptions()
    o.compensation.position_gain = 0.0
    with pytest.raises(ValueError, match="position_gain"):
        adj.run(program, o)
    o = A.AdjustmentOptions()
    o.gradient.damping = -1.0
    with pytest.raises(ValueError, match="damping"):
        adj.run(program, o)
    s = A.SpeedSearchOptions()
    s.tolerance_mm_s = 0.0
    with pytest.raises(ValueError, match="tolerance_mm_s"):
        A.fastest_passing_speed(adj, program, s)
    with pytest.raises(ValueError, match="primitives"):
        pipeline.make_program(abb, placement, primitives="spline")
    with pytest.raises(ValueError, match="segment_length_mm"):
        pipeline.make_program(abb, placement, segment_length_mm=math.nan)


def test_greedy_programs_keep_their_rotation_rate_jumps_within_the_turn_budget(abb, fanuc):
    """make_program's greedy fits bound each primitive's slerp rate against the path's by half the jump
    the ABB turn budget passes at the design speed (default: the placement's speed limit), so that the
    junctions do not slow the program (curve 1, baseline placement, reference path at 200 mm/s: the
    unbounded fit's speed cv is 1.1 %, the bounded one's below 0.01 %)."""
    budget = ct._core.Controller(abb, "paint_gun").profile.orientation_turn_rate_deg_s
    assert budget > 0
    assert pipeline.greedy_rate_deviation(abb, "paint_gun", 500.0) == pytest.approx(math.radians(budget / 500.0) / 2)
    assert pipeline.greedy_rate_deviation(fanuc, "paint_gun", 500.0) == math.inf  # no budget in that profile
    with pytest.raises(ValueError, match="speed_mm_s"):
        pipeline.greedy_rate_deviation(abb, "paint_gun", 0.0)
    curve = ct.builtin_curve("curve1", points=5000)
    placement = ct.baseline_placement(abb, curve, "paint_gun")
    v = 200.0  # below the baseline placement's joint-limit speed (232 mm/s)
    fit, program = pipeline.make_program(abb, placement, "paint_gun", primitives="greedy", fit_rate_speed_mm_s=v)
    free = ct.fitting.fit_greedy(ct.fitting.PathFitter(abb, "paint_gun", placement.positions, placement.normals,
                                                       placement.joints), ct.fitting.FitThresholds(0.02))
    J = pipeline.greedy_rate_deviation(abb, "paint_gun", v)
    long_fits = [f for f in fit.fits if f.length_mm >= 5.0 and f.type != ct.MotionType.MoveJ]
    assert long_fits and all(f.orientation_rate_deviation_rad_mm <= J for f in long_fits)
    assert len(fit.fits) > len(free.fits)
    assert fit.report.max_position_error_mm <= 0.02 + 1e-9
    ctl = ct._core.Controller(abb, "paint_gun")
    ev = ct.TrackingEvaluator(placement.positions, placement.normals)
    cv = {}
    for name, prog in (("bounded", program), ("free", pipeline.extend_within_reach(free.program, abb, "paint_gun", 100.0))):
        r = ctl.run(A.with_tcp_speed(prog, v), tcp=True, dynamics=False)
        tool_z = np.ascontiguousarray(np.asarray(r.tcp_rotation)[:, :, 2])
        cv[name] = ev.evaluate(np.asarray(r.t), np.ascontiguousarray(r.tcp_position), tool_z).summary.speed_cv
    assert cv["bounded"] < 0.5 * cv["free"], cv


def test_ramp_runout_follows_the_profile_and_the_job_retries_its_fastest_form(abb, monkeypatch):
    p = ct._core.Controller(abb, "paint_gun").profile
    v = 1500.0
    ramp = p.ramp_time_s + p.ramp_time_per_speed_s * 1.5 + p.rest_ramp_extra_s  # both ends are ramps from / to rest
    assert pipeline.ramp_runout_mm(abb, "paint_gun", v, margin=1.0) == pytest.approx(v * ramp * max(1.0, p.brake_time_factor) / 2)
    assert pipeline.ramp_runout_mm(abb, "paint_gun", 2 * v) > 2 * pipeline.ramp_runout_mm(abb, "paint_gun", v)
    # When the ramps need more than the job's run-outs (here: a stand-in asking 60 mm at any speed, as
    # the blade's 1.8 m/s asks 320 mm), the job tries its fastest form again with the longer run-outs, on
    # both sides, and keeps what is faster.
    asked = []

    def ramp_stand_in(robot, tool, speed_mm_s, margin=1.2):
        asked.append(speed_mm_s)
        return 60.0

    monkeypatch.setattr(pipeline, "ramp_runout_mm", ramp_stand_in)
    job = pipeline.run_job(abb, ct.builtin_curve("curve1", points=3000), generations=3, primitives="movel",
                           segment_length_mm=10.0, extension_mm=20.0, tolerance_mm_s=25.0)
    assert len(job.forms) == 2  # 60 mm again is not 10 % more than the 60 mm just tried: no third try
    first, retry = job.forms
    assert asked[0] == pytest.approx(1.1 * first.speed.speed_mm_s)
    # Asked again only if the retry went faster, from the retry's speed.
    assert asked[1:] == ([pytest.approx(1.1 * retry.speed.speed_mm_s)] if retry.speed.speed_mm_s > first.speed.speed_mm_s else [])
    assert first.runout_mm is None and retry.runout_mm == 60 and "60 mm run-outs" in retry.label
    assert retry.segment_length_mm == first.segment_length_mm
    # The retried program's first and last moves carry the longer run-outs.
    a, b = first.program.segment_lengths_mm(), retry.program.segment_lengths_mm()
    assert b[-1] - a[-1] == pytest.approx(40.0, abs=0.5) and b[1] - a[1] == pytest.approx(40.0, abs=0.5)
    assert job.speed.speed_mm_s == max(first.speed.speed_mm_s, retry.speed.speed_mm_s)
    assert job.baseline_speed.speed_mm_s == max(first.baseline_speed.speed_mm_s, retry.baseline_speed.speed_mm_s)


@pytest.mark.parametrize("law, retries_expected", [
    ("rising", 3),      # every retry faster: stops at the cap of three
    ("saturating", 2),  # the second retry's speed asks for run-outs less than 10 % longer
    ("falling", 1),     # the first retry goes slower: the first form stands
])
def test_job_lengthens_the_run_outs_while_the_speed_they_allow_keeps_rising(abb, monkeypatch, law, retries_expected):
    # A speed found with given run-outs is capped by them: the job retries with run-outs for 10 % more
    # than the speed found while that goes faster and the run-outs grow by more than 10 %, at most three
    # times.  The rule is tested on its own here, with stand-ins for the ramp law and for the speed search
    # (a speed that is a law of the program's run-in length); the real search's first retry is tested
    # above.
    asked = []

    def ramp_stand_in(robot, tool, speed_mm_s, margin=1.2):
        asked.append(speed_mm_s)
        return 60.0 * (speed_mm_s / 500.0) ** 2  # grows like a ramp's length, v T(v) / 2

    speed_of = {"rising": lambda run_in: 300.0 + 4.0 * run_in,
                "saturating": lambda run_in: min(300.0 + 4.0 * run_in, 520.0),
                "falling": lambda run_in: 500.0 - run_in}[law]

    def search_stand_in(robot, placement, program, tool="paint_gun", **options):
        return types.SimpleNamespace(found=True, speed_mm_s=speed_of(program.segment_lengths_mm()[1]))

    monkeypatch.setattr(pipeline, "ramp_runout_mm", ramp_stand_in)
    monkeypatch.setattr(pipeline, "fastest_speed", search_stand_in)
    job = pipeline.run_job(abb, ct.builtin_curve("curve1", points=3000), generations=1, primitives="movel",
                           segment_length_mm=5.0, extension_mm=20.0, orientation_turn=False)
    first, retries = job.forms[0], job.forms[1:]
    assert first.runout_mm is None and len(retries) == retries_expected
    # Each retry asks for run-outs for 10 % more than the fastest speed so far, the same form.
    speeds = [f.speed.speed_mm_s for f in job.forms]
    assert asked[:len(retries)] == pytest.approx([1.1 * max(speeds[:k + 1]) for k in range(len(retries))])
    assert [r.runout_mm for r in retries] == [round(60.0 * (v / 500.0) ** 2) for v in asked[:len(retries)]]
    assert all(r.segment_length_mm == first.segment_length_mm for r in retries)
    for k in range(1, len(retries)):
        # Retry k + 1 only after retry k went faster than every form before it, with run-outs more than
        # 10 % longer (to the mm they are rounded to).
        assert speeds[k] > max(speeds[:k])
        assert retries[k].runout_mm > 1.1 * retries[k - 1].runout_mm - 1
    if len(retries) < 3:
        # It stopped for a reason: the last retry went no faster, or the next run-outs grow too little.
        last = retries[-1]
        assert speeds[-1] <= max(speeds[:-1]) or 60.0 * (1.1 * max(speeds) / 500.0) ** 2 <= 1.1 * last.runout_mm + 1
    assert job.speed.speed_mm_s == max(speeds)
    assert job.form is max(job.forms, key=lambda f: f.speed.speed_mm_s)


def test_speed_search_meets_the_spec_it_is_given(abb, curve1_baseline):
    # A welding-like spec (0.2 mm) must give a lower speed than the product spec, a loose one (1 mm) a
    # higher one, and every passing trial meets the spec asked for, not the default.
    placement, program = curve1_baseline
    found = {}
    for mm in (0.2, 0.5, 1.0):
        r = pipeline.fastest_speed(abb, placement, program, adjust=False, tolerance_mm_s=10.0,
                                   spec=ct.TrackingSpec(max_position_error_mm=mm))
        assert r.found
        summary = r.best.tracking.summary
        assert summary.spec.max_position_error_mm == mm and summary.max_position_error_mm <= mm
        assert all(t.max_position_error_mm > mm or t.speed_cv > 0.05 for t in r.trials if not t.passed)
        found[mm] = r.speed_mm_s
    assert found[0.2] < found[0.5] < found[1.0]
    with pytest.raises(ValueError, match="max_position_error_mm"):
        pipeline.fastest_speed(abb, placement, program, adjust=False, spec=ct.TrackingSpec(max_position_error_mm=-1))
