"""Composition of the stages: mesh → surface or patches → flattening → passes → joint path →
timed trajectory, with stage-named errors; the figures for the reports.

``stages`` the settings, the plan and one surface's planning; ``plan`` the entry points;
``whole`` whole-part plans; ``robot`` placement and IK; ``remedies`` what is done when no
placement reaches a path; ``timed`` smoothing, timing and the collision check; ``coverage``
the simulated coverage for the reports; ``report`` the plan's report and figure.
"""

from .coverage import compare_orientations, simulate_plan
from .plan import plan_file, plan_mesh
from .remedies import TILT_CAPS, solve_oriented, solve_reachable
from .report import plan_figure, plan_figures, plan_report
from .solve import RobotPlan, collision_scene, plan_robot, robot_figures
from .stages import STRATEGIES, Plan, PlanSettings, progress, stage
from .timed import TimedPlan, clearance_figures, executed_path, plan_timed, scan_speed_of, timing_figures
from .whole import plan_part

__all__ = ["STRATEGIES", "TILT_CAPS", "Plan", "PlanSettings", "RobotPlan", "TimedPlan", "clearance_figures",
           "collision_scene", "compare_orientations", "executed_path", "plan_figure", "plan_figures", "plan_file",
           "plan_mesh", "plan_part", "plan_report", "plan_robot", "plan_timed", "progress", "robot_figures",
           "scan_speed_of", "simulate_plan", "solve_oriented", "solve_reachable", "stage", "timing_figures"]
