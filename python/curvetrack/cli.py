"""Command-line interface: ``curvetrack <command>`` (or ``python -m curvetrack``)."""
from __future__ import annotations

import argparse
import sys

import numpy as np

from . import summary


def _cmd_demo(args: argparse.Namespace) -> int:
    """Built-in defaults: both robots' kinematics, then the main job on curve1 for the IRB 6640."""
    from .curves import builtin_curve
    from .pipeline import run_job
    from .report import write_job_outputs
    from .robots import load_robot

    robots = args.robots or ["abb_irb6640_180_255", "fanuc_m710ic_70"]
    for name in robots:
        print(summary.kinematics_summary(name, tool=args.tool))
        print()
    robot = load_robot(robots[0])
    print(f"curve1 on {robot.name}: placement, joint path, motion program, waypoint adjustment and speed")
    progress = None if args.quiet else _ProgressBar(args.generations)
    try:
        job = run_job(robot, builtin_curve("curve1"), args.tool, generations=args.generations, callback=progress)
    finally:
        if progress is not None:
            progress.close()
    print(job.summary())
    _print_written(write_job_outputs(job, robot, args.out, "curve1", curve="curve1", tool=args.tool))
    return 0


def _print_written(paths) -> None:
    for path in paths:
        print(f"  written: {path}")


def _cmd_run(args: argparse.Namespace) -> int:
    """The main job on a curve of the user's (a CSV file) or a built-in one, for one robot."""
    from pathlib import Path

    from .curves import builtin_curve, read_curve
    from .pipeline import run_job
    from .report import write_job_outputs
    from .robots import load_robot

    robot = load_robot(args.robot)
    builtin = args.curve in _builtin_names()
    curve = builtin_curve(args.curve) if builtin else read_curve(args.curve)
    lengths = _numbers(args.segment_lengths, "--segment-lengths", "mm values separated by commas") \
        if args.segment_lengths else None
    stem = args.name or (args.curve if builtin else Path(args.curve).stem)
    print(f"{args.curve} on {robot.name}: placement, joint path, motion program, waypoint adjustment and speed")
    progress = None if args.quiet else _ProgressBar(args.generations)
    options = {} if lengths is None else {"segment_length_mm": lengths}
    spec = _spec(args)
    part_pose = None
    if args.part_pose:
        part_pose = _part_pose(args.part_pose)
        print(f"  part pose given (x,y,z,w,p,r = {args.part_pose}): searching the tool roll and IK branch only")
    print(f"  spec: max position error {spec.max_position_error_mm:g} mm, max normal error "
          f"{np.degrees(spec.max_normal_error_rad):g} deg, speed cv {100 * spec.max_speed_cv:g} %")
    try:
        job = run_job(robot, curve, args.tool, seed=args.seed, generations=args.generations, threads=args.threads,
                      primitives=args.primitives, zone=args.zone, extension_mm=args.extension, spec=spec,
                      part_pose=part_pose, callback=progress, **options)
    finally:
        if progress is not None:
            progress.close()
    print(job.summary())
    _print_written(write_job_outputs(job, robot, args.out, stem, curve=args.curve, tool=args.tool))
    return 0 if job.speed.found else 1


def _numbers(text: str, flag: str, expected: str, count: int | None = None) -> list[float]:
    """Comma-separated numbers of a command-line option; ValueError naming the option otherwise."""
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise ValueError(f"{flag}: expected {expected}, not {text!r}") from None
    if count is not None and len(values) != count:
        raise ValueError(f"{flag}: expected {count} values {expected}, got {len(values)}")
    return values


def _part_pose(text: str):
    """4x4 part pose of a --part-pose value x,y,z (mm),w,p,r (deg)."""
    from .placement import part_pose_from_xyzwpr

    return part_pose_from_xyzwpr(_numbers(text, "--part-pose", "x,y,z (mm),w,p,r (deg)", count=6))


def _spec(args: argparse.Namespace):
    """The tracking spec of `run`'s options (the product spec where one is not given)."""
    from .metrics import TrackingSpec

    default = TrackingSpec()
    values = {"--max-error-mm": args.max_error_mm, "--max-normal-error-deg": args.max_normal_error_deg,
              "--max-speed-cv-percent": args.max_speed_cv_percent}
    for flag, value in values.items():
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"{flag} must be a positive number, not {value}")
    return TrackingSpec(
        max_position_error_mm=args.max_error_mm or default.max_position_error_mm,
        max_normal_error_rad=np.radians(args.max_normal_error_deg) if args.max_normal_error_deg else default.max_normal_error_rad,
        max_speed_cv=args.max_speed_cv_percent / 100.0 if args.max_speed_cv_percent else default.max_speed_cv)


class _ProgressBar:
    """One-line text progress bar on stderr for the placement search (generation, best speed)."""

    def __init__(self, total: int, width: int = 30):
        self.total, self.width = max(total, 1), width

    def __call__(self, generation: int, best_mm_s: float) -> None:
        done = min(generation / self.total, 1.0)
        bar = "#" * int(done * self.width)
        sys.stderr.write(f"\r  search [{bar:<{self.width}}] generation {generation}/{self.total}, "
                         f"best min speed limit {best_mm_s:8.1f} mm/s")
        sys.stderr.flush()

    def close(self) -> None:
        sys.stderr.write("\n")


def _cmd_place(args: argparse.Namespace) -> int:
    from .baseline import baseline_placement
    from .curves import builtin_curve, read_curve
    from .placement import optimize_placement
    from .robots import load_robot

    robot = load_robot(args.robot)
    curve = builtin_curve(args.curve) if args.curve in _builtin_names() else read_curve(args.curve)
    base = baseline_placement(robot, curve, args.tool)
    print(base.summary())
    progress = None if args.quiet else _ProgressBar(args.generations)
    try:
        result = optimize_placement(robot, curve, args.tool, seed=args.seed, maxiter=args.generations,
                                    threads=args.threads, callback=progress)
    finally:
        if progress is not None:
            progress.close()
    print(result.summary())
    print(f"  part pose (curve frame -> base, mm):\n{np.array2string(result.part_pose, precision=3)}")
    print(f"  optimized / baseline min speed limit: "
          f"{result.min_speed_limit_mm_s / base.min_speed_limit_mm_s:.2f}x "
          f"(search {result.wall_time_s:.1f} s, {result.evaluations} evaluations)")
    return 0


def _builtin_names() -> list[str]:
    from .curves import builtin_curve_names

    return builtin_curve_names()


def _cmd_export(args: argparse.Namespace) -> int:
    """A saved program (JSON) as a RAPID module or FANUC TP program, for the robot the program names."""
    from .exporters import export_program
    from .programs import load_program
    from .robots import load_robot

    program = load_program(args.program)
    robot = load_robot(program.robot)
    cog = _numbers(args.tool_cog_mm, "--tool-cog-mm", "x,y,z in mm") if args.tool_cog_mm else None
    path = export_program(program, robot, args.output, fmt=args.format, name=args.name,
                          tool_load_kg=args.tool_load_kg, tool_cog_mm=cog)
    print(f"{len(program)} primitives for {robot.name} written to {path}")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    """A program (JSON) run once on the controller emulator and measured against its curve: what a
    programmer's own program, or one of ours at another speed, achieves."""
    import json
    from pathlib import Path

    from .curves import builtin_curve, read_curve
    from .metrics import format_summary
    from .pipeline import check_program
    from .programs import load_program
    from .robots import load_robot

    program = load_program(args.program)
    robot = load_robot(program.robot)
    curve_name, pose = args.curve, None
    if args.report:
        path = Path(args.report)
        report = json.loads(path.read_text())
        if report.get("schema") != "curvetrack.job_report":
            raise ValueError(f"--report {path}: not a curvetrack job report (schema {report.get('schema')!r})")
        try:
            curve_name = curve_name or report["curve"]
            pose = np.asarray(report["placement"]["part_pose"], dtype=float)
        except (KeyError, TypeError):
            raise ValueError(f"--report {path}: no curve or placement part_pose in it") from None
        if pose.shape != (4, 4):
            raise ValueError(f"--report {path}: placement part_pose is not a 4x4 matrix")
    if args.part_pose:
        pose = _part_pose(args.part_pose)
    if not curve_name:
        raise ValueError("check: give the desired curve (--curve) or the job report that names it (--report)")
    curve = builtin_curve(curve_name) if curve_name in _builtin_names() else read_curve(curve_name)
    P, N = np.asarray(curve.positions), np.asarray(curve.normals)
    if pose is not None:  # curve frame -> robot base
        P, N = P @ pose[:3, :3].T + pose[:3, 3], N @ pose[:3, :3].T
    if args.speed is not None and not (np.isfinite(args.speed) and args.speed > 0):
        raise ValueError(f"--speed must be a positive number of mm/s, not {args.speed}")
    execution, tracking = check_program(robot, program, P, N, spec=_spec(args), speed_mm_s=args.speed,
                                        dynamics=not args.kinematic)
    where = "in the robot base" if pose is None else "placed by the part pose"
    print(f"{args.program}: {len(program) - 1} moves for {robot.name} on the curve {curve_name} ({where})"
          + (f", reprogrammed at {args.speed:g} mm/s" if args.speed is not None else "")
          + (", controller reference path (no servo model)" if args.kinematic else ""))
    print(f"  cycle time {execution.cycle_time_s:.3f} s, executed path {execution.path_length_mm:.1f} mm")
    for w in execution.warnings:
        if w.primitive == 0 and w.code == "zero_length":
            continue  # the run starts at the program's start joints: its MoveJ there has nothing to do
        print(f"  warning (primitive {w.primitive}, {w.code}): {w.message}")
    print(format_summary(tracking.summary))
    if args.log:
        smp = tracking.samples
        cols = np.column_stack([smp.t_s, np.asarray(execution.q), smp.tcp_mm, smp.speed_mm_s, smp.position_error_mm,
                                np.degrees(smp.normal_error_rad), smp.counted.astype(float)])
        header = "t_s,q1,q2,q3,q4,q5,q6,x_mm,y_mm,z_mm,speed_mm_s,position_error_mm,normal_error_deg,counted"
        np.savetxt(args.log, cols, delimiter=",", header=header, comments="", fmt="%.9g")
        print(f"  written: {args.log}")
    return 0 if tracking.summary.passed else 1


def _cmd_robots(args: argparse.Namespace) -> int:
    from .robots import available_robots

    for name in available_robots():
        print(name)
    return 0


def _add_spec_arguments(p: argparse.ArgumentParser) -> None:
    """The tracking spec's thresholds (`run` and `check`)."""
    p.add_argument("--max-error-mm", type=float, help="spec: max TCP position error, mm (default 0.5)")
    p.add_argument("--max-normal-error-deg", type=float, help="spec: max tool-z (normal) error, deg (default 3)")
    p.add_argument("--max-speed-cv-percent", type=float,
                   help="spec: max TCP speed standard deviation, %% of the mean (default 5)")


def _add_curve_job_arguments(p: argparse.ArgumentParser) -> None:
    """The options `run` and `place` share: what to place and the search budget."""
    p.add_argument("--robot", default="abb_irb6640_180_255", help="robot name or path")
    p.add_argument("--curve", default="curve1", help="built-in curve name or CSV file (x,y,z,nx,ny,nz in mm)")
    p.add_argument("--tool", default="paint_gun")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--generations", type=int, default=300, help="placement-search (differential-evolution) generations")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="curvetrack", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the main job on built-in defaults")
    demo.add_argument("--robot", dest="robots", action="append", help="robot name or path (repeatable)")
    demo.add_argument("--tool", default="paint_gun", help="tool name (default: paint_gun)")
    demo.add_argument("--generations", type=int, default=300, help="placement-search generations")
    demo.add_argument("--out", default="out", help="folder for the results (default: out)")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=_cmd_demo)
    run = sub.add_parser("run", help="the main job on a curve (CSV or built-in): programs and a report in --out")
    _add_curve_job_arguments(run)
    run.add_argument("--primitives", choices=["auto", "movel", "greedy_movel", "greedy"], default="auto",
                     help="program forms: auto (default) = equally spaced MoveL of each --segment-lengths and the "
                     "greedy MoveL fit; movel = the MoveL only; greedy_movel / greedy = that greedy fit only")
    run.add_argument("--segment-lengths", help="MoveL segment lengths to try, mm, comma-separated (default 5,10,20)")
    run.add_argument("--zone", help="zone name (default z10 / CNT50)")
    run.add_argument("--extension", type=float, default=100.0, help="run-in / run-out length, mm (default 100)")
    run.add_argument("--out", default="out", help="folder for the programs and the report (default: out)")
    run.add_argument("--name", help="file name stem (default: the curve's name)")
    run.add_argument("--part-pose", help="keep the part where the cell has it: x,y,z (mm),w,p,r (deg) of the curve "
                     "frame in the robot base, R = Rz(r) Ry(p) Rx(w); only the tool roll and IK branch are searched")
    _add_spec_arguments(run)
    run.set_defaults(func=_cmd_run)
    place = sub.add_parser("place", help="placement search: part pose, tool roll and IK branch")
    _add_curve_job_arguments(place)
    place.set_defaults(func=_cmd_place)
    export = sub.add_parser("export", help="write a program (JSON) as a RAPID module (.mod) or FANUC TP program (.ls)")
    export.add_argument("program", help="program JSON file (curvetrack.program schema)")
    export.add_argument("-o", "--output", required=True, help="output file: .mod (RAPID) or .ls (FANUC TP)")
    export.add_argument("--format", choices=["rapid", "fanuc_tp"], help="format (default: from the suffix)")
    export.add_argument("--name", help="module / program name (default: from the output file name)")
    export.add_argument("--tool-load-kg", type=float, help="RAPID: the tool's mass, kg (without it 1 kg is written and flagged)")
    export.add_argument("--tool-cog-mm", help="RAPID: the tool's centre of gravity x,y,z in the flange frame, mm")
    export.set_defaults(func=_cmd_export)
    check = sub.add_parser("check", help="run a program (JSON) once on the controller emulator and measure it "
                           "against its curve: pass/fail on the spec (exit 0 / 1)")
    check.add_argument("program", help="program JSON file (curvetrack.program schema), e.g. out/curve1_adjusted_program.json")
    check.add_argument("--curve", help="the desired curve: built-in name or CSV file (default: the one --report names)")
    check.add_argument("--report", help="a job report (curvetrack run): the curve and the part pose come from it")
    check.add_argument("--part-pose", help="x,y,z (mm),w,p,r (deg) placing the curve in the robot base "
                       "(default: the report's, else the curve is in the robot base already)")
    check.add_argument("--speed", type=float, help="reprogram every move at this TCP speed, mm/s")
    check.add_argument("--kinematic", action="store_true", help="the controller's reference path, no servo model")
    check.add_argument("--log", help="write the executed samples as CSV (t, joints, TCP, speed, errors)")
    _add_spec_arguments(check)
    check.set_defaults(func=_cmd_check)
    lst = sub.add_parser("robots", help="list the robots found by name")
    lst.set_defaults(func=_cmd_robots)
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True)
    try:
        return args.func(args)
    except (ValueError, RuntimeError, OSError) as e:  # OSError: missing or unreadable files
        print(f"curvetrack: error: {e}", file=sys.stderr)
        return 2
