"""The robot's records (postproc/report/robot.py): what the JSON report holds of them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from postproc.report import ClearanceFigures, RobotFigures, TimingFigures, robot_sections


def _robot() -> RobotFigures:
    pose = np.eye(4)
    pose[:3, 3] = [0.5, -0.1234567891234, 0.2]
    return RobotFigures(robot_model="rv-7frl", placement="placed", part_pose=pose, tool_pose=np.eye(4),
                        configurations=(0, 4), laser_flipped_passes=(2,),
                        joint_limit_margin=np.radians([10.00049, 20, 30, 40, 50, 60]),
                        wrist_margin=math.radians(15.0), max_joint_step=0.0)


def _timing(**kw) -> TimingFigures:
    six = np.ones(6)
    base = dict(cycle_time=12.34567, lower_bound=11.0, run_in=0.0045, scan_speed=0.03, override=1.0, rate=250.0,
                velocity_limits=six, acc_limits=2 * six, jerk_limits=3 * six, peak_velocity=0.123456 * six,
                peak_acceleration=six, peak_jerk=six, peak_jerk_abs=np.radians(100.0) * six,
                peak_jerk_linking=0.5 * six, smoothing_deviation=1.23456e-4, smoothing_angle=math.radians(0.5),
                slow=((1, 1, 0.0, 5.0),), events=((1.23456, True, 1, 1),))
    return TimingFigures(**{**base, **kw})


def test_robot_figures_give_poses_in_mm_and_angles_in_degrees():
    d = _robot().to_dict()
    assert list(d) == ["robot_model", "placement", "part_pose", "tool_pose", "configurations",
                       "laser_flipped_passes", "joint_limit_margin_deg", "wrist_singularity_margin_deg",
                       "max_joint_step_in_pass_deg"]
    assert d["part_pose"][1][3] == pytest.approx(-123.456789123, abs=1e-9) and d["part_pose"][0][0] == 1.0
    assert d["joint_limit_margin_deg"][0] == 10.0 and d["wrist_singularity_margin_deg"] == 15.0
    assert d["configurations"] == [0, 4] and d["laser_flipped_passes"] == [2] and d["max_joint_step_in_pass_deg"] == 0


def test_timing_figures_give_mm_degrees_and_rounded_fractions():
    d = _timing().to_dict()
    assert d["cycle_time_s"] == 12.346 and d["run_in_mm"] == 4.5 and d["scan_speed_mm_s"] == 30.0
    assert d["peak_velocity_fraction"] == [0.1235] * 6 and d["peak_jerk_deg_s3"] == [100.0] * 6
    assert d["smoothing_deviation_mm"] == 0.1235 and d["smoothing_deviation_deg"] == 0.5
    assert d["slow_scanning"] == [{"pass": 1, "segment": 1, "from_mm": 0.0, "to_mm": 5.0}]
    assert d["scanner_events"] == [{"t_s": 1.2346, "on": True, "pass": 1, "segment": 1}]


def test_robot_sections_leave_out_an_unchecked_clearance():
    clear = ClearanceFigures(distance=-0.0012, t=3.14159, move="scan", pass_no=2, segment_no=1,
                             bodies=("scanner housing", "part"), wanted=0.005, evaluated=99)
    both = robot_sections(_robot(), _timing(), clear)
    assert both["min_clearance_mm"] == -1.2 and both["clearance_mm"] == 5.0
    assert both["min_clearance_at"] == {"t_s": 3.1416, "move": "scan", "pass": 2, "segment": 1,
                                        "bodies": ["scanner housing", "part"]}
    assert list(both)[:2] == ["robot_model", "placement"] and list(both)[-1] == "collision_samples_evaluated"
    assert "min_clearance_mm" not in robot_sections(_robot(), _timing(), None)
