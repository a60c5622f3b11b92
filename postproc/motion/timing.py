"""Timing stage: jerk-limited scanning runs and linking moves (ruckig).

Each run (a pass or a segment of one, with its run-in and run-out) is parameterised by the
TCP arc length s in metres and timed by a jerk-limited law s(t) (:mod:`postproc.motion.profile`:
ruckig on s, one DoF, within bounds on s̈ and s⃛ derived from the joint acceleration and jerk
limits along the path): from rest up to the scan speed within the run-in, at the scan speed
exactly while scanning (slower only where the joint limits do not allow it: reported as slow),
down to rest within the run-out. Each timed run is sampled at 1 kHz and checked against the
joint velocity, acceleration and jerk limits (× the override, +1 %).

:func:`time_run` — TOPP-RA (``ParametrizeConstAccel``, which held the acceleration limits in
measurements where ``ParametrizeSpline`` overshot them) with a seventh path coordinate whose
velocity limit is the scan speed — is the fastest s(t) within the joint velocity and
acceleration limits only (a step in acceleration at each gridpoint); ``scanpost check`` uses
it to estimate the controller's time along programmed linear moves.

Between runs the robot moves rest to rest with ruckig (jerk-limited, time-optimal, in joint
space, as the program's joint moves) through the via poses of :mod:`postproc.robot.links`:
to the pose backed off from the run's end along the beam axis by the approach distance (and
up to the clearance height where the next run is on another patch), across to the next run's
via poses and onto it; from home before the first run and back home after the last.
Open-source ruckig has no intermediate waypoints, so every linking move is one
state-to-state trajectory. Runs and linking moves meet at rest with zero acceleration.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import CheckError, InputError
from ..model import JointPath, runs_of
from .linking import plan_links
from .profile import PathLaw, time_scan_run

# toppra and ruckig are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")


@dataclass(frozen=True)
class TimingSettings:
    """scan_speed: TCP speed while scanning, m/s. override: fraction of the joint velocity,
    acceleration and jerk limits used. rate: sample rate of the trajectory, Hz."""

    scan_speed: float
    override: float = 1.0
    rate: float = 250.0


@dataclass(frozen=True)
class Move:
    """One piece of the trajectory: kind ("scan" or "link"), pass and segment (from 1; 0 for
    home moves), start time and duration in s, and its evaluator t ↦ (q, qd, qdd)."""

    kind: str
    pass_no: int
    segment_no: int
    start: float
    duration: float
    evaluate: object = field(repr=False)
    scan_window: tuple[float, float] | None = None  # laser on, local times


#: the most samples a trajectory may have (about 0.7 GB with its columns)
MAX_SAMPLES = 4_000_000


@dataclass(frozen=True)
class Trajectory:
    """The sampled trajectory.

    t: (K,) s. q, qd, qdd, jerk: (K, 6) rad, rad/s, rad/s², rad/s³ (jerk by differences of
    the sampled acceleration). tcp_speed: (K,) m/s. scan: (K,) bool, laser on.
    events: (time s, True = on / False = off, pass, segment) of the scanner trigger.
    moves: the pieces. cycle_time: s. lower_bound: scanned length / scan speed + the linking
    moves, s. vias: the linking targets moved through (:func:`~postproc.motion.linking.plan_links`:
    per run, and after the last). slow: (pass, segment, from mm, to mm) stretches of the scanned path where a
    joint limit kept the TCP below 98 % of the scan speed. short_run_in: (pass, segment) of
    the runs whose run-in is too short to reach 98 % of the scan speed.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray
    tcp_speed: np.ndarray
    scan: np.ndarray
    events: list
    moves: list
    cycle_time: float
    lower_bound: float
    slow: list
    short_run_in: list
    vias: tuple = ((), ())


def _toppra_run(q: np.ndarray, s: np.ndarray, vmax: np.ndarray, amax: np.ndarray, v_scan: float,
                scale: float = 1.0, density: int = 1, sigma: np.ndarray | None = None):
    """TOPP-RA of one run; the constraints hold at the gridpoints (the path's own samples,
    about 1 mm apart, ``density`` times denser), ``scale`` tightens the joint velocity and
    acceleration limits for a retry."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    path = toppra.SplineInterpolator(s, np.c_[q, s if sigma is None else sigma])
    if density > 1:
        s = np.interp(np.arange((len(s) - 1) * density + 1) / density, np.arange(len(s)), s)
    vlim = np.c_[-np.r_[vmax * scale, v_scan], np.r_[vmax * scale, v_scan]]
    alim = np.c_[-np.r_[amax * scale, 1e3], np.r_[amax * scale, 1e3]]
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(vlim),
                        constraint.JointAccelerationConstraint(alim)], path,
                       gridpoints=s, parametrizer="ParametrizeConstAccel")
    return inst.compute_trajectory(0.0, 0.0)


def time_run(q: np.ndarray, s: np.ndarray, vmax: np.ndarray, amax: np.ndarray, v_scan: float,
             sigma: np.ndarray | None = None, pass_no: int | None = None, where: str | None = None,
             strict: bool = True):
    """Time one run from rest to rest with TOPP-RA and check it at 1 kHz (at most 200 samples a
    gridpoint).

    q: (n, 6) rad at the arc lengths s (n,) m. The TCP speed is held to ``v_scan`` (m/s)
    through a seventh path coordinate, ``sigma`` (n,) m, by default s itself; a sigma that
    grows faster than s (dσ/ds = v_scan / v(s)) holds a speed v(s) that varies along the run.
    The limits hold at the gridpoints; where sampling finds more than 1 % over in between, the
    run is timed again with tighter acceleration limits and a denser grid.
    Returns (toppra trajectory, its 1 kHz sample times, None) — or, when ``strict`` is False
    and no retry holds the limits, the last timing with (what, joint, excess, time) of its
    worst excess in third place. Raises CheckError (strict: also for the excess).
    """
    sigma = s if sigma is None else sigma
    for scale, density in ((1.0, 1), (0.98, 2), (0.95, 4), (0.9, 8)):
        traj = _toppra_run(q, s, vmax, amax, v_scan, scale, density, sigma)
        if traj is None:
            raise CheckError("TOPP-RA found no feasible timing (the path may pass too close "
                             "to a singularity)", stage="timing", pass_index=pass_no, file=where)
        # 1 kHz, but at most 200 samples a gridpoint: a slow run (a crawl of hours) stays bounded
        t_grid = np.linspace(0.0, traj.duration, max(2, min(int(math.ceil(traj.duration * 1000)), 200 * len(q)) + 1))
        problem = _verify(traj, t_grid, vmax, amax)
        if problem is None:
            return traj, t_grid, None
    if not strict:
        return traj, t_grid, problem
    name, j, excess, at = problem
    raise CheckError(f"the timed run exceeds the joint {name} limit by {100 * excess:.1f} % "
                     f"at t = {at:.3f} s", stage="timing", pass_index=pass_no, joint=j + 1, file=where)


def _ruckig_move(a: np.ndarray, b: np.ndarray, vmax, amax, jmax):
    import ruckig

    otg = ruckig.Ruckig(6)
    inp = ruckig.InputParameter(6)
    traj = ruckig.Trajectory(6)
    inp.current_position, inp.target_position = a.tolist(), b.tolist()
    inp.current_velocity = inp.current_acceleration = [0.0] * 6
    inp.target_velocity = inp.target_acceleration = [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = vmax.tolist(), amax.tolist(), jmax.tolist()
    inp.synchronization = ruckig.Synchronization.Phase  # a straight line in joint space, where it can
    result = otg.calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise CheckError(f"ruckig could not plan a linking move ({result})", stage="timing")
    return traj


def _eval_ruckig(traj):
    """(t → q, qd, qdd) of a ruckig trajectory: each joint's seven constant-jerk phases as a
    :class:`~postproc.motion.profile.PathLaw`, vectorised (a move from rest has no brake
    phase; ruckig's own ``at_time``, one time at a time, for a profile that has one)."""
    profiles = [traj.profiles[0][k] for k in range(6)]
    if any(p.brake.duration > 0 or p.accel.duration > 0 for p in profiles):
        def evaluate(t: np.ndarray):
            out = np.array([np.concatenate(traj.at_time(float(x))) for x in np.atleast_1d(t)])
            return out[:, :6], out[:, 6:12], out[:, 12:18]
        return evaluate
    laws = [PathLaw(t=np.r_[0.0, np.cumsum(p.t)], p=np.asarray(p.p[:7], float), v=np.asarray(p.v[:7], float),
                    a=np.asarray(p.a[:7], float), j=np.asarray(p.j, float)) for p in profiles]

    def evaluate(t: np.ndarray):
        q, qd, qdd, _ = (np.stack(x, 1) for x in zip(*(law(t) for law in laws)))
        return q, qd, qdd
    return evaluate


def time_path(robot, joints: JointPath, arc: np.ndarray, scanning: np.ndarray,
              settings: TimingSettings, approach: float = 0.05, standoff: float = 0.06,
              sample: bool = True) -> Trajectory:
    """Time the conditioned joint path (see the module docstring).

    joints: the IK of the conditioned path (rows in travel order, runs with run-in/out), with
    the via poses of each run's linking moves (``joints.links``). arc: (N,) arc length of each
    row from its run start, m. scanning: (N,) laser on. approach: the approach/retract
    distance along the beam axis where ``joints`` has no links, m. standoff: d*, m (the
    scanner origin's place behind the TCP, followed across the linking moves). sample: False
    leaves the samples (t, q, ...) empty, for a first look at the moves; :func:`sampled`
    fills them in.
    """
    lim = robot.limits
    k = settings.override
    vmax, amax, jmax = lim.velocity * k, lim.acceleration * k, lim.jerk * k
    runs = runs_of(joints.pass_index, joints.segment_index)
    v_scan = settings.scan_speed

    moves: list[Move] = []
    clock = 0.0
    link_time = 0.0
    scanned = 0.0
    slow: list = []
    short_run_in: list = []
    current = joints.home

    def add_link(target: np.ndarray, pass_no: int, seg_no: int) -> None:
        nonlocal clock, current, link_time
        if np.abs(target - current).max() < 1e-12:
            return
        traj = _ruckig_move(current, target, vmax, amax, jmax)
        moves.append(Move("link", pass_no, seg_no, clock, traj.duration, _eval_ruckig(traj)))
        clock += traj.duration
        link_time += traj.duration
        current = target

    vias, home = plan_links(robot, joints, standoff, approach)
    for rows, rv in zip(runs, vias):
        p_no, s_no = int(joints.pass_index[rows[0]]) + 1, int(joints.segment_index[rows[0]]) + 1
        q, s = joints.q[rows], arc[rows] - arc[rows[0]]
        for v in rv.before:  # across, down from the clearance height, the approach
            add_link(v.q, p_no, s_no)
        add_link(q[0], p_no, s_no)
        on = np.flatnonzero(scanning[rows])
        s_on, s_off = float(s[on[0]]), float(s[on[-1]])
        run, t_grid = time_scan_run(q, s, vmax, amax, jmax, v_scan, (s_on, float(s[-1]) - s_off), pass_no=p_no)
        scanned += s_off - s_on
        sv, sd, _, _ = run.law(t_grid)
        t_on = float(np.interp(s_on, sv, t_grid))
        t_off = float(np.interp(s_off, sv, t_grid))
        inside = (sv >= s_on) & (sv <= s_off)
        # short: still speeding up once the laser is on; where the joint limits hold the whole
        # run below the scan speed (a small --override), a longer run-in would not help
        if sd[sv <= s_on].max(initial=0.0) < 0.98 * min(v_scan, sd[inside].max(initial=0.0)):
            short_run_in.append((p_no, s_no))
        low = inside & (sd < 0.98 * v_scan)
        if low.any():
            edges = np.flatnonzero(np.diff(np.r_[0, low.astype(int), 0]))
            for a, b in zip(edges[::2], edges[1::2]):
                slow.append((p_no, s_no, round(float(sv[a] - s_on) * 1e3, 1), round(float(sv[b - 1] - s_on) * 1e3, 1)))
        moves.append(Move("scan", p_no, s_no, clock, run.duration, run.evaluate, (t_on, t_off)))
        clock += run.duration
        current = q[-1]
        for v in rv.after:  # the retract, then up to the clearance height
            add_link(v.q, p_no, s_no)
    for v in home:
        add_link(v.q, 0, 0)

    events = []
    for m in moves:
        if m.scan_window is not None:
            events.append((m.start + m.scan_window[0], True, m.pass_no, m.segment_no))
            events.append((m.start + m.scan_window[1], False, m.pass_no, m.segment_no))
    none = np.zeros((0, 6))
    traj = Trajectory(t=np.zeros(0), q=none, qd=none, qdd=none, jerk=none, tcp_speed=np.zeros(0),
                      scan=np.zeros(0, dtype=bool), events=events, moves=moves, cycle_time=clock,
                      lower_bound=scanned / v_scan + link_time, slow=slow,
                      short_run_in=short_run_in, vias=(vias, home))
    return sampled(traj, robot, joints.tool, settings.rate) if sample else traj


def sampled(traj: Trajectory, robot, tool: np.ndarray, rate: float) -> Trajectory:
    """``traj`` with its moves sampled at ``rate`` (Hz): t, q, qd, qdd, jerk, TCP speed
    (``tool``: flange → TCP), laser on. More than ``MAX_SAMPLES`` is an InputError."""
    n = traj.cycle_time * rate
    if n > MAX_SAMPLES:
        raise InputError(f"the trajectory lasts {traj.cycle_time:.0f} s: sampled at {rate:g} Hz it would "
                         f"have {n:.3g} samples, more than {MAX_SAMPLES:.0e}; lower --rate or raise "
                         "--override", stage="timing")
    t, q, qd, qdd, scan = _sample(traj.moves, traj.cycle_time, rate)
    jerk = np.gradient(qdd, t, axis=0) if len(t) > 1 else np.zeros_like(qdd)
    positions = (robot.fk_fast(q) @ tool)[:, :3, 3]
    tcp_speed = np.linalg.norm(np.gradient(positions, t, axis=0), axis=1) if len(t) > 1 else np.zeros(len(t))
    return dataclasses.replace(traj, t=t, q=q, qd=qd, qdd=qdd, jerk=jerk, tcp_speed=tcp_speed, scan=scan)


def _verify(traj, t_grid, vmax, amax) -> tuple[str, int, float, float] | None:
    """Sampled check of a TOPP-RA run: joint velocity and acceleration within limits + 1 %.
    Returns (what, joint, excess fraction, time) of the worst violation, or None."""
    qd = traj(t_grid, 1)[:, :6]
    qdd = traj(t_grid, 2)[:, :6]
    for name, value, limit in (("velocity", qd, vmax), ("acceleration", qdd, amax)):
        ratio = np.abs(value) / limit
        if ratio.max() > 1.01:
            i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
            return name, int(j), float(ratio[i, j] - 1), float(t_grid[i])
    return None


def _sample(moves: list[Move], total: float, rate: float):
    n = int(math.floor(total * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    if t[-1] < total - 1e-12:
        t = np.r_[t, total]
    q = np.zeros((len(t), 6))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    scan = np.zeros(len(t), dtype=bool)
    starts = np.array([m.start for m in moves])
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(moves) - 1)
    for i, m in enumerate(moves):
        sel = np.flatnonzero(which == i)
        if len(sel) == 0:
            continue
        local = np.clip(t[sel] - m.start, 0.0, m.duration)
        q[sel], qd[sel], qdd[sel] = m.evaluate(local)
        if m.scan_window is not None:
            scan[sel] = (local >= m.scan_window[0]) & (local <= m.scan_window[1])
    return t, q, qd, qdd, scan
