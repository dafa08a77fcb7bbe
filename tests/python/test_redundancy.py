"""Redundancy resolution, path-speed limits and placement search (Python layer).

The speed-limit profile is cross-checked against toppra (a test-only dependency) on a resolved path;
tracking is checked with the independent KDL kinematics; the placement search runs with small budgets
(the full search is in bench/redundancy.py)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import curvetrack as ct
from curvetrack import baseline, placement
from curvetrack._core import redundancy as R

ROBOTS = ["abb_irb6640_180_255", "fanuc_m710ic_70"]


def curve1(n: int):
    x = np.linspace(0.0, 1000.0, n)
    y = 30.0 * np.sin(0.54 * np.pi / 180.0 * (x / 1000.0) * x)
    z = 25.4 * (50.8**2 - y**2) / 50.8**2
    N = -np.stack([0 * x, 2 * 25.4 * y / 50.8**2, np.ones_like(x)], axis=1)
    return np.stack([x, y, z], axis=1), N / np.linalg.norm(N, axis=1)[:, None]


def blade(shared):
    return ct.read_curve(shared / "curves" / "curve2_blade_500.csv")


def check_tracking(robot, result, P, N):
    kin = ct.Kinematics(robot, "paint_gun")
    Q = np.asarray(result.joints)
    assert Q.shape == (len(P), 6)
    Pk, Rk = kin.fk_batch(Q)
    assert np.max(np.linalg.norm(Pk - P, axis=1)) <= 1e-3
    cosang = np.clip(np.einsum("ij,ij->i", Rk[:, :, 2], N / np.linalg.norm(N, axis=1)[:, None]), -1, 1)
    assert np.max(np.arccos(cosang)) <= 1e-4
    # Including the coupled (J2/J3 interaction) limits of the FANUC.
    assert all(robot.within_limits(q, 1e-9) for q in Q[:: max(1, len(Q) // 500)])
    lo, hi = np.asarray(robot.limits.lower), np.asarray(robot.limits.upper)
    assert np.all(Q >= lo - 1e-9) and np.all(Q <= hi + 1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_baseline_tracks_curve1_and_blade_within_tolerance(name, shared):
    robot = ct.load_robot(name)
    for curve in (curve1(500), blade(shared)):
        b = baseline.baseline_placement(robot, curve)
        check_tracking(robot, b.tool_roll, b.positions, b.normals)
        assert b.min_speed_limit_mm_s > 0
        assert b.min_speed_limit_mm_s >= b.uniform_speed_mm_s * (1 - 1e-9)
        T = b.part_pose
        P, _ = placement.curve_arrays(curve)
        np.testing.assert_allclose(P @ T[:3, :3].T + T[:3, 3], b.positions, atol=1e-9)
        # Baseline rule: mean normal along -z of the base, centroid at (2/3 x0, y0, z0/2) of home.
        n = np.mean(b.normals, axis=0)
        e1 = np.linalg.eigh(np.cov((b.positions - b.positions.mean(axis=0)).T))[1][:, -1]
        assert abs(e1[1]) > 1 - 1e-9  # principal axis along base y
        n = n - np.dot(n, e1) * e1
        np.testing.assert_allclose(n / np.linalg.norm(n), [0, 0, -1], atol=1e-9)
        home = ct.Kinematics(robot, "paint_gun").fk(np.zeros(6))[:3, 3]
        np.testing.assert_allclose(b.positions.mean(axis=0), [2 / 3 * home[0], home[1], home[2] / 2], atol=1e-6)


def test_speed_limits_match_toppra_on_a_resolved_path():
    # toppra is a test dependency (pip install toppra==0.6.10): this test must run, not skip.
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    robot = ct.load_robot("fanuc_m710ic_70")  # constant acceleration limits, as toppra's constraint needs
    b = baseline.baseline_placement(robot, curve1(400))
    # toppra works best with O(1) numbers: the path parameter in m (speeds in m/s).  A uniform grid:
    # toppra's forward step uses the previous interval's length (deltas[i - 1]), which only agrees with
    # the exact step on a uniform grid.
    path = toppra.SplineInterpolator(b.arc_length / 1000.0, b.joints)
    grid_m = np.linspace(0.0, b.arc_length[-1] / 1000.0, 400)
    Q = path(grid_m)
    dQ, ddQ = path(grid_m, 1) / 1e3, path(grid_m, 2) / 1e6  # per mm
    mine = R.path_speed_limits(robot, Q, grid_m * 1000.0, dQ, ddQ)
    vmax = np.asarray(robot.limits.velocity)
    amax = np.asarray(robot.acceleration_limits.constants)
    pc_vel = constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1))
    pc_acc = constraint.JointAccelerationConstraint(
        np.stack([-amax, amax], axis=1), discretization_scheme=constraint.DiscretizationType.Collocation)
    inst = algo.TOPPRA([pc_vel, pc_acc], path, gridpoints=grid_m, solver_wrapper="seidel")
    # toppra's last controllable set is the given end range; ours is the feasible set of the last point.
    K = inst.compute_controllable_sets(0.0, mine.controllable_mm_s[-1] / 1e3) * 1e6
    L = inst.compute_reachable_sets(0.0, np.sqrt(K[0, 1]) / 1e3) * 1e6
    X = inst.compute_feasible_sets() * 1e6
    assert not np.isnan(K).any() and not np.isnan(L).any()
    np.testing.assert_allclose(mine.controllable_mm_s ** 2, K[:, 1], rtol=1e-6)
    np.testing.assert_allclose(mine.max_velocity_curve_mm_s ** 2, X[:, 1], rtol=1e-6)
    np.testing.assert_allclose(mine.speed_limit_mm_s ** 2, np.minimum(K[:, 1], L[:, 1]), rtol=1e-6)
    np.testing.assert_allclose(mine.min_speed_limit_mm_s, np.sqrt(np.min(np.minimum(K[:, 1], L[:, 1]))), rtol=1e-6)
    assert mine.min_speed_limit_mm_s >= mine.uniform_speed_mm_s * (1 - 1e-9) > 0


def test_tool_roll_failure_names_the_point_and_reason():
    robot = ct.load_robot("abb_irb6640_180_255")
    solver = placement.ToolRollSolver(robot, "paint_gun")
    P = np.column_stack([np.linspace(1500, 6000, 300), np.zeros(300), np.full(300, 1000.0)])
    N = np.tile([0.0, 0.0, -1.0], (300, 1))
    res = solver.resolve(P, N, 0.0, 0)
    assert not res.success
    assert res.failed_point > 0
    assert res.reason in ("unreachable", "singularity", "joint limit")
    assert f"point {res.failed_point}" in res.message
    assert res.joints.shape == (res.failed_point, 6)
    with pytest.raises(ValueError):
        solver.resolve(P, N[:10], 0.0, 0)
    with pytest.raises(ValueError):
        solver.resolve(P, np.zeros_like(N), 0.0, 0)
    with pytest.raises(ValueError):
        solver.resolve(P, N, 0.0, 9)


def test_box_qp_binding_clips_and_reports_active_bounds():
    x, active, ok = R.solve_box_qp(np.eye(6), -np.array([2, -2, 0.5, 0, 3, -0.1]), -np.ones(6), np.ones(6))
    assert ok
    np.testing.assert_allclose(x, [1, -1, 0.5, 0, 1, -0.1], atol=1e-12)
    assert list(active) == [1, -1, 0, 0, 1, 0]


def test_placement_search_is_deterministic_and_beats_baseline():
    robot = ct.load_robot("abb_irb6640_180_255")
    curve = curve1(300)
    progress = []
    kw = dict(seed=5, search_points=300, popsize=8, maxiter=25, refine_evaluations=60, threads=2)
    a = placement.optimize_placement(robot, curve, callback=lambda g, v: progress.append((g, v)), **kw)
    b = placement.optimize_placement(robot, curve, **kw)
    assert progress and progress[-1][0] == len(progress)
    assert all(v2 >= v1 for (_, v1), (_, v2) in zip(progress, progress[1:]))  # DE keeps its best
    np.testing.assert_array_equal(a.decision, b.decision)
    assert a.min_speed_limit_mm_s == b.min_speed_limit_mm_s
    base = baseline.baseline_placement(robot, curve)
    assert a.min_speed_limit_mm_s > 1.3 * base.min_speed_limit_mm_s
    check_tracking(robot, a.tool_roll, a.positions, a.normals)
    assert a.part_pose.shape == (4, 4) and a.joints.shape == (300, 6)
    assert a.speed_limit_mm_s.shape == (300,)
    assert a.tool_roll.min_limit_distance_rad >= 0.1 - 1e-9  # the near-limit penalty kept it away
    # The decision holds the pose, theta and the 4 roll-bias knots the result was resolved with.
    assert a.decision.shape == (11,) and np.array_equal(a.roll_bias_rad_per_mm, a.decision[7:])
    # Evaluating the population in C++ on 1 or 2 threads gives identical objectives.
    prob, _ = placement.make_problem(robot, "paint_gun", *placement.curve_arrays(curve), 300, 0.1, roll_bias_knots=4)
    noise = np.r_[np.full(7, 0.02), np.full(4, 1e-4)]
    X = np.tile(a.decision, (6, 1)) + np.random.default_rng(0).normal(0, 1, (6, 11)) * noise
    o1 = prob.evaluate_population(X, [a.branch.index] * 6, 1)["objective"]
    o2 = prob.evaluate_population(X, [a.branch.index] * 6, 2)["objective"]
    np.testing.assert_array_equal(o1, o2)


def test_runouts_prolong_the_curve_along_its_end_tangents():
    curve = ct.builtin_curve("curve1", points=5000)
    P, N = np.array(curve.positions), np.array(curve.normals)
    Px, Nx, first = placement.curve_with_runouts(P, N, 50.0)
    assert np.array_equal(Px[first:first + len(P)], P) and np.array_equal(Nx[first:first + len(P)], N)
    assert len(Px) == len(P) + 2 * first
    for run, end, prev in ((Px[first + len(P):], P[-1], P[-20]), (Px[:first][::-1], P[0], P[19])):
        steps = np.diff(np.vstack([end, run]), axis=0)
        assert np.linalg.norm(run[-1] - end) == pytest.approx(50.0)
        # Straight on along the end chord, at the curve's own spacing.
        direction = steps / np.linalg.norm(steps, axis=1)[:, None]
        chord = (end - prev) / np.linalg.norm(end - prev)
        assert np.allclose(direction, direction[0]) and direction[0] @ chord > 0.999
        assert np.linalg.norm(steps, axis=1).max() <= 1.01 * curve.length / (len(P) - 1)
    # The normals stay unit and keep turning at the end's rate (a constant angle per step).
    assert np.allclose(np.linalg.norm(Nx, axis=1), 1.0)
    tail = Nx[first + len(P) - 1:]
    angles = np.arccos(np.clip(np.sum(tail[1:] * tail[:-1], axis=1), -1, 1))
    assert np.allclose(angles, angles[0], atol=1e-9) and angles[0] > 0
    with pytest.raises(ct.InvalidInputError, match="runout_mm"):
        placement.curve_with_runouts(P, N, -1.0)


def test_runout_search_leaves_the_program_room_to_stay_at_speed(fanuc):
    # FANUC on curve 1.  A part pose that leaves the curve's end at the edge of the workspace (a pose a
    # search without run-outs found, moved 130 mm on along the curve's end tangent): the curve itself is
    # tracked, but its program cannot run on past the end and the speed on the curve stops being uniform.
    # The search with run-outs sees them: at that pose it finds nothing, 80 mm short of it the run-outs
    # pull its objective down, and its own result runs at a uniform speed.  (Fixed poses, so that the
    # contrast does not hang on where one differential-evolution run lands on a given platform.)
    from curvetrack import _core, adjustment, pipeline
    curve = ct.builtin_curve("curve1")
    P = np.asarray(curve.positions)

    def speed_cv(pl):
        assert pl.positions.shape == P.shape and pl.arc_length[0] == 0.0
        kin = ct.Kinematics(fanuc, "paint_gun")
        for i in (0, len(pl.joints) // 2, len(pl.joints) - 1):
            assert np.linalg.norm(kin.fk(pl.joints[i])[:3, 3] - pl.positions[i]) < 1e-3
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # "the program is not extended": expected at the edge
            _, program = pipeline.make_program(fanuc, pl, "paint_gun", segment_length_mm=10.0, extension_mm=100.0)
        run = _core.Controller(fanuc, "paint_gun").run(adjustment.with_tcp_speed(program, 300.0), tcp=True)
        rep = ct.TrackingEvaluator(pl.positions, pl.normals).evaluate(
            run.t, run.tcp_position, np.ascontiguousarray(run.tcp_rotation[:, :, 2]))
        return rep.summary.speed_cv

    found = np.array([[0.5125, 0.3224, 0.7959, 527.48], [0.3256, -0.9306, 0.1672, 96.39],
                      [0.7945, 0.1734, -0.5819, 1549.34], [0.0, 0.0, 0.0, 1.0]])
    u, _, vt = np.linalg.svd(found[:3, :3])
    found[:3, :3] = u @ vt
    end_tangent = found[:3, :3] @ (P[-1] - P[-20])
    end_tangent /= np.linalg.norm(end_tangent)

    def moved(mm):
        T = found.copy()
        T[:3, 3] += mm * end_tangent
        return T

    edge = placement.fixed_pose_placement(fanuc, curve, moved(130.0), "paint_gun")
    assert edge.min_speed_limit_mm_s > 250.0 and speed_cv(edge) > 0.05
    with pytest.raises(ct.UnreachableError, match="no tool roll and IK branch track the curve"):
        placement.fixed_pose_placement(fanuc, curve, moved(130.0), "paint_gun", runout_mm=100.0)
    near, near_runout = (placement.fixed_pose_placement(fanuc, curve, moved(50.0), "paint_gun", runout_mm=r)
                         for r in (0.0, 100.0))
    assert near_runout.runout_mm == 100.0 and near_runout.positions.shape == P.shape
    assert near_runout.search_min_speed_mm_s < 0.8 * near.search_min_speed_mm_s

    published = dict(roll_bias_knots=0, limit_margin_rad=0.2, maxiter=150, refine_algorithm="bobyqa",
                     refine_evaluations=300)
    searched = placement.optimize_placement(fanuc, curve, "paint_gun", seed=1, threads=2, runout_mm=100.0, **published)
    assert searched.runout_mm == 100.0 and speed_cv(searched) < 0.02


def test_placement_rejects_bad_input():
    robot = ct.load_robot("abb_irb6640_180_255")
    P, N = curve1(50)
    with pytest.raises(ValueError):
        placement.optimize_placement(robot, (P, N[:10]))
    with pytest.raises(ValueError):
        placement.optimize_placement(robot, (P, N), branches=[8])
    prob, _ = placement.make_problem(robot, "paint_gun", P, N, 50, 0.2)
    with pytest.raises(ValueError):
        prob.evaluate(np.zeros(6), 0)
    with pytest.raises(ValueError):
        prob.evaluate_population(np.full((2, 7), np.nan), [0, 0], 1)
    # With roll-bias knots the decision vector is longer, and a short one is named as such.
    biased, _ = placement.make_problem(robot, "paint_gun", P, N, 50, 0.1, roll_bias_knots=4)
    assert biased.decision_size == 11 and len(biased.search_box().lower) == 11
    with pytest.raises(ValueError, match="expected 11"):
        biased.evaluate(np.zeros(7), 0)
    with pytest.raises(ValueError, match="search box has 9 entries"):
        placement.optimize_placement(robot, (P, N), box=placement.SearchBox(np.zeros(9), np.ones(9)), maxiter=1)
    with pytest.raises(ValueError, match="roll_bias_knots"):
        placement.optimize_placement(robot, (P, N), roll_bias_knots=40, maxiter=1)


@pytest.mark.parametrize("name", ROBOTS)
def test_dense_curves_track_every_point(name, shared):
    """The must-show check on the dense curves: curve 1 (50,000 points) and the published blade
    densified to 50,000 points, baseline placement and a small-budget optimized placement."""
    robot = ct.load_robot(name)
    dense = [ct.builtin_curve("curve1", points=50_000), blade(shared).resampled_count(50_000)]
    for curve in dense:
        b = baseline.baseline_placement(robot, curve)
        check_tracking(robot, b.tool_roll, b.positions, b.normals)
    o = placement.optimize_placement(robot, dense[0], seed=2, popsize=6, maxiter=8, refine_evaluations=20,
                                     refine_starts=1)
    assert o.joints.shape == (50_000, 6)
    check_tracking(robot, o.tool_roll, o.positions, o.normals)
    assert o.tool_roll.min_limit_distance_rad >= 0.1 - 1e-6


def test_unreachable_search_box_raises_with_a_clear_error():
    robot = ct.load_robot("abb_irb6640_180_255")
    P, N = curve1(100)
    prob, _ = placement.make_problem(robot, "paint_gun", P, N, 100, 0.2)
    box = prob.search_box()
    lo, hi = np.array(box.lower), np.array(box.upper)
    lo[3:6] = [8000.0, 8000.0, 8000.0]  # the centroid 8 m away in every direction
    hi[3:6] = [9000.0, 9000.0, 9000.0]
    with pytest.raises(ct.UnreachableError, match="no feasible placement"):
        placement.optimize_placement(robot, (P, N), box=placement.SearchBox(lo, hi), popsize=4, maxiter=2,
                                     use_baseline_seed=False)
    stops = []
    res = placement.optimize_placement(robot, (P, N), popsize=5, maxiter=50, refine_evaluations=0,
                                       callback=lambda g, v: stops.append(g) or g >= 3)
    assert stops[-1] == 3 and len(res.history) == 3  # the callback stopped the search


def test_cli_place_shows_progress_and_result(capsys):
    """The CLI runs the placement search with a progress bar and prints the gain over the baseline."""
    from curvetrack.cli import main

    rc = main(["place", "--curve", "curve1", "--generations", "3", "--seed", "2"])
    out, err = capsys.readouterr()
    assert rc == 0
    assert "generation 3/3" in err and "best min speed limit" in err
    assert "baseline:" in out and "optimized:" in out and "x (search" in out


def test_cli_place_reports_bad_input(capsys):
    from curvetrack.cli import main

    assert main(["place", "--robot", "no_such_robot"]) == 2
    assert "no_such_robot" in capsys.readouterr().err


def test_demo_plans_curve1_and_writes_its_program(tmp_path, capsys):
    """`make demo`'s job on a small budget: kinematics of both robots, then curve1 placed, resolved,
    fitted and written as a program that loads back."""
    from curvetrack.cli import main

    rc = main(["demo", "--generations", "2", "--out", str(tmp_path), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "fanuc_m710ic_70" in out and "placement gain over the baseline" in out and "segments" in out
    program = ct.load_program(tmp_path / "curve1_program.json")
    assert len(program.primitives) >= 3 and program.primitives[0].type == ct.MotionType.MoveJ


def test_part_pose_from_xyzwpr_composes_fixed_axis_rotations():
    T = placement.part_pose_from_xyzwpr([100, -20, 300, 90, 0, 0])  # Rx(90): y -> z
    np.testing.assert_allclose(T[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [100, -20, 300])
    T = placement.part_pose_from_xyzwpr([0, 0, 0, 90, 0, 90])  # Rz(90) Rx(90): y -> z -> z, x -> y
    np.testing.assert_allclose(T[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    with pytest.raises(ValueError, match="6 finite numbers"):
        placement.part_pose_from_xyzwpr([0, 0, 0, np.nan, 0, 0])


@pytest.mark.parametrize("name", ROBOTS)
def test_fixed_part_pose_keeps_the_pose_and_chooses_roll_and_branch(name):
    # The baseline's pose given as the cell's fixture: the part stays there, and roll and branch are
    # chosen at least as well as the baseline's (tool x along the curve, most manipulable branch).
    robot = ct.load_robot(name)
    curve = curve1(2000)
    base = baseline.baseline_placement(robot, curve)
    fixed = placement.fixed_pose_placement(robot, curve, base.part_pose, threads=2)
    assert fixed.method == "fixed"
    np.testing.assert_allclose(fixed.part_pose, base.part_pose, atol=1e-9)
    np.testing.assert_allclose(fixed.positions, base.positions, atol=1e-9)
    check_tracking(robot, fixed.tool_roll, fixed.positions, fixed.normals)
    assert fixed.min_speed_limit_mm_s >= 0.99 * base.min_speed_limit_mm_s
    # With the program's run-outs searched too, the result still covers the curve's own points.
    with_runouts = placement.fixed_pose_placement(robot, curve, base.part_pose, runout_mm=50.0)
    assert with_runouts.joints.shape == (2000, 6) and with_runouts.runout_mm == 50.0
    np.testing.assert_allclose(with_runouts.positions, base.positions, atol=1e-9)


def test_fixed_part_pose_rejects_bad_and_unreachable_poses():
    robot = ct.load_robot("abb_irb6640_180_255")
    curve = curve1(500)
    far = placement.part_pose_from_xyzwpr([10_000, 0, 500, 0, 0, 0])
    with pytest.raises(ct.UnreachableError, match="fixed part pose: no tool roll and IK branch"):
        placement.fixed_pose_placement(robot, curve, far)
    skew = np.eye(4)
    skew[0, 1] = 0.5
    with pytest.raises(ValueError, match="must be a rotation"):
        placement.fixed_pose_placement(robot, curve, skew)
    with pytest.raises(ValueError, match="4x4"):
        placement.fixed_pose_placement(robot, curve, np.eye(3))


def test_roll_bias_and_minimax_refinement_raise_the_speed_limit(fanuc):
    # From a placement optimised without roll bias, the bias knots (zero: the same candidate) are a
    # freedom the minimax refinement turns into a higher minimum speed limit on the M-710iC/70, whose
    # optimum on curve 1 is bound by several joints' accelerations at once.  The plain optimum is the
    # one a small search (seed 3, 8 x 25) found on one machine, fixed here: where a search lands
    # differs between platforms in the last bits; the refinement gains 2.4 % from it, 2.0-3.2 % from
    # starts up to 1e-3 off.
    curve = curve1(300)
    plain = placement.optimize_placement(fanuc, curve, seed=3, search_points=60, popsize=4, maxiter=2,
                                         roll_bias_knots=0, refine_evaluations=10)
    assert plain.decision.shape == (7,) and plain.roll_bias_rad_per_mm.shape == (0,)
    decision, branch = np.array([1.597, -1.1819, 0.6128, 644.2608, -92.7143, 1863.5279, -2.9002]), 1
    P, N = placement.curve_arrays(curve)
    p0, _ = placement.make_problem(fanuc, "paint_gun", P, N, 300, 0.1)
    p4, _ = placement.make_problem(fanuc, "paint_gun", P, N, 300, 0.1, roll_bias_knots=4)
    x = np.r_[decision, np.zeros(4)]
    f0 = p4.evaluate(x, branch).objective
    assert f0 == p0.evaluate(decision, branch).objective < 0
    step = np.r_[0.05, 0.05, 0.05, 20.0, 20.0, 20.0, 0.05, np.full(4, 2e-4)]
    r = p4.refine(x, branch, p4.search_box(), 400, "minimax", step)
    assert r.objective < 1.01 * f0 and np.any(np.asarray(r.x)[7:] != 0)  # at least 1 % faster, by the bias
    with pytest.raises(ValueError, match="minimax"):
        p4.refine(x, branch, p4.search_box(), 10, "simplex", step)


def test_orientation_turn_budget_caps_the_searched_limit_and_the_roll_is_chosen_against_it():
    """The controller's orientation turn budget (ABB) as a path-speed limit: the placement search
    maximises the lower of it and the joint limits, and finds a better trade than the roll chosen
    without it (curve 1 in 5 mm moves: its normal turns up to 0.65 deg/mm near the end)."""
    from curvetrack import pipeline

    abb, fanuc = ct.load_robot("abb_irb6640_180_255"), ct.load_robot("fanuc_m710ic_70")
    budget = pipeline.orientation_turn_budget(abb, "paint_gun", 5.0)
    assert (budget.rate_deg_s, budget.rate_per_mm_deg_s, budget.segment_length_mm) == (20.0, 0.88, 5.0)
    assert budget.window_mm == pytest.approx(2.5) and budget.active
    assert not pipeline.orientation_turn_budget(fanuc, "paint_gun", 5.0).active  # no budget in that profile
    with pytest.raises(ValueError, match="segment_length_mm"):
        pipeline.orientation_turn_budget(abb, "paint_gun", 0.0)
    with pytest.raises(ct.InvalidInputError, match="window_mm"):
        placement.OrientationTurnBudget(20.0, 0.88, 5.0, 3.0)
    curve = curve1(300)
    kw = dict(seed=5, search_points=300, popsize=8, maxiter=25, refine_evaluations=60, threads=2, runout_mm=100.0)
    plain = placement.optimize_placement(abb, curve, **kw)
    capped = placement.optimize_placement(abb, curve, orientation_turn=budget, **kw)

    def both_limits(result):
        idx = result.profile_indices
        q, s = result.joints[idx], result.arc_length[idx]
        return (placement.path_speed_limits(abb, q, s).speed_limit_mm_s,
                R.orientation_turn_speed_limits(abb, q, s, budget))

    assert plain.orientation_turn is None and len(plain.profile.orientation_turn_limit_mm_s) == 0
    joint, cap = both_limits(capped)
    assert capped.orientation_turn.segment_length_mm == 5.0
    np.testing.assert_allclose(capped.profile.orientation_turn_limit_mm_s, cap, rtol=1e-9)
    np.testing.assert_allclose(capped.profile.speed_limit_mm_s, np.minimum(joint, cap), rtol=1e-9)
    assert capped.min_speed_limit_mm_s == pytest.approx(np.minimum(joint, cap).min(), rel=1e-9)
    joint0, cap0 = both_limits(plain)
    plain_capped = np.minimum(joint0, cap0).min()
    # This small search: 421.3 mm/s for the roll chosen without the budget (its joint limits allow
    # 423.7), 436.2 with it; the main job's full search: 460.4 -> 516.2 (joint limits 548.8 -> 533.0).
    assert capped.min_speed_limit_mm_s > 1.02 * plain_capped
    # The same cap through the helper the results use.
    prof = placement.speed_limit_profile(abb, plain.joints[plain.profile_indices], plain.arc_length[plain.profile_indices],
                                         budget)
    assert prof.min_speed_limit_mm_s == pytest.approx(plain_capped, rel=1e-9)
