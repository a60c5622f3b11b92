"""Program stage: the timed plan as a controller-neutral list of moves, for the emitters.

The vocabulary is the one of offline post-processors: a joint move to home, joint and linear
moves to targets, a speed per linear move, an output switched at the start of a move. Every
run becomes

    [MoveJ down from the clearance height]  →  MoveJ approach (TCP backed off along the beam
    axis)  →  MoveJ run-in start
    → MoveL scan start (run-in, at scan speed)  → [laser on] MoveL … scan points (blended)
    → MoveL scan end → [laser off] MoveL run-out end (exact stop) → MoveJ retract
    → [MoveJ up to the clearance height]

(joint moves where the timing stage times rest-to-rest joint moves, so that the estimated
cycle time is the program's)

with home at both ends; the moves to and from the clearance height (before the first run,
after the last and between patches; :mod:`postproc.robot.links`) where the part needs them. Scan points are the conditioned path, thinned where straight-line
interpolation between kept points stays within the program tolerance. Targets are TCP poses
in the robot base frame (the program's tool is the scanner TCP); each carries the joints the
IK chose, from which the dialects derive their configuration flags.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

from .. import __version__
from ..errors import InputError
from ..model import runs_of
from ..robot.cell import pose

# scipy is imported where used: heavy to load, and `import postproc` stays fast


@dataclass(frozen=True)
class ProgramSettings:
    """output: controller output of the scanner trigger. delay_on/off: trigger delays, s —
    negative: a lead, the output switched that long before the point where scanning starts or
    ends (a scanner's latency). native_delay: the dialect delays a switching itself (KRL
    TRIGGER DELAY); otherwise the switching is moved along the programmed line by the scan
    speed × the delay, to a position of its own. tolerance, angle_tolerance: thinning of the
    scan points, m and rad. max_positions: above this many positions the program is split
    between whole runs."""

    output: int = 1
    delay_on: float = 0.0
    delay_off: float = 0.0
    native_delay: bool = True
    tolerance: float = 0.01e-3
    angle_tolerance: float = math.radians(0.05)
    max_positions: int = 5000


@dataclass(frozen=True)
class Target:
    """A programmed position: pose (4, 4) of the TCP in the robot base frame, m; the joints
    q (6,) rad that the IK chose for it."""

    pose: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class Step:
    """One instruction.

    kind: "home" (joint move to ``q``), "movej" or "movel" (to ``target``).
    speed: TCP speed of a linear move, m/s. blend: continuous path through the end point.
    output: (port, value) switched when this move starts, or None. delay: its delay, s.
    comment: a note for the program text. run: (pass, segment) from 1, or None.
    """

    kind: str
    target: Target | None = None
    q: np.ndarray | None = None
    speed: float | None = None
    blend: bool = False
    output: tuple[int, bool] | None = None
    delay: float = 0.0
    comment: str = ""
    run: tuple[int, int] | None = None


@dataclass(frozen=True)
class Payload:
    """The load the scanner puts on the flange, for the controller's dynamic model.

    name: the scanner's. mass: kg. cog: (3,) centre of gravity in the flange frame, m.
    axes: (3, 3) rotation flange → the axes ``inertia`` is given along (the scanner frame's).
    inertia: (3,) principal moments of inertia about the centre of gravity, kg·m² (zeros:
    not given, as the controllers take it)."""

    name: str
    mass: float
    cog: np.ndarray
    axes: np.ndarray
    inertia: np.ndarray

    @property
    def frame(self) -> np.ndarray:
        """(4, 4) the centre-of-gravity frame (origin the centre, axes ``axes``) on the
        flange, m."""
        t = np.eye(4)
        t[:3, :3], t[:3, 3] = self.axes, self.cog
        return t


def scanner_payload(scanner, tool: np.ndarray) -> Payload:
    """The :class:`Payload` of a :class:`~postproc.model.Scanner` on the flange: its
    centre of gravity and inertia axes, given in the scanner frame (origin C0 = the TCP
    backed off by the standoff along the beam axis), carried through ``tool`` (4, 4;
    flange → TCP, m)."""
    flange_scanner = np.array(tool, float)
    flange_scanner[:3, 3] = tool[:3, 3] - scanner.standoff * tool[:3, 2]
    cog = flange_scanner[:3, :3] @ np.asarray(scanner.cog, float) + flange_scanner[:3, 3]
    return Payload(name=scanner.name, mass=float(scanner.mass), cog=cog,
                   axes=flange_scanner[:3, :3].copy(), inertia=np.asarray(scanner.inertia, float))


@dataclass(frozen=True)
class Program:
    """Everything an emitter needs. name: a letters-digits-underscore name from the part.
    header: lines of text for the comment header. tool: (4, 4) flange → TCP, m.
    steps: the instructions in order. scan_speed: m/s. override: fraction of the limits.
    cycle_time: the timing's estimate, s. payload: the scanner's load on the flange (None:
    the program sets none)."""

    name: str
    header: list[str]
    part: str
    tool: np.ndarray
    home: np.ndarray
    steps: list[Step]
    scan_speed: float
    override: float
    cycle_time: float
    settings: ProgramSettings = field(default_factory=ProgramSettings)
    payload: Payload | None = None

    @property
    def targets(self) -> list[Target]:
        return [s.target for s in self.steps if s.target is not None]


def program_name(path: str, limit: int = 24) -> str:
    """A controller-safe name from a file name: letters, digits and '_', starting with a
    letter, at most ``limit`` characters."""
    stem = os.path.splitext(os.path.basename(path))[0]
    name = re.sub(r"[^A-Za-z0-9_]", "_", stem)
    if not name or not name[0].isalpha():
        name = "P" + name
    return name[:limit]


def split_runs(program: Program) -> list[list[Step]]:
    """The steps between the two home moves in groups of whole runs, a new group starting
    once a group holds ``max_positions`` positions (a longer run stays whole)."""
    groups: list[list[Step]] = []
    current: list[Step] = []
    count = 0
    previous = None
    for step in program.steps[1:-1]:
        if step.run != previous and current and count >= program.settings.max_positions:
            groups.append(current)
            current, count = [], 0
        previous = step.run
        current.append(step)
        count += step.target is not None
    if current:
        groups.append(current)
    return groups


def thin(poses: np.ndarray, tolerance: float, angle_tolerance: float) -> np.ndarray:
    """Indices of the poses (N, 4, 4) to keep: each dropped pose is within ``tolerance`` (m)
    of the straight line between the kept poses around it, and within ``angle_tolerance``
    (rad) of the orientation interpolated between them (slerp at the same fraction). Greedy
    from the first pose; the first and last poses are always kept."""
    from scipy.spatial.transform import Rotation

    n = len(poses)
    if n <= 2:
        return np.arange(n)
    pos = poses[:, :3, 3]
    rots = Rotation.from_matrix(poses[:, :3, :3])

    def fits(i: int, k: int) -> bool:
        a, d = pos[i], pos[k] - pos[i]
        mid = pos[i + 1:k]
        t = np.clip(((mid - a) @ d) / max(float(d @ d), 1e-30), 0.0, 1.0)
        if np.linalg.norm(mid - (a + t[:, None] * d), axis=1).max() > tolerance:
            return False
        turn = (rots[i].inv() * rots[k]).as_rotvec()
        interp = rots[i] * Rotation.from_rotvec(t[:, None] * turn)
        return float((interp.inv() * rots[i + 1:k]).magnitude().max()) <= angle_tolerance

    keep = [0]
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and fits(i, j + 1):
            j += 1
        keep.append(j)
        i = j
    return np.array(keep)


def _switch_targets(line: list[Target], on_at: int, off_at: int, switches: list[Target],
                    label: str) -> tuple[list[Target], int, int]:
    """The programmed line (targets, in order) with the switching points ``switches`` (on, off:
    where the timed trajectory is at the switching times) put in, each where it falls along
    the line (the segment it is nearest): (the targets, the index of the switch-on point, of
    the switch-off point)."""
    out = list(line)
    at = []
    for target in switches:
        pos = np.array([t.pose[:3, 3] for t in out])
        p = target.pose[:3, 3]
        a, d = pos[:-1], np.diff(pos, axis=0)
        f = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-30), 0.0, 1.0)
        k = int(np.argmin(np.linalg.norm(a + f[:, None] * d - p, axis=1)))
        if f[k] <= 1e-6 or f[k] >= 1 - 1e-6:  # on a target already
            at.append(k if f[k] <= 1e-6 else k + 1)
            continue
        out.insert(k + 1, target)
        at = [i + (i > k) for i in at]
        at.append(k + 1)
    on, off = at
    if not 0 < on < off < len(out) - 1:
        raise InputError(f"{label}: the trigger delay puts the switchings outside the run or in the wrong "
                         "order: give a smaller --trigger-delay", stage="program")
    return out, on, off


def build_program(tp, part_file: str, settings: ProgramSettings = ProgramSettings(),
                  name: str | None = None) -> Program:
    """The controller-neutral program of a :class:`~postproc.pipeline.TimedPlan`.

    name: the program's file name, whose stem (sanitised) becomes the program name (KRL needs
    DEF and the file to agree); by default the part's file name.
    """
    rp = tp.robot_plan
    joints = rp.joints
    scanning = tp.toolpath.scanning
    runs = runs_of(joints.pass_index, joints.segment_index)
    v_scan = tp.timing.scan_speed
    vias, home = tp.trajectory.vias  # the linking targets the timing moved through

    steps: list[Step] = [Step("home", q=joints.home, comment="home")]
    scan_moves = (m for m in tp.trajectory.moves if m.kind == "scan")  # one a run, in order
    for rows, rv in zip(runs, vias):
        run = (int(joints.pass_index[rows[0]]) + 1, int(joints.segment_index[rows[0]]) + 1)
        on = rows[scanning[rows]]
        first_on, last_on = int(on[0]), int(on[-1])
        tcp, q = joints.tcp, joints.q
        label = f"pass {run[0]}" + (f" segment {run[1]}" if run[1] > 1 else "")
        for v in rv.before:
            steps.append(Step("movej", Target(v.pose, v.q), comment=f"{label}: {v.what}", run=run))
        steps.append(Step("movej", Target(tcp[rows[0]], q[rows[0]]),
                          comment=f"{label}: run-in start", run=run))
        scan = np.arange(first_on, last_on + 1)
        kept = scan[thin(tcp[scan], settings.tolerance, settings.angle_tolerance)]
        line = [Target(tcp[i], q[i]) for i in (rows[0], *kept, rows[-1])]  # the programmed line
        on_at, off_at = 1, len(line) - 2  # the targets where scanning starts and ends
        d_on, d_off = settings.delay_on, settings.delay_off
        if not settings.native_delay and (d_on or d_off):  # switched where the robot is then
            move = next(scan_moves)
            t_on, t_off = move.scan_window
            when = (t_on + d_on, t_off + d_off)
            if not 0.0 < when[0] < when[1] < move.duration:
                raise InputError(f"{label}: a trigger delay of {d_on * 1e3:g} / {d_off * 1e3:g} ms switches "
                                 f"outside the run (its run-in takes {t_on * 1e3:.0f} ms, its run-out "
                                 f"{(move.duration - t_off) * 1e3:.0f} ms): give a smaller --trigger-delay",
                                 stage="program")
            qs = [np.asarray(move.evaluate(np.array([t]))[0][0], float) for t in when]
            switches = [Target(rp.robot.fk_fast(qq[None])[0] @ rp.tool, qq) for qq in qs]
            line, on_at, off_at = _switch_targets(line, on_at, off_at, switches, label)
            d_on = d_off = 0.0
        elif d_on or d_off:
            next(scan_moves)
        for k, target in enumerate(line[1:], 1):
            steps.append(Step("movel", target, speed=v_scan, blend=k < len(line) - 1,
                              output=((settings.output, False) if k == off_at + 1 else
                                      (settings.output, True) if k == on_at + 1 else None),
                              delay=d_off if k == off_at + 1 else d_on if k == on_at + 1 else 0.0,
                              comment=(f"{label}: scanning starts here" if k == 1 else
                                       f"{label}: scanning ends, run-out" if k == len(line) - 1 else ""),
                              run=run))
        for v in rv.after:
            steps.append(Step("movej", Target(v.pose, v.q), comment=f"{label}: {v.what}", run=run))
    for v in home[:-1]:  # across to home
        steps.append(Step("movej", Target(v.pose, v.q), comment=v.what, run=None))
    steps.append(Step("home", q=joints.home, comment="home"))

    sc = rp.plan.settings.scanner
    shown = re.sub(r"[\x00-\x1f\x7f]", "?", os.path.basename(part_file))  # one comment line
    header = [f"scanpost {__version__}",
              f"part: {shown}",
              f"scanner: {sc.name}, laser width {sc.laser_width * 1e3:g} mm, standoff "
              f"{sc.standoff * 1e3:g} mm, pass interval {rp.plan.path.pass_interval * 1e3:.3f} mm, "
              f"{rp.plan.settings.strategy}",
              f"robot: {rp.robot.title} ({rp.robot.name})",
              f"scan speed {v_scan * 1e3:g} mm/s, estimated cycle time {tp.trajectory.cycle_time:.1f} s"]
    return Program(name=program_name(name or part_file), header=header,
                   part=os.path.basename(part_file), tool=rp.tool, home=joints.home,
                   steps=steps, scan_speed=v_scan, override=tp.timing.override,
                   cycle_time=tp.trajectory.cycle_time, settings=settings,
                   payload=scanner_payload(sc, rp.tool))


def zyx_angles(rot: np.ndarray) -> np.ndarray:
    """(..., 3) angles (roll about x, pitch about y, yaw about z) in degrees with
    R = Rz(yaw)·Ry(pitch)·Rx(roll) — MELFA (A, B, C), KUKA (C, B, A), RoboDK (r, p, w)."""
    rot = np.asarray(rot, float)
    pitch = np.arcsin(np.clip(-rot[..., 2, 0], -1, 1))
    gimbal = np.abs(rot[..., 2, 0]) > 1 - 1e-12
    roll = np.where(gimbal, 0.0, np.arctan2(rot[..., 2, 1], rot[..., 2, 2]))
    yaw = np.where(gimbal, np.arctan2(-rot[..., 0, 1], rot[..., 1, 1]),
                   np.arctan2(rot[..., 1, 0], rot[..., 0, 0]))
    return np.degrees(np.stack([roll, pitch, yaw], -1))


def zyx_matrix(roll_deg: float, pitch_deg: float, yaw_deg: float) -> np.ndarray:
    """(3, 3) R = Rz(yaw)·Ry(pitch)·Rx(roll), angles in degrees (inverse of zyx_angles)."""
    return pose((0, 0, 0), np.radians([roll_deg, pitch_deg, yaw_deg]))[:3, :3]
