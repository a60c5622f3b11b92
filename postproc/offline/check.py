"""Checks of a robot program as read (``scanpost check``): reach, configuration, joint limits,
wrist singularity, continuity, and the cycle time at the programmed speeds.

Every Cartesian target is solved in closed form. A joint move (MELFA ``Mov``, KRL ``PTP``)
goes to the solution that has the target's configuration flags (MELFA FL1/FL2, KRL S/T);
without flags, to the solution nearest the current joints. A linear move (``Mvs``, ``LIN``)
keeps the arm's configuration — the controllers do not read the flags of its target — so it
is followed from the current joints in steps of at most 1 mm and 0.5°, each step taking the
solution nearest the previous one. Along it the joints must stay within their limits, keep
away from the wrist singularity (|θ5| ≥ ``singularity``) and move continuously (no joint
step over ``max_joint_step``, which is what crossing a singularity or a configuration change
looks like); on MELFA, where ``Mvs`` keeps the posture, the target's FL1 must be the one the
arm arrives with.

The cycle time is estimated as the main command times its own programs: joint moves rest to
rest with ruckig, each chain of linear moves (up to an exact stop or a joint move) with
TOPP-RA along the followed path, holding the programmed TCP speed of each move, with the
joint limits scaled by the program's override; plus the programmed waits.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import CheckError, InputError
from ..motion.profile import time_scan_run
from ..motion.timing import _ruckig_move, time_run
from ..robot.collision import check_samples

# scipy is imported where used: heavy to load, and `import postproc` stays fast


@dataclass(frozen=True)
class CheckSettings:
    """step: largest TCP step when following a linear move, m; angle_step: rad.
    singularity: smallest |θ5| on linear moves, rad. max_joint_step: largest joint change
    between two steps of a linear move, rad. port: the output that switches the scanner
    (None: its switching is not checked). scan_speed: the fastest a scanning move (one with
    the scanner on) may run, m/s — the scanner's frame rate × line pitch, or the main
    command's --scan-speed (None: not checked). min_speed: the slowest linear move, m/s (the
    main command's least scan speed). max_wait: the longest wait at one place, s."""

    step: float = 1e-3
    angle_step: float = math.radians(0.5)
    singularity: float = math.radians(5.0)
    max_joint_step: float = math.radians(5.0)
    port: int | None = None
    scan_speed: float | None = None
    min_speed: float = 1e-4
    max_wait: float = 3600.0


@dataclass(frozen=True)
class Finding:
    """A failed check: the position (``P123``), where its move is (``file:line``), why."""

    position: str
    where: str
    problem: str

    def __str__(self) -> str:
        return f"{self.position} ({self.where}): {self.problem}" if self.position else \
            f"{self.where}: {self.problem}"


@dataclass(frozen=True)
class CheckResult:
    """q: (M, 6) rad, the joints at the end of each move (NaN where unsolved).
    findings: the failed checks, in program order. cycle_time: s, or None when a check failed.
    limit_margin: (6,) rad, the smallest distance of each joint to its limits over all moves
    and steps. wrist: rad, the smallest |θ5| along the linear moves (π/2 if none).
    notes: what the reader and the checks skipped or assumed."""

    q: np.ndarray
    findings: list[Finding]
    cycle_time: float | None
    limit_margin: np.ndarray
    wrist: float
    positions: int
    linear_length: float
    notes: list[str] = field(default_factory=list)
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    sample_move: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    pieces: list = field(default_factory=list)  # the solved moves, in order (the replay's)


@dataclass(frozen=True)
class _JointMove:
    """A timed joint move: from q_from (None at the start) to q_to (6,), rad."""

    q_from: np.ndarray | None
    q_to: np.ndarray
    override: float
    wait: float
    index: int = -1  # the move's index in the program


@dataclass(frozen=True)
class _LinearMove:
    """A followed linear move: its steps' joints q (n, 6) rad and TCP points (n, 3) m, from
    the TCP ``start`` (3,) m and joints q_from (6,), and the instruction."""

    q_from: np.ndarray
    q: np.ndarray
    points: np.ndarray
    start: np.ndarray
    move: object


def _wrist(robot, q: np.ndarray) -> np.ndarray:
    return robot.closed.wrist_margin(q)


def _override(robot, mv) -> float:
    """The fraction of the joint limits a joint move runs at: its override, or (URScript) its
    leading joint's speed and acceleration against the slowest joint's limits."""
    if mv.leading is None:
        return mv.override
    v, a = mv.leading
    return min(1.0, v / float(robot.limits.velocity.min()), a / float(robot.limits.acceleration.min()))


def _deg(x: float) -> str:
    d = math.degrees(x)
    return f"{d:.1f}°" if abs(d) < 1e6 else f"{d:.3g}°"


def _at(flange: np.ndarray) -> str:
    """``flange at x, y, z mm`` of a flange pose (4, 4; m), absurd coordinates shortened."""
    return "flange at " + ", ".join(f"{v:.1f}" if abs(v) < 1e6 else f"{v:.3g}"
                                    for v in flange[:3, 3] * 1e3) + " mm"


def _reachable(robot, flange: np.ndarray) -> bool:
    """Whether some closed-form solution reaches the flange pose (4, 4), limits aside."""
    if not np.isfinite(flange).all():
        return False
    raw = robot.closed.ik(flange[None])[0]
    return bool((~np.isnan(raw[:, 0])).any())


def _solve_target(robot, config_of, flange: np.ndarray, flags, current,
                  turns_text=str) -> tuple[np.ndarray | None, str | None]:
    """Joints for a joint move to ``flange`` (4, 4): (q, None) or (None, why not; a turn flag
    in the dialect's words, ``turns_text``)."""
    raw = robot.closed.ik(flange[None])[0] if np.isfinite(flange).all() else np.full((1, 6), np.nan)
    raw = raw[~np.isnan(raw[:, 0])]
    if not len(raw):
        return None, f"out of reach ({_at(flange)})"
    cand = robot.ik(flange[None])[0]
    cand = cand[~np.isnan(cand[:, 0])]
    if flags is None:
        if not len(cand):
            return None, _beyond(robot, raw)
        ref = robot.home if current is None else current
        return cand[int(np.argmin(np.abs(cand - ref).max(axis=1)))], None
    have = config_of(robot, cand) if len(cand) else np.zeros((0, 2), int)
    match = cand[_flags_match(robot, config_of, cand, flags)] if len(cand) else cand
    if len(match):
        ref = robot.home if current is None else current
        return match[int(np.argmin(np.abs(match - ref).max(axis=1)))], None
    turns = sorted({int(f[1]) for f in have if f[0] == flags[0]})
    if turns:
        return None, (f"in the configuration {flags[0]} it is reachable within the joint limits only "
                      f"with {' or '.join(turns_text(t) for t in turns)}, not {turns_text(int(flags[1]))}")
    same_config = raw[config_of(robot, raw)[:, 0] == flags[0]]
    if len(same_config):
        return None, (f"with the flags {tuple(flags)} " + _beyond(robot, same_config, turns=True))
    shown = sorted({tuple(int(v) for v in f) for f in config_of(robot, cand)}) if len(cand) else []
    return None, (f"no arm configuration with the flags {tuple(flags)} reaches it"
                  + (f"; it is reachable with {', '.join(map(str, shown))}" if shown else
                     "; within the joint limits it is not reachable at all"))


def _flags_match(robot, config_of, q: np.ndarray, flags) -> np.ndarray:
    """(n,) which joint vectors q (n, 6) have the configuration flags ``flags`` (2,). A bit
    that flips within 1e-6 rad of q (a joint at 0° for KRL T, at ±180° for MELFA FL2, as
    positions rounded in the program text put them) matches either way."""
    a, b = config_of(robot, q + 1e-6), config_of(robot, q - 1e-6)
    care = ~(a ^ b)
    return (((a ^ np.asarray(flags, dtype=a.dtype)) & care) == 0).all(axis=1)


def _beyond(robot, q: np.ndarray, turns: bool = False) -> str:
    """Why the solutions q (k, 6) are not within the limits: the joint out the least."""
    lo, hi = robot.limits.lower, robot.limits.upper
    two_pi = 2 * math.pi
    best = None
    for row in q:
        for j in range(6):
            vals = row[j] + two_pi * np.arange(-2, 3) if turns else np.array([row[j]])
            out = np.maximum(lo[j] - vals, vals - hi[j])
            k = int(np.argmin(out))
            if out[k] > 0 and (best is None or out[k] < best[0]):
                best = (float(out[k]), j, float(vals[k]))
    if best is None:
        return "no solution within the joint limits"
    _, j, v = best
    return (f"joint {j + 1} would be at {_deg(v)}, beyond its limits "
            f"{_deg(lo[j])}..{_deg(hi[j])}")


def _follow(robot, flanges: np.ndarray, q0: np.ndarray, settings: CheckSettings):
    """Follow the flange poses (n, 4, 4) from q0 with the nearest closed-form solution.
    Returns (q (k, 6), k, why it stopped or None); k < n when it stopped early."""
    raw = robot.closed.ik(flanges)
    two_pi = 2 * math.pi
    out = np.empty((len(flanges), 6))
    prev = q0
    for i in range(len(flanges)):
        c = raw[i][~np.isnan(raw[i][:, 0])]
        if not len(c):
            return out[:i], i, f"leaves the reach ({_at(flanges[i])})"
        c = c + two_pi * np.round((prev - c) / two_pi)
        d = np.abs(c - prev)
        b = int(np.argmin(d.max(axis=1)))
        if d[b].max() > settings.max_joint_step:
            j = int(np.argmax(d[b]))
            return out[:i], i, (f"joint {j + 1} jumps {_deg(d[b, j])} in one step (a singularity or a "
                                "change of arm configuration on a linear move)")
        out[i] = prev = c[b]
    return out, len(flanges), None


def _line(a: np.ndarray, b: np.ndarray, settings: CheckSettings) -> np.ndarray:
    """Poses (n, 4, 4) from a (exclusive) to b (inclusive): straight line, slerped orientation."""
    from scipy.spatial.transform import Rotation, Slerp

    d = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
    rots = Rotation.from_matrix(np.stack([a[:3, :3], b[:3, :3]]))
    angle = float((rots[0].inv() * rots[1]).magnitude())
    n = max(1, math.ceil(d / settings.step - 1e-9), math.ceil(angle / settings.angle_step - 1e-9))
    f = np.arange(1, n + 1) / n
    out = np.tile(np.eye(4), (n, 1, 1))
    out[:, :3, :3] = Slerp([0.0, 1.0], rots)(f).as_matrix()
    out[:, :3, 3] = a[:3, 3] + f[:, None] * (b[:3, 3] - a[:3, 3])
    return out


def check_program(program, robot, dialect, settings: CheckSettings = CheckSettings()) -> CheckResult:
    """Run the checks on a :class:`~postproc.emit.dialects.ParsedProgram` for ``robot``.

    dialect: the dialect module (``postproc.emit.dialects.melfa`` or ``krl``): its
    ``config_of(robot, q) -> (n, 2)`` flags of joint vectors, and ``LINEAR_KEEPS_CONFIG``,
    whether a linear move must arrive with its target's configuration flag (MELFA Mvs keeps
    the posture; KRL LIN ignores S and T).
    """
    config_of = dialect.config_of
    turns_text = getattr(dialect, "turns_text", lambda flag: f"the turn flag {flag}")
    if robot.closed is None:
        raise InputError(f"checking a program needs a closed-form (OPW or UR) robot model; "
                         f"{robot.name!r} is not one", stage="check")
    tool_inv = np.linalg.inv(program.tool)
    lo, hi = robot.limits.lower, robot.limits.upper
    findings: list[Finding] = _program_findings(program, settings)
    notes = list(program.notes)
    q_end = np.full((len(program.moves), 6), np.nan)
    margin = np.full(6, np.inf)
    wrist_min = math.pi / 2
    length = 0.0
    current: np.ndarray | None = None
    pieces: list[_JointMove | _LinearMove] = []
    no_flags = 0
    for k, mv in enumerate(program.moves):
        fail = None
        if mv.joints is not None:
            q = np.asarray(mv.joints, float)
            out = np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9))
            if len(out):
                j = int(out[0])
                fail = (f"joint {j + 1} at {_deg(q[j])} is beyond its limits "
                        f"{_deg(lo[j])}..{_deg(hi[j])}")
            elif current is not None or k == 0:
                pieces.append(_JointMove(current, q, _override(robot, mv), mv.wait, k))
        elif mv.kind == "joint" or current is None:
            flange = mv.pose @ tool_inv
            no_flags += mv.flags is None
            q, fail = _solve_target(robot, config_of, flange, mv.flags, current, turns_text)
            if fail is None and mv.kind == "joint":
                pieces.append(_JointMove(current, q, _override(robot, mv), mv.wait, k))
            elif fail is None:  # a linear move from an unknown place: only its target is checked
                why = ("the program starts with it, from an unknown place" if k == 0 else
                       "it starts where an earlier check failed")
                notes.append(f"{mv.name} ({mv.where}): only the target of this linear move was "
                             f"checked ({why}); it is not in the cycle time")
        elif not _reachable(robot, mv.pose @ tool_inv):  # before following it: absurd targets
            fail = f"out of reach ({_at(mv.pose @ tool_inv)})"
        else:
            start = robot.fk_fast(current[None])[0] @ program.tool
            poses = _line(start, mv.pose, settings)
            qs, stop, why = _follow(robot, poses @ tool_inv, current, settings)
            w = _wrist(robot, qs) if len(qs) else np.zeros(0)
            near = np.flatnonzero(w < settings.singularity)
            outside = np.argwhere((qs < lo - 1e-9) | (qs > hi + 1e-9))
            along = np.linalg.norm(np.diff(np.vstack([start[None, :3, 3], poses[:, :3, 3]]), axis=0), axis=1)
            at = np.cumsum(along) * 1e3
            total = at[-1] if len(at) else 0.0
            first = min([len(poses)] + ([int(near[0])] if len(near) else [])
                        + ([int(outside[0, 0])] if len(outside) else []) + ([stop] if why else []))
            if first < len(poses):
                where = f"at {at[first]:.1f} of {total:.1f} mm of the linear move to it"
                if len(near) and near[0] == first:
                    fail = (f"{where}, joint 5 is {_deg(w[first])} from the wrist singularity "
                            f"(keep ≥ {_deg(settings.singularity)})")
                elif len(outside) and outside[0, 0] == first:
                    j = int(outside[0, 1])
                    fail = (f"{where}, joint {j + 1} reaches {_deg(qs[first, j])}, beyond its limits "
                            f"{_deg(lo[j])}..{_deg(hi[j])}")
                else:
                    fail = f"{where}, the arm {why}"
                q = None
            else:
                q = qs[-1]
                wrist_min = min(wrist_min, float(w.min()))
                if mv.flags is not None:
                    got = config_of(robot, q[None])[0]
                    if got[0] != mv.flags[0]:
                        text = (f"the linear move arrives with the configuration "
                                f"{int(got[0])}, the position says {mv.flags[0]}")
                        if dialect.LINEAR_KEEPS_CONFIG:
                            fail = text + " (Mvs keeps the posture: correct FL1)"
                        else:
                            notes.append(f"{mv.name} ({mv.where}): {text}; LIN ignores S")
                if fail is None:
                    length += total * 1e-3
                    margin = np.minimum(margin, np.minimum(qs - lo, hi - qs).min(axis=0))
                    pieces.append(_LinearMove(current, qs, poses[:, :3, 3], start[:3, 3], mv))
        if fail is not None:
            findings.append(Finding(mv.name, mv.where, fail))
            current = None
            continue
        q_end[k] = q
        if mv.pose is not None:  # the path's margin, as the main report gives it: not home
            margin = np.minimum(margin, np.minimum(q - lo, hi - q))
        current = q
    if no_flags:
        notes.append(f"{no_flags} position(s) without configuration flags: solved nearest the "
                     "previous joints")
    cycle = None if findings else _cycle_time(robot, pieces, program.wait_end, notes)
    # the positions: the Cartesian targets and the joint targets between the homes at the ends
    # (URScript's movej carry the joints of every approach and link)
    n_pos = sum(1 for i, m in enumerate(program.moves)
                if m.pose is not None or (m.joints is not None and 0 < i < len(program.moves) - 1))
    samples, sample_move = _samples(pieces, program.moves)
    return CheckResult(q=q_end, findings=findings, cycle_time=cycle, limit_margin=margin,
                       wrist=wrist_min, positions=n_pos, linear_length=length, notes=notes,
                       samples=samples, sample_move=sample_move, pieces=pieces)


def _program_findings(program, settings: CheckSettings) -> list[Finding]:
    """What the program does wrong as a scan program, before any position is solved: the
    reader's faults (no Tool, no End, a trigger shifted too far), the scanner output (never
    switched on, on during a joint move, switched off by a linear move where it is not on,
    on after the last move), the speeds (a scanning move faster than ``scan_speed``, a
    linear move slower than ``min_speed``) and waits longer than ``max_wait``."""
    found = [Finding("", where, problem) for where, problem in program.faults]
    moves = program.moves
    mm = 1e3

    def add(mv, problem: str) -> None:
        found.append(Finding(mv.name, mv.where, problem))

    on = ever = False
    flagged_joint = False
    last_fast = last_slow = None
    for mv in moves:
        if settings.port is not None and mv.output is not None and mv.output[0] == settings.port:
            if not mv.output[1] and not on and mv.kind == "linear":
                add(mv, f"the linear move to it switches the scanner output {settings.port} off where "
                        "it is not on (was the switch-on before it removed?)")
            if mv.output[1] and not on:
                flagged_joint = False
            on, ever = mv.output[1], ever or mv.output[1]
        if on and mv.kind == "joint" and not flagged_joint:
            add(mv, f"the scanner output {settings.port} is on during the joint move to it (was the "
                    "switch-off at the end of the pass before it removed?)")
            flagged_joint = True
        if mv.kind == "linear":
            fast = on and settings.scan_speed is not None and \
                mv.speed > settings.scan_speed * 1.01 + 1e-5
            if fast and mv.speed != last_fast:
                add(mv, f"it scans at {mv.speed * mm:.6g} mm/s, above the scan speed "
                        f"{settings.scan_speed * mm:g} mm/s (frame rate × line pitch, or --scan-speed): "
                        f"laser lines {mv.speed / settings.scan_speed:.3g} times as far apart")
            last_fast = mv.speed if fast else None
            slow = mv.speed < settings.min_speed
            if slow and mv.speed != last_slow:
                add(mv, f"the linear move to it runs at {mv.speed * mm:.6g} mm/s, slower than the "
                        f"{settings.min_speed * mm:g} mm/s a scan program moves at least")
            last_slow = mv.speed if slow else None
        if mv.wait > settings.max_wait:
            add(mv, f"the program waits {mv.wait:.6g} s before the move to it, longer than the "
                    f"{settings.max_wait:g} s checked for one wait")
    if moves and program.wait_end > settings.max_wait:
        add(moves[-1], f"the program waits {program.wait_end:.6g} s after its last move, longer than "
                       f"the {settings.max_wait:g} s checked for one wait")
    if settings.port is not None and ever:  # never on: said once below, not for every pass
        found += _dark_passes(moves, settings.port) + _spikes(moves, settings.port)
    if settings.port is not None and moves:
        if on:
            add(moves[-1], f"the scanner output {settings.port} is still on after the last move")
        if not ever:
            others = sorted({m.output[0] for m in moves if m.output is not None and m.output[1]})
            add(next((m for m in moves if m.kind == "linear"), moves[0]),
                f"the scanner output {settings.port} is never switched on: the program digitizes "
                "nothing" + (f" (it switches on output {', '.join(map(str, others))}: give "
                             "--output-port)" if others else ""))
    order = {(m.name, m.where): k for k, m in enumerate(moves)}
    return sorted(found, key=lambda f: order.get((f.position, f.where),
                                                 -1 if f.where.endswith(":1") else len(moves)))


#: a chain of this many blended linear moves at one speed is a pass: scanned, not linking
PASS_MOVES = 5
#: a scanning path that turns back by more than this at a target has that target off the pass, rad
SPIKE = math.radians(120.0)


def _spikes(moves, port: int) -> list[Finding]:
    """A finding for each target where the path turns back by more than :data:`SPIKE` and
    the scanner ``port`` is on along the move to it or the move from it (the first and the last
    scan targets included): a scan path runs on along its pass, so such a target is off it
    (moved by hand). The targets are followed from each joint move's on, along the linear moves.
    A target moved off makes its neighbours turn too, along the long leg they share with it: of
    neighbouring targets that turn back, only the sharpest turn is reported."""
    found: list[tuple[int, float, Finding]] = []  # (the move's index, its turn, the finding)
    on, chain = False, []  # (move, scanning) since the last joint move, that one first
    for at, mv in enumerate(moves):
        if mv.output is not None and mv.output[0] == port:
            on = mv.output[1]
        if mv.pose is None or mv.kind == "joint":
            chain = [] if mv.pose is None else [(mv, False)]
            continue
        chain.append((mv, on))
        if len(chain) < 3:
            continue
        (a, _), (b, b_on), (c, c_on) = chain[-3:]
        if not (b_on or c_on):
            continue
        u, v = b.pose[:3, 3] - a.pose[:3, 3], c.pose[:3, 3] - b.pose[:3, 3]
        nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
        if nu > 1e-6 and nv > 1e-6:
            turn = math.acos(float(np.clip(u @ v / (nu * nv), -1.0, 1.0)))
            if turn > SPIKE:
                found.append((at - 1, turn, Finding(b.name, b.where, f"the scanning path turns back by {_deg(turn)} "
                                                    f"at it ({nu * 1e3:.1f} mm from the target before, "
                                                    f"{nv * 1e3:.1f} mm to the one after): a scan target moved off "
                                                    "its pass?")))
    turns = {at: turn for at, turn, _ in found}
    return [f for at, turn, f in found if max(turns.get(at - 1, 0.0), turns.get(at + 1, 0.0)) <= turn]


def _dark_passes(moves, port: int) -> list[Finding]:
    """A finding for each chain of at least :data:`PASS_MOVES` blended linear moves at one
    speed along which the scanner output ``port`` stays off: a pass whose switch-on is gone."""
    found: list[Finding] = []
    on, chain = False, []

    def close() -> None:
        if len(chain) >= PASS_MOVES:
            a, b = chain[0], chain[-1]
            found.append(Finding(a.name, a.where, f"the {len(chain)} blended linear moves from it to {b.name} "
                                                  f"({b.where}) run at {a.speed * 1e3:g} mm/s with the scanner "
                                                  f"output {port} off: a pass that does not scan"))
        chain.clear()

    for mv in moves:
        if mv.output is not None and mv.output[0] == port:
            on = mv.output[1]
        dark = mv.kind == "linear" and not on and mv.blend
        if not dark or (chain and mv.speed != chain[-1].speed):
            close()
        if dark:
            chain.append(mv)
    close()
    return found


def _samples(pieces: list, moves) -> tuple[np.ndarray, np.ndarray]:
    """The joints along the solved moves, (K, 6), and the index of each one's move, (K,): a
    joint move as a straight line in joint space in steps of at most 0.25° of any joint."""
    index = {id(m): k for k, m in enumerate(moves)}
    qs, at = [], []
    for piece in pieces:
        if isinstance(piece, _LinearMove):
            line, move = piece.q, index[id(piece.move)]
        elif piece.q_from is None:
            line, move = piece.q_to[None], piece.index
        else:
            n = max(2, int(np.ceil(np.abs(piece.q_to - piece.q_from).max() / math.radians(0.25))) + 1)
            line, move = piece.q_from + np.linspace(0.0, 1.0, n)[:, None] * (piece.q_to - piece.q_from), piece.index
        qs.append(line)
        at.append(np.full(len(line), move))
    if not qs:
        return np.zeros((0, 6)), np.zeros(0, dtype=np.int64)
    return np.vstack(qs), np.concatenate(at).astype(np.int64)
def _cycle_time(robot, pieces: list, wait_end: float, notes: list[str]) -> float:
    """Joint moves with ruckig, linear chains with TOPP-RA (see the module docstring). Where
    the timing of a chain (its path follows the programmed corners) cannot be held within the
    limits between its gridpoints, the estimate stands and ``notes`` says by how much."""
    lim = robot.limits
    total = wait_end
    chain: list[_LinearMove] = []

    def flush() -> float:
        if not chain:
            return 0.0
        first, where = chain[0], chain[-1].move.where
        qs = np.vstack([first.q_from[None]] + [c.q for c in chain])
        pts = np.vstack([first.start[None]] + [c.points for c in chain])
        speed = np.concatenate([[first.move.speed]] + [np.full(len(c.q), c.move.speed) for c in chain])
        k = first.move.override
        # a pass as the main command writes it (one speed, at least a run-in, a scan move and a
        # run-out): timed as the main command times its runs, jerk-limited along the cubic
        # spline through the programmed points (the 1 mm steps of the lines would put the
        # corners' curvature, which the controller's blending rounds off, into the jerk)
        if len(chain) >= 3 and len({c.move.speed for c in chain}) == 1:
            knots_q = np.vstack([first.q_from[None]] + [c.q[-1:] for c in chain])
            knots_p = np.vstack([first.start[None]] + [c.points[-1:] for c in chain])
            d = np.linalg.norm(np.diff(knots_p, axis=0), axis=1)
            if (d > 1e-6).all():
                with contextlib.suppress(CheckError):  # else: the fastest within the acceleration limits
                    run, _ = time_scan_run(knots_q, np.r_[0.0, np.cumsum(d)], lim.velocity * k,
                                           lim.acceleration * k, lim.jerk * k, float(first.move.speed),
                                           (float(d[0]), float(d[-1])))
                    chain.clear()
                    return float(run.law.duration)
        chain.clear()
        dp = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        dq = np.abs(np.diff(qs, axis=0)).max(axis=1)
        keep = np.r_[True, (dp > 1e-9) | (dq > 1e-9)]
        qs, dp, dq, speed = qs[keep], np.r_[0.0, dp][keep], np.r_[0.0, dq][keep], speed[keep]
        if len(qs) < 2:
            return 0.0
        # path parameter: TCP distance (at least 1 mm per rad of joint motion, for turns on
        # the spot); the 7th coordinate grows as distance × v_ref / v, holding each move's speed
        s = np.cumsum(np.maximum(dp, 1e-3 * dq))
        v_ref = float(speed[1:].max())
        sigma = np.cumsum(dp * v_ref / speed)
        traj, _, over = time_run(qs, s, lim.velocity * k, lim.acceleration * k, v_ref, sigma=sigma,
                                 where=where, strict=False)
        if over is not None:
            name, j, excess, _ = over
            notes.append(f"{where}: the cycle estimate of the linear moves up to here exceeds the joint "
                         f"{j + 1} {name} limit by {100 * excess:.1f} % between its samples (the "
                         "programmed corners are followed sharply)")
        return float(traj.duration)

    for piece in pieces:
        if isinstance(piece, _JointMove):
            total += flush() + piece.wait
            if piece.q_from is not None and np.abs(piece.q_to - piece.q_from).max() > 1e-12:
                k = piece.override
                total += float(_ruckig_move(piece.q_from, piece.q_to, lim.velocity * k,
                                            lim.acceleration * k, lim.jerk * k).duration)
        else:
            if piece.move.wait:
                total += flush() + piece.move.wait
            chain.append(piece)
            if not piece.move.blend:
                total += flush()
    return total + flush()


def collision_findings(result: CheckResult, program, scene, clearance: float):
    """The collision check of a checked program (``result.samples``) in ``scene`` (a
    :class:`~postproc.robot.collision.Scene`): one finding for each move along which a body
    comes nearer than ``clearance`` (m) to the part, the table or the arm — the nearest
    approach on it —, and the closest contact of all (its index that of its move), or None
    where nothing was solved."""
    if not len(result.samples):
        return [], None
    found = check_samples(scene, result.samples, clearance)
    worst: dict[int, object] = {}
    for i, c in found.below:
        k = int(result.sample_move[i])
        if k not in worst or c.distance < worst[k].distance:
            worst[k] = c
    findings = []
    for k in sorted(worst):
        c, mv = worst[k], program.moves[k]
        what = (f"penetrates the {c.second} {-c.distance * 1e3:.1f} mm deep" if c.distance < 0
                else f"comes within {c.distance * 1e3:.1f} mm of the {c.second}")
        findings.append(Finding(mv.name, mv.where, f"on the move to it the {c.first} {what} "
                                                  f"(the cell wants {clearance * 1e3:g} mm clear)"))
    s = found.smallest
    closest = type(s)(s.distance, int(result.sample_move[s.index]), s.first, s.second) if s.index >= 0 else None
    return findings, closest
