"""Controller emulator from Python: a straight MoveL (log grid, speed, TCP), determinism, warnings and
errors naming the primitive, the FANUC profile, and bench/fidelity.py on a fresh folder in the rsdata
layout (two recorded runs copied from ../shared/rsdata)."""
from __future__ import annotations

import csv
import re
import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import curvetrack._core as core

REPO = Path(__file__).resolve().parents[2]


def line_program(robot, q0, offsets, speed, zone):
    kin = core.Kinematics(robot, "paint_gun")
    T = kin.fk(q0)
    prog = core.Program(robot=robot.name, tool="paint_gun", start_joints_rad=q0)
    acc = np.zeros(3)
    for i, off in enumerate(offsets):
        acc = acc + np.asarray(off, float)
        Ti = T.copy()
        Ti[:3, 3] += acc
        last = i + 1 == len(offsets)
        prog.append(core.Primitive.move_l(core.Target(pose=Ti), speed, core.abb_zone("fine") if last else zone))
    return prog, T


Q0 = np.array([0.1, 0.3, 0.2, 0.1, 0.8, -0.2])


@pytest.fixture(scope="module")
def abb_ctl(abb):
    return core.Controller(abb, "paint_gun")


def test_straight_line_on_the_log_grid(abb, abb_ctl):
    prog, T = line_program(abb, Q0, [(0, 400, 0)], core.abb_speed("v500"), core.abb_zone("fine"))
    res = abb_ctl.run(prog, tcp=True, dynamics=False)
    t, q = np.asarray(res.t), np.asarray(res.q)
    assert q.shape == (len(t), 6) and np.all(np.isfinite(q))
    assert np.allclose(np.diff(t), 0.004)
    P = np.asarray(res.tcp_position)
    assert np.allclose(P[0], T[:3, 3], atol=1e-6) and np.allclose(P[-1], T[:3, 3] + [0, 400, 0], atol=1e-6)
    # Straight: the y axis carries the motion, x and z stay.
    assert np.abs(P[:, [0, 2]] - T[[0, 2], 3]).max() < 1e-3
    v = np.asarray(res.tcp_speed_mm_s)
    assert abs(v.max() - 500 * abb_ctl.profile.log_clock_factor) < 0.5
    assert np.asarray(res.tcp_rotation).shape == (len(t), 3, 3)
    assert set(np.asarray(res.primitive)) == {0}


def test_bit_identical_and_dynamics_leave_the_line(abb, abb_ctl):
    prog, T = line_program(abb, Q0, [(0, 300, 0), (0, 200, -200)], core.abb_speed("v1000"), core.abb_zone("z20"))
    a, b = abb_ctl.run(prog), abb_ctl.run(prog)
    assert np.array_equal(np.asarray(a.q), np.asarray(b.q))
    kin = abb_ctl.run(prog, dynamics=False)
    # The servo model changes the path at 1 m/s, but not by centimetres.
    dq = np.abs(np.asarray(a.q)[: len(np.asarray(kin.q))] - np.asarray(kin.q)[: len(np.asarray(a.q))]).max()
    assert 1e-5 < dq < 0.05


def test_closed_form_and_newton_ik_routes_reach_the_same_joints(abb, abb_ctl):
    prog, _ = line_program(abb, Q0, [(0, 300, 0), (0, 200, -200)], core.abb_speed("v1000"), core.abb_zone("z20"))
    a, b = abb_ctl.run(prog), abb_ctl.run(prog, closed_form_ik=False)
    qa, qb = np.asarray(a.q), np.asarray(b.q)
    assert qa.shape == qb.shape and list(a.primitive) == list(b.primitive)
    assert 0 < np.abs(qa - qb).max() < 1e-6  # two routes (Newton stops ~1e-7 rad short), one answer


def test_warnings_and_errors_name_the_primitive(abb, abb_ctl):
    prog, _ = line_program(abb, Q0, [(0, 100, 0), (0, 0, 0)], core.abb_speed("v100"), core.abb_zone("z10"))
    res = abb_ctl.run(prog)
    assert [w.code for w in res.warnings] == ["zero_length"] and res.warnings[0].primitive == 1
    far, _ = line_program(abb, Q0, [(0, 0, 5000)], core.abb_speed("v100"), core.abb_zone("fine"))
    with pytest.raises(RuntimeError, match="primitive 0"):
        abb_ctl.run(far)
    bad = Q0.copy()
    bad[1] = 3.0
    pj = core.Program(robot=abb.name, tool="paint_gun", start_joints_rad=Q0)
    pj.append(core.Primitive.move_j(bad, core.abb_speed("v100"), core.abb_zone("fine")))
    with pytest.raises(ValueError, match="primitive 0"):
        abb_ctl.run(pj)
    with pytest.raises(ValueError):
        abb_ctl.run(prog, start_joints=np.array([0, 0, np.nan, 0, 0, 0]))


def test_fanuc_profile(fanuc):
    ctl = core.Controller(fanuc, "paint_gun")
    assert ctl.profile.vendor == core.ControllerVendor.FANUC and ctl.profile.sample_period_s == 0.008
    q0 = np.array([0.0, 0.2, 0.1, 0.0, 0.7, 0.0])
    kin = core.Kinematics(fanuc, "paint_gun")
    T = kin.fk(q0)
    A, B = T.copy(), T.copy()
    A[:3, 3] += [0, 300, 0]
    B[:3, 3] += [0, 300, -300]
    cuts = []
    for v in (200, 1000):
        prog = core.Program(robot=fanuc.name, tool="paint_gun", start_joints_rad=q0)
        prog.append(core.Primitive.move_l(core.Target(pose=A), core.fanuc_speed(v), core.fanuc_cnt(50)))
        prog.append(core.Primitive.move_l(core.Target(pose=B), core.fanuc_speed(v), core.fanuc_fine()))
        res = ctl.run(prog, tcp=True, dynamics=False)
        assert np.allclose(np.diff(np.asarray(res.t)), 0.008)
        cuts.append(np.linalg.norm(np.asarray(res.tcp_position) - A[:3, 3], axis=1).min())
    assert cuts[1] > cuts[0] + 1.0  # CNT corner rounding grows with speed


def test_fidelity_bench_on_an_unseen_folder(shared, tmp_path):
    src = shared / "rsdata" / "movel_30_car"
    case = tmp_path / "data" / "some_case"
    (case / "runs").mkdir(parents=True)
    for f in ("program.json", "curve.csv"):
        shutil.copy(src / f, case / f)
    with open(src / "runs" / "index.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    keep = [r for r in rows if r["file"] in ("v500_z10.csv", "v1000_fine.csv")]
    with open(case / "runs" / "index.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(keep)
    for r in keep:
        shutil.copy(src / "runs" / r["file"], case / "runs" / r["file"])
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(REPO / "bench" / "fidelity.py"), "--data", str(tmp_path / "data"),
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "aggregated by speed" in proc.stdout
    for r in keep:
        f = out / "some_case" / r["file"]
        head = f.read_text().splitlines()
        assert head[0] == "t,q1,q2,q3,q4,q5,q6"
        data = np.loadtxt(f, delimiter=",", skiprows=1)
        assert data.shape[1] == 7 and np.allclose(np.diff(data[:, 0]), 0.004, atol=1e-6)
    # Per-run lines: a sanity bound on the cycle-time error (5th column, %; the fine-point run is the
    # model's weak spot, docs/emulator_model.md) and on the mean path mismatch (6th column, mm).  A wrong
    # start/standstill detection or time base gives tens of percent.
    lines = {l.split()[1]: l.split() for l in proc.stdout.splitlines() if l.startswith("some_case")}
    assert set(lines) == {"v500_z10.csv", "v1000_fine.csv"}
    assert float(lines["v500_z10.csv"][4]) < 2.0, lines
    assert float(lines["v1000_fine.csv"][4]) < 10.0, lines
    for l in lines.values():
        assert float(l[5]) < 0.5, l


def test_profile_servo_model_and_ramp_law_are_exposed(abb):
    prof = core.ControllerProfile.for_robot(abb)
    # The shipped ABB profile: deflection servo model and the ramp law measured on the logs.
    assert prof.servo_model == core.ServoModel.Deflection
    assert prof.ramp_by_speed_change and prof.brake_only_to_stop and prof.ramp_truncation
    assert np.all(np.asarray(prof.servo_compliance_s2) > 0)
    # Switching to the low-pass model changes the emulated joints but not the reference.
    prog, _ = line_program(abb, Q0, [(0, 400, 0)], core.abb_speed("v1000"), core.abb_zone("fine"))
    low = core.ControllerProfile.for_robot(abb)
    low.servo_model = core.ServoModel.LowPass
    a = core.Controller(abb, "paint_gun").run(prog)
    b = core.Controller(abb, core.program_tool(abb, prog), low).run(prog)
    assert not np.allclose(np.asarray(a.q)[: len(b.q)], np.asarray(b.q)[: len(a.q)])
    with pytest.raises(ValueError, match="compliance_s2"):
        bad = core.ControllerProfile.for_robot(abb)
        bad.servo_compliance_s2 = np.full(6, -1.0)
        bad.check()


def test_tangential_compliance_and_corner_time_are_profile_parameters(abb):
    prof = core.ControllerProfile.for_robot(abb)
    # The shipped ABB profile splits the compliance and caps small-zone corners.
    assert prof.servo_tangential_compliance_s2 is not None
    assert np.all(np.asarray(prof.servo_tangential_compliance_s2) > 0)
    assert prof.corner_min_time_s > 0
    # Unset, one compliance takes the whole acceleration; equal to it (and not softened), nothing changes.
    prog, _ = line_program(abb, Q0, [(0, 300, 0), (0, 200, -100)], core.abb_speed("v1000"), core.abb_zone("z10"))
    tool = core.program_tool(abb, prog)
    # The curvature smoothing acts on the curvature part only (it needs the split): off in both.
    one = core.ControllerProfile.for_robot(abb)
    one.servo_tangential_compliance_s2 = None
    with pytest.raises(ValueError, match="curvature_smoothing_s needs servo.tangential_compliance_s2"):
        one.check()
    one.servo_curvature_smoothing_s = 0.0
    same = core.ControllerProfile.for_robot(abb)
    same.servo_tangential_compliance_s2 = np.asarray(same.servo_compliance_s2)
    same.servo_tangential_speed_softening = 0.0
    same.servo_curvature_smoothing_s = 0.0
    qa = np.asarray(core.Controller(abb, tool, one).run(prog).q)
    qb = np.asarray(core.Controller(abb, tool, same).run(prog).q)
    assert qa.shape == qb.shape and np.abs(qa - qb).max() < 1e-12
    with pytest.raises(ValueError, match="tangential_compliance_s2"):
        bad = core.ControllerProfile.for_robot(abb)
        bad.servo_tangential_compliance_s2 = np.full(6, 0.5)
        bad.check()
    with pytest.raises(ValueError, match="corner_min_time_s"):
        bad = core.ControllerProfile.for_robot(abb)
        bad.corner_min_time_s = float("nan")
        bad.check()


def test_profile_file_with_a_bad_tangential_compliance_is_named(tmp_path):
    src = REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml"
    text = src.read_text()
    bad = tmp_path / "controller.yaml"
    bad.write_text(text.replace("tangential_compliance_s2: [", "tangential_compliance_s2: [1, 2, "))
    with pytest.raises(Exception, match="tangential_compliance_s2"):
        core.ControllerProfile.load(str(bad))


def test_coupled_compliance_matrix_is_a_profile_parameter(abb, tmp_path):
    prog, _ = line_program(abb, Q0, [(0, 300, 0), (0, 200, -100)], core.abb_speed("v1000"), core.abb_zone("z10"))
    tool = core.program_tool(abb, prog)
    per_joint = core.ControllerProfile.for_robot(abb)
    per_joint.servo_compliance_matrix_s2 = None
    diag = core.ControllerProfile.for_robot(abb)
    diag.servo_compliance_matrix_s2 = np.diag(np.asarray(per_joint.servo_compliance_s2))
    assert np.allclose(np.asarray(diag.servo_compliance_matrix_s2), np.diag(np.asarray(per_joint.servo_compliance_s2)))
    qa = np.asarray(core.Controller(abb, tool, per_joint).run(prog).q)
    qb = np.asarray(core.Controller(abb, tool, diag).run(prog).q)
    assert qa.shape == qb.shape and np.abs(qa - qb).max() < 1e-12
    # A coupling moves the path; an asymmetric one is refused, naming the entry.
    coupled = core.ControllerProfile.for_robot(abb)
    C = np.diag(np.asarray(per_joint.servo_compliance_s2))
    C[3, 5] = C[5, 3] = 3e-4
    coupled.servo_compliance_matrix_s2 = C
    qc = np.asarray(core.Controller(abb, tool, coupled).run(prog).q)
    assert np.abs(qc[: len(qa)] - qa[: len(qc)]).max() > 1e-6
    # With a coupling window the matrix takes only the slow part of the curvature load: the path moves.
    coupled.servo_coupling_window_s = 0.1
    qw = np.asarray(core.Controller(abb, tool, coupled).run(prog).q)
    assert np.abs(qw[: len(qc)] - qc[: len(qw)]).max() > 1e-7
    coupled.servo_coupling_window_s = float("nan")
    with pytest.raises(ValueError, match="coupling_window_s"):
        coupled.check()
    coupled.servo_coupling_window_s = 0.0
    C[1, 2] = 1e-4
    coupled.servo_compliance_matrix_s2 = C
    with pytest.raises(ValueError, match=r"compliance_matrix_s2.*row 2, column 3"):
        coupled.check()
    # In the profile file: 6 rows of 6 numbers, the bad row named.
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    bad = tmp_path / "controller.yaml"
    bad.write_text(text.replace("servo:\n", "servo:\n  compliance_matrix_s2: [[0, 0, 0, 0, 0, 0], [1, 2]" + ", [0, 0, 0, 0, 0, 0]" * 4 + "]\n", 1))
    with pytest.raises(Exception, match="compliance_matrix_s2 row 2"):
        core.ControllerProfile.load(str(bad))


def test_arc_compliance_is_a_profile_parameter_that_moves_only_circles(abb, tmp_path):
    # The shipped ABB profile bows MoveC interiors (servo.arc_compliance_s2); MoveL programs are the same
    # with it set to zero, a MoveC program is not.
    shipped = core.ControllerProfile.for_robot(abb)
    assert shipped.servo_arc_compliance_s2 > 0
    off = core.ControllerProfile.for_robot(abb)
    off.servo_arc_compliance_s2 = 0.0
    lines, _ = line_program(abb, Q0, [(0, 300, 0), (0, 200, -100)], core.abb_speed("v1000"), core.abb_zone("z10"))
    tool = core.program_tool(abb, lines)
    qa = np.asarray(core.Controller(abb, tool, shipped).run(lines).q)
    qb = np.asarray(core.Controller(abb, tool, off).run(lines).q)
    assert qa.shape == qb.shape and np.array_equal(qa, qb)
    T0 = core.Kinematics(abb, "paint_gun").fk(Q0)
    via, end = T0.copy(), T0.copy()
    via[:3, 3] += [0, 150, 150]
    end[:3, 3] += [0, 300, 0]
    arc = core.Program(robot=abb.name, tool="paint_gun", start_joints_rad=Q0)
    arc.append(core.Primitive.move_c(core.Target(pose=via), core.Target(pose=end), core.abb_speed("v1000"), core.abb_zone("fine")))
    qc = np.asarray(core.Controller(abb, tool, shipped).run(arc).q)
    qd = np.asarray(core.Controller(abb, tool, off).run(arc).q)
    assert qc.shape == qd.shape and np.abs(qc - qd).max() > 1e-5
    off.servo_arc_compliance_s2 = float("nan")
    with pytest.raises(ValueError, match="arc_compliance_s2"):
        off.check()
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    bad = tmp_path / "controller.yaml"
    bad.write_text(text.replace("arc_compliance_s2: 1.0e-4", "arc_compliance_s2: strong"))
    with pytest.raises(Exception, match="arc_compliance_s2"):
        core.ControllerProfile.load(str(bad))
    # The bow grows slower than v^2 in the shipped profile (step 13), and a bad exponent is named.
    assert 1.0 <= shipped.servo_arc_speed_exponent < 2.0
    bad.write_text(text.replace("arc_speed_exponent: 1.25", "arc_speed_exponent: 7"))
    with pytest.raises(ValueError, match="arc_speed_exponent"):
        core.ControllerProfile.load(str(bad))
    # The out-of-plane term and the curvature smoothing (step 17): shipped on, out-of-range values named.
    assert shipped.servo_arc_binormal_compliance_s2 > 0 and shipped.servo_curvature_smoothing_s > 0
    bad.write_text(text.replace("arc_binormal_compliance_s2: 3.0e-5", "arc_binormal_compliance_s2: 0.5"))
    with pytest.raises(ValueError, match="arc_binormal_compliance_s2"):
        core.ControllerProfile.load(str(bad))
    bad.write_text(text.replace("curvature_smoothing_s: 0.008", "curvature_smoothing_s: -0.01"))
    with pytest.raises(ValueError, match="curvature_smoothing_s"):
        core.ControllerProfile.load(str(bad))
    # Out of the plane: without the binormal term the arc's samples move.
    flat = core.ControllerProfile.for_robot(abb)
    flat.servo_arc_binormal_compliance_s2 = 0.0
    qe = np.asarray(core.Controller(abb, tool, flat).run(arc).q)
    assert qe.shape == qc.shape and np.abs(qe - qc).max() > 1e-6


def _fidelity_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("curvetrack_bench_fidelity", REPO / "bench" / "fidelity.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _shipped_and_changed(fid, case_dir, **profile_changes):
    """The case with its robot's shipped profile, and with `profile_changes` applied to it."""
    shipped = fid.CaseContext(case_dir)
    prof = fid.CaseContext(case_dir).profile
    for name, value in profile_changes.items():
        setattr(prof, name, value)
    return shipped, fid.CaseContext(case_dir, prof), {r["file"]: r for r in fid.read_index(case_dir)}


def _assert_the_shipped_term_helps(case_dir, runs, *, mismatch_below, cycle_gain, cycle_max, **term_off):
    """On `runs` of the case, the shipped profile against the same with `term_off` (a term switched off):
    mean path mismatch below `mismatch_below` x the term-less one, cycle-time error lower by `cycle_gain`
    and below `cycle_max(run)`."""
    fid = _fidelity_module()
    shipped, without, rows = _shipped_and_changed(fid, case_dir, **term_off)
    for name, value in term_off.items():
        assert getattr(shipped.profile, name) != value, name  # the term is on in the shipped profile
    for run in runs:
        a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(without, rows[run])
        assert a["mm_mean"] < mismatch_below * b["mm_mean"], (run, a["mm_mean"], b["mm_mean"])
        assert a["cyc"] < b["cyc"] - cycle_gain, (run, a["cyc"], b["cyc"])
        assert a["cyc"] < cycle_max(run), (run, a["cyc"])


def test_corner_turn_budget_reproduces_the_recorded_30_degree_corners(shared):
    # The recorded 30-degree corners dip by zone alone (v ~ zone^0.3, the same at v1500 and vmax); without
    # the turn budget the joint-acceleration limit lets the emulator through them too fast: its cycle
    # time is short by 3-7 % and its path misses the recorded one by 15-35 % more.
    fid = _fidelity_module()
    shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / "movel_30_car", corner_turn_speed_mm_s=0.0)
    assert shipped.profile.corner_turn_speed_mm_s > 0
    for run in ("v1500_z20.csv", "v1500_z50.csv", "vmax_z20.csv", "vmax_z50.csv"):
        a = fid.evaluate_run(shipped, rows[run])
        b = fid.evaluate_run(without, rows[run])
        assert a["mm_mean"] < 0.92 * b["mm_mean"], (run, a["mm_mean"], b["mm_mean"])
        assert a["cyc"] < b["cyc"] - 0.005, (run, a["cyc"], b["cyc"])
        assert a["T_emu"] > b["T_emu"]  # the budget only slows corners down


def _slowest_speed_near(p, point, radius_mm, dt=0.004):
    """The lowest TCP speed (mm/s, 5-sample mean) of the samples `p` (mm, every `dt` s) within `radius_mm` of `point`."""
    v = np.convolve(np.linalg.norm(np.gradient(p, dt, axis=0), axis=1), np.ones(5) / 5, "same")
    return v[np.linalg.norm(p - point, axis=1) < radius_mm].min()


def test_corner_turn_angle_exponent_gives_the_15_degree_corners_their_recorded_speed(shared):
    # movelll_30_car's two 15-degree corners (a straight MoveC between them) dip to ~1070 mm/s at z10 and
    # ~1220 at z20 at v1500 and vmax, 1.4 x the 30-degree corners' speed (750 / 910), not the 2 x of a
    # velocity-change law; with that law the emulator passes them 9-27 % too fast, its cycle time is short
    # by 3-5.5 % and its path misses the recorded one by 35-40 % more.
    fid = _fidelity_module()
    import json

    case = shared / "rsdata" / "movelll_30_car"
    shipped, old, rows = _shipped_and_changed(fid, case, corner_turn_angle_exponent=1.0, corner_turn_speed_mm_s=300.0)
    assert shipped.profile.corner_turn_angle_exponent == pytest.approx(0.5)
    corner = np.array(json.loads((case / "program.json").read_text())["primitives"][5]["target"]["position_mm"])
    for run in ("v1500_z10.csv", "v1500_z20.csv", "vmax_z10.csv", "vmax_z20.csv"):
        a, b = fid.evaluate_run(shipped, rows[run], keep=True), fid.evaluate_run(old, rows[run], keep=True)
        v_rec, v_a, v_b = (_slowest_speed_near(o, corner, 20.0) for o in (a["p_rec"], a["p_emu"], b["p_emu"]))
        assert abs(v_a - v_rec) < 0.07 * v_rec, (run, v_a, v_rec)
        assert v_b > 1.08 * v_rec, (run, v_b, v_rec)
        assert a["mm_mean"] < 0.75 * b["mm_mean"], (run, a["mm_mean"], b["mm_mean"])
        # vmax z10: 2.8 % since the dip floor's speed cap (its path 0.42 -> 0.37 mm), 5.6 % without the law.
        limit = 0.03 if run == "vmax_z10.csv" else 0.02
        assert a["cyc"] < limit < b["cyc"], (run, a["cyc"], b["cyc"])


def test_orientation_turn_budget_slows_the_junctions_the_recordings_slow(shared):
    # Where the rotation rate jumps (movel_30_ori: a straight path whose rotation axis turns by 30 deg;
    # the blade's first MoveC junction) the recordings slow to v dk ~ 33-35 deg/s at z10, at v1000..vmax
    # alike; without the budget nothing slows the emulator there (the blade's junction passes at ~960
    # mm/s against ~720 recorded) and these runs' mean path mismatch is 15-27 % higher.
    fid = _fidelity_module()
    import json

    for case, runs in (("movel_30_ori", ("vmax_z10.csv",)),
                       ("blade", ("v1000_z10.csv", "v1500_z10.csv", "vmax_z10.csv", "vmax_z20.csv"))):
        shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / case, orientation_turn_rate_deg_s=0.0)
        assert shipped.profile.orientation_turn_rate_deg_s > 0
        junction = np.array(json.loads((shared / "rsdata" / case / "program.json").read_text())["primitives"][1]["target"]["position_mm"])
        for run in runs:
            a = fid.evaluate_run(shipped, rows[run], keep=True)
            b = fid.evaluate_run(without, rows[run], keep=True)
            assert a["mm_mean"] < 0.9 * b["mm_mean"], (case, run, a["mm_mean"], b["mm_mean"])
            v_rec, v_a, v_b = (_slowest_speed_near(o, junction, 40.0) for o in (a["p_rec"], a["p_emu"], b["p_emu"]))
            assert abs(v_a - v_rec) < 0.1 * v_rec, (case, run, v_a, v_rec)
            assert v_b > v_a + 0.1 * v_rec, (case, run, v_b, v_a)


def test_orientation_turn_budget_outside_its_range_is_named(tmp_path):
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    assert "orientation_turn_rate_deg_s: 20.0" in text
    f = tmp_path / "controller.yaml"
    for key, bad in (("orientation_turn_rate_deg_s: 20.0", "-5.0"), ("orientation_turn_rate_per_mm_deg_s: 0.88", "nan")):
        f.write_text(text.replace(key, key.split(":")[0] + ": " + bad))
        with pytest.raises(ValueError, match=key.split(":")[0]):
            core.ControllerProfile.load(str(f))


def test_dip_ramp_floor_gives_the_recorded_corner_dips_their_width(shared):
    # The recorded 30-degree corner dips ramp for ~0.1 s per m/s of plateau speed each way however
    # shallow they are (12 % at v1000 z20).  Planned by their speed change alone they brake in
    # 0.02-0.05 s: the emulated path then swings into the corner harder than the recorded one (25-70 %
    # more mean mismatch on these runs) and the cycle time is off by 0.9-2.2 % instead of < 1 % (at
    # v1000 1.3-1.6 % with the floor: these runs' final stop is 20 ms shorter than recorded since step 11).
    # At vmax the floor holds at its speed cap's 0.12 s: z100 gains 30 %, z50 only 13 % since the cap.
    _assert_the_shipped_term_helps(shared / "rsdata" / "movel_30_car", ("v1000_z10.csv", "v1000_z20.csv", "v1500_z50.csv", "vmax_z100.csv"),
                                   mismatch_below=0.85, cycle_gain=0.003,
                                   cycle_max=lambda run: 0.017 if run.startswith("v1000") else 0.01,
                                   dip_ramp_time_per_speed_s=0.0)


def test_dip_floor_speed_cap_lets_vmax_follow_the_joint_limits(shared, tmp_path):
    # At vmax the ramps between moving speeds are mostly ripples along the joint velocity limits; a
    # floor growing with the top speed beyond the v1500 it was measured at keeps the emulated speed
    # below the recorded one there.  With the cap the vmax runs of movel_30_ori miss the recorded path
    # by 5-28 % less and their cycle time by under 1 %; at v1500 and below nothing changes.
    _assert_the_shipped_term_helps(shared / "rsdata" / "movel_30_ori", ("vmax_z1.csv", "vmax_z10.csv", "vmax_z20.csv"),
                                   mismatch_below=0.96, cycle_gain=0.004, cycle_max=lambda run: 0.01,
                                   dip_ramp_speed_cap_mm_s=0.0)
    fid = _fidelity_module()
    shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / "movel_30_ori", dip_ramp_speed_cap_mm_s=0.0)
    for run in ("v1500_z10.csv", "v1000_z1.csv"):
        a = fid.evaluate_run(shipped, rows[run], keep=True)
        b = fid.evaluate_run(without, rows[run], keep=True)
        assert np.array_equal(a["q_emu"], b["q_emu"]), run
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    bad = tmp_path / "controller.yaml"
    bad.write_text(text.replace("dip_ramp_speed_cap_mm_s: 1500", "dip_ramp_speed_cap_mm_s: -3"))
    with pytest.raises(ValueError, match="dip_ramp_speed_cap_mm_s"):
        core.ControllerProfile.load(str(bad))


def test_ramp_joint_limit_gives_the_30_degree_stops_their_recorded_length(shared):
    # The final stop of the 30-degree cases loads J2 beyond its table value; the logs take ~0.24 s for
    # it at v1500 and vmax, where the speed-change law alone brakes in ~0.19 s.  With the ramps' joint
    # limit the emulated stop is as long as the recorded one: these runs' mean path mismatch drops by
    # 23-32 % and their cycle-time error from 2.7-6.3 % to under 2 %.  The smooth legs, which load no
    # joint that much, do not move.
    _assert_the_shipped_term_helps(shared / "rsdata" / "movel_30_car", ("v1500_z10.csv", "v1500_z100.csv", "vmax_z10.csv", "vmax_fine.csv"),
                                   mismatch_below=0.8, cycle_gain=0.01, cycle_max=lambda run: 0.02,
                                   ramp_joint_acceleration_scale=0.0)
    fid = _fidelity_module()
    shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / "movel_smooth", ramp_joint_acceleration_scale=0.0)
    for run in ("v1000_z10.csv", "vmax_z10.csv"):
        a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(without, rows[run])
        assert a["T_emu"] == b["T_emu"] and a["mm_mean"] == b["mm_mean"], run


def test_tangential_softening_brings_the_fast_ramps_onto_the_recordings(shared, tmp_path):
    # The logged starts and stops of v1500 and vmax deflect less per unit of path acceleration than
    # those of v300-v500.  With the path-acceleration compliances softened by the speed (step 14) the
    # fast runs of the smooth and 30-degree cases miss the recorded path by 9-30 % less, the v300 runs
    # move by under 1 %, and the cycle times do not move (the servo does not change the timing).
    fid = _fidelity_module()
    for case, fast in (("movec_smooth", ("v1500_z10.csv", "vmax_z10.csv")), ("movec_30_car", ("v1500_z10.csv", "vmax_fine.csv")),
                       ("movel_smooth", ("v1500_z10.csv",))):
        shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / case, servo_tangential_speed_softening=0.0)
        assert shipped.profile.servo_tangential_speed_softening > 0
        for run in fast:
            a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(without, rows[run])
            assert a["mm_mean"] < 0.92 * b["mm_mean"], (case, run, a["mm_mean"], b["mm_mean"])
            assert a["T_emu"] == b["T_emu"], (case, run)
        a, b = fid.evaluate_run(shipped, rows["v300_z10.csv"]), fid.evaluate_run(without, rows["v300_z10.csv"])
        assert abs(a["mm_mean"] - b["mm_mean"]) < 0.01 * b["mm_mean"], (case, a["mm_mean"], b["mm_mean"])
    # A bad value in the yaml is named.
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    bad = tmp_path / "controller.yaml"
    for key, value in (("tangential_speed_softening", "-1"), ("tangential_softening_exponent", "0")):
        bad.write_text(re.sub(rf"{key}: [^ ]+", f"{key}: {value}", text, count=1))
        with pytest.raises(ValueError, match=key):
            core.ControllerProfile.load(str(bad))


def test_calibration_score_counts_the_max_error_only_above_its_target_when_asked():
    # Steps 12 and 14 trade path mismatch against the max-error prediction only where its 0.1 mm target
    # is at stake; the other steps weigh the prediction linearly.
    spec = importlib.util.spec_from_file_location("calibrate_abb_profile", REPO / "tools" / "calibrate_abb_profile.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    def groups(d_err):
        return {"v500": [dict(mm_mean=0.05, cyc=0.01, err_emu=1.0 + d_err, err_rec=1.0)],
                "v1000": [dict(mm_mean=0.15, cyc=0.02, err_emu=3.0, err_rec=1.0)]}  # no max-error term above v500
    assert tool.score(groups(0.05)) == pytest.approx(1 + 1 + 0.5 + 1 + 2)
    assert tool.score(groups(0.05), max_error_to_target=True) == pytest.approx(1 + 1 + 0 + 1 + 2)
    assert tool.score(groups(0.15), max_error_to_target=True) == pytest.approx(1 + 1 + 5 + 1 + 2)
    assert tool.score(groups(0.15), cycle_time=False) == pytest.approx(1 + 1.5 + 1)


def test_j1_inertia_rate_brings_the_reaching_legs_onto_the_recordings(shared):
    # On the second leg of the 30-degree corner cases the arm reaches out while J1 turns: J1's torque
    # has the inertia-rate part I1' q1', and without it the emulated leg bows sideways twice as much as
    # the recorded one.  With it the mean path mismatch of these runs drops by 13-24 %; a leg along
    # which the reach hardly changes (movel_smooth) does not move.
    fid = _fidelity_module()
    for case, runs in (("movel_30_car", ("v500_z10.csv", "v1000_z10.csv", "v1000_z500.csv")),
                       ("movelcl_30_car", ("v500_z10.csv", "v1000_z10.csv"))):
        shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / case, servo_swing_inertia_radius_mm=0.0)
        assert shipped.profile.servo_swing_inertia_radius_mm > 0
        for run in runs:
            a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(without, rows[run])
            assert a["mm_mean"] < 0.9 * b["mm_mean"], (case, run, a["mm_mean"], b["mm_mean"])
            assert a["T_emu"] == b["T_emu"]  # a servo term: the timing stays
    shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / "movel_smooth", servo_swing_inertia_radius_mm=0.0)
    a, b = fid.evaluate_run(shipped, rows["v1000_z10.csv"]), fid.evaluate_run(without, rows["v1000_z10.csv"])
    assert abs(a["mm_mean"] - b["mm_mean"]) < 0.05 * b["mm_mean"]


def test_calibration_scan_gives_the_same_objective_with_worker_processes(shared):
    # --jobs splits each evaluation's runs over forked workers that see the profile as just set: the
    # scan must print the same objectives (two settings, so that a stale profile in a worker would show).
    cases = sorted(p.name for p in (shared / "rsdata").iterdir() if (p / "program.json").exists())
    keep = "movel_30_car"
    assert keep in cases
    cmd = [sys.executable, str(REPO / "tools" / "calibrate_abb_profile.py"), "--data", str(shared / "rsdata"), "--dip-only",
           "--dip-grid", "0,0.08", "--exclude", ",".join(c for c in cases if c != keep)]
    serial = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    forked = subprocess.run(cmd + ["--jobs", "2"], capture_output=True, text=True, check=True).stdout
    lines = [line for line in serial.splitlines() if "objective" in line]
    assert len(lines) == 2 and lines[0] != lines[1], serial
    assert [line for line in forked.splitlines() if "objective" in line] == lines


def _calibration_tool():
    spec = importlib.util.spec_from_file_location("calibrate_abb_profile", REPO / "tools" / "calibrate_abb_profile.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    return tool


def test_arm_compliance_brings_the_runs_of_every_speed_onto_the_recordings(shared):
    # The arm's configuration-dependent compliance (step 15): without it the z10 runs of the smooth and
    # 30-degree cases miss the recorded path by 10-50 % more at v500-v1500; the timing does not move.
    fid = _fidelity_module()
    for case in ("movel_smooth", "movelcl_30_car", "movec_smooth", "movel_30_car"):
        shipped, without, rows = _shipped_and_changed(fid, shared / "rsdata" / case, servo_arm_compliance=None)
        assert shipped.profile.servo_arm_compliance is not None
        for run in ("v500_z10.csv", "v1000_z10.csv", "v1500_z10.csv"):
            a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(without, rows[run])
            assert a["mm_mean"] < 0.93 * b["mm_mean"], (case, run, a["mm_mean"], b["mm_mean"])
            assert a["T_emu"] == b["T_emu"], (case, run)


def test_softening_window_brings_the_fast_runs_onto_the_recordings(shared):
    # The path-acceleration compliance softened by the highest speed within +-50 ms (step 14, session
    # 16) against the sample's own speed (beta 0.065 as before it): the vmax runs of the smooth and
    # 30-degree cases 6-15 % closer to the recorded path, v500 within 1 %, the timing the same.
    fid = _fidelity_module()
    for case in ("movel_smooth", "movec_smooth", "movelcl_30_car", "movel_30_car"):
        shipped, own, rows = _shipped_and_changed(fid, shared / "rsdata" / case, servo_tangential_softening_window_s=0.0,
                                                  servo_tangential_speed_softening=0.065)
        assert shipped.profile.servo_tangential_softening_window_s > 0
        for run in ("vmax_z10.csv", "vmax_fine.csv"):
            a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(own, rows[run])
            assert a["mm_mean"] < 0.95 * b["mm_mean"], (case, run, a["mm_mean"], b["mm_mean"])
            assert a["T_emu"] == b["T_emu"], (case, run)
        a, b = fid.evaluate_run(shipped, rows["v500_z10.csv"]), fid.evaluate_run(own, rows["v500_z10.csv"])
        assert abs(a["mm_mean"] - b["mm_mean"]) < 0.01 * b["mm_mean"], case


def test_along_path_lead_share_brings_the_speed_profile_onto_the_recordings(shared):
    # Only a share of the deflection's along-path lead shows in the logged timing (step 16): with all
    # of it the MoveL cases' speed over arc length is 20-50 % further from the recorded one at
    # v500-v1500; the path and the cycle times stay.
    fid = _fidelity_module()
    for case in ("movel_smooth", "movel_30_car", "movelcl_30_car"):
        shipped, whole, rows = _shipped_and_changed(fid, shared / "rsdata" / case, servo_along_path_lead_share=1.0)
        assert shipped.profile.servo_along_path_lead_share < 1.0
        for run in ("v500_z10.csv", "v1000_z10.csv", "v1500_z10.csv"):
            a, b = fid.evaluate_run(shipped, rows[run]), fid.evaluate_run(whole, rows[run])
            assert a["spd"] < 0.85 * b["spd"], (case, run, a["spd"], b["spd"])
            assert abs(a["mm_mean"] - b["mm_mean"]) < 0.002, (case, run)
            assert a["T_emu"] == b["T_emu"], (case, run)


def test_along_path_lead_share_outside_its_range_is_named(tmp_path):
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    assert "along_path_lead_share: 0.6" in text
    f = tmp_path / "controller.yaml"
    for bad in ("1.5", "-0.2", "x"):
        f.write_text(text.replace("along_path_lead_share: 0.6", f"along_path_lead_share: {bad}"))
        with pytest.raises(ValueError, match="along_path_lead_share"):
            core.ControllerProfile.load(str(f))


def test_arm_compliance_block_round_trips_and_bad_blocks_are_named(abb, tmp_path):
    # The calibration tool writes the yaml block that the profile loader reads back (4 significant
    # digits); a malformed block is refused naming the key.
    tool = _calibration_tool()
    shipped = core.ControllerProfile.for_robot(abb).servo_arm_compliance
    assert shipped is not None and shipped.q2_range_rad[0] < shipped.q2_range_rad[1]
    text = (REPO / "robots" / "abb_irb6640_180_255" / "controller.yaml").read_text()
    v = np.arange(1, 19) * 1e-6 * np.array([1, -1] * 9)
    arm = tool.arm_from_vector(v, (0.1, 0.9), (-0.3, 0.8))
    block = tool.write_arm_block(arm)
    start = text.index("  # The arm's configuration-dependent")
    end = text.index("fitted:")
    f = tmp_path / "controller.yaml"
    f.write_text(text[:start] + block + text[end:])
    back = core.ControllerProfile.load(str(f)).servo_arm_compliance
    got = np.r_[back.j1, np.ravel(back.j23), np.ravel(back.j23_cos_q3), np.ravel(back.j23_sin_q3), back.wrist]
    assert np.allclose(got, v, rtol=1e-3, atol=0)
    assert list(back.q2_range_rad) == [0.1, 0.9] and list(back.q3_range_rad) == [-0.3, 0.8]
    assert back.j1_at(2.0, 0.0) == pytest.approx(back.j1_at(0.9, 0.0))  # held within its range
    for old, new, name in (("    j23: [[", "    j23: [[1e-5], [", "arm_compliance_s2.j23"),
                           ("    wrist: ", "    wrist: x", "arm_compliance_s2.wrist"),
                           ("    wrist: ", "    wrist: 0.5\n    wirst: ", "unknown key 'wirst'"),
                           ("    q3_range_rad: [", "    q3_range_rad: [2, ", "q3_range_rad")):
        f.write_text(text[:start] + block.replace(old, new, 1) + text[end:])
        with pytest.raises(ValueError, match=re.escape(name)):
            core.ControllerProfile.load(str(f))
