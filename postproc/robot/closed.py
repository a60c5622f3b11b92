"""The closed-form kinematics of a robot model, whichever family its arm is of.

Two families are solved in closed form, each with 8 branches numbered 4·shoulder + 2·elbow +
wrist: ortho-parallel arms with a spherical wrist (:mod:`.opw`: MELFA, KUKA, ABB, FANUC) and
the Universal Robots arms (:mod:`.ur`, whose wrist is not spherical). :func:`derive` finds
which one a model is — the parameters checked against Pinocchio's FK of its URDF on random
joints — and the pipeline talks to either through :class:`ClosedForm`: IK, FK, the reach,
the wrist's bend (its singularity) and points along the arm for the placement search's
keep-out proxies. Joint values are the controller's, rad; poses are flange poses in the
robot base frame, (4, 4), m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import opw, ur
from .opw import OPWParams
from .ur import URParams, _dh


@dataclass(frozen=True)
class ClosedForm:
    """A closed-form solver: ``family`` "OPW" or "UR" and its parameters."""

    family: str
    params: OPWParams | URParams

    def ik(self, poses: np.ndarray) -> np.ndarray:
        """Every solution (N, 8, 6) in (−π, π] of the flange poses (N, 4, 4), limits aside;
        NaN where a branch does not exist."""
        return (opw if self.family == "OPW" else ur).ik(self.params, poses)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Flange poses (N, 4, 4) of joints q (N, 6), vectorised."""
        return (opw if self.family == "OPW" else ur).fk(self.params, q)

    @property
    def reach(self) -> float:
        """Reach, m: from axis 1 to the wrist centre with the arm stretched (OPW: the
        datasheet's reach), or from the shoulder to the wrist-2 point (UR: 0.917 m for the
        UR5e, whose datasheet says 0.85 m to the flange)."""
        p = self.params
        if isinstance(p, OPWParams):
            return p.reach
        return abs(p.a2) + abs(p.a3) + p.d5

    @property
    def shoulder(self) -> float:
        """Height of axis 2 above the base frame, m."""
        p = self.params
        return p.c1 if isinstance(p, OPWParams) else p.d1

    def bend(self, q: np.ndarray) -> np.ndarray:
        """The wrist's bend θ5 (rad) of joints q (..., 6): the wrist is singular where its
        sine is 0."""
        p = self.params
        if isinstance(p, OPWParams):
            return q[..., 4] * p.sign[4] + p.offset[4]
        return q[..., 4]

    def wrist_margin(self, q: np.ndarray) -> np.ndarray:
        """|θ5| folded into [0, π/2]: the distance to the wrist singularity, rad."""
        return np.abs(np.arcsin(np.clip(np.sin(self.bend(q)), -1, 1)))

    def arm_points(self, q: np.ndarray) -> np.ndarray:
        """(..., 5, 3) points along the arm for joints q (..., 6), base frame, m: the shoulder,
        the elbow, the wrist (OPW: its centre; UR: the wrist-2 point) and halfway between."""
        p = self.params
        if isinstance(p, OPWParams):
            t = q[..., :3] * p.sign[:3] + p.offset[:3]
            c1, s1 = np.cos(t[..., 0]), np.sin(t[..., 0])
            k, psi = math.hypot(p.a2, p.c3), math.atan2(p.a2, p.c3)
            x = np.stack([np.full_like(c1, p.a1), p.a1 + p.c2 * np.sin(t[..., 1]),
                          p.a1 + p.c2 * np.sin(t[..., 1]) + k * np.sin(t[..., 1] + t[..., 2] + psi)], -1)
            z = np.stack([np.full_like(c1, p.c1), p.c1 + p.c2 * np.cos(t[..., 1]),
                          p.c1 + p.c2 * np.cos(t[..., 1]) + k * np.cos(t[..., 1] + t[..., 2] + psi)], -1)
            pts = np.stack([c1[..., None] * x - s1[..., None] * p.b, s1[..., None] * x + c1[..., None] * p.b, z], -1)
        else:
            shape = q.shape[:-1]
            flat = q.reshape(-1, 6)
            frame = np.broadcast_to(np.eye(4), (len(flat), 4, 4))
            found = []
            for j, (d, a, alpha) in enumerate(p.table[:4]):
                frame = frame @ _dh(flat[:, j], d, a, alpha)
                if j == 0:
                    found.append(frame[:, :3, 3])  # the shoulder (frame 1: axis 2 at d1)
                elif j == 1:
                    found.append(frame[:, :3, 3])  # the elbow
                elif j == 3:
                    found.append(frame[:, :3, 3] + p.d5 * frame[:, :3, 2])  # the wrist-2 point
            pts = np.stack(found, 1).reshape(shape + (3, 3))
        mid = 0.5 * (pts[..., :2, :] + pts[..., 1:, :])
        return np.concatenate([pts, mid], axis=-2)


def derive(robot, ur_table: URParams | None = None) -> ClosedForm | None:
    """The closed form of ``robot`` (an :class:`~postproc.robot.arm.Robot` with its Pinocchio
    model): OPW where its axes are ortho-parallel with a spherical wrist, else UR where
    ``ur_table`` (its limits.yaml's ``ur_dh``) is given; each must match Pinocchio's FK to
    1e-9 m on 50 random joint vectors. None where neither does."""
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.limits.lower, robot.limits.upper, (50, 6))
    if robot.opw is not None:
        return ClosedForm("OPW", robot.opw)
    if ur_table is not None:
        solver = ClosedForm("UR", ur_table)
        if np.abs(solver.fk(q) - robot.fk(q)).max() <= 1e-9:
            return solver
    return None
