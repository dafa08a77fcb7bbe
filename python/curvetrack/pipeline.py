"""The main job, stage by stage: curve -> placement -> joint path -> program -> execution -> adjustment
-> speed.

Each stage is one call of the C++ core; this module only chains them and keeps the results together:

* :func:`plan_curve`: baseline and optimized placement, the joint path, the motion program;
* :func:`fastest_speed`: the highest programmed speed whose execution on the controller emulator,
  after waypoint adjustment, meets the tracking spec (bisection on the speed);
* :func:`run_job`: both, for the optimized placement and for the industry-practice baseline (baseline
  placement, the same equally spaced MoveL, speed bisection without adjustment).

Program form.  Equally spaced MoveL (``primitives="movel"``) is the default because waypoint adjustment
needs waypoints close enough to shape the servo's deflection between them: on curve 1 (IRB 6640,
optimized placement, z10) 200 MoveL meet the spec at 500 mm/s after adjustment, the greedy MoveL/MoveC
fit within 0.02 mm (``primitives="greedy"``, 86 moves with its orientation rates bounded, see
:func:`make_program`) at 400 but not 500, and the same fit unbounded (30 arcs) stays above 2 mm of
error from 300 mm/s, slowed at its waypoints (bench/adjustment.py prints them all).  How dense depends
on the curve and the speed, so :func:`run_job` tries several segment lengths
(:data:`JOB_SEGMENT_LENGTHS_MM`) and the greedy MoveL-only fit on both sides and keeps each side's
fastest.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Callable, Optional, Sequence

import numpy as np

from . import adjustment, fitting
from ._core import Controller, Program, UnreachableError, abb_zone, fanuc_zone
from .baseline import baseline_placement
from .metrics import TrackingEvaluator, TrackingSpec
from .placement import OrientationTurnBudget, PlacementResult, fixed_pose_placement, optimize_placement, path_speed_limits


@dataclass
class Plan:
    """A curve planned for a robot: where it sits, how the arm follows it, and the motion program."""

    baseline: PlacementResult    #: industry-practice placement, for comparison
    placement: PlacementResult   #: optimized (or given) part pose, tool roll, IK branch and joint path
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


def orientation_turn_budget(robot, tool: str, segment_length_mm: float) -> OrientationTurnBudget:
    """The controller's orientation turn budget (its profile's blend.orientation_turn_rate_deg_s and
    _per_mm_deg_s) for a program of moves about `segment_length_mm` long, as the placement search takes
    it (:func:`curvetrack.placement.optimize_placement`).  The fitted programs widen their orientation
    zones to half a segment (ProgramOptions.smooth_orientation), so the window's half-width is the
    controller's clip of that, min(blend_start_factor x zone_segment_fraction x L, L / 2).  Inactive for
    a profile without the budget (the FANUC one)."""
    if not (segment_length_mm > 0 and math.isfinite(segment_length_mm)):
        raise ValueError(f"segment_length_mm must be a positive number, not {segment_length_mm}")
    p = Controller(robot, tool).profile
    L = float(segment_length_mm)
    w = min(p.blend_start_factor * p.zone_segment_fraction * L, 0.5 * L)
    return OrientationTurnBudget(p.orientation_turn_rate_deg_s, p.orientation_turn_rate_per_mm_deg_s, L, w)


def greedy_rate_deviation(robot, tool: str, speed_mm_s: float) -> float:
    """FitThresholds.max_orientation_rate_deviation_rad_mm for greedy programs meant to run at
    `speed_mm_s`: half the rotation-rate jump the controller's orientation turn budget passes at that
    speed without its window term, (orientation_turn_rate_deg_s / speed) / 2, so that consecutive
    primitives' slerp rates, each within it of the path's own rate, jump by no more than the junction
    absorbs at speed.  Infinite (no limit) for a profile without the budget (the FANUC one)."""
    if not (speed_mm_s > 0 and math.isfinite(speed_mm_s)):
        raise ValueError(f"speed_mm_s must be a positive number, not {speed_mm_s}")
    rate = Controller(robot, tool).profile.orientation_turn_rate_deg_s
    return math.radians(rate / speed_mm_s) / 2 if rate > 0 else math.inf


def make_program(robot, placement: PlacementResult, tool: str = "paint_gun", *, primitives: str = "movel",
                 segment_length_mm: float = 5.0, fit_tolerance_mm: float = 0.02, fit_normal_tolerance_deg: float = 3.0,
                 fit_rate_speed_mm_s: Optional[float] = None, zone: Optional[str] = None,
                 extension_mm: float = 100.0) -> tuple[fitting.FitResult, Program]:
    """Motion program of a resolved placement: ``primitives="movel"`` (equally spaced MoveL of about
    `segment_length_mm`), ``"greedy"`` (greedy MoveL/MoveC/MoveJ fit within the tolerances, mm / deg) or
    ``"greedy_movel"`` (the greedy fit with MoveL only); zone: the vendor's zone name (default z10 /
    CNT50); extended by `extension_mm` at both ends.

    The greedy fits also keep each primitive's orientation rate near the path's
    (:func:`greedy_rate_deviation` at `fit_rate_speed_mm_s`, default: the placement's minimum
    path-speed limit, the fastest the joints allow anyway).  Without it the fit within 0.02 mm puts
    rotation-rate jumps of up to 0.2 deg/mm at its waypoints (curve 1, 30 arcs), where the controller
    slows to 140 mm/s whatever the programmed speed (bench/adjustment.py)."""
    fitter = fitting.PathFitter(robot, tool, placement.positions, placement.normals, placement.joints)
    z = _zone(robot, zone) if zone else None
    if primitives == "movel":
        if not (segment_length_mm > 0 and math.isfinite(segment_length_mm)):
            raise ValueError(f"segment_length_mm must be a positive number, not {segment_length_mm}")
        n = max(1, round(float(placement.arc_length[-1]) / segment_length_mm))
        fit = fitting.fit_equal_spacing(fitter, n, zone=z, tool_name=tool)
    elif primitives in ("greedy", "greedy_movel"):
        v_rate = placement.min_speed_limit_mm_s if fit_rate_speed_mm_s is None else fit_rate_speed_mm_s
        thresholds = fitting.FitThresholds(fit_tolerance_mm, math.radians(fit_normal_tolerance_deg),
                                           greedy_rate_deviation(robot, tool, v_rate))
        only_movel = primitives == "greedy_movel"
        fit = fitting.fit_greedy(fitter, thresholds, movec=not only_movel, movej=not only_movel, zone=z, tool_name=tool)
    else:
        raise ValueError(f"primitives must be 'movel', 'greedy' or 'greedy_movel', not {primitives!r}")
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


def plan_curve(robot, curve, tool: str = "paint_gun", *, seed: int = 1, generations: int = 300,
               threads: int = 2, primitives: str = "movel", segment_length_mm: float = 5.0,
               fit_tolerance_mm: float = 0.02, fit_normal_tolerance_deg: float = 3.0, zone: Optional[str] = None,
               extension_mm: float = 100.0, part_pose=None, orientation_turn: bool = True,
               callback: Optional[Callable[[int, float], Optional[bool]]] = None) -> Plan:
    """Place `curve` (a curvetrack.Curve, curve frame) for `robot`, resolve the joint path and make the
    motion program (see :func:`make_program`).  With `part_pose` (4x4, curve frame -> base, mm) the part
    stays where it is and only the tool roll and IK branch are searched (:func:`fixed_pose_placement`).

    With `orientation_turn` and equally spaced MoveL, the searched path-speed limit includes the
    controller's orientation turn budget for moves of `segment_length_mm` (:func:`orientation_turn_budget`;
    the greedy forms' moves have no one length, so they get the joint limits only).  Curve 1 on the
    IRB 6640 in 5 mm moves: the roll chosen without it jumps in rotation rate enough to cap the
    junctions below the joint limits' minimum."""
    budget = (orientation_turn_budget(robot, tool, segment_length_mm)
              if orientation_turn and primitives == "movel" else None)
    budget = budget if budget is not None and budget.active else None
    baseline = baseline_placement(robot, curve, tool, orientation_turn=budget)
    # The run-outs the program gets are searched with the curve, so that the placement leaves room for them.
    if part_pose is not None:
        placement = fixed_pose_placement(robot, curve, part_pose, tool, threads=threads, runout_mm=extension_mm,
                                         orientation_turn=budget)
    else:
        placement = optimize_placement(robot, curve, tool, seed=seed, maxiter=generations, threads=threads,
                                       runout_mm=extension_mm, orientation_turn=budget, callback=callback)
    fit, program = make_program(robot, placement, tool, primitives=primitives, segment_length_mm=segment_length_mm,
                                fit_tolerance_mm=fit_tolerance_mm, fit_normal_tolerance_deg=fit_normal_tolerance_deg,
                                zone=zone, extension_mm=extension_mm)
    return Plan(baseline=baseline, placement=placement, fit=fit, program=program)


def fastest_speed(robot, placement: PlacementResult, program: Program, tool: str = "paint_gun", *,
                  adjust: bool = True, max_speed_mm_s: Optional[float] = None, tolerance_mm_s: float = 5.0,
                  options: Optional[adjustment.SpeedSearchOptions] = None,
                  spec: Optional[TrackingSpec] = None) -> adjustment.SpeedSearchResult:
    """Highest programmed speed (mm/s) at which `program` (for `placement`'s curve) meets the tracking spec
    on the controller emulator, with waypoint adjustment at every trial speed (``adjust``) or without (the
    industry-practice speed bisection).  The bracket tops out at 1.5x the placement's minimum path-speed
    limit under the joint limits unless `max_speed_mm_s` is given.  `spec`: the pass/fail thresholds
    (default: the product spec, 0.5 mm, 3 deg, speed cv 5 %); the adjustment aims at its position
    threshold."""
    o = options or adjustment.SpeedSearchOptions()
    o.adjust = adjust
    o.tolerance_mm_s = tolerance_mm_s
    top = placement.min_speed_limit_mm_s
    if placement.orientation_turn is not None:
        # The budget's dips are local: a program that dips at a few junctions can still meet the speed
        # uniformity spec above the capped minimum (curve 1 in 10 mm moves: capped at 321 mm/s, passes at
        # 482), so the bracket is set by the joint limits alone.
        i = placement.profile_indices
        top = max(top, path_speed_limits(robot, placement.joints[i], placement.arc_length[i]).min_speed_limit_mm_s)
    o.max_mm_s = max_speed_mm_s or max(2.0 * o.min_mm_s, 1.5 * top)
    evaluator = TrackingEvaluator(placement.positions, placement.normals, spec or TrackingSpec())
    adjuster = adjustment.WaypointAdjuster(Controller(robot, tool), evaluator)
    return adjustment.fastest_passing_speed(adjuster, program, o)


def check_program(robot, program: Program, positions_mm, normals, *, spec: Optional[TrackingSpec] = None,
                  speed_mm_s: Optional[float] = None, dynamics: bool = True):
    """Runs `program` once on the controller emulator and measures it against the desired curve
    (`positions_mm` / `normals`, N x 3, robot base frame).  `speed_mm_s` reprograms every move's TCP
    speed first; `dynamics=False` runs the controller's reference path without the servo model.
    Returns (execution, tracking report); the report's summary says whether `spec` holds."""
    if speed_mm_s is not None:
        program = adjustment.with_tcp_speed(program, float(speed_mm_s))
    evaluator = TrackingEvaluator(np.ascontiguousarray(positions_mm, dtype=float),
                                  np.ascontiguousarray(normals, dtype=float), spec or TrackingSpec())
    return adjustment.WaypointAdjuster(Controller(robot, program.tool), evaluator).measure(program, dynamics)


#: Segment lengths (mm) of the equally spaced MoveL forms :func:`run_job` tries.  The best density depends
#: on the curve and the speed: 5 mm suits curve 1 (about 490 mm/s on the IRB 6640), 20 mm the blade
#: (about 1700 mm/s), where 5 mm waypoints, one per control tick, leave an erratic 0.5-0.8 mm.
JOB_SEGMENT_LENGTHS_MM = (5.0, 10.0, 20.0)


@dataclass
class ProgramForm:
    """One program form the job tried, for the optimized placement (adjusted) and the baseline (not)."""

    primitives: str                               #: make_program's form: movel, greedy or greedy_movel
    segment_length_mm: Optional[float]           #: movel: segments of about this length; else None
    fit: fitting.FitResult                        #: optimized placement's primitives, before extension
    program: Program                              #: ... extended
    speed: adjustment.SpeedSearchResult
    baseline_program: Program
    baseline_speed: adjustment.SpeedSearchResult

    fit_tolerance_mm: float = 0.02               #: greedy forms: the fit's position threshold
    runout_mm: Optional[float] = None             #: run-in / run-out asked for, when not the job's extension_mm

    @property
    def label(self) -> str:
        if self.primitives == "movel":
            text = f"{self.segment_length_mm:g} mm MoveL"
        else:
            kind = "greedy MoveL" if self.primitives == "greedy_movel" else "greedy fit"
            text = f"{kind} {self.fit_tolerance_mm:g} mm"
        return text if self.runout_mm is None else f"{text}, {self.runout_mm:.0f} mm run-outs"


@dataclass
class JobResult:
    """The main job's outcome: the plan, our speed and the industry-practice baseline's, each with the
    program form that went fastest (see :func:`run_job`)."""

    plan: Plan                                    #: its fit / program: the form of our speed
    speed: adjustment.SpeedSearchResult           #: optimized placement, adjusted program
    baseline_program: Program                     #: baseline placement, the same kind of program
    baseline_speed: adjustment.SpeedSearchResult  #: ... speed bisection without adjustment
    forms: list = field(default_factory=list)     #: every ProgramForm tried
    form: Optional[ProgramForm] = None            #: the one of `speed`
    baseline_form: Optional[ProgramForm] = None   #: the one of `baseline_speed`

    @property
    def program(self) -> Program:
        """The adjusted program at the speed found (the one to send to the robot)."""
        return self.speed.best.program

    def summary(self) -> str:
        s, b = self.speed, self.baseline_speed
        lines = [self.plan.summary()]
        if len(self.forms) > 1:
            lines.append("  program forms, fastest speed meeting the spec (curvetrack / baseline): " + "; ".join(
                f"{f.label} {_speed_text(f.speed)} / {_speed_text(f.baseline_speed)}" for f in self.forms))
        bform = f"{self.baseline_form.label}, " if self.baseline_form is not None else ""
        lines.append(f"  baseline (baseline placement, {bform}{len(self.baseline_program.primitives) - 1} moves, speed "
                     "bisection): " + (f"{b.speed_mm_s:.1f} mm/s" if b.found else "no speed meets the spec"))
        if s.found:
            sm = s.best.tracking.summary
            gain = f", {s.speed_mm_s / b.speed_mm_s:.2f}x the baseline" if b.found and b.speed_mm_s > 0 else ""
            form = f", {self.form.label}" if self.form is not None else ""
            where = "given part pose" if self.plan.placement.method == "fixed" else "optimized placement"
            lines.append(f"  curvetrack ({where}{form}, adjusted waypoints): {s.speed_mm_s:.1f} mm/s{gain}")
            lines.append(f"    at that speed: max error {sm.max_position_error_mm:.3f} mm, normal "
                         f"{math.degrees(sm.max_normal_error_rad):.2f} deg, mean speed {sm.mean_speed_mm_s:.1f} mm/s, "
                         f"speed cv {100 * sm.speed_cv:.2f} %, after {len(s.best.history) - 1} adjustment iterations")
        else:
            lines.append("  curvetrack: no speed meets the spec")
        lines.append(f"  speed trials: {sum(len(f.speed.trials) for f in self.forms) or len(s.trials)} (adjusted), "
                     f"{sum(len(f.baseline_speed.trials) for f in self.forms) or len(b.trials)} (baseline)")
        return "\n".join(lines)


def _speed_text(result: adjustment.SpeedSearchResult) -> str:
    return f"{result.speed_mm_s:.1f} mm/s" if result.found else "none"


def _segment_lengths(segment_length_mm: float | Sequence[float]) -> list[float]:
    lengths = [float(segment_length_mm)] if isinstance(segment_length_mm, (int, float)) else [float(x) for x in segment_length_mm]
    if not lengths or not all(x > 0 and math.isfinite(x) for x in lengths):
        raise ValueError(f"segment_length_mm must be a positive number or a non-empty list of them, not {segment_length_mm!r}")
    return lengths


def ramp_runout_mm(robot, tool: str, speed_mm_s: float, margin: float = 1.2) -> float:
    """Run-in / run-out length (mm) the controller needs to reach `speed_mm_s` from rest and to stop from
    it, by its profile's ramp law (S-shaped: distance = v T / 2, ramps from rest rest_ramp_extra_s longer,
    braking brake_time_factor longer), times `margin`."""
    p = Controller(robot, tool).profile
    ramp_s = p.ramp_time_s + p.ramp_time_per_speed_s * speed_mm_s / 1000.0 + p.rest_ramp_extra_s
    return margin * speed_mm_s * ramp_s * max(1.0, p.brake_time_factor) / 2.0


def _job_forms(primitives: str, segment_length_mm) -> list[tuple[str, Optional[float]]]:
    if primitives == "auto":
        return [("movel", x) for x in _segment_lengths(segment_length_mm)] + [("greedy_movel", None)]
    if primitives == "movel":
        return [("movel", x) for x in _segment_lengths(segment_length_mm)]
    if primitives in ("greedy", "greedy_movel"):
        return [(primitives, None)]
    raise ValueError(f"primitives must be 'auto', 'movel', 'greedy' or 'greedy_movel', not {primitives!r}")


def run_job(robot, curve, tool: str = "paint_gun", *, seed: int = 1, generations: int = 300, threads: int = 2,
            primitives: str = "auto", segment_length_mm: float | Sequence[float] = JOB_SEGMENT_LENGTHS_MM,
            fit_tolerance_mm: float = 0.02, zone: Optional[str] = None, extension_mm: float = 100.0,
            tolerance_mm_s: float = 5.0, spec: Optional[TrackingSpec] = None, part_pose=None,
            orientation_turn: bool = True,
            callback: Optional[Callable[[int, float], Optional[bool]]] = None) -> JobResult:
    """The whole job on `curve`: plan, then the fastest speed meeting the spec for the optimized placement
    (adjusted) and for the baseline placement (not adjusted), with the same program forms.

    Forms (:func:`make_program`): ``primitives="auto"`` tries equally spaced MoveL of every length in
    `segment_length_mm` and the greedy MoveL-only fit at `fit_tolerance_mm` (on curve 1 / IRB 6640 it
    reaches 577 mm/s, the 5 mm MoveL 600); ``"movel"`` the MoveL lengths only; ``"greedy"`` /
    ``"greedy_movel"`` that one fit.  Both sides get every form (the industry practice picks its MoveL
    too, and the published baselines include greedy MoveL), and each side keeps its fastest (ties: the
    first).  `spec` sets the pass/fail thresholds of both sides (default: 0.5 mm, 3 deg, speed cv 5 %).
    `part_pose` (4x4, curve frame -> base, mm) keeps the part where the cell has it: then only the tool
    roll and the IK branch are chosen for our side (see :func:`plan_curve`).  `orientation_turn`: the
    placement search takes the controller's orientation turn budget for the first form's moves when that
    form is equally spaced MoveL (see :func:`plan_curve`)."""
    spec = spec or TrackingSpec()
    forms_to_try = _job_forms(primitives, segment_length_mm)
    first_kind, first_length = forms_to_try[0]
    plan = plan_curve(robot, curve, tool, seed=seed, generations=generations, threads=threads, primitives=first_kind,
                      segment_length_mm=first_length or 5.0, fit_tolerance_mm=fit_tolerance_mm, zone=zone,
                      extension_mm=extension_mm, part_pose=part_pose, orientation_turn=orientation_turn,
                      callback=callback)

    def try_form(kind: str, seg: Optional[float], runout: Optional[float], reuse_plan: bool = False) -> ProgramForm:
        make = dict(primitives=kind, segment_length_mm=seg or 5.0, fit_tolerance_mm=fit_tolerance_mm, zone=zone,
                    extension_mm=runout or extension_mm)
        fit, program = (plan.fit, plan.program) if reuse_plan else make_program(robot, plan.placement, tool, **make)
        _, baseline_program = make_program(robot, plan.baseline, tool, **make)
        return ProgramForm(
            primitives=kind, segment_length_mm=seg, fit=fit, program=program,
            speed=fastest_speed(robot, plan.placement, program, tool, adjust=True, tolerance_mm_s=tolerance_mm_s,
                                spec=spec),
            baseline_program=baseline_program,
            baseline_speed=fastest_speed(robot, plan.baseline, baseline_program, tool, adjust=False,
                                         tolerance_mm_s=tolerance_mm_s, spec=spec),
            fit_tolerance_mm=fit_tolerance_mm, runout_mm=runout)

    forms = [try_form(kind, seg, None, reuse_plan=k == 0) for k, (kind, seg) in enumerate(forms_to_try)]
    ours = max(forms, key=lambda f: f.speed.speed_mm_s)          # max() keeps the first of equals
    # Run-outs for the speed found: at about 1 m/s the controller needs more than 100 mm to get up to
    # speed and to stop, and the curve's ends then fall into the ramps (FANUC on the blade: 1170 mm/s with
    # 100 mm, 1280 with 240 mm).  The fastest form is tried again with run-outs long enough for 10 %
    # more speed, and kept if it goes faster; again from the speed that gives, while the run-outs grow
    # by more than 10 % (at most three times: the speed found is capped by the run-outs it was given).
    needed = 1.2 * extension_mm  # run-outs worth a try: 20 % over the job's, then 10 % over the last tried
    for _ in range(3):
        if not ours.speed.found:
            break
        runout = ramp_runout_mm(robot, tool, 1.1 * ours.speed.speed_mm_s)
        if runout <= needed:
            break
        forms.append(try_form(ours.primitives, ours.segment_length_mm, round(runout)))
        needed = 1.1 * runout
        best = max(forms, key=lambda f: f.speed.speed_mm_s)
        if best is ours:
            break
        ours = best
    theirs = max(forms, key=lambda f: f.baseline_speed.speed_mm_s)
    return JobResult(plan=replace(plan, fit=ours.fit, program=ours.program), speed=ours.speed,
                     baseline_program=theirs.baseline_program, baseline_speed=theirs.baseline_speed,
                     forms=forms, form=ours, baseline_form=theirs)
