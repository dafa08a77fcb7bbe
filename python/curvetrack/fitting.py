"""Motion-primitive fitting of a resolved path (the computation is C++: ``curvetrack._core.fitting``).

A resolved path is the output of redundancy resolution: TCP positions (N x 3, mm), desired tool z axes
(N x 3) and joints (N x 6, rad) at every dense curve point, in the robot base frame::

    fitter = PathFitter(robot, "paint_gun", positions, normals, joints)   # constant, reusable
    result = fit_greedy(fitter, FitThresholds(0.02, math.radians(3)))    # Program + FitReport
    print(format_report(result.report))
    baseline = fit_equal_spacing(fitter, 100)                            # the "100L" baseline
    program = extend_program(result.program, robot, "paint_gun", 100.0, 100.0)

Definitions (fits, exact errors, greedy search, tie order) are documented in
``cpp/include/curvetrack/fitting/*.hpp``.  This module only loads data and formats results.
"""
from __future__ import annotations

import math
import os

import numpy as np

from ._core import fitting as _f

FitReport = _f.FitReport
FitResult = _f.FitResult
FitThresholds = _f.FitThresholds
PathFitter = _f.PathFitter
PathState = _f.PathState
PrimitiveFit = _f.PrimitiveFit
SegmentReport = _f.SegmentReport
extend_program = _f.extend_program
fit_equal_spacing = _f.fit_equal_spacing
fit_equal_spacing_for = _f.fit_equal_spacing_for
fit_greedy = _f.fit_greedy

__all__ = [
    "FitReport",
    "FitResult",
    "FitThresholds",
    "PathFitter",
    "PathState",
    "PrimitiveFit",
    "SegmentReport",
    "extend_program",
    "fit_equal_spacing",
    "fit_equal_spacing_for",
    "fit_greedy",
    "format_report",
    "read_resolved_path",
    "report_dict",
]


def read_resolved_path(folder: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, normals, joints) from a folder holding curve.csv (x,y,z,nx,ny,nz, base frame) and
    curve_js.csv (q1..q6, rad), as the RobotStudio recordings and the redundancy-resolution output.
    InvalidInputError (a ValueError) naming the file and line."""
    return _f.read_resolved_path(os.fspath(folder))


def report_dict(report: FitReport) -> dict:
    """The report's summary as plain numbers (no per-point arrays)."""
    return {
        "segments": len(report),
        "movel": report.movel_count,
        "movec": report.movec_count,
        "movej": report.movej_count,
        "max_position_error_mm": report.max_position_error_mm,
        "mean_position_error_mm": report.mean_position_error_mm,
        "max_normal_error_deg": math.degrees(report.max_normal_error_rad),
        "mean_normal_error_deg": math.degrees(report.mean_normal_error_rad),
        "fit_time_s": report.fit_time_s,
        "max_orientation_rate_jump_deg_mm": math.degrees(report.max_orientation_rate_jump_rad_mm),
    }


def format_report(report: FitReport) -> str:
    d = report_dict(report)
    return (f"{d['segments']} segments ({d['movel']} MoveL, {d['movec']} MoveC, {d['movej']} MoveJ); "
            f"position error max {d['max_position_error_mm']:.4f} mm, mean {d['mean_position_error_mm']:.4f} mm; "
            f"normal error max {d['max_normal_error_deg']:.3f} deg, mean {d['mean_normal_error_deg']:.3f} deg")
