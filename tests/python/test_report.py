"""The main job from the CLI (`curvetrack run`) and its report: the files a user gets, and their content."""
from __future__ import annotations

import json

import numpy as np
import pytest

import curvetrack as ct
from curvetrack import cli
from curvetrack.report import REPORT_SCHEMA


def test_run_writes_programs_and_a_report_that_agree(tmp_path, capsys):
    # A user's curve file: curve 1 written as CSV (x, y, z, nx, ny, nz), run on a small budget.
    curve = ct.builtin_curve("curve1", points=3000)
    path = tmp_path / "my-part.csv"
    np.savetxt(path, np.hstack([curve.positions, curve.normals]), delimiter=",", header="x,y,z,nx,ny,nz", comments="")
    out = tmp_path / "results"
    rc = cli.main(["run", "--curve", str(path), "--generations", "3", "--segment-lengths", "10,20", "--out", str(out),
                   "--quiet", "--max-error-mm", "0.45", "--max-speed-cv-percent", "4"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "program forms" in text and "written:" in text
    assert "spec: max position error 0.45 mm, max normal error 3 deg, speed cv 4 %" in text
    names = sorted(p.name for p in out.iterdir())
    assert names == ["my-part_adjusted_program.json", "my-part_adjusted_program.mod", "my-part_program.json",
                     "my-part_report.json"]
    report = json.loads((out / "my-part_report.json").read_text())
    assert report["schema"] == REPORT_SCHEMA and report["robot"] == "abb_irb6640_180_255"
    assert [f["form"] for f in report["forms"]] == ["10 mm MoveL", "20 mm MoveL", "greedy MoveL 0.02 mm"]
    ours, base = report["curvetrack"], report["baseline"]
    assert ours["found"] and base["found"]
    # The speed reported is the best form's and the adjusted program runs at it; it meets the spec.
    assert ours["speed_mm_s"] == max(f["speed_mm_s"] for f in report["forms"] if f["speed_mm_s"] is not None)
    adjusted = ct.load_program(str(out / "my-part_adjusted_program.json"))
    assert adjusted.primitives[1].speed.v_tcp_mm_s == pytest.approx(ours["speed_mm_s"])
    # The spec asked for on the command line is the one reported and met.
    assert report["spec"]["max_position_error_mm"] == 0.45 and report["spec"]["max_speed_cv"] == pytest.approx(0.04)
    assert ours["tracking"]["max_position_error_mm"] < report["spec"]["max_position_error_mm"]
    assert ours["tracking"]["speed_cv"] < report["spec"]["max_speed_cv"]
    assert report["speed_ratio"] == pytest.approx(ours["speed_mm_s"] / base["speed_mm_s"])
    assert any(t["passed"] for t in ours["trials"]) and any(not t["passed"] for t in ours["trials"])
    assert report["placement"]["min_speed_limit_mm_s"] > report["baseline_placement"]["min_speed_limit_mm_s"]
    # Both placements' limits are capped by the IRB 6640's orientation turn budget for the first form's
    # 10 mm moves (the window: half a move).
    for key in ("placement", "baseline_placement"):
        assert report[key]["orientation_turn"] == {"rate_deg_s": 20.0, "rate_per_mm_deg_s": 0.88,
                                                   "segment_length_mm": 10.0, "window_mm": 5.0}
    assert np.allclose(np.asarray(report["placement"]["part_pose"])[3], [0, 0, 0, 1])
    # The RAPID module holds one move per primitive of the adjusted program.
    mod = (out / "my-part_adjusted_program.mod").read_text()
    assert mod.count("MoveL ") == sum(p.type == ct.MotionType.MoveL for p in adjusted.primitives)
    # `check` runs the adjusted program again from the report (curve and part pose) and measures what the
    # job measured; reprogrammed twice as fast it fails the spec (exit 1), with its log written.
    spec = ["--max-error-mm", "0.45", "--max-speed-cv-percent", "4"]
    prog, rep = str(out / "my-part_adjusted_program.json"), str(out / "my-part_report.json")
    assert cli.main(["check", prog, "--report", rep, *spec]) == 0
    text = capsys.readouterr().out
    assert "tracking: PASSED" in text and "placed by the part pose" in text
    # Warnings at most that short moves with small corners do not reach the programmed speed (the corner
    # time of the ABB profile): nothing about the configuration, singularities or the targets.
    assert all("speed_limited" in line for line in text.splitlines() if "warning" in line)
    assert f"max position error {ours['tracking']['max_position_error_mm']:.4f} mm (limit 0.45)" in text
    log = tmp_path / "fast.csv"
    assert cli.main(["check", prog, "--report", rep, "--speed", str(2 * ours["speed_mm_s"]), "--log", str(log), *spec]) == 1
    assert "tracking: FAILED" in capsys.readouterr().out
    rows = np.loadtxt(log, delimiter=",", skiprows=1)
    assert rows.shape[1] == 14 and rows[:, 12].max() > 0 and set(np.unique(rows[:, 13])) == {0.0, 1.0}
    assert rows[:, 11][rows[:, 13] == 1].max() > 0.45
    # Bad input is named: no curve, a file that is not a job report, a speed <= 0.
    assert cli.main(["check", prog]) == 2
    assert "--curve" in capsys.readouterr().err
    assert cli.main(["check", prog, "--report", prog]) == 2
    assert "not a curvetrack job report" in capsys.readouterr().err
    assert cli.main(["check", prog, "--report", rep, "--speed", "-5"]) == 2
    assert "--speed" in capsys.readouterr().err


def test_run_rejects_bad_arguments_by_name(tmp_path, capsys):
    assert cli.main(["run", "--curve", "curve1", "--segment-lengths", "5,x", "--out", str(tmp_path)]) == 2
    assert "--segment-lengths" in capsys.readouterr().err
    assert cli.main(["run", "--curve", str(tmp_path / "missing.csv"), "--out", str(tmp_path)]) == 2
    assert "missing.csv" in capsys.readouterr().err
    for flag in ("--max-error-mm", "--max-normal-error-deg", "--max-speed-cv-percent"):
        assert cli.main(["run", "--curve", "curve1", flag, "-1", "--out", str(tmp_path)]) == 2
        assert flag in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_run_with_a_given_part_pose_keeps_it(tmp_path, capsys):
    from scipy.spatial.transform import Rotation

    abb = ct.load_robot("abb_irb6640_180_255")
    curve = ct.builtin_curve("curve1", points=3000)
    T = ct.baseline_placement(abb, curve).part_pose
    wpr = Rotation.from_matrix(T[:3, :3]).as_euler("xyz", degrees=True)  # fixed axes: Rz Ry Rx
    pose = ",".join(f"{v:.9f}" for v in [*T[:3, 3], *wpr])
    path = tmp_path / "fixtured.csv"
    np.savetxt(path, np.hstack([curve.positions, curve.normals]), delimiter=",", header="x,y,z,nx,ny,nz", comments="")
    rc = cli.main(["run", "--curve", str(path), f"--part-pose={pose}", "--primitives", "movel", "--segment-lengths", "20",
                   "--out", str(tmp_path / "out"), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "searching the tool roll and IK branch only" in text and "curvetrack (given part pose" in text
    report = json.loads((tmp_path / "out" / "fixtured_report.json").read_text())
    assert report["placement"]["method"] == "fixed"
    np.testing.assert_allclose(report["placement"]["part_pose"], T, atol=1e-6)
    assert cli.main(["run", "--curve", "curve1", "--part-pose", "1,2,3", "--out", str(tmp_path / "bad")]) == 2
    assert "--part-pose" in capsys.readouterr().err
