"""The linking moves' targets: home, the via poses around each run, and the crossings.

Around every run the robot goes through the via poses of :mod:`postproc.robot.links` (the
approach and retract along the beam axis, the rise to the clearance height and the descent),
each in the run's arm configuration. Between one run's last via and the next run's first the
robot crosses in a joint move — a straight line in joint space (ruckig, phase-synchronised),
which is not a straight line for the scanner: it may sag. Each crossing is therefore followed
with the forward kinematics, and where the scanner origin sinks more than ``SAG`` below the
lower of its two ends, a via is put at the middle — the Cartesian midpoint of the two ends,
raised to the higher end, solved with the joints that make the longer of its two joint moves
the shortest — and both halves are followed again, so that the scanner crosses at its
clearance height. Where the arm changes its configuration between two runs (the shoulder or
the elbow branch: J1 or J2 and J3 swing far, and the wrist may fold onto the forearm on the
way), the crossing goes through home, where the arm stands clear of the part. The program
(:mod:`postproc.emit.program`) and the timing (:mod:`postproc.motion.timing`) use the same
targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CheckError
from ..model import JointPath, runs_of
from ..robot.branches import via_poses
from ..robot.links import RunLinks

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: how far the scanner origin may sink below the lower end of a crossing, m
SAG = 0.005
#: samples along a crossing, and halvings at most
_SAMPLES = 24
_DEPTH = 4


@dataclass(frozen=True)
class Via:
    """One target of the linking moves: joints q (6,) rad, the TCP pose (4, 4) in the base
    frame (None for home), and what it is for, in words (the program's comment)."""

    q: np.ndarray
    pose: np.ndarray | None
    what: str


@dataclass(frozen=True)
class RunVias:
    """The linking targets of one run: ``before`` from the previous run's last via (or home)
    to its approach pose, the crossing's vias first; ``after`` its retract and rise."""

    before: list[Via]
    after: list[Via]


def _nearest(robot, flange: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """The IK solution of one flange pose nearest q_ref (any configuration), or None."""
    if robot.closed is None:
        sol = robot.ik_numeric(flange[None], seed=q_ref[None])[0]
        return None if np.isnan(sol).any() else sol
    sol = robot.ik(flange[None])[0]
    ok = ~np.isnan(sol[:, 0])
    if not ok.any():
        return None
    d = np.abs(sol[ok] - q_ref).max(axis=1)
    return sol[ok][int(np.argmin(d))]


def _between(robot, flange: np.ndarray, qa: np.ndarray, qb: np.ndarray) -> np.ndarray | None:
    """The IK solution of one flange pose whose longer joint move, from qa and on to qb, is the
    shortest (max-norm), or None."""
    if robot.closed is None:
        return _nearest(robot, flange, 0.5 * (qa + qb))
    sol = robot.ik(flange[None])[0]
    sol = sol[~np.isnan(sol[:, 0])]
    if not len(sol):
        return None
    d = np.maximum(np.abs(sol - qa).max(axis=1), np.abs(sol - qb).max(axis=1))
    return sol[int(np.argmin(d))]


def run_vias(robot, joints: JointPath, rows: np.ndarray, links, approach: float) -> tuple[list[Via], list[Via]]:
    """The via poses of one run before its start and after its end, in its configuration."""
    tool_inv = np.linalg.inv(joints.tool)
    if links is None:
        links = RunLinks(((approach, 0.0),), ((approach, 0.0),))
    out = []
    for row, pairs, names in ((rows[0], links.before, ["down from the clearance height", "approach"]),
                              (rows[-1], links.after, ["retract", "up to the clearance height"])):
        off = np.array([b for b, _ in pairs])
        rise = np.array([h * np.asarray(links.up) for _, h in pairs]).reshape(-1, 3)
        poses = via_poses(np.repeat(joints.tcp[row][None], len(pairs), axis=0), joints.part_pose, off, rise)
        if len(pairs) == 1:  # no rise: the approach (before) or the retract (after) only
            names = names[1:] if row == rows[0] else names[:1]
        vias = []
        for pose, what in zip(poses, names):
            q = _nearest(robot, pose @ tool_inv, joints.q[row])
            if q is None:
                raise CheckError("a via pose of the linking moves (approach, retract or the rise to the "
                                 "clearance height) is out of reach", stage="timing",
                                 pass_index=int(joints.pass_index[row]) + 1)
            vias.append(Via(q=q, pose=pose, what=what))
        out.append(vias)
    return out[0], out[1]


def plan_links(robot, joints: JointPath, standoff: float, approach: float = 0.05
               ) -> tuple[list[RunVias], list[Via]]:
    """The linking targets of a joint path: per run its :class:`RunVias`, and the targets
    after the last run up to home (the last is home). See the module docstring."""
    runs = runs_of(joints.pass_index, joints.segment_index)
    links = joints.links or [None] * len(runs)
    up = joints.part_pose[:3, :3] @ np.asarray(links[0].up if links[0] is not None else (0.0, 0.0, 1.0))
    per_run = [run_vias(robot, joints, rows, lk, approach) for rows, lk in zip(runs, links)]
    out = []
    last = Via(q=joints.home, pose=None, what="home")
    for k, ((before, after), rows) in enumerate(zip(per_run, runs)):
        first = before[0] if before else Via(q=joints.q[rows[0]], pose=joints.tcp[rows[0]], what="run-in start")
        cross = crossing(robot, joints.tool, standoff, up, last, first, joints.home, park=k in joints.parked)
        out.append(RunVias(before=cross + before, after=after))
        last = after[-1] if after else Via(q=joints.q[rows[-1]], pose=joints.tcp[rows[-1]], what="run-out end")
    home = Via(q=joints.home, pose=None, what="home")
    return out, crossing(robot, joints.tool, standoff, up, last, home, joints.home) + [home]


def _arm(robot, q: np.ndarray) -> int | None:
    """The shoulder and elbow branch (2·shoulder + elbow) of joints q (6,), None without a
    closed form."""
    if robot.closed is None:
        return None
    sol = robot.closed.ik(robot.fk_fast(q[None]))[0]  # (8, 6) in (−π, π]
    d = np.abs((sol - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    return int(np.nanargmin(d)) >> 1 if not np.isnan(d).all() else None


def crossing(robot, tool: np.ndarray, standoff: float, up: np.ndarray, a: Via, b: Via,
             home: np.ndarray | None = None, park: bool = False) -> list[Via]:
    """The vias to put between ``a`` and ``b`` so that the scanner origin does not sink more
    than ``SAG`` below the lower of the two along the joint moves; through ``home`` where the
    arm would change its shoulder or elbow branch on the way, or where ``park`` asks it (module
    docstring)."""
    vias = _crossing(robot, tool, standoff, up, a, b)
    if home is None or np.allclose(a.q, home) or np.allclose(b.q, home):
        return vias
    if not park and len({_arm(robot, v.q) for v in (a, *vias, b)}) <= 1:
        return vias
    why = "a collision on the crossing" if park else "the arm changes its configuration"
    park = Via(q=np.array(home, float), pose=robot.fk_fast(np.atleast_2d(home))[0] @ tool,
               what=f"through home ({why})")
    return crossing(robot, tool, standoff, up, a, park) + [park] + crossing(robot, tool, standoff, up, park, b)


def _crossing(robot, tool: np.ndarray, standoff: float, up: np.ndarray, a: Via, b: Via) -> list[Via]:
    """The crossing's vias against the sag alone (:func:`crossing`)."""
    back = np.eye(4)
    back[2, 3] = -standoff
    scanner = tool @ back  # flange → scanner origin

    def origin(q: np.ndarray) -> np.ndarray:
        return (robot.fk_fast(np.atleast_2d(q)) @ scanner)[:, :3, 3]

    def split(a: Via, b: Via, depth: int) -> list[Via]:
        s = np.linspace(0.0, 1.0, _SAMPLES + 1)[:, None]
        h = origin(a.q + s * (b.q - a.q)) @ up
        if h.min() >= min(h[0], h[-1]) - SAG or depth >= _DEPTH:
            return []
        pa = a.pose if a.pose is not None else robot.fk_fast(a.q[None])[0] @ tool
        pb = b.pose if b.pose is not None else robot.fk_fast(b.q[None])[0] @ tool
        mid = _midpose(pa, pb)
        mid[:3, 3] += (max(h[0], h[-1]) - float(origin_of(mid, standoff) @ up)) * up
        q = _between(robot, mid @ np.linalg.inv(tool), a.q, b.q)
        if q is None:
            return []
        m = Via(q=q, pose=mid, what="across at the clearance height")
        return split(a, m, depth + 1) + [m] + split(m, b, depth + 1)

    return split(a, b, 0)


def origin_of(tcp: np.ndarray, standoff: float) -> np.ndarray:
    """(3,) the scanner origin of a TCP pose (the standoff back along its z)."""
    return tcp[:3, 3] - standoff * tcp[:3, 2]


def _midpose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(4, 4) halfway from pose a to pose b: positions averaged, rotations slerped."""
    from scipy.spatial.transform import Rotation, Slerp

    rots = Rotation.from_matrix(np.stack([a[:3, :3], b[:3, :3]]))
    out = np.eye(4)
    out[:3, :3] = Slerp([0.0, 1.0], rots)([0.5]).as_matrix()[0]
    out[:3, 3] = 0.5 * (a[:3, 3] + b[:3, 3])
    return out
