"""The robot's figures: the joint path (:class:`RobotFigures`), its timing
(:class:`TimingFigures`) and its clearance (:class:`ClearanceFigures`), as records, computed
by :mod:`postproc.pipeline.solve` and :mod:`postproc.pipeline.timed`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _mm(t: np.ndarray) -> list[list[float]]:
    """A pose (4, 4), m, as the report gives it: its translation in mm, 9 digits."""
    out = np.array(t, float)
    out[:3, 3] *= 1e3
    return (np.round(out, 9) + 0.0).tolist()


@dataclass(frozen=True)
class RobotFigures:
    """The joint path as solved. robot_model: the robot's name; placement: the placement
    search's result (:class:`~postproc.robot.placement.Placement`); part_pose, tool_pose:
    (4, 4), m, in the robot base and flange frames; configurations: the IK branches used;
    laser_flipped_passes: the passes run with the laser line turned half a turn (from 1);
    joint_limit_margin: (6,) the least margin to each joint's limits, rad; wrist_margin: the
    least distance to the wrist singularity, rad; max_joint_step: the largest joint step
    between two points of one run, rad."""

    robot_model: str
    placement: object
    part_pose: np.ndarray
    tool_pose: np.ndarray
    configurations: tuple[int, ...]
    laser_flipped_passes: tuple[int, ...]
    joint_limit_margin: np.ndarray
    wrist_margin: float
    max_joint_step: float

    def to_dict(self) -> dict:
        return {
            "robot_model": self.robot_model,
            "placement": self.placement,
            "part_pose": _mm(self.part_pose),
            "tool_pose": _mm(self.tool_pose),
            "configurations": list(self.configurations),
            "laser_flipped_passes": list(self.laser_flipped_passes),
            "joint_limit_margin_deg": [round(math.degrees(float(m)), 3) for m in self.joint_limit_margin],
            "wrist_singularity_margin_deg": round(math.degrees(self.wrist_margin), 3),
            "max_joint_step_in_pass_deg": round(math.degrees(self.max_joint_step), 3),
        }


@dataclass(frozen=True)
class TimingFigures:
    """The timed trajectory. cycle_time, lower_bound: s; run_in: m; scan_speed: m/s;
    override: the speed override (0..1); rate: the sample rate, Hz; velocity_limits,
    acc_limits, jerk_limits: (6,) the joints' limits with the override, rad/s, rad/s², rad/s³;
    peak_velocity, peak_acceleration, peak_jerk: (6,) the peaks as fractions of them;
    peak_jerk_abs: (6,) rad/s³; peak_jerk_linking: (6,) the linking moves' peak jerk as a
    fraction of the limit; smoothing_deviation: m, smoothing_angle: rad, how far the smoothed
    path strays from the driven points; slow: (pass, segment, from mm, to mm) stretches
    scanned slower than the scan speed; events: (t s, on, pass, segment) of the scanner."""

    cycle_time: float
    lower_bound: float
    run_in: float
    scan_speed: float
    override: float
    rate: float
    velocity_limits: np.ndarray
    acc_limits: np.ndarray
    jerk_limits: np.ndarray
    peak_velocity: np.ndarray
    peak_acceleration: np.ndarray
    peak_jerk: np.ndarray
    peak_jerk_abs: np.ndarray
    peak_jerk_linking: np.ndarray
    smoothing_deviation: float
    smoothing_angle: float
    slow: tuple
    events: tuple

    def to_dict(self) -> dict:
        def r(values: np.ndarray, digits: int) -> list[float]:
            return [round(float(v), digits) for v in values]

        return {
            "cycle_time_s": round(self.cycle_time, 3),
            "cycle_time_lower_bound_s": round(self.lower_bound, 3),
            "run_in_mm": round(self.run_in * 1e3, 3),
            "scan_speed_mm_s": round(self.scan_speed * 1e3, 3),
            "override": self.override,
            "sample_rate_hz": self.rate,
            "joint_velocity_limits": r(self.velocity_limits, 6),
            "joint_acc_limits": r(self.acc_limits, 6),
            "joint_jerk_limits": r(self.jerk_limits, 6),
            "peak_velocity_fraction": r(self.peak_velocity, 4),
            "peak_acceleration_fraction": r(self.peak_acceleration, 4),
            "peak_jerk_fraction": r(self.peak_jerk, 4),
            "peak_jerk_deg_s3": r(np.degrees(self.peak_jerk_abs), 3),
            "peak_jerk_fraction_linking_moves": r(self.peak_jerk_linking, 4),
            "smoothing_deviation_mm": round(self.smoothing_deviation * 1e3, 4),
            "smoothing_deviation_deg": round(math.degrees(self.smoothing_angle), 4),
            "slow_scanning": [{"pass": p, "segment": s, "from_mm": a, "to_mm": b} for p, s, a, b in self.slow],
            "scanner_events": [{"t_s": round(t, 4), "on": on, "pass": p, "segment": s}
                               for t, on, p, s in self.events],
        }


@dataclass(frozen=True)
class ClearanceFigures:
    """The smallest clearance of the trajectory: distance (m, negative: a penetration depth),
    where (t s, move kind, pass, segment), the two bodies; wanted: what it was held to (m);
    evaluated: the samples whose distances were evaluated."""

    distance: float
    t: float
    move: str
    pass_no: int
    segment_no: int
    bodies: tuple[str, str]
    wanted: float
    evaluated: int

    def to_dict(self) -> dict:
        return {"min_clearance_mm": round(self.distance * 1e3, 3),
                "min_clearance_at": {"t_s": round(self.t, 4), "move": self.move, "pass": self.pass_no,
                                     "segment": self.segment_no, "bodies": list(self.bodies)},
                "clearance_mm": round(self.wanted * 1e3, 3),
                "collision_samples_evaluated": self.evaluated}


def robot_sections(robot: RobotFigures, timing: TimingFigures, clearance: ClearanceFigures | None) -> dict:
    """The robot's part of the JSON report: the joint path's, the timing's and the clearance's
    figures (none where the trajectory was not checked), in that order."""
    return {**robot.to_dict(), **timing.to_dict(), **({} if clearance is None else clearance.to_dict())}
