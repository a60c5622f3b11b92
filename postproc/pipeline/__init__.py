"""Composition of the stages: mesh → surface or patches → flattening → passes → joint path →
timed trajectory, with stage-named errors; the figures for the reports.

``stages`` the settings, the plan and one surface's planning; ``plan`` the entry points;
``whole`` whole-part plans; ``robot`` placement and IK; ``remedies`` what is done when no
placement reaches a path; ``timed`` smoothing, timing and the collision check; ``report``
the figures.
"""

from .plan import plan_file, plan_mesh
from .remedies import TILT_CAPS, solve_oriented, solve_reachable
from .report import orientation_report, plan_figure, plan_report, report_with_coverage, simulation_report
from .solve import RobotPlan, collision_scene, plan_robot, robot_report
from .stages import STRATEGIES, Plan, PlanSettings, progress, stage
from .timed import TimedPlan, collision_report, executed_path, plan_timed, scan_speed_of, timing_report
from .whole import plan_part

__all__ = ["STRATEGIES", "TILT_CAPS", "Plan", "PlanSettings", "RobotPlan", "TimedPlan", "collision_report",
           "collision_scene", "executed_path", "orientation_report", "plan_figure", "plan_file", "plan_mesh", "plan_part",
           "plan_report", "plan_robot", "plan_timed", "progress", "report_with_coverage", "robot_report",
           "scan_speed_of", "simulation_report", "solve_oriented", "solve_reachable", "stage", "timing_report"]
