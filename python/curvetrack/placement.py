"""Placement and configuration search: where to put the curve in the cell, with which initial tool
roll and IK branch, so that the robot can traverse it fastest.

The objective is the minimum path-speed limit (mm/s) of the resolved joint path (tool-roll
resolution + time-optimal path-parameterisation limits, both in C++).  Search: differential
evolution (scipy, one C++ call per generation evaluating the whole population on threads with the
GIL released), then a local refinement with NLopt (BOBYQA by default, in C++), then the tool-roll
resolution on the full curve.  Deterministic for a given seed (unless a time limit cuts it short).

Decision vector: [rx, ry, rz] rotation vector of the curve frame (rad), [tx, ty, tz] position of the
curve's centroid in the base frame (mm), theta = initial tool roll (rad); plus the IK branch.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np
from scipy.optimize import differential_evolution, minimize_scalar
from scipy.spatial.transform import Rotation

from . import _core
from ._core import redundancy as _r

ToolRollSolver = _r.ToolRollSolver
ToolRollOptions = _r.ToolRollOptions
ToolRollResult = _r.ToolRollResult
PlacementProblem = _r.PlacementProblem
PlacementOptions = _r.PlacementOptions
SpeedLimitProfile = _r.SpeedLimitProfile
SearchBox = _r.SearchBox
OrientationTurnBudget = _r.OrientationTurnBudget
path_speed_limits = _r.path_speed_limits
path_derivatives = _r.path_derivatives
solve_box_qp = _r.solve_box_qp
tool_pose_at = _r.tool_pose_at


@dataclass
class PlacementResult:
    """A resolved placement, ready for the next stage (primitive fitting)."""

    method: str                      #: "optimized", "baseline" or "fixed" (a given part pose)
    part_pose: np.ndarray            #: 4x4, curve frame -> robot base (mm)
    roll: float                      #: initial tool roll theta (rad) at the first point
    branch: _core.IkBranch           #: IK branch of the initial joints
    decision: np.ndarray             #: [rx, ry, rz, tx, ty, tz, theta, roll bias knots (rad/mm)...]
    positions: np.ndarray            #: N x 3 placed curve (base frame, mm)
    normals: np.ndarray              #: N x 3 placed normals
    joints: np.ndarray               #: N x 6 joint path of the full curve (rad)
    arc_length: np.ndarray           #: N, TCP arc length (mm)
    speed_limit_mm_s: np.ndarray     #: N, per-point path-speed limit (interpolated from the stations)
    profile_indices: np.ndarray      #: curve indices at which the speed profile was computed
    profile: SpeedLimitProfile       #: the speed-limit profile at those stations
    min_speed_limit_mm_s: float      #: min of the profile (the optimized quantity)
    uniform_speed_mm_s: float        #: v*, the exact bound for traversal at one uniform speed
    tool_roll: ToolRollResult        #: full-curve tracking report (errors per point)
    search_min_speed_mm_s: float = float("nan")  #: objective on the downsampled search curve (run-outs included)
    runout_mm: float = 0.0           #: straight run-in / run-out searched with the curve (not in the arrays)
    #: roll bias knots (rad per mm of arc, evenly spaced over the searched curve, run-outs included;
    #: empty = the minimum-norm roll): see ToolRollOptions.roll_bias_rad_per_mm
    roll_bias_rad_per_mm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: the controller's orientation turn budget that caps the profile (None: joint limits only)
    orientation_turn: Optional[OrientationTurnBudget] = None
    evaluations: int = 0
    wall_time_s: float = 0.0
    history: list = field(default_factory=list)  #: (generation, best min speed limit)

    def summary(self) -> str:
        bias = (f", roll bias [{', '.join(f'{b:.2e}' for b in self.roll_bias_rad_per_mm)}] rad/mm"
                if len(self.roll_bias_rad_per_mm) else "")
        return (f"{self.method}: min speed limit {self.min_speed_limit_mm_s:.1f} mm/s, v* "
                f"{self.uniform_speed_mm_s:.1f} mm/s, roll {self.roll:.3f} rad{bias}, branch {self.branch.label}, "
                f"max error {self.tool_roll.max_position_error_mm:.2e} mm / {self.tool_roll.max_normal_error_rad:.2e} rad")


def curve_arrays(curve) -> tuple[np.ndarray, np.ndarray]:
    """(positions, normals) of a curvetrack.Curve or of a (positions, normals) pair."""
    if hasattr(curve, "positions") and hasattr(curve, "normals"):
        P, N = np.asarray(curve.positions, dtype=float), np.asarray(curve.normals, dtype=float)
    else:
        try:
            P, N = curve
        except (TypeError, ValueError):
            raise _core.InvalidInputError("curve must be a curvetrack.Curve or a (positions, normals) pair") from None
        P, N = np.asarray(P, dtype=float), np.asarray(N, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or N.shape != P.shape:
        raise _core.InvalidInputError(f"curve: positions and normals must both be N x 3, got {P.shape} and {N.shape}")
    if len(P) < 3:
        raise _core.InvalidInputError("curve: at least 3 points are needed")
    return np.ascontiguousarray(P), np.ascontiguousarray(N)


def curve_with_runouts(P: np.ndarray, N: np.ndarray, runout_mm: float,
                       chord_mm: float = 2.5) -> tuple[np.ndarray, np.ndarray, int]:
    """The curve prolonged at both ends by `runout_mm` along its end tangents, the normals turning on at
    the rate they turn at the ends (what the program's run-outs do: a MoveL prolonged with its
    orientation extrapolated), at the curve's mean point spacing.  Returns (positions, normals, index of
    the curve's first point).  Tangent and rate come from the chord over the last `chord_mm`."""
    if not (runout_mm > 0 and np.isfinite(runout_mm)):
        raise _core.InvalidInputError(f"runout_mm must be a positive number, not {runout_mm}")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    step = s[-1] / max(len(P) - 1, 1)
    k = max(1, int(np.ceil(runout_mm / step)))
    ds = np.arange(1, k + 1) * (runout_mm / k)

    def prolong(Pc, Nc, sc):
        j = int(np.searchsorted(sc, sc[-1] - chord_mm))
        j = min(j, len(Pc) - 2)
        chord = Pc[-1] - Pc[j]
        length = float(np.linalg.norm(chord))
        if length <= 0:
            raise _core.InvalidInputError("runout: the curve end is degenerate (zero-length end chord)")
        t = chord / length
        axis = np.cross(Nc[j], Nc[-1])
        sin = float(np.linalg.norm(axis))
        angle = np.arctan2(sin, float(np.dot(Nc[j], Nc[-1])))
        u = axis / sin if sin > 1e-12 else np.zeros(3)
        phi = ds * angle / length  # rad at each run-out point
        n = Nc[-1]
        # Rodrigues, vectorised over the run-out points.
        Nr = (np.outer(np.cos(phi), n) + np.outer(np.sin(phi), np.cross(u, n))
              + np.outer(1 - np.cos(phi), u * np.dot(u, n)))
        return Pc[-1] + np.outer(ds, t), Nr

    Pe, Ne = prolong(P, N, s)
    Ps, Ns = prolong(P[::-1], N[::-1], s[-1] - s[::-1])
    return np.vstack([Ps[::-1], P, Pe]), np.vstack([Ns[::-1], N, Ne]), k


def restrict_to_curve(result: "PlacementResult", robot, first: int, count: int,
                      profile_points: Optional[int] = None) -> "PlacementResult":
    """`result` (resolved on the curve with its run-outs) cut to the curve's own points, with the
    speed-limit profile recomputed over the curve alone."""
    sl = slice(first, first + count)
    joints = result.joints[sl]
    s = result.arc_length[sl] - result.arc_length[first]
    stations = subsample_indices(count, int(profile_points or len(result.profile_indices)))
    prof = speed_limit_profile(robot, joints[stations], s[stations], result.orientation_turn)
    return PlacementResult(
        method=result.method, part_pose=result.part_pose, roll=result.roll, branch=result.branch,
        decision=result.decision, positions=result.positions[sl], normals=result.normals[sl], joints=joints,
        arc_length=s, speed_limit_mm_s=np.interp(s, s[stations], prof.speed_limit_mm_s), profile_indices=stations,
        profile=prof, min_speed_limit_mm_s=float(prof.min_speed_limit_mm_s),
        uniform_speed_mm_s=float(prof.uniform_speed_mm_s), tool_roll=result.tool_roll,
        search_min_speed_mm_s=result.search_min_speed_mm_s, evaluations=result.evaluations,
        wall_time_s=result.wall_time_s, history=result.history, roll_bias_rad_per_mm=result.roll_bias_rad_per_mm,
        orientation_turn=result.orientation_turn)


def subsample_indices(n: int, count: int) -> np.ndarray:
    """Evenly spaced indices (first and last kept), as numpy.linspace(0, n - 1, count).astype(int)."""
    count = int(min(max(count, 3), n))
    return np.linspace(0, n - 1, count).astype(int)


def speed_limit_profile(robot, joints: np.ndarray, s: np.ndarray,
                        orientation_turn: Optional[OrientationTurnBudget] = None) -> SpeedLimitProfile:
    """Path-speed limits of a joint path (N x 6 rad, arc length s mm) under the joint velocity and
    acceleration limits, capped by the controller's orientation turn budget when one is given and active
    (the same limit the placement search maximises)."""
    prof = _r.path_speed_limits(robot, joints, s)
    if orientation_turn is not None and orientation_turn.active:
        prof = _r.cap_speed_limits(prof, _r.orientation_turn_speed_limits(robot, joints, s, orientation_turn))
    return prof


def make_problem(robot, tool, P, N, search_points: int, limit_margin_rad: float,
                 tool_roll: Optional[ToolRollOptions] = None, wrist_margin_rad: float = 0.1,
                 roll_bias_knots: int = 0, roll_bias_bound_rad_per_mm: float = 0.03,
                 orientation_turn: Optional[OrientationTurnBudget] = None):
    idx = subsample_indices(len(P), search_points)
    opts = _r.PlacementOptions()
    if orientation_turn is not None:
        opts.orientation_turn = orientation_turn
    opts.limit_margin_rad = float(limit_margin_rad)
    opts.wrist_margin_rad = float(wrist_margin_rad)
    opts.roll_bias_knots = int(roll_bias_knots)
    opts.roll_bias_bound_rad_per_mm = float(roll_bias_bound_rad_per_mm)
    if tool_roll is not None:
        opts.tool_roll = tool_roll
    return _r.PlacementProblem(robot, tool, P[idx], N[idx], opts), idx


def search_problem(robot, tool, curve, runout_mm: float, search_points: int, limit_margin_rad: float,
                   wrist_margin_rad: float, tool_roll: Optional[ToolRollOptions], branches: Optional[Sequence[int]],
                   caller: str, roll_bias_knots: int = 0, orientation_turn: Optional[OrientationTurnBudget] = None):
    """The searched problem of a placement search: the curve (with its run-outs when `runout_mm` > 0)
    downsampled to `search_points`, and the IK branches to try.  Returns (problem, positions, normals,
    index of the curve's first point, the curve's point count, branch list)."""
    P, N = curve_arrays(curve)
    count, first = len(P), 0
    if runout_mm:
        P, N, first = curve_with_runouts(P, N, runout_mm)
    problem, _ = make_problem(robot, tool, P, N, search_points, limit_margin_rad, tool_roll, wrist_margin_rad,
                              roll_bias_knots, orientation_turn=orientation_turn)
    branch_list = list(range(8)) if branches is None else [int(b) for b in branches]
    if not branch_list or any(b < 0 or b > 7 for b in branch_list):
        raise _core.InvalidInputError(f"{caller}: branches must be a non-empty list of indices 0..7")
    return problem, P, N, first, count, branch_list


def finalize_placement(problem, robot, tool, P, N, x, branch: int, *, method: str,
                       profile_points: Optional[int] = None) -> PlacementResult:
    """Tool-roll resolution of the full curve at decision x, and its speed-limit profile.

    The profile is computed at `profile_points` evenly spaced stations (default: as many as the search
    curve, so that the reported minimum is the optimized quantity): the joint path is tracked to
    1e-3 mm, and second differences over much shorter steps than ~1 mm would amplify that noise."""
    x = np.asarray(x, dtype=float)
    T = problem.part_pose(x)
    Pb = P @ T[:3, :3].T + T[:3, 3]
    Nb = N @ T[:3, :3].T
    solver = _r.ToolRollSolver(robot, tool, problem.solver.options)
    bias = x[7:]
    tr = solver.resolve(Pb, Nb, float(x[6]), int(branch), roll_bias=bias if len(bias) else None)
    if not tr.success:
        raise _core.UnreachableError(f"{method} placement: the full curve cannot be tracked: {tr.message}")
    s = _r.arc_length(Pb)
    stations = subsample_indices(len(P), int(profile_points or problem.size))
    budget = problem.options.orientation_turn
    budget = budget if budget.active else None
    prof = speed_limit_profile(robot, np.asarray(tr.joints)[stations], s[stations], budget)
    speed = np.interp(s, s[stations], prof.speed_limit_mm_s)
    return PlacementResult(
        method=method, part_pose=T, roll=float(x[6]), branch=_core.IkBranch.from_index(int(branch)), decision=x,
        positions=Pb, normals=Nb, joints=np.asarray(tr.joints), arc_length=s, speed_limit_mm_s=speed,
        profile_indices=stations, profile=prof, min_speed_limit_mm_s=float(prof.min_speed_limit_mm_s),
        uniform_speed_mm_s=float(prof.uniform_speed_mm_s), tool_roll=tr,
        search_min_speed_mm_s=float(-problem.evaluate(x, int(branch)).objective), roll_bias_rad_per_mm=bias.copy(),
        orientation_turn=budget)


def optimize_placement(robot: _core.RobotModel, curve, tool: str | np.ndarray = "paint_gun", *,
                       seed: int = 0, search_points: int = 500, branches: Optional[Sequence[int]] = None,
                       strategy: str = "best1bin", popsize: int = 15, maxiter: int = 300, tol: float = 1e-8, threads: int = 2,
                       limit_margin_rad: float = 0.1, wrist_margin_rad: float = 0.1, refine_evaluations: int = 1500,
                       refine_algorithm: str = "minimax", refine_starts: int = 4, box: Optional[SearchBox] = None,
                       roll_bias_knots: int = 4,
                       use_baseline_seed: bool = True, time_limit_s: Optional[float] = None,
                       profile_points: Optional[int] = None, tool_roll: Optional[ToolRollOptions] = None,
                       runout_mm: float = 0.0, orientation_turn: Optional[OrientationTurnBudget] = None,
                       callback: Optional[Callable[[int, float], Optional[bool]]] = None) -> PlacementResult:
    """Maximize the minimum path-speed limit over the curve pose, initial roll and IK branch.

    `curve`: a curvetrack.Curve or (positions, normals) in the curve frame (mm).  The search runs on
    `search_points` evenly spaced points; the result is resolved on the full curve.  `callback(generation,
    best_min_speed_mm_s)` is called after every generation (return True to stop).  Raises
    UnreachableError when no candidate is feasible.

    `runout_mm` > 0 searches the curve together with straight run-in / run-out of that length (see
    :func:`curve_with_runouts`): the program runs them to be at speed over the whole curve, and a
    placement whose curve ends at the edge of the workspace leaves them no room (the FANUC arm on
    curve 1 crawled through its run-out at 135 mm/s).  The result covers the curve's points only; its
    profile is the curve's, `search_min_speed_mm_s` the optimized quantity with the run-outs.

    `roll_bias_knots` > 0 adds that many decision variables that turn the tool roll along the curve
    beyond the minimum-norm choice (ToolRollOptions.roll_bias_rad_per_mm; 0 = the published method's
    roll).  `refine_algorithm="minimax"` refines on the epigraph of the minimum (NLopt COBYLA with
    one constraint per station), which keeps following the several stations that bind together at
    the optimum.  Curve 1 on the M-710iC/70: 341 mm/s with neither, 363 with both.

    `orientation_turn` (see :func:`curvetrack.pipeline.orientation_turn_budget`) caps the maximised
    limit by the controller's orientation turn budget for the program's moves: the roll, whose second
    derivative adds to the rotation-rate jumps at the waypoints, is then chosen against it too."""
    t_start = time.perf_counter()
    problem, P, N, first, count, branch_list = search_problem(
        robot, tool, curve, runout_mm, search_points, limit_margin_rad, wrist_margin_rad, tool_roll, branches,
        "optimize_placement", roll_bias_knots, orientation_turn)
    n = int(problem.decision_size)  # decision entries: pose, theta, roll-bias knots (the branch comes after)
    if popsize < 2 or maxiter < 0 or threads < 0:
        raise _core.InvalidInputError("optimize_placement: popsize >= 2, maxiter >= 0 and threads >= 0 are required")
    default_box = problem.search_box()
    box = box or default_box
    if len(box.lower) == 7 and n > 7:  # a pose-and-roll box: the roll-bias knots keep their default bounds
        box = SearchBox(np.r_[box.lower, default_box.lower[7:]], np.r_[box.upper, default_box.upper[7:]])
    if len(box.lower) != n:
        raise _core.InvalidInputError(f"optimize_placement: the search box has {len(box.lower)} entries, expected 7 or {n}")
    lower = np.append(np.asarray(box.lower, dtype=float), 0.0)
    upper = np.append(np.asarray(box.upper, dtype=float), float(len(branch_list) - 1))
    bounds = list(zip(lower, upper))
    branch_arr = np.asarray(branch_list)
    evaluations = 0

    def objective(X: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        Xt = np.atleast_2d(np.asarray(X, dtype=float).T)  # scipy passes (n_params, S)
        b = branch_arr[np.clip(np.rint(Xt[:, n]).astype(int), 0, len(branch_list) - 1)]
        out = problem.evaluate_population(np.ascontiguousarray(Xt[:, :n]), b.tolist(), threads)
        evaluations += len(Xt)
        return out["objective"]

    x0 = None
    if use_baseline_seed:
        T0 = baseline_pose(robot, P, N, tool)
        best0 = None
        for theta in (0.0, np.pi):
            xd = problem.decision_of(T0, theta)
            for i, b in enumerate(branch_list):
                f = problem.evaluate(xd, b).objective
                if best0 is None or f < best0[0]:
                    best0 = (f, np.append(xd, float(i)))
        if best0 is not None and np.all(best0[1] >= lower) and np.all(best0[1] <= upper):
            x0 = best0[1]

    history: list = []
    generation = 0

    def de_callback(intermediate_result):
        nonlocal generation
        generation += 1
        best = float(-intermediate_result.fun)
        history.append((generation, best))
        stop = False
        if callback is not None:
            stop = bool(callback(generation, best))
        if time_limit_s is not None and time.perf_counter() - t_start > time_limit_s:
            stop = True
        return stop

    de = differential_evolution(
        objective, bounds, strategy=strategy, maxiter=maxiter, popsize=popsize, tol=tol, atol=0.0,
        mutation=(0.5, 1.0), recombination=0.7, rng=np.random.default_rng(seed), init="latinhypercube",
        polish=False, vectorized=True, updating="deferred", integrality=[False] * n + [True], x0=x0,
        callback=de_callback)
    if not np.isfinite(de.fun) or de.fun > 0:
        raise _core.UnreachableError("optimize_placement: no feasible placement found in the search box "
                                     f"(best penalty {de.fun:.1f}); widen the box or check the curve")
    # Local refinement (NLopt, in C++, GIL released) from the best `refine_starts` members of the final
    # population with distinct branches or decisions, in parallel; the best refined point wins.
    def branch_of(member) -> int:
        return branch_list[int(np.clip(np.rint(member[n]), 0, len(branch_list) - 1))]

    pop = np.asarray(de.population, dtype=float)
    energies = np.asarray(de.population_energies, dtype=float)
    starts = [(float(de.fun), np.asarray(de.x, dtype=float))]
    scale = np.maximum(upper - lower, 1e-12)
    for k in np.argsort(energies, kind="stable"):
        if len(starts) >= max(1, refine_starts) or energies[k] > 0:
            break
        if all(branch_of(pop[k]) != branch_of(x) or np.max(np.abs(pop[k] - x) / scale) > 0.02 for _, x in starts):
            starts.append((float(energies[k]), pop[k]))
    candidates = [(float(de.fun), np.asarray(de.x[:n], dtype=float), branch_of(de.x))]
    if refine_evaluations > 1:
        step = np.r_[0.05, 0.05, 0.05, 20.0, 20.0, 20.0, 0.05, np.full(n - 7, 2e-4)]

        def run(start):
            return start, problem.refine(start[1][:n], branch_of(start[1]), box, refine_evaluations,
                                         refine_algorithm, step)

        with ThreadPoolExecutor(max_workers=max(1, threads or os.cpu_count() or 1)) as pool:
            refined = list(pool.map(run, starts))
        for start, ref in refined:  # in start order: deterministic whatever the thread timing
            evaluations += ref.evaluations
            if ref.objective < 0:
                candidates.append((float(ref.objective), np.asarray(ref.x, dtype=float), branch_of(start[1])))
    # The full-curve resolution of each candidate (tens of ms each) decides: stepping 100 times denser
    # moves the roll, and with it the minimum, by a few tenths of a percent, which is the margin
    # between the best refined candidates.
    result, failures = None, []
    for _, xc, bc in sorted(candidates, key=lambda c: c[0]):
        try:
            fin = finalize_placement(problem, robot, tool, P, N, xc, bc, method="optimized", profile_points=profile_points)
        except _core.UnreachableError as e:
            failures.append(str(e))
            continue
        if result is None or fin.min_speed_limit_mm_s > result.min_speed_limit_mm_s:
            result = fin
    if result is None:
        raise _core.UnreachableError("optimize_placement: no candidate tracks the full curve: " + "; ".join(failures))
    result.evaluations = evaluations
    result.history = history
    if runout_mm:
        result = restrict_to_curve(result, robot, first, count, profile_points)
        result.runout_mm = float(runout_mm)
    result.wall_time_s = time.perf_counter() - t_start
    return result


def part_pose_from_xyzwpr(values: Sequence[float]) -> np.ndarray:
    """4x4 part pose (curve frame -> robot base, mm) from x, y, z (mm) and w, p, r (deg): rotations about
    the base's fixed x, y and z axes in that order, R = Rz(r) Ry(p) Rx(w) (FANUC user-frame WPR; ABB's
    work-object Euler angles as RobotStudio shows them, ZYX)."""
    v = np.asarray(values, dtype=float).ravel()
    if v.shape != (6,) or not np.all(np.isfinite(v)):
        raise _core.InvalidInputError(f"part pose: expected 6 finite numbers x,y,z (mm), w,p,r (deg), got {list(v)}")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", v[3:], degrees=True).as_matrix()  # lower case: fixed axes
    T[:3, 3] = v[:3]
    return T


def fixed_pose_placement(robot: _core.RobotModel, curve, part_pose: np.ndarray, tool: str | np.ndarray = "paint_gun", *,
                         search_points: int = 500, branches: Optional[Sequence[int]] = None, roll_samples: int = 72,
                         limit_margin_rad: float = 0.2, wrist_margin_rad: float = 0.1, threads: int = 2,
                         runout_mm: float = 0.0, profile_points: Optional[int] = None,
                         tool_roll: Optional[ToolRollOptions] = None,
                         orientation_turn: Optional[OrientationTurnBudget] = None) -> PlacementResult:
    """Redundancy resolution for a part whose pose is given (a fixture the cell already has): only the
    initial tool roll and the IK branch are searched, for the highest minimum path-speed limit.  The
    roll is sampled at `roll_samples` values over [-pi, pi) on every branch, the best candidate refined
    by a bounded scalar search, and the full curve resolved.  `part_pose`: 4x4, curve frame -> base (mm);
    `orientation_turn` as in :func:`optimize_placement`.
    UnreachableError, naming the best candidate's reason, when no roll and branch track the curve."""
    t_start = time.perf_counter()
    T = np.asarray(part_pose, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise _core.InvalidInputError(f"part pose: expected a finite 4x4 matrix, got shape {T.shape}")
    Rm = T[:3, :3]
    if not (np.allclose(Rm.T @ Rm, np.eye(3), atol=1e-6) and np.linalg.det(Rm) > 0 and np.allclose(T[3], [0, 0, 0, 1])):
        raise _core.InvalidInputError("part pose: the 3x3 block must be a rotation and the last row [0, 0, 0, 1]")
    if roll_samples < 4:
        raise _core.InvalidInputError("fixed_pose_placement: roll_samples must be at least 4")
    problem, P, N, first, count, branch_list = search_problem(
        robot, tool, curve, runout_mm, search_points, limit_margin_rad, wrist_margin_rad, tool_roll, branches,
        "fixed_pose_placement", orientation_turn=orientation_turn)
    thetas = np.linspace(-np.pi, np.pi, int(roll_samples), endpoint=False)
    X = np.tile(problem.decision_of(T, 0.0), (len(thetas) * len(branch_list), 1))
    X[:, 6] = np.repeat(thetas, len(branch_list))
    B = branch_list * len(thetas)
    out = problem.evaluate_population(np.ascontiguousarray(X), B, threads)
    k = int(np.argmin(out["objective"]))
    if out["objective"][k] > 0:
        detail = problem.evaluate(X[k], B[k]).message
        raise _core.UnreachableError(f"fixed part pose: no tool roll and IK branch track the curve (best candidate: "
                                     f"roll {X[k][6]:.3f} rad on branch {_core.IkBranch.from_index(B[k]).label}: {detail})")
    branch, step = B[k], 2 * np.pi / len(thetas)
    ref = minimize_scalar(lambda th: problem.evaluate(problem.decision_of(T, th), branch).objective,
                          bounds=(X[k][6] - step, X[k][6] + step), method="bounded", options={"xatol": 1e-4})
    theta = float(ref.x) if ref.fun < out["objective"][k] else float(X[k][6])
    result = finalize_placement(problem, robot, tool, P, N, problem.decision_of(T, theta), branch, method="fixed",
                                profile_points=profile_points)
    result.evaluations = len(X) + int(ref.nfev)
    if runout_mm:
        result = restrict_to_curve(result, robot, first, count, profile_points)
        result.runout_mm = float(runout_mm)
    result.wall_time_s = time.perf_counter() - t_start
    return result


# The baseline lives in its own module (it uses the helpers above); re-exported here for convenience.
from .baseline import baseline_placement, baseline_pose  # noqa: E402,F401
