"""Redundancy-resolution benchmark: tool-roll stepping throughput, the whole placement search on 2
cores, and the minimum path-speed limit and v* reached, optimized vs baseline, on curve 1 and the
published blade (densified to 50,000 points), for both robots.

Run: .venv/bin/python bench/redundancy.py [--quick] [--robots abb_irb6640_180_255,...] [--curves curve1,blade]
Targets: stepping >= 200,000 points/s on one core (curve 1); search <= 30 s for curve 1 on the IRB 6640.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path


import curvetrack as ct
from curvetrack import baseline, placement

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def load_curve(name: str, points: int = 50_000):
    if name == "curve1":
        return ct.builtin_curve("curve1", points=points)
    path = SHARED / "curves" / "curve2_blade_500.csv"
    if not path.exists():
        raise SystemExit(f"{path} not found (the blade needs the shared curves)")
    return ct.read_curve(str(path)).resampled_count(points)


def stepping_throughput(robot, curve, base: placement.PlacementResult, repeats: int = 5) -> tuple[float, float]:
    """Points/s of the tool-roll stepping (one core) on the full curve and on its 500-point subsample."""
    solver = placement.ToolRollSolver(robot, "paint_gun")
    P, N = base.positions, base.normals
    q0 = base.joints[0]
    t0 = time.perf_counter()
    for _ in range(repeats):
        res = solver.solve(P, N, q0)
    dense = repeats * len(P) / (time.perf_counter() - t0)
    assert res.success, res.message
    idx = placement.subsample_indices(len(P), 500)
    t0 = time.perf_counter()
    for _ in range(200):
        solver.solve(P[idx], N[idx], q0)
    sub = 200 * len(idx) / (time.perf_counter() - t0)
    return dense, sub


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="abb_irb6640_180_255,fanuc_m710ic_70")
    ap.add_argument("--curves", default="curve1,blade")
    ap.add_argument("--quick", action="store_true", help="small DE budget (smoke run)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    budget = dict(maxiter=30, popsize=8) if args.quick else {}
    print(f"cores available: {os.cpu_count()}, threads used: {args.threads}, seed {args.seed}"
          + (" (quick budget)" if args.quick else ""))
    rows = []
    for cname in args.curves.split(","):
        curve = load_curve(cname)
        for rname in args.robots.split(","):
            robot = ct.load_robot(rname)
            base = baseline.baseline_placement(robot, curve)
            dense, sub = stepping_throughput(robot, curve, base)
            print(f"\n{cname} ({len(curve)} points, {curve.length:.1f} mm) on {rname}")
            print(f"  tool-roll stepping: {dense:,.0f} points/s on the dense curve, {sub:,.0f} points/s on 500 points "
                  f"(one core); max error {base.tool_roll.max_position_error_mm:.1e} mm, "
                  f"{base.tool_roll.max_normal_error_rad:.1e} rad")
            t0 = time.perf_counter()
            last = [0]

            def progress(gen, best):
                if gen - last[0] >= 25:
                    last[0] = gen
                    print(f"    generation {gen}: best min speed limit {best:.1f} mm/s", flush=True)

            opt = placement.optimize_placement(robot, curve, seed=args.seed, threads=args.threads, callback=progress,
                                               **budget)
            wall = time.perf_counter() - t0
            ok = (opt.tool_roll.max_position_error_mm <= 1e-3 and opt.tool_roll.max_normal_error_rad <= 1e-4)
            ratio = opt.min_speed_limit_mm_s / base.min_speed_limit_mm_s
            print(f"  placement search: {wall:.1f} s wall on {args.threads} threads ({opt.evaluations} evaluations, "
                  f"{len(opt.history)} generations; includes the full-curve resolution)")
            print(f"  baseline : min speed limit {base.min_speed_limit_mm_s:7.2f} mm/s, v* {base.uniform_speed_mm_s:7.1f} mm/s"
                  f"  (roll {base.roll:+.3f}, {base.branch.label})")
            print(f"  optimized: min speed limit {opt.min_speed_limit_mm_s:7.2f} mm/s, v* {opt.uniform_speed_mm_s:7.1f} mm/s"
                  f"  (roll {opt.roll:+.3f}, {opt.branch.label}); ratio {ratio:.3f}x; tracking within 1e-3 mm / 1e-4 rad: {ok}")
            rows.append((cname, rname, wall, base.min_speed_limit_mm_s, opt.min_speed_limit_mm_s, ratio,
                         base.uniform_speed_mm_s, opt.uniform_speed_mm_s, dense))
    print("\nsummary: curve, robot, search s, baseline / optimized min speed limit (mm/s), ratio, baseline / optimized v*, stepping pts/s")
    for r in rows:
        print(f"  {r[0]:7s} {r[1]:20s} {r[2]:6.1f} s  {r[3]:7.1f} / {r[4]:7.1f}  {r[5]:5.3f}x  {r[6]:7.1f} / {r[7]:7.1f}  {r[8]:,.0f}")


if __name__ == "__main__":
    main()
