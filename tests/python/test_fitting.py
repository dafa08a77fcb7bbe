"""Primitive fitting from Python: a helix resolved by IK fits within the thresholds with continuity,
per-point errors checked against a numpy brute force, the equal-spacing baseline, extensions, the
RobotStudio blade recording (3 arcs) and errors for bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest

import curvetrack as ct
from curvetrack import fitting


def helix_path(abb, n=3001, tilt_rad=0.0):
    """A helix (radius 150 mm, pitch 60 mm, 1.2 turns) in front of the IRB 6640; tool z forwards (turned
    about base z by tilt_rad * sin(2 t) when tilt_rad != 0), joints by IK nearest the previous point."""
    ik = ct.InverseKinematics(abb, "paint_gun")
    t = np.linspace(0.0, 1.2 * 2 * math.pi, n)
    P = np.column_stack([1800.0 + 60.0 * t / (2 * math.pi), 150.0 * np.cos(t), 1000.0 + 150.0 * np.sin(t)])
    R0 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # tool z = base +x
    N = np.zeros((n, 3))
    Q = np.zeros((n, 6))
    T = np.eye(4)
    seed = None
    for i in range(n):
        a = tilt_rad * math.sin(2.0 * t[i])
        Rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
        T[:3, :3] = Rz @ R0
        T[:3, 3] = P[i]
        N[i] = T[:3, 2]
        seed = ik.on_branch(T, ct.IkBranch()).q if seed is None else ik.nearest(T, seed).q
        Q[i] = seed
    return P, N, Q


@pytest.fixture(scope="module")
def helix(abb):
    P, N, Q = helix_path(abb)
    return P, N, Q, fitting.PathFitter(abb, "paint_gun", P, N, Q)


def test_greedy_helix_within_thresholds_and_continuous(helix):
    P, N, Q, F = helix
    thr = fitting.FitThresholds(0.05, math.radians(3.0))
    res = fitting.fit_greedy(F, thr)
    rep = res.report
    assert len(rep) == len(res.fits) == len(res.program.primitives) - 1
    assert rep.max_position_error_mm <= 0.05
    assert rep.movel_count + rep.movec_count + rep.movej_count == len(rep)
    assert res.fits[0].begin == 0 and res.fits[-1].end == len(P) - 1
    for a, b in zip(res.fits, res.fits[1:]):
        assert b.begin == a.end
        np.testing.assert_allclose(b.start.position_mm, a.finish.position_mm, atol=1e-12)
    # A helix is no circle: several MoveC, far fewer than equally spaced MoveL need.
    assert rep.movec_count >= 2
    need = fitting.fit_equal_spacing_for(F, fitting.FitThresholds(rep.max_position_error_mm, math.pi))
    assert len(need.report) > 3 * len(rep)
    assert res.program.primitives[0].type == ct.MotionType.MoveJ
    res.program.validate()


def test_per_point_errors_match_numpy_brute_force(helix):
    P, N, Q, F = helix
    res = fitting.fit_greedy(F, fitting.FitThresholds(0.05, math.radians(3.0)), movec=False, movej=False)
    err = np.asarray(res.report.position_error_mm)
    for f in res.fits:
        a, b = f.start.position_mm, f.finish.position_mm
        X = P[f.begin + 1:f.end + 1]
        t = np.clip((X - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        d = np.linalg.norm(X - (a + t[:, None] * (b - a)), axis=1)
        np.testing.assert_allclose(err[f.begin + 1:f.end + 1], d, atol=1e-9)
    assert res.report.max_position_error_mm == pytest.approx(err.max())
    assert res.report.mean_position_error_mm == pytest.approx(err.mean())


def test_equal_spacing_and_extension(abb, helix):
    P, N, Q, F = helix
    eq = fitting.fit_equal_spacing(F, 40)
    assert len(eq.report) == 40
    idx = [f.end for f in eq.fits]
    assert idx == [k * (len(P) - 1) // 40 for k in range(1, 41)]
    res = fitting.fit_greedy(F, fitting.FitThresholds(0.05, math.radians(3.0)))
    ext = fitting.extend_program(res.program, abb, "paint_gun", 80.0, 60.0)
    assert len(ext.primitives) == len(res.program.primitives)
    assert ext.path_length_mm() == pytest.approx(res.program.path_length_mm() + 140.0, abs=0.5)
    with pytest.raises(ct.InvalidInputError):
        fitting.extend_program(res.program, abb, "paint_gun", -1.0, 0.0)


def test_rsdata_blade_is_three_arcs(abb, shared):
    P, N, Q = fitting.read_resolved_path(shared / "rsdata" / "blade")
    F = fitting.PathFitter(abb, "paint_gun", P, N, Q)
    res = fitting.fit_greedy(F, fitting.FitThresholds(0.1, math.radians(3.0)))
    assert res.report.movec_count == 3 and len(res.report) == 3
    assert res.report.max_position_error_mm <= 0.1
    assert "segments" in fitting.format_report(res.report)


def test_bad_input(abb, helix):
    P, N, Q, F = helix
    with pytest.raises(ct.InvalidInputError, match="rows"):
        fitting.PathFitter(abb, "paint_gun", P, N, Q[:10])
    with pytest.raises(ct.InvalidInputError, match="max_position_error_mm"):
        fitting.fit_greedy(F, fitting.FitThresholds(-1.0, 0.1))
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ct.InvalidInputError, match="max_orientation_rate_deviation_rad_mm"):
            fitting.fit_greedy(F, fitting.FitThresholds(0.05, 0.1, bad))
    with pytest.raises(ct.InvalidInputError):
        fitting.fit_equal_spacing(F, 0)
    with pytest.raises(ct.InvalidInputError):
        F.fit(ct.MotionType.MoveL, 5, 5)


def test_orientation_zones_and_short_segment_merge(abb):
    """ABB blended waypoints get orientation zones over half the shorter neighbour (position zone as
    programmed) when the orientation turns; off on request; merging short segments leaves none."""
    P, N, Q = helix_path(abb, 2001, tilt_rad=0.3)
    F = fitting.PathFitter(abb, "paint_gun", P, N, Q)
    thr = fitting.FitThresholds(0.05, math.radians(3.0))
    v50, z1 = ct.abb_speed("v50"), ct.abb_zone("z1")
    res = fitting.fit_greedy(F, thr, speed=v50, zone=z1)
    segs, prims = res.report.segments, res.program.primitives
    assert res.report.max_orientation_rate_jump_rad_mm > 0
    assert any(s.orientation_zone_mm > 0 for s in segs)
    for k in range(len(segs) - 1):
        z = prims[k + 1].zone
        assert z.pzone_tcp_mm == 1.0
        if segs[k].orientation_zone_mm > 0:
            assert z.pzone_ori_mm == pytest.approx(0.5 * min(segs[k].length_mm, segs[k + 1].length_mm))
            assert math.radians(z.zone_ori_deg) >= z.pzone_ori_mm * segs[k].orientation_rate_rad_mm
        else:
            assert z == z1
    assert prims[-1].zone.is_fine
    raw = fitting.fit_greedy(F, thr, speed=v50, zone=z1, smooth_orientation=False)
    assert all(p.zone == z1 for p in raw.program.primitives[1:-1])
    with pytest.raises(ct.InvalidInputError, match="orientation_zone_fraction"):
        fitting.fit_greedy(F, thr, orientation_zone_fraction=0.7)
    shortest = min(s.length_mm for s in segs)
    merged = fitting.fit_greedy(F, thr, min_segment_length_mm=shortest + 1.0)
    assert len(merged.report) < len(segs)
    assert min(s.length_mm for s in merged.report.segments) >= shortest + 1.0
    assert [f.begin for f in merged.fits[1:]] == [f.end for f in merged.fits[:-1]]
    with pytest.raises(ct.InvalidInputError, match="min_segment_length_mm"):
        fitting.fit_greedy(F, thr, min_segment_length_mm=-1.0)


def test_read_resolved_path_names_the_bad_file(tmp_path):
    (tmp_path / "curve.csv").write_text("x,y,z,nx,ny,nz\n1000,0,800,0,0,-1\n1000,10,800,0,0,-1\n")
    (tmp_path / "curve_js.csv").write_text("q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5,0\n0,0.1,0.2,0,0.5,0.01\n")
    P, N, Q = fitting.read_resolved_path(tmp_path)
    assert P.shape == (2, 3) and N.shape == (2, 3) and Q.shape == (2, 6)
    assert Q[1, 5] == 0.01 and P[1, 1] == 10.0
    (tmp_path / "curve_js.csv").write_text("q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5,0\n")
    with pytest.raises(ValueError, match="2 points but curve_js.csv 1 joint rows"):
        fitting.read_resolved_path(tmp_path)
