"""curvetrack: program industrial robots to track spatial curves fast, accurately and uniformly.

The numerical core is C++ (``curvetrack._core``); this package holds the orchestration, I/O and CLI.
Lengths are in mm, angles in rad, times in s.
"""
from ._core import (
    AbbConfdata,
    AccelerationLimits,
    Error,
    FanucConfig,
    IkBranch,
    IkSolution,
    InvalidInputError,
    InverseKinematics,
    JointLimits,
    KinematicStructureError,
    Kinematics,
    OrthoParallelParameters,
    RobotModel,
    RobotModelError,
    Tool,
    UnreachableError,
    ZeroGeometry,
    abb_confdata,
    fanuc_config,
    solve_with_confdata,
    solve_with_fanuc_config,
)
from .robots import available_robots, load_robot, robot_search_paths
from .curves import Curve, CurveWarning, builtin_curve, builtin_curve_names, builtin_curve_parameters, pose_matrix, read_curve
from .metrics import CurveDistance, EvaluationOptions, TrackingEvaluator, TrackingReport, TrackingSpec, format_summary, path_speed, repair_glitch_rows
from .programs import MotionType, Primitive, Program, Speed, SpeedKind, Target, Vendor, Zone, ZoneKind, abb_custom_speed, abb_custom_zone, abb_speed, abb_zone, fanuc_cnt, fanuc_speed, fanuc_zone, load_program, load_rsdata_program, rsdata_run_program, rsdata_runs, save_program, speed_by_name, zone_by_name
from .placement import (OrientationTurnBudget, PlacementResult, ToolRollOptions, ToolRollSolver, baseline_placement,
                        fixed_pose_placement, optimize_placement, part_pose_from_xyzwpr, path_speed_limits,
                        speed_limit_profile)
from . import fitting

__version__ = "0.1.0"

__all__ = [name for name in dir() if not name.startswith("_")]
