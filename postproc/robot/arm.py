"""Robot models: URDF + limits files, Pinocchio kinematics, closed-form and numeric IK.

A model is a folder with ``robot.urdf`` (kinematics, joint position and velocity limits, a
frame named ``flange`` equal to the controller's mechanical-interface frame) and
``limits.yaml`` (acceleration and jerk limits, controller dialect, Euler convention, home).
The shipped models live in the package's ``robots/`` folder; ``load_robot`` also takes the
path of such a folder.

Joint values are the controller's joint values, in radians. Poses are flange poses in the
robot base frame, (4, 4) homogeneous matrices in metres.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..resources import data_dir
from . import opw
from .closed import derive
from .opw import N_BRANCHES, NotOPW, OPWParams
from .ur import URParams

# yaml and pinocchio are imported where used: heavy to load, and `import postproc` stays fast

#: the controller names of the CLI and their default model
ALIASES = {"melfa": "rv-7frl", "kuka": "kr6-r900-sixx", "abb": "irb120", "fanuc": "lrmate200id",
           "ur": "ur5e", "robodk": "kr6-r900-sixx"}


def robots_dir() -> Path:
    return data_dir("robots")


def list_robots() -> list[str]:
    """Names of the shipped robot models."""
    return sorted(p.name for p in robots_dir().iterdir() if (p / "robot.urdf").is_file())


def load_robot(name: str | os.PathLike) -> Robot:
    """Load a shipped model by name (or controller alias), or a model folder by path."""
    text = os.fspath(name)
    folder = Path(text)
    if not (folder / "robot.urdf").is_file():
        key = ALIASES.get(text, text)
        folder = robots_dir() / key
        if not (folder / "robot.urdf").is_file():
            raise InputError(f"unknown robot model {text!r}; shipped models: "
                             f"{', '.join(list_robots())} (or a folder with robot.urdf and "
                             "limits.yaml)", stage="robot")
    return Robot(folder)


@dataclass(frozen=True)
class Limits:
    """Per-joint limits, (6,) each: position lower/upper (rad), velocity (rad/s),
    acceleration (rad/s²), jerk (rad/s³)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


class Robot:
    """A 6-axis arm: limits, forward kinematics (Pinocchio) and inverse kinematics.

    The IK is closed-form (:mod:`.closed`) when the chain is ortho-parallel with a spherical
    wrist (OPW) or a Universal Robots arm whose limits.yaml gives UR's DH table (``ur_dh``) —
    checked at load time against Pinocchio on random configurations — and damped least
    squares on Pinocchio otherwise.
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        import yaml

        self.folder = Path(folder)
        self.name = self.folder.name
        urdf = self.folder / "robot.urdf"
        limits_file = self.folder / "limits.yaml"
        try:
            self.urdf_text = urdf.read_text()
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's where installed: 9× faster
            meta = yaml.load(limits_file.read_text(), Loader=loader) if limits_file.exists() else {}
        except (OSError, yaml.YAMLError) as exc:
            raise InputError(f"cannot read the robot files ({exc})", file=str(self.folder),
                             stage="robot") from exc
        meta = meta or {}
        self.title: str = str(meta.get("title", self.name))
        self.vendor: str = str(meta.get("vendor", ""))
        self.dialect: str = str(meta.get("dialect", ""))
        self.euler: str = str(meta.get("euler", ""))
        try:
            model = self.model
        except (ValueError, RuntimeError) as exc:  # Pinocchio's word for a broken URDF
            raise InputError(f"not a valid URDF robot model ({str(exc).strip()[:160]})", file=str(urdf),
                             stage="robot") from None
        placements = [np.r_[m.translation, m.rotation.ravel()] for m in model.jointPlacements]
        if not all(np.isfinite(p).all() for p in placements):
            raise InputError("a joint's origin in the URDF is not a finite number (NaN or infinite)",
                             file=str(urdf), stage="robot")
        if model.nq != 6:
            raise InputError(f"the URDF has {model.nq} joints; scanpost drives 6-axis arms",
                             file=str(urdf), stage="robot")
        if not model.existFrame("flange"):
            raise InputError("the URDF has no frame named 'flange'", file=str(urdf), stage="robot")
        vel = np.asarray(model.velocityLimit, float)
        acc = self._six(meta, "acceleration", vel * 2.0, limits_file)
        jerk = self._six(meta, "jerk", acc * 10.0, limits_file)
        if not (np.isfinite(vel).all() and (vel > 0).all()):
            raise InputError("every joint needs a positive velocity limit", file=str(urdf), stage="robot")
        lower, upper = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
        if not (np.isfinite(lower).all() and np.isfinite(upper).all() and (lower < upper).all()):
            raise InputError("every joint needs finite limits, lower below upper", file=str(urdf), stage="robot")
        self.limits = Limits(lower=np.asarray(model.lowerPositionLimit, float).copy(),
                             upper=np.asarray(model.upperPositionLimit, float).copy(),
                             velocity=vel.copy(), acceleration=acc, jerk=jerk)
        for a in (self.limits.lower, self.limits.upper, self.limits.velocity,
                  self.limits.acceleration, self.limits.jerk):
            a.flags.writeable = False
        self.home = np.radians(np.asarray(meta.get("home_deg", [0.0] * 6), float))
        if self.home.shape != (6,) or ((self.home < self.limits.lower) | (self.home > self.limits.upper)).any():
            raise InputError("home_deg must be six joint values within the limits", file=str(limits_file),
                             stage="robot")
        self.opw = self._derive_opw()
        self.closed = self._derive_closed(meta.get("ur_dh"), limits_file)

    @property
    def kind(self) -> str:
        """``a MELFA robot``, ``a KRL robot``, … or what its limits.yaml leaves out."""
        return (f"a {self.dialect.upper()} robot" if self.dialect else
                "a robot of no controller language (its limits.yaml gives no dialect)")

    @staticmethod
    def _six(meta: dict, key: str, default: np.ndarray, file: Path) -> np.ndarray:
        value = meta.get(key)
        if value is None:
            return default
        try:
            arr = np.asarray(value, float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.shape != (6,) or not (np.isfinite(arr).all() and (arr > 0).all()):
            raise InputError(f"{key} must be six positive numbers (joints 1..6)", file=str(file),
                             stage="robot")
        return arr

    # ------------------------------------------------------------------ Pinocchio
    @cached_property
    def model(self):
        import pinocchio as pin

        return pin.buildModelFromXML(self.urdf_text)

    @cached_property
    def _flange_id(self) -> int:
        return self.model.getFrameId("flange")

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Flange poses (N, 4, 4) in the base frame for joint values q (N, 6), Pinocchio."""
        import pinocchio as pin

        q = np.atleast_2d(np.asarray(q, float))
        data = self.model.createData()
        out = np.empty((len(q), 4, 4))
        for i, qi in enumerate(q):
            pin.framesForwardKinematics(self.model, data, qi)
            out[i] = data.oMf[self._flange_id].homogeneous
        return out

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Flange Jacobians (N, 6, 6): rows (v, ω) of the flange origin in base-frame axes."""
        import pinocchio as pin

        q = np.atleast_2d(np.asarray(q, float))
        data = self.model.createData()
        out = np.empty((len(q), 6, 6))
        for i, qi in enumerate(q):
            out[i] = pin.computeFrameJacobian(self.model, data, qi, self._flange_id,
                                              pin.LOCAL_WORLD_ALIGNED)
        return out

    def manipulability(self, q: np.ndarray) -> np.ndarray:
        """Yoshikawa manipulability sqrt(det(J Jᵀ)) of the position part, (N,) m³."""
        jv = self.jacobian(q)[:, :3, :]
        return np.sqrt(np.clip(np.linalg.det(jv @ np.swapaxes(jv, 1, 2)), 0, None))

    # ------------------------------------------------------------------ OPW
    def _derive_opw(self) -> OPWParams | None:
        import pinocchio as pin

        model, data = self.model, self.model.createData()
        q0 = np.zeros(6)
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, self._flange_id, pin.WORLD)
        axes = jac[3:].T.copy()
        points = np.cross(axes, jac[:3].T)  # the point of each axis nearest the origin
        # a point on the axis at the joint origin is more telling for offsets along the axis
        for j in range(6):
            origin = data.oMi[j + 1].translation
            points[j] = points[j] + axes[j] * (axes[j] @ (origin - points[j]))
        try:
            params = opw.derive(axes, points, data.oMf[self._flange_id].homogeneous)
        except NotOPW:
            return None
        rng = np.random.default_rng(0)
        q = rng.uniform(self.limits.lower, self.limits.upper, (50, 6))
        if np.abs(opw.fk(params, q) - self.fk(q)).max() > 1e-9:
            return None
        return params

    def _derive_closed(self, table, file: Path):
        """The closed form (:mod:`.closed`): OPW, or UR from limits.yaml's ``ur_dh`` (UR's DH
        table: d1, a2, a3, d4, d5, d6 in m), which must then match the URDF."""
        if table is None or self.opw is not None:
            return derive(self)
        try:
            values = [float(v) for v in table]
        except (TypeError, ValueError):
            values = []
        if len(values) != 6 or not all(math.isfinite(v) for v in values):
            raise InputError("ur_dh must be UR's DH table: six numbers d1, a2, a3, d4, d5, d6 in m",
                             file=str(file), stage="robot")
        closed = derive(self, URParams(*values))
        if closed is None:
            raise InputError("ur_dh does not match the URDF's kinematics (Pinocchio's FK differs by more "
                             "than 1e-9 m)", file=str(file), stage="robot")
        return closed

    @property
    def reach(self) -> float:
        """Reach, m (:attr:`.closed.ClosedForm.reach`; without a closed form, the flange's
        distance from the base at home)."""
        if self.closed is not None:
            return self.closed.reach
        return float(max(np.linalg.norm(self.fk(self.home)[0, :3, 3]), 0.0))

    def fk_fast(self, q: np.ndarray) -> np.ndarray:
        """Vectorised FK (closed form where there is one; Pinocchio otherwise), (N, 4, 4)."""
        return self.closed.fk(q) if self.closed is not None else self.fk(q)

    @cached_property
    def copies(self) -> np.ndarray:
        """(6,) how many 2π-copies of a joint value the joint range holds at most (a value
        exactly on both ends of a range of whole turns, such as ±360°, keeps one of them)."""
        span = self.limits.upper - self.limits.lower
        return np.maximum(np.ceil(span / (2 * math.pi) - 1e-9), 1).astype(int)

    @cached_property
    def branch_config(self) -> np.ndarray:
        """(B,) arm configuration (0..7: 4·shoulder + 2·elbow + wrist) of each closed-form IK
        branch (the numeric IK of non-OPW arms returns one branch, not these)."""
        return np.repeat(np.arange(N_BRANCHES), int(np.prod(self.copies)))

    def ik(self, poses: np.ndarray) -> np.ndarray:
        """All IK solutions within the joint limits, (N, B, 6), NaN where a branch does not
        exist. Branch b has arm configuration ``branch_config[b]``; branches of the same
        configuration differ by 2π turns of joints whose range exceeds a full turn."""
        poses = np.asarray(poses, float).reshape(-1, 4, 4)
        if self.closed is None:
            return self.ik_numeric(poses)[:, None, :]
        base = self.closed.ik(poses)  # (N, 8, 6) in (−π, π]
        lo, hi = self.limits.lower, self.limits.upper
        eps = 1e-9
        two_pi = 2 * math.pi
        first = base + two_pi * np.ceil((lo - eps - base) / two_pi)  # lowest turn ≥ lower
        turns = self._turns  # (C, 6)
        n, grid = len(poses), tuple(int(c) for c in self.copies)
        ok = (first <= hi + eps).all(-1).reshape((n, N_BRANCHES) + (1,) * 6)  # False for NaN
        for j in np.flatnonzero(self.copies > 1):  # copy k of joint j inside the range?
            inside = first[:, :, j, None] + two_pi * np.arange(grid[j]) <= hi[j] + eps
            ok = ok & inside.reshape((n, N_BRANCHES) + tuple(grid[j] if i == j else 1 for i in range(6)))
        ok = np.broadcast_to(ok, (n, N_BRANCHES) + grid).reshape(n, N_BRANCHES, -1)
        # one broadcast pass writes the (N, 8, C, 6) result; invalid rows become NaN
        q = np.where(ok[..., None], first[:, :, None, :], np.nan)
        q += two_pi * turns
        return q.reshape(len(poses), -1, 6)

    @cached_property
    def _turns(self) -> np.ndarray:
        """(C, 6) the 2π-turn count of each joint in each copy, all combinations."""
        grids = np.meshgrid(*[np.arange(c) for c in self.copies], indexing="ij")
        return np.stack([g.reshape(-1) for g in grids], -1).astype(float)

    def ik_numeric(self, poses: np.ndarray, seed: np.ndarray | None = None,
                   iterations: int = 200, tol: float = 1e-10) -> np.ndarray:
        """Damped-least-squares IK on Pinocchio, one solution per pose (N, 6), NaN where it
        does not converge within the limits. Each pose starts from ``seed`` (N, 6), from the
        previous pose's solution, or from home."""
        import pinocchio as pin

        poses = np.asarray(poses, float).reshape(-1, 4, 4)
        model, data = self.model, self.model.createData()
        out = np.full((len(poses), 6), np.nan)
        q = self.home.copy()
        for i, target in enumerate(poses):
            if seed is not None:
                q = np.asarray(seed[i], float).copy()
            goal = pin.SE3(target[:3, :3], target[:3, 3])
            for _ in range(iterations):
                pin.framesForwardKinematics(model, data, q)
                err = pin.log6(data.oMf[self._flange_id].actInv(goal)).vector
                if err @ err < tol * tol:
                    break
                jac = pin.computeFrameJacobian(model, data, q, self._flange_id, pin.LOCAL)
                damping = 1e-6 + 1e-2 * min(1.0, float(err @ err))
                dq = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), err)
                q = np.clip(q + dq, self.limits.lower, self.limits.upper)
            else:
                continue
            out[i] = q
        return out

    def describe(self) -> dict:
        """Name, reach (mm) and limits (deg, deg/s, deg/s², deg/s³) for listings."""
        lim = self.limits
        return {"model": self.name, "title": self.title, "dialect": self.dialect,
                "reach_mm": round(self.reach * 1e3, 1),
                "ik": f"closed-form ({self.closed.family})" if self.closed is not None else "numeric (DLS)",
                "lower_deg": np.round(np.degrees(lim.lower), 2).tolist(),
                "upper_deg": np.round(np.degrees(lim.upper), 2).tolist(),
                "velocity_deg_s": np.round(np.degrees(lim.velocity), 1).tolist(),
                "acceleration_deg_s2": np.round(np.degrees(lim.acceleration), 1).tolist(),
                "jerk_deg_s3": np.round(np.degrees(lim.jerk), 0).tolist()}


def posture(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arm posture of joint vectors q (N, 6): (front, elbow_up), bool (N,) each.

    front: the wrist centre is in front of axis 1 (on the side the arm points to at zero).
    elbow_up: the elbow is above the line from axis 2 to the wrist centre (seen with the arm
    reaching forward). Needs the closed-form (OPW) model.
    """
    if robot.opw is None:
        raise InputError("posture flags need a closed-form (OPW) robot model", stage="program")
    p = robot.opw
    t = np.atleast_2d(q) * p.sign + p.offset
    k = np.hypot(p.a2, p.c3)
    psi3 = np.arctan2(p.a2, p.c3)
    wx = p.c2 * np.sin(t[:, 1]) + k * np.sin(t[:, 1] + t[:, 2] + psi3)  # wrist − axis 2
    wz = p.c2 * np.cos(t[:, 1]) + k * np.cos(t[:, 1] + t[:, 2] + psi3)
    ex, ez = p.c2 * np.sin(t[:, 1]), p.c2 * np.cos(t[:, 1])           # elbow − axis 2
    front = p.a1 + wx > 0
    cross = wx * ez - wz * ex
    elbow_up = np.where(front, cross > 0, cross < 0)
    return front, elbow_up
