#!/usr/bin/env python3
"""Waypoint adjustment and the speed search on the controller emulator (servo model on).

1. Program forms at fixed speeds (curve 1, IRB 6640, optimized placement, z10): the greedy MoveL/MoveC
   fit (0.02 mm), the greedy MoveL-only fit (0.02 mm), each also with its slerp rates bounded as
   pipeline.make_program bounds them (FitThresholds.max_orientation_rate_deviation_rad_mm), 100 and 200
   equally spaced MoveL; for each the
   executed max / mean position error before and after adjustment, the speed uniformity, whether the
   spec holds (0.5 mm, 3 deg, speed cv 5 %), iterations, emulator runs and wall time.
2. Low speed (issue 6's check): greedy programs of curve 1 (0.02 / 0.1 mm) at v50 / z1, extended 20 mm,
   baseline and optimized placement: the fit's max error, the executed one (servo model) and the
   executed one after waypoint adjustment.
3. The main job (curvetrack.pipeline.run_job) per curve and robot: the industry-practice baseline
   (baseline placement, equally spaced MoveL, speed bisection, no adjustment) against ours (optimized
   placement, the same program forms, adjusted at every trial speed), each with its fastest of 5, 10 and
   20 mm MoveL and the greedy MoveL fit (0.02 mm): the fastest programmed speed meeting the spec and the
   ratio (the published method reports about 3x on curve 1).

    PYTHONPATH=build/<name>-stage .venv/bin/python bench/adjustment.py [--generations 300] [--quick]
"""
from __future__ import annotations

import argparse
import math
import time

import curvetrack as ct
from curvetrack import _core, adjustment as A, fitting, pipeline


def program_forms(robot, generations: int) -> None:
    placement = ct.optimize_placement(robot, ct.builtin_curve("curve1"), "paint_gun", seed=1, maxiter=generations, threads=2)
    F = fitting.PathFitter(robot, "paint_gun", placement.positions, placement.normals, placement.joints)
    adj = A.WaypointAdjuster(_core.Controller(robot, "paint_gun"), ct.TrackingEvaluator(placement.positions, placement.normals))
    z10 = ct.abb_zone("z10")
    # The rate-bounded greedy fits as make_program makes them: slerp rates within half the turn budget's
    # jump at the placement's speed limit of the path's own rate.
    rate = fitting.FitThresholds(0.02, math.radians(3.0),
                                 pipeline.greedy_rate_deviation(robot, "paint_gun", placement.min_speed_limit_mm_s))
    forms = [
        ("greedy MoveL/MoveC 0.02 mm", lambda: fitting.fit_greedy(F, fitting.FitThresholds(0.02), zone=z10, tool_name="paint_gun")),
        ("  rate-bounded", lambda: fitting.fit_greedy(F, rate, zone=z10, tool_name="paint_gun")),
        ("greedy MoveL 0.02 mm", lambda: fitting.fit_greedy(F, fitting.FitThresholds(0.02), movec=False, movej=False, zone=z10,
                                                          tool_name="paint_gun")),
        ("  rate-bounded", lambda: fitting.fit_greedy(F, rate, movec=False, movej=False, zone=z10, tool_name="paint_gun")),
        ("100 MoveL", lambda: fitting.fit_equal_spacing(F, 100, zone=z10, tool_name="paint_gun")),
        ("200 MoveL", lambda: fitting.fit_equal_spacing(F, 200, zone=z10, tool_name="paint_gun")),
    ]
    print(f"1. curve 1 on {robot.name}, optimized placement (min path-speed limit {placement.min_speed_limit_mm_s:.1f} mm/s), z10")
    print(f"   {'program':<27} {'moves':>5} {'speed':>6}  {'max err mm':>16}  {'mean err mm':>15}  {'cv %':>5}  pass  "
          f"{'iter':>4}  {'runs':>5}  {'wall s':>6}")
    for label, make in forms:
        base = fitting.extend_program(make().program, robot, "paint_gun", 100.0, 100.0)
        for v in (300.0, 400.0, 500.0):
            prog = A.with_tcp_speed(base, v)
            t0 = time.perf_counter()
            r = adj.run(prog, A.AdjustmentOptions())
            wall = time.perf_counter() - t0
            h0, s = r.history[0], r.tracking.summary
            print(f"   {label:<27} {len(prog.primitives) - 1:5d} {v:6.0f}  {h0.max_position_error_mm:6.3f} -> {s.max_position_error_mm:6.3f}  "
                  f"{h0.mean_position_error_mm:5.3f} -> {s.mean_position_error_mm:5.3f}  {100 * s.speed_cv:5.2f}  "
                  f"{'yes' if s.passed else 'no':>4}  {len(r.history) - 1:4d}  {sum(x.executions for x in r.history):5d}  {wall:6.2f}",
                  flush=True)


def low_speed(robot, generations: int) -> None:
    curve = ct.builtin_curve("curve1")
    print("2. greedy programs of curve 1 at v50 / z1: max position error, fit -> executed -> adjusted (mm)")
    for label, pl in [("baseline", ct.baseline_placement(robot, curve, "paint_gun")),
                      ("optimized", ct.optimize_placement(robot, curve, "paint_gun", seed=1, maxiter=generations, threads=2))]:
        F = fitting.PathFitter(robot, "paint_gun", pl.positions, pl.normals, pl.joints)
        adj = A.WaypointAdjuster(_core.Controller(robot, "paint_gun"), ct.TrackingEvaluator(pl.positions, pl.normals))
        for thr in (0.02, 0.1):
            fit = fitting.fit_greedy(F, fitting.FitThresholds(thr), speed=ct.abb_speed("v50"), zone=ct.abb_zone("z1"),
                                     tool_name="paint_gun")
            r = adj.run(fitting.extend_program(fit.program, robot, "paint_gun", 20.0, 20.0), A.AdjustmentOptions())
            print(f"   {label:<9} threshold {thr:4.2f}: {fit.report.max_position_error_mm:.4f} -> "
                  f"{r.history[0].max_position_error_mm:.4f} -> {r.tracking.summary.max_position_error_mm:.4f} "
                  f"({len(r.history) - 1} iterations)", flush=True)


def main_job(robot_name: str, curve_name: str, generations: int) -> None:
    robot = ct.load_robot(robot_name)
    t0 = time.perf_counter()
    job = pipeline.run_job(robot, ct.builtin_curve(curve_name), "paint_gun", generations=generations)
    wall = time.perf_counter() - t0
    b, s = job.baseline_speed, job.speed
    ratio = s.speed_mm_s / b.speed_mm_s if b.found and s.found and b.speed_mm_s > 0 else float("nan")
    sm = s.best.tracking.summary
    trials = sum(len(f.speed.trials) + len(f.baseline_speed.trials) for f in job.forms)
    print(f"   {curve_name:<7} {robot_name:<20} baseline {b.speed_mm_s:7.1f} mm/s ({job.baseline_form.label})   curvetrack "
          f"{s.speed_mm_s:7.1f} mm/s ({job.form.label})   {ratio:5.2f}x   (max err {sm.max_position_error_mm:.3f} mm, normal "
          f"{math.degrees(sm.max_normal_error_rad):.2f} deg, cv {100 * sm.speed_cv:.2f} %; {trials} trials, {wall:.1f} s wall)",
          flush=True)
    print("      forms (curvetrack / baseline): " + "; ".join(
        f"{f.label} {speed_text(f.speed)} / {speed_text(f.baseline_speed)}" for f in job.forms), flush=True)


def speed_text(result) -> str:
    return f"{result.speed_mm_s:.1f}" if result.found else "none"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=300, help="placement-search generations")
    ap.add_argument("--quick", action="store_true", help="part 2 on curve 1 / IRB 6640 only")
    args = ap.parse_args()
    program_forms(ct.load_robot("abb_irb6640_180_255"), args.generations)
    low_speed(ct.load_robot("abb_irb6640_180_255"), args.generations)
    print("3. main job: fastest programmed speed meeting the spec (0.5 mm, 3 deg, speed cv 5 %)")
    cases = [("curve1", "abb_irb6640_180_255")]
    if not args.quick:
        cases += [("curve1", "fanuc_m710ic_70"), ("blade", "abb_irb6640_180_255"), ("blade", "fanuc_m710ic_70")]
    for curve, robot in cases:
        try:
            main_job(robot, curve, args.generations)
        except ct.Error as e:  # a case the pipeline cannot run is reported, the others still run
            print(f"   {curve:<7} {robot:<20} failed: {e}")


if __name__ == "__main__":
    main()
