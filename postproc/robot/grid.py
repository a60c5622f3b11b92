"""The placement of arms without a closed-form IK (:func:`~postproc.robot.placement.place_part`
for the others): a few positions in front of the robot, each solved in full."""

from __future__ import annotations

import math

import numpy as np

from ..errors import CheckError
from ..model import JointPath, ScanPath
from .arm import Robot
from .branches import solve_path
from .cell import Motion, pose
from .placement import Placement, PlacementError, align


def place_on_grid(robot: Robot, path: ScanPath, tool: np.ndarray, motion: Motion,
                  home: np.ndarray | None, links, up) -> tuple[Placement, JointPath]:
    """Placement for arms without a closed-form IK: a few positions in front of the robot,
    solved in full with the numeric IK; the one farthest from the limits wins (collisions are
    judged on the timed trajectory only)."""
    if up is None:
        beam = path.beam_axis.mean(axis=0)
        up = -beam / np.linalg.norm(beam)
    rest = align(np.asarray(up, float), np.array([0.0, 0.0, 1.0]))
    pts = path.position @ rest[:3, :3].T
    centre = np.r_[0.5 * (pts.min(axis=0) + pts.max(axis=0))[:2], pts[:, 2].max()]
    reach = robot.reach
    shoulder = float(robot.fk(robot.home)[0, 2, 3])
    best, tried, feasible, failure = None, 0, 0, None
    for yaw in (0.0, math.pi / 2):
        for fx in (0.45, 0.55, 0.65, 0.35, 0.75):
            for dz in (-0.35, -0.2, -0.05, -0.5):
                tried += 1
                placed = (pose((fx * reach, 0.0, shoulder + dz * reach), (0.0, 0.0, yaw))
                          @ pose(-centre, (0, 0, 0)) @ rest)
                try:
                    jp = solve_path(robot, path, placed, tool, motion, home, links)
                except CheckError as exc:
                    failure = failure or exc
                    continue
                feasible += 1
                score = min(float(jp.limit_margin.min()), float(jp.wrist.min()))
                if best is None or score > best[0] + 1e-9:
                    best = (score, placed, jp, (fx * reach, shoulder + dz * reach, yaw))
    if best is None:
        raise PlacementError(f"no automatic placement lets the robot scan the whole path; the first "
                             f"tried fails at {failure}", stage="placement")
    score, placed, jp, (x, z, yaw) = best
    what = (f"scanned side up, its path's centre {x * 1e3:.0f} mm in front of axis 1 and its top at "
            f"z = {z * 1e3:.0f} mm, turned {math.degrees(yaw):.0f}° about z; the path keeps "
            f"{math.degrees(float(jp.limit_margin.min())):.1f}° from the joint limits and "
            f"{math.degrees(float(jp.wrist.min())):.1f}° from the wrist singularity")
    return Placement(placed, what, tried, feasible), jp
