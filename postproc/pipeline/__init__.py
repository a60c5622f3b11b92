"""Composition of the stages: mesh → surface or patches → flattening → passes → joint path →
timed trajectory, with stage-named errors; the figures for the reports.

``stages`` the settings, the plan and one surface's planning; ``plan`` the entry points;
``whole`` whole-part plans; ``robot`` placement, IK, smoothing and timing; ``report`` the
figures.
"""

from .plan import plan_file, plan_mesh
from .report import orientation_report, plan_figure, plan_report, report_with_coverage, simulation_report
from .robot import (
    TILT_CAPS,
    RobotPlan,
    TimedPlan,
    collision_report,
    collision_scene,
    executed_path,
    plan_robot,
    plan_timed,
    robot_report,
    scan_speed_of,
    solve_oriented,
    solve_reachable,
    timing_report,
)
from .stages import STRATEGIES, Plan, PlanSettings, progress, stage
from .whole import plan_part

__all__ = ["STRATEGIES", "TILT_CAPS", "Plan", "PlanSettings", "RobotPlan", "TimedPlan", "collision_report",
           "collision_scene", "executed_path", "orientation_report", "plan_figure", "plan_file", "plan_mesh", "plan_part",
           "plan_report", "plan_robot", "plan_timed", "progress", "report_with_coverage", "robot_report",
           "scan_speed_of", "simulation_report", "solve_oriented", "solve_reachable", "stage", "timing_report"]
