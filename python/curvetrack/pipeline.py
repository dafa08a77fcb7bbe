"""The main job, stage by stage: curve -> placement -> joint path -> program -> execution -> adjustment
-> speed.

Each stage is one call of the C++ core; this module only chains them and keeps the results together:

* :func:`plan_curve`: baseline and optimized placement, the joint path, the motion program;
* :func:`fastest_speed`: the highest programmed speed whose execution on the controller emulator,
  after waypoint adjustment, meets the tracking spec (bisection on the speed);
* :func:`run_job`: both, for the optimized placement and for the industry-practice baseline (baseline
  placement, the same equally spaced MoveL, speed bisection without adjustment).

Program form.  Dense equally spaced MoveL (``primitives="movel"``, 5 mm segments by default) is the
default because waypoint adjustment needs waypoints close enough to shape the servo's deflection
between them: on curve 1 (IRB 6640, optimized placement, z10) 200 MoveL reach 481 mm/s within the spec
after adjustment, while the greedy MoveL/MoveC fit (30 arcs, ``primitives="greedy"``) stays above 1 mm
of error at 300 mm/s (bench/adjustment.py prints both).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Callable, Optional

from . import adjustment, fitting
from ._core import Controller, Program, UnreachableError, abb_zone, fanuc_zone
from .baseline import baseline_placement
from .metrics import TrackingEvaluator
from .placement import PlacementResult, optimize_placement


@dataclass
class Plan:
    """A curve planned for a robot: where it sits, how the arm follows it, and the motion program."""

    baseline: PlacementResult    #: industry-practice placement, for comparison
    placement: PlacementResult   #: optimized part pose, tool roll, IK branch and joint path
    fit: fitting.FitResult       #: the primitives (program + fit report), before extension
    program: Program             #: the program to run: fitted primitives extended at both ends

    def summary(self) -> str:
        gain = self.placement.min_speed_limit_mm_s / self.baseline.min_speed_limit_mm_s
        return "\n".join([
            f"  {self.baseline.summary()}",
            f"  {self.placement.summary()}",
            f"  placement gain over the baseline: {gain:.2f}x in the minimum path-speed limit",
            f"  fit: {fitting.format_report(self.fit.report)}",
            f"  program: {len(self.program.primitives)} primitives incl. the MoveJ to the start, "
            f"{self.program.path_length_mm():.1f} mm of path",
        ])


def _zone(robot, zone: str):
    return fanuc_zone(zone) if robot.vendor.upper() == "FANUC" else abb_zone(zone)


def make_program(robot, placement: PlacementResult, tool: str = "paint_gun", *, primitives: str = "movel",
                 segment_length_mm: float = 5.0, fit_tolerance_mm: float = 0.02, fit_normal_tolerance_deg: float = 3.0,
                 zone: Optional[str] = None, extension_mm: float = 100.0) -> tuple[fitting.FitResult, Program]:
    """Motion program of a resolved placement: ``primitives="movel"`` (equally spaced MoveL of about
    `segment_length_mm`) or ``"greedy"`` (greedy MoveL/MoveC/MoveJ fit within the tolerances, mm / deg);
    zone: the vendor's zone name (default z10 / CNT50); extended by `extension_mm` at both ends."""
    fitter = fitting.PathFitter(robot, tool, placement.positions, placement.normals, placement.joints)
    z = _zone(robot, zone) if zone else None
    if primitives == "movel":
        if not (segment_length_mm > 0 and math.isfinite(segment_length_mm)):
            raise ValueError(f"segment_length_mm must be a positive number, not {segment_length_mm}")
        n = max(1, round(float(placement.arc_length[-1]) / segment_length_mm))
        fit = fitting.fit_equal_spacing(fitter, n, zone=z, tool_name=tool)
    elif primitives == "greedy":
        thresholds = fitting.FitThresholds(fit_tolerance_mm, math.radians(fit_normal_tolerance_deg))
        fit = fitting.fit_greedy(fitter, thresholds, zone=z, tool_name=tool)
    else:
        raise ValueError(f"primitives must be 'movel' or 'greedy', not {primitives!r}")
    return fit, extend_within_reach(fit.program, robot, tool, extension_mm)


def extend_within_reach(program: Program, robot, tool: str, extension_mm: float) -> Program:
    """`program` extended by `extension_mm` at both ends (so that the robot is at speed over the whole
    curve), or by the longest of 1/2, 1/4 or none of it whose extensions are reachable and add no
    near-singular passage: the placement is chosen for the curve, so the straight run-out beyond its
    ends can leave the workspace or cross a wrist singularity (the FANUC arm on curve 1, the blade)."""
    ctl = Controller(robot, tool)

    def singular_moves(p: Program) -> set[int]:
        return {w.primitive for w in ctl.run(p, dynamics=False).warnings if w.code == "near_singular"}

    plain = singular_moves(program)
    last = len(program.primitives) - 1
    problems = []
    for ext in (extension_mm, 0.5 * extension_mm, 0.25 * extension_mm):
        try:
            extended = fitting.extend_program(program, robot, tool, ext, ext)
        except UnreachableError as e:
            problems.append(f"{ext:.0f} mm: {e}")
            continue
        added = singular_moves(extended) - plain
        if not added & {1, last}:
            return extended
        problems.append(f"{ext:.0f} mm: the run-out passes near a singularity")
    warnings.warn("the program is not extended: " + "; ".join(problems), RuntimeWarning, stacklevel=2)
    return program


def plan_curve(robot, curve, tool: str = "paint_gun", *, seed: int = 1, generations: int = 150,
               threads: int = 2, primitives: str = "movel", segment_length_mm: float = 5.0,
               fit_tolerance_mm: float = 0.02, fit_normal_tolerance_deg: float = 3.0, zone: Optional[str] = None,
               extension_mm: float = 100.0,
               callback: Optional[Callable[[int, float], Optional[bool]]] = None) -> Plan:
    """Place `curve` (a curvetrack.Curve, curve frame) for `robot`, resolve the joint path and make the
    motion program (see :func:`make_program`)."""
    baseline = baseline_placement(robot, curve, tool)
    placement = optimize_placement(robot, curve, tool, seed=seed, maxiter=generations, threads=threads,
                                   callback=callback)
    fit, program = make_program(robot, placement, tool, primitives=primitives, segment_length_mm=segment_length_mm,
                                fit_tolerance_mm=fit_tolerance_mm, fit_normal_tolerance_deg=fit_normal_tolerance_deg,
                                zone=zone, extension_mm=extension_mm)
    return Plan(baseline=baseline, placement=placement, fit=fit, program=program)


def fastest_speed(robot, placement: PlacementResult, program: Program, tool: str = "paint_gun", *,
                  adjust: bool = True, max_speed_mm_s: Optional[float] = None, tolerance_mm_s: float = 5.0,
                  options: Optional[adjustment.SpeedSearchOptions] = None) -> adjustment.SpeedSearchResult:
    """Highest programmed speed (mm/s) at which `program` (for `placement`'s curve) meets the tracking spec
    on the controller emulator, with waypoint adjustment at every trial speed (``adjust``) or without (the
    industry-practice speed bisection).  The bracket tops out at 1.5x the placement's minimum path-speed
    limit unless `max_speed_mm_s` is given."""
    o = options or adjustment.SpeedSearchOptions()
    o.adjust = adjust
    o.tolerance_mm_s = tolerance_mm_s
    o.max_mm_s = max_speed_mm_s or max(2.0 * o.min_mm_s, 1.5 * placement.min_speed_limit_mm_s)
    adjuster = adjustment.WaypointAdjuster(Controller(robot, tool), TrackingEvaluator(placement.positions, placement.normals))
    return adjustment.fastest_passing_speed(adjuster, program, o)


@dataclass
class JobResult:
    """The main job's outcome: the plan, our speed and the industry-practice baseline's."""

    plan: Plan
    speed: adjustment.SpeedSearchResult           #: optimized placement, adjusted program
    baseline_program: Program                     #: baseline placement, the same kind of program
    baseline_speed: adjustment.SpeedSearchResult  #: ... speed bisection without adjustment

    @property
    def program(self) -> Program:
        """The adjusted program at the speed found (the one to send to the robot)."""
        return self.speed.best.program

    def summary(self) -> str:
        s, b = self.speed, self.baseline_speed
        lines = [self.plan.summary()]
        lines.append(f"  baseline (baseline placement, {len(self.baseline_program.primitives) - 1} moves, speed bisection): "
                     + (f"{b.speed_mm_s:.1f} mm/s" if b.found else "no speed meets the spec"))
        if s.found:
            sm = s.best.tracking.summary
            gain = f", {s.speed_mm_s / b.speed_mm_s:.2f}x the baseline" if b.found and b.speed_mm_s > 0 else ""
            lines.append(f"  curvetrack (optimized placement, adjusted waypoints): {s.speed_mm_s:.1f} mm/s{gain}")
            lines.append(f"    at that speed: max error {sm.max_position_error_mm:.3f} mm, normal "
                         f"{math.degrees(sm.max_normal_error_rad):.2f} deg, mean speed {sm.mean_speed_mm_s:.1f} mm/s, "
                         f"speed cv {100 * sm.speed_cv:.2f} %, after {len(s.best.history) - 1} adjustment iterations")
        else:
            lines.append("  curvetrack: no speed meets the spec")
        lines.append(f"  speed trials: {len(s.trials)} (adjusted), {len(b.trials)} (baseline)")
        return "\n".join(lines)


def run_job(robot, curve, tool: str = "paint_gun", *, seed: int = 1, generations: int = 150, threads: int = 2,
            primitives: str = "movel", segment_length_mm: float = 5.0, zone: Optional[str] = None,
            extension_mm: float = 100.0, tolerance_mm_s: float = 5.0,
            callback: Optional[Callable[[int, float], Optional[bool]]] = None) -> JobResult:
    """The whole job on `curve`: plan, then the fastest speed meeting the spec for the optimized placement
    (adjusted) and for the baseline placement (not adjusted), with the same kind of program."""
    plan = plan_curve(robot, curve, tool, seed=seed, generations=generations, threads=threads, primitives=primitives,
                      segment_length_mm=segment_length_mm, zone=zone, extension_mm=extension_mm, callback=callback)
    speed = fastest_speed(robot, plan.placement, plan.program, tool, adjust=True, tolerance_mm_s=tolerance_mm_s)
    _, baseline_program = make_program(robot, plan.baseline, tool, primitives=primitives,
                                       segment_length_mm=segment_length_mm, zone=zone, extension_mm=extension_mm)
    baseline_speed = fastest_speed(robot, plan.baseline, baseline_program, tool, adjust=False,
                                   tolerance_mm_s=tolerance_mm_s)
    return JobResult(plan=plan, speed=speed, baseline_program=baseline_program, baseline_speed=baseline_speed)
