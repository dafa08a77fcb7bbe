"""Baseline curve placement (industry practice), for comparison with the optimized placement.

The curve is centred in the workspace away from singularities, at (2/3 x0, y0, z0 / 2) where
(x0, y0, z0) is the TCP position at the home pose (all joints 0); its principal axis is aligned with
the robot's y axis and its mean normal (projected orthogonal to that axis) with the robot's -z axis
(tool pointing down onto the part); the tool x axis runs along the curve (roll 0 or pi), and of the
IK branches that track the curve the one of largest manipulability (largest smallest singular value
of J at the first point) is chosen.
"""
from __future__ import annotations

import numpy as np

from . import _core
from .placement import PlacementResult, curve_arrays, finalize_placement, make_problem


def baseline_pose(robot: _core.RobotModel, positions: np.ndarray, normals: np.ndarray,
                  tool: str | np.ndarray = "paint_gun") -> np.ndarray:
    """4x4 curve-frame -> base pose of the baseline rule (no IK involved)."""
    P = np.asarray(positions, dtype=float)
    N = np.asarray(normals, dtype=float)
    c = P.mean(axis=0)
    # Principal axis: the eigenvector of the largest eigenvalue of the point covariance, oriented
    # from the first point towards the last.
    w, V = np.linalg.eigh(np.cov((P - c).T))
    e1 = V[:, np.argmax(w)]
    if np.dot(P[-1] - P[0], e1) < 0:
        e1 = -e1
    n = N.mean(axis=0)
    n = n - np.dot(n, e1) * e1
    if np.linalg.norm(n) < 1e-9:
        raise _core.InvalidInputError("baseline: the mean normal is parallel to the curve's principal axis")
    n /= np.linalg.norm(n)
    curve_basis = np.column_stack([e1, n, np.cross(e1, n)])
    base_basis = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], np.cross([0.0, 1.0, 0.0], [0.0, 0.0, -1.0])])
    R = base_basis @ curve_basis.T
    kin = _core.Kinematics(robot, tool) if isinstance(tool, str) else _core.Kinematics(robot, np.asarray(tool))
    home = kin.fk(np.zeros(6))[:3, 3]
    centre = np.array([2.0 / 3.0 * home[0], home[1], home[2] / 2.0])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centre - R @ c
    return T


def baseline_placement(robot: _core.RobotModel, curve, tool: str | np.ndarray = "paint_gun", *,
                       search_points: int = 500, limit_margin_rad: float = 0.0,
                       profile_points: int | None = None, orientation_turn=None) -> PlacementResult:
    """The baseline placement of `curve` (a curvetrack.Curve or (positions, normals)), resolved on the
    full curve.  Raises UnreachableError when no branch tracks the curve at this pose.  `orientation_turn`
    (an OrientationTurnBudget) caps the reported speed-limit profile as it caps the optimized one; the
    rule does not look at it."""
    P, N = curve_arrays(curve)
    # The rule fixes the pose: no wrist margin (a baseline near a wrist singularity is what the rule gives).
    problem, idx = make_problem(robot, tool, P, N, search_points, limit_margin_rad, wrist_margin_rad=0.0,
                                orientation_turn=orientation_turn)
    T = baseline_pose(robot, P, N, tool)
    kin = _core.Kinematics(robot, tool) if isinstance(tool, str) else _core.Kinematics(robot, np.asarray(tool))
    best = None
    reasons = []
    for theta in (0.0, np.pi):
        x = problem.decision_of(T, theta)
        for b in range(8):
            res = problem.evaluate(x, b)
            if not res.feasible:
                reasons.append(f"roll {theta:.2f}, branch {_core.IkBranch.from_index(b).label}: {res.message}")
                continue
            placed = problem.evaluate_detail(x, b)
            sigma = kin.min_singular_value(placed.tool_roll.joints[0])
            if best is None or sigma > best[0]:
                best = (sigma, x, b)
    if best is None:
        raise _core.UnreachableError("baseline placement: no IK branch tracks the curve at the baseline pose:\n  "
                                     + "\n  ".join(reasons))
    _, x, b = best
    return finalize_placement(problem, robot, tool, P, N, x, b, method="baseline",
                              profile_points=profile_points)
