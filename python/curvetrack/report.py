"""The main job's report: what was planned, how fast it runs, and how well it tracks, as plain data.

:func:`job_report` turns a :class:`curvetrack.pipeline.JobResult` into a JSON-ready dict (units in the
key names: mm, mm/s, deg, s); :func:`write_job_outputs` writes the report with the planned and the
adjusted program (JSON and the controller's own language) into one folder.  Schema name
``curvetrack.job_report``, version 1; keys are only ever added.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import numpy as np

REPORT_SCHEMA = "curvetrack.job_report"
REPORT_VERSION = 1


def _speed_result(result) -> dict:
    """A speed search: the speed found, and at it the tracking summary and the trials."""
    out = {"found": bool(result.found), "speed_mm_s": float(result.speed_mm_s) if result.found else None}
    if result.found:
        s = result.best.tracking.summary
        out["tracking"] = {
            "max_position_error_mm": s.max_position_error_mm,
            "mean_position_error_mm": s.mean_position_error_mm,
            "max_normal_error_deg": math.degrees(s.max_normal_error_rad),
            "mean_speed_mm_s": s.mean_speed_mm_s,
            "speed_cv": s.speed_cv,
            "worst_position_s_mm": s.worst_position.s_mm,
            "adjustment_iterations": len(result.best.history) - 1,
        }
    out["trials"] = [{"speed_mm_s": t.speed_mm_s, "passed": bool(t.passed),
                      "max_position_error_mm": t.max_position_error_mm,
                      "max_normal_error_deg": math.degrees(t.max_normal_error_rad),
                      "speed_cv": t.speed_cv, "iterations": t.iterations, "executions": t.executions}
                     for t in result.trials]
    return out


def _placement(p) -> dict:
    return {"method": p.method, "part_pose": np.asarray(p.part_pose).tolist(), "roll_rad": float(p.roll),
            "branch": p.branch.label, "roll_bias_rad_per_mm": np.asarray(p.roll_bias_rad_per_mm, dtype=float).tolist(),
            "min_speed_limit_mm_s": float(p.min_speed_limit_mm_s),
            "uniform_speed_mm_s": float(p.uniform_speed_mm_s),
            "max_tracking_error_mm": float(p.tool_roll.max_position_error_mm),
            # The controller's orientation turn budget that capped min_speed_limit_mm_s (None: joint limits only).
            "orientation_turn": None if p.orientation_turn is None else {
                "rate_deg_s": p.orientation_turn.rate_deg_s, "rate_per_mm_deg_s": p.orientation_turn.rate_per_mm_deg_s,
                "segment_length_mm": p.orientation_turn.segment_length_mm, "window_mm": p.orientation_turn.window_mm}}


def job_report(job, *, robot: str, curve: str, tool: str) -> dict:
    """`job` (a JobResult) as a JSON-ready dict; `robot`, `curve` and `tool` name what it ran on."""
    b, s = job.baseline_speed, job.speed
    ratio = s.speed_mm_s / b.speed_mm_s if s.found and b.found and b.speed_mm_s > 0 else None
    return {
        "schema": REPORT_SCHEMA, "version": REPORT_VERSION,
        "robot": robot, "curve": curve, "tool": tool,
        "spec": {"max_position_error_mm": s.best.tracking.summary.spec.max_position_error_mm,
                 "max_normal_error_deg": math.degrees(s.best.tracking.summary.spec.max_normal_error_rad),
                 "max_speed_cv": s.best.tracking.summary.spec.max_speed_cv},
        "placement": _placement(job.plan.placement),
        "baseline_placement": _placement(job.plan.baseline),
        "program_form": job.form.label if job.form is not None else None,
        "baseline_program_form": job.baseline_form.label if job.baseline_form is not None else None,
        "moves": len(job.plan.program.primitives) - 1,
        "curvetrack": _speed_result(s),
        "baseline": _speed_result(b),
        "speed_ratio": ratio,
        "forms": [{"form": f.label, "moves": len(f.program.primitives) - 1,
                   "speed_mm_s": f.speed.speed_mm_s if f.speed.found else None,
                   "baseline_speed_mm_s": f.baseline_speed.speed_mm_s if f.baseline_speed.found else None}
                  for f in job.forms],
    }


def write_job_outputs(job, robot, out: str | Path, stem: str, *, curve: str, tool: str,
                      report: Optional[dict] = None) -> list[Path]:
    """Writes into `out`: <stem>_program.json (planned), and when a speed was found
    <stem>_adjusted_program.json and .mod / .ls (RAPID for ABB, TP for FANUC), plus <stem>_report.json.
    Returns the paths written."""
    from .exporters import export_program

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / f"{stem}_program.json"]
    job.plan.program.save(written[0])
    if job.speed.found:
        written.append(out / f"{stem}_adjusted_program.json")
        job.program.save(written[-1])
        suffix = ".ls" if robot.vendor.upper() == "FANUC" else ".mod"
        written.append(export_program(job.program, robot, out / f"{stem}_adjusted_program{suffix}"))
    written.append(out / f"{stem}_report.json")
    data = report if report is not None else job_report(job, robot=robot.name, curve=curve, tool=tool)
    written[-1].write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    return written
