"""IK stage over a whole path: TCP poses, branch choice per pass, checks, part placement.

For each pass the robot keeps one arm configuration (shoulder, elbow, wrist: no flip inside
a pass) and one laser orientation (the scanner may be turned 180° about its beam axis; the
laser line is symmetric). Along the pass the joints are unwrapped so that J4 and J6 turn
continuously, and one whole number of turns per joint brings the pass inside the limits.
Among the feasible choices a dynamic programme over the passes minimises

    joint travel along the passes and between them (rad, summed over joints)
    + soft penalties near joint limits (within 15°) and near the wrist singularity (20°),

starting and ending at home. Checks, each naming pass, point and joint: reach, joint limits
with a margin, wrist singularity |θ5| ≥ threshold, continuity (joint step between
neighbouring points ≤ bound). The continuity bound (30° by default) catches a change of
branch, which moves a joint by tens of degrees at once; it lets through the quick turns of
the raw ISOvScan orientation where a pass meets the outline (about 10° from one driven point
to the next), which the conditioning stage smooths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CheckError
from ..model import JointPath, ScanPath
from .arm import Robot
from .cell import Motion
from .links import RunLinks

SOFT_LIMIT = math.radians(15.0)
SOFT_WRIST = math.radians(20.0)


def tcp_poses(path: ScanPath, part_pose: np.ndarray, flipped: bool = False) -> np.ndarray:
    """(N, 4, 4) TCP poses in the robot base frame: z = VC, x = ±VL, origin CE."""
    z = path.beam_axis
    x = -path.laser_dir if flipped else path.laser_dir
    out = np.zeros((len(z), 4, 4))
    out[:, :3, 0], out[:, :3, 1], out[:, :3, 2] = x, np.cross(z, x), z
    out[:, :3, 3] = path.position
    out[:, 3, 3] = 1.0
    return part_pose @ out


@dataclass(frozen=True)
class _Candidate:
    """One way to run a pass: configuration, laser flip, joint values and its cost."""

    config: int
    flipped: bool
    q: np.ndarray
    cost: float
    margin: np.ndarray
    wrist: np.ndarray


@dataclass(frozen=True)
class _Failure:
    """Why a configuration cannot run a pass: how far it got and what stopped it."""

    point: int
    message: str


def _wrist_angle(robot: Robot, q: np.ndarray) -> np.ndarray:
    """|θ5| folded into [0, π/2]: the distance to the wrist singularity (θ5 = 0 or π)."""
    if robot.closed is not None:
        return robot.closed.wrist_margin(q)
    return np.abs(np.arcsin(np.clip(np.sin(q[..., 4]), -1, 1)))


def _margins(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(n, 6) distance of each joint to its nearer limit, rad."""
    return np.minimum(q - robot.limits.lower, robot.limits.upper - q)


def _plan_pass(robot: Robot, q_branch: np.ndarray, motion: Motion, rows: np.ndarray,
               flange: np.ndarray, q_back: np.ndarray | None = None,
               ends: np.ndarray | None = None, segment: np.ndarray | None = None) -> _Candidate | _Failure:
    """Make one configuration's joint values over a pass feasible, or say why not.

    q_branch: (n, 6) the configuration's closed-form solutions in (−π, π] at each point.
    q_back: (m, 6) the same configuration's solutions at the via poses of the pass's runs
    (the TCP backed off along the beam axis: approach, retract, the rise to the clearance
    height); ends: (m,) the point of the pass each via pose backs off from. They must be
    reachable within the limits too. segment: (n,) the segment of each point; the joints may
    jump between segments (a linking move joins them).
    """
    lo, hi = robot.limits.lower + motion.joint_margin, robot.limits.upper - motion.joint_margin
    missing = np.flatnonzero(np.isnan(q_branch[:, 0]))
    if len(missing):
        i = int(missing[0])
        p = flange[rows[i], :3, 3] * 1e3
        return _Failure(i, f"out of reach in this arm configuration (flange at "
                           f"{p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f} mm)")
    q = np.unwrap(q_branch, axis=0)
    steps = np.abs(np.diff(q, axis=0))
    if segment is not None:
        steps[np.diff(segment) != 0] = 0.0  # between segments: a linking move
    big = np.argwhere(steps > motion.max_joint_step)
    wrist = _wrist_angle(robot, q)
    near = np.flatnonzero(wrist < motion.singularity)
    first_big = int(big[0, 0]) + 1 if len(big) else len(q)
    first_near = int(near[0]) if len(near) else len(q)
    if first_near < len(q) and first_near <= first_big:
        return _Failure(first_near, f"joint 5 at {math.degrees(wrist[first_near]):.2f}° from the "
                                    f"wrist singularity (keep ≥ {math.degrees(motion.singularity):g}°)")
    if first_big < len(q):
        j = int(big[0, 1])
        return _Failure(first_big, f"joint {j + 1} jumps {math.degrees(steps[first_big - 1, j]):.1f}° "
                                   f"between neighbouring points (bound "
                                   f"{math.degrees(motion.max_joint_step):g}°)")
    # one number of turns per joint to fit the whole pass inside the limits, centred
    two_pi = 2 * math.pi
    k_lo = np.ceil((lo - q.min(axis=0)) / two_pi - 1e-12)
    k_hi = np.floor((hi - q.max(axis=0)) / two_pi + 1e-12)
    bad = np.flatnonzero(k_lo > k_hi)
    if len(bad):
        j = int(bad[0])
        mid = 0.5 * (lo[j] + hi[j])
        k = np.round((mid - q[:, j].mean()) / two_pi)
        qj = q[:, j] + two_pi * k
        out = np.flatnonzero((qj < lo[j]) | (qj > hi[j]))
        i = int(out[0]) if len(out) else 0
        span = math.degrees(np.ptp(q[:, j]))
        return _Failure(i, f"joint {j + 1} at {math.degrees(qj[i]):.1f}° is beyond its limits "
                           f"{math.degrees(robot.limits.lower[j]):.1f}°..{math.degrees(robot.limits.upper[j]):.1f}° "
                           f"with a {math.degrees(motion.joint_margin):g}° margin (the pass needs "
                           f"{span:.1f}° of it)")
    mid = 0.5 * (lo + hi)
    k = np.clip(np.round((mid - 0.5 * (q.min(axis=0) + q.max(axis=0))) / two_pi), k_lo, k_hi)
    q = q + two_pi * k
    if q_back is not None and ends is not None and len(ends):  # via poses in the same configuration
        qa = q_back
        qa = qa + two_pi * np.round((q[ends] - qa) / two_pi)  # the turn nearest the pass
        bad = ~((qa >= lo) & (qa <= hi)).all(axis=1)  # NaN (out of reach) counts as bad
        if bad.any():
            i = int(ends[np.flatnonzero(bad)[0]])
            return _Failure(i, "a via pose backed off along the beam axis (approach, retract or the "
                               "rise to the clearance height) is out of reach or beyond the joint "
                               "limits here")
    margin = _margins(robot, q).min(axis=1)
    travel = float(steps.sum())
    soft = np.clip((SOFT_LIMIT - _margins(robot, q)) / SOFT_LIMIT, 0, None) ** 2
    soft_w = np.clip((SOFT_WRIST - wrist) / SOFT_WRIST, 0, None) ** 2
    cost = travel + 0.05 * float(soft.sum() + soft_w.sum())
    return _Candidate(config=-1, flipped=False, q=q, cost=cost, margin=margin, wrist=wrist)


def via_rows(path: ScanPath, links) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The via poses of ``links`` (one :class:`~postproc.robot.links.RunLinks` per run) as
    (rows (m,) the path point each starts from, back-off (m,) m, rise (m, 3) m, part frame)."""
    rows, off, rise = [], [], []
    for r, lk in zip(path.runs(), links):
        for row, vias in ((int(r[0]), lk.before), (int(r[-1]), lk.after)):
            for b, h in vias:
                rows.append(row)
                off.append(b)
                rise.append(h * np.asarray(lk.up))
    return (np.array(rows, dtype=np.int64), np.array(off, dtype=float),
            np.array(rise, dtype=float).reshape(-1, 3))


def via_poses(tcp: np.ndarray, part_pose: np.ndarray, off: np.ndarray, rise: np.ndarray) -> np.ndarray:
    """(m, 4, 4) the via TCP poses (base frame) of the TCP poses ``tcp`` (m, 4, 4): backed off
    by ``off`` (m,) along their beam axis and raised by ``rise`` (m, 3) (part frame)."""
    out = np.array(tcp, float, copy=True)
    out[:, :3, 3] += -off[:, None] * out[:, :3, 2] + rise @ part_pose[:3, :3].T
    return out


def solve_path(robot: Robot, path: ScanPath, part_pose: np.ndarray, tool: np.ndarray,
               motion: Motion = Motion(), home: np.ndarray | None = None, links=None,
               keep_side: bool = False) -> JointPath:
    """Joint values for every driven point (see the module docstring).

    part_pose: (4, 4) part frame in the robot base frame. tool: (4, 4) flange → TCP.
    links: the back-offs of each run (:func:`~postproc.robot.links.backoffs`), whose via poses
    must be reachable in the run's configuration; default: the approach distance only.
    keep_side: a pass is turned 180° about the beam axis only where it cannot be run as
    planned (a scanner with one camera: turning it puts the camera on the other side).
    Raises CheckError naming the pass, point and joint that no choice can satisfy.
    """
    home = robot.home if home is None else np.asarray(home, float)
    flips = (False, True) if motion.flip_laser else (False,)
    tool_inv = np.linalg.inv(tool)
    tcp = {f: tcp_poses(path, part_pose, f) for f in flips}
    flange = {f: tcp[f] @ tool_inv for f in flips}
    if links is None:
        links = [RunLinks(((motion.approach, 0.0),), ((motion.approach, 0.0),)) for _ in path.runs()]
    v_rows, v_off, v_rise = via_rows(path, links)
    if robot.closed is not None:
        base = {f: robot.closed.ik(flange[f]) for f in flips}
        backed = {f: robot.closed.ik(via_poses(tcp[f][v_rows], part_pose, v_off, v_rise) @ tool_inv)
                  for f in flips}
    ids = np.unique(path.pass_index)  # the passes that have points (numbers may have gaps)
    if not len(ids):
        raise CheckError("the path has no points to solve", stage="ik")
    passes = [np.flatnonzero(path.pass_index == p) for p in ids]

    options: list[list[_Candidate]] = []
    for p, rows in zip(ids.tolist(), passes):
        found: list[_Candidate] = []
        failures: list[_Failure] = []
        mine = np.flatnonzero(path.pass_index[v_rows] == p)
        ends = np.searchsorted(rows, v_rows[mine])  # the pass point each via backs off from
        for f in flips:
            if robot.closed is None:
                configs = [(-1, robot.ik_numeric(flange[f][rows], seed=None), None)]
            else:
                configs = [(c, base[f][rows, c], backed[f][mine, c]) for c in range(8)]
            for c, qb, qk in configs:
                r = _plan_pass(robot, qb, motion, rows, flange[f], qk, ends, path.segment_index[rows])
                if isinstance(r, _Failure):
                    failures.append(r)
                else:
                    found.append(_Candidate(c, f, r.q, r.cost, r.margin, r.wrist))
        if not found:
            worst = max(failures, key=lambda x: x.point)
            raise CheckError(worst.message, stage="ik", pass_index=p + 1, point_index=worst.point + 1)
        if keep_side and not all(c.flipped for c in found):
            found = [c for c in found if not c.flipped]
        options.append(found)

    # dynamic programme over passes: pass costs plus joint travel of the linking moves
    def link(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.abs(b - a).sum())

    costs = [np.array([link(home, c.q[0]) + c.cost for c in options[0]])]
    back: list[np.ndarray] = []
    for p in range(1, len(options)):
        prev, cur = options[p - 1], options[p]
        trans = np.array([[costs[-1][i] + link(a.q[-1], b.q[0]) for i, a in enumerate(prev)] for b in cur])
        back.append(trans.argmin(axis=1))
        costs.append(trans.min(axis=1) + np.array([c.cost for c in cur]))
    final = costs[-1] + np.array([link(c.q[-1], home) for c in options[-1]])
    choice = [int(final.argmin())]
    for p in range(len(options) - 1, 0, -1):
        choice.append(int(back[p - 1][choice[-1]]))
    choice.reverse()

    n = len(path.position)
    q = np.zeros((n, 6))
    config = np.zeros(n, dtype=np.int64)
    flipped = np.zeros(n, dtype=bool)
    margin = np.zeros(n)
    wrist = np.zeros(n)
    tcp_out = np.zeros((n, 4, 4))
    for rows, opts, ci in zip(passes, options, choice):
        c = opts[ci]
        q[rows], config[rows], flipped[rows] = c.q, c.config, c.flipped
        margin[rows], wrist[rows] = c.margin, c.wrist
        tcp_out[rows] = tcp[c.flipped][rows]
    return JointPath(q=q, pass_index=path.pass_index.copy(), segment_index=path.segment_index.copy(),
                     config=config, flipped=flipped, tcp=tcp_out, part_pose=np.array(part_pose, float),
                     tool=np.array(tool, float), home=np.array(home, float), robot_model=robot.name,
                     limit_margin=margin, wrist=wrist, links=tuple(links))
