"""The time law of a scanning run: a jerk-limited profile of its path parameter (ruckig, 1 DoF).

A run (a pass or a segment of one, with its run-in and run-out) is the joint path q(s), the
cubic spline through its IK samples at the TCP arc length s (m). Along it the joints move as

    q̇ = q′ṡ,   q̈ = q′s̈ + q″ṡ²,   q⃛ = q′s⃛ + 3q″ṡs̈ + q‴ṡ³        (′ = d/ds)

so on a stretch where ṡ ≤ v the joint acceleration and jerk limits hold when

    |s̈| ≤ A = min over the stretch and the joints of (a_max − |q″|v²) / |q′|,
    |s⃛| ≤ J = min of (j_max − 3|q″|vA − |q‴|v³) / |q′|.

The law s(t) goes from rest to rest through plateaus of constant ṡ: the scan speed wherever the
joint limits allow it — where they do not, the largest speed v_scan·0.95^i (i = 1, 2, …) below
the joint velocity limits, 0.9 of the speed at which q″ṡ² alone reaches an acceleration limit
and 0.9 of that at which q‴ṡ³ alone reaches a jerk limit (the margins leave room to change
speed). Between plateaus the speed changes in a time-optimal jerk-limited transition (ruckig's
velocity interface, zero acceleration at both ends) within the A and J of its own stretch,
always inside the faster plateau's stretch; a plateau too short for its transitions drops to
the next speed down. The start from rest and the stop are spread over 80 % of the run-in (up
to the laser start) and of the run-out, 0.1 s at most, with a jerk lower than J where J allows
a shorter ramp: the run-in is there to get up to speed, and a gentle start leaves a lagging
servo time to settle from the approach before the laser starts (a 50 rad/s servo was 0.08 mm
off the path at the first scanned sample, 0.64 mm with time-optimal ramps; 0.09 s longer on
test_surface's 32 s). Each law is sampled at 1 kHz and checked against the joint limits
(+1 %); where the check fails it is planned again with tighter bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import CheckError

# ruckig and scipy are imported where used: heavy to load, and `import postproc` stays fast

#: ratio of consecutive plateau speeds below the scan speed
LEVEL = 0.95
#: a plateau's speed at most these fractions of the speeds at which q″ṡ² alone reaches an
#: acceleration limit and q‴ṡ³ alone a jerk limit
ROOM_ACC, ROOM_JERK = 0.9, 0.9
#: the start from rest (the stop) spread over this fraction of the run-in (run-out), and over
#: no longer than this, s
EASE, EASE_TIME = 0.8, 0.1
#: derivative samples per interval between the path's samples
_SUB = 4


@dataclass(frozen=True)
class PathLaw:
    """s(t) in pieces of constant jerk: piece k starts at time t[k] (s) with position p[k] (m),
    velocity v[k] (m/s) and acceleration a[k] (m/s²) and has jerk j[k] (m/s³); t (m + 1,)
    ends with the duration."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, ṡ, s̈, s⃛) at the times t (clipped to the law's span), each of t's shape (1-D)."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.j) - 1)
        h = t - self.t[k]
        p, v, a, j = self.p[k], self.v[k], self.a[k], self.j[k]
        return (p + h * (v + h * (a / 2 + h * j / 6)), v + h * (a + h * j / 2), a + h * j, j.copy())


@dataclass(frozen=True)
class TimedRun:
    """One run timed: its joint path ``path`` (scipy CubicSpline of q (6,) over s, m) and the
    law s(t); ``evaluate(t)`` gives (q, q̇, q̈) and ``jerk(t)`` q⃛, (len(t), 6) each."""

    path: object = field(repr=False)
    law: PathLaw
    length: float

    @property
    def duration(self) -> float:
        return self.law.duration

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, sd, sdd, _ = self.law(t)
        s = np.clip(s, 0.0, self.length)
        d1 = self.path(s, 1)
        return self.path(s), d1 * sd[:, None], d1 * sdd[:, None] + self.path(s, 2) * (sd * sd)[:, None]

    def jerk(self, t: np.ndarray) -> np.ndarray:
        s, sd, sdd, sddd = self.law(t)
        s = np.clip(s, 0.0, self.length)
        return (self.path(s, 1) * sddd[:, None] + 3 * self.path(s, 2) * (sd * sdd)[:, None]
                + self.path(s, 3) * (sd ** 3)[:, None])


@dataclass(frozen=True)
class _Derivatives:
    """|q′|, |q″|, |q‴| (m, 6) of a run's path at the dense arc lengths s (m,)."""

    s: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    d3: np.ndarray

    def stretch(self, lo: float, hi: float, within: tuple[float, float]) -> slice:
        """The samples covering [lo, hi] — with the one on either side, as far as they lie
        in ``within`` (the plateau's stretch: its neighbours' samples may be slower)."""
        first = int(np.searchsorted(self.s, within[0] - 1e-12, side="left"))
        last = int(np.searchsorted(self.s, within[1] + 1e-12, side="right"))
        i0 = max(int(np.searchsorted(self.s, lo, side="right")) - 1, first)
        i1 = min(int(np.searchsorted(self.s, hi, side="left")) + 1, last)
        return slice(i0, max(i1, i0 + 1))


def _bounds(der: _Derivatives, sel: slice, v: float, dv: float, amax: np.ndarray,
            jmax: np.ndarray) -> tuple[float, float]:
    """(A, J): bounds on |s̈| and |s⃛| that hold the joint acceleration and jerk limits on the
    samples ``sel`` at speeds up to v (module docstring), chosen for a change of speed by dv:
    its peak s̈ is at most sqrt(dv J), so A need not be larger (a smaller A leaves more of the
    jerk limit to s⃛). Raises CheckError where the limits leave no room to change speed."""
    d1, d2, d3 = der.d1[sel], der.d2[sel], der.d3[sel]
    moving = d1 > 0
    if not moving.any():  # no joint moves along the stretch: nothing bounds s (a finite stand-in)
        return 1e3, 1e6
    amax, jmax = np.broadcast_to(amax, d1.shape)[moving], np.broadcast_to(jmax, d1.shape)[moving]
    d1, d2, d3 = d1[moving], d2[moving], d3[moving]  # flattened: one entry per sample and joint
    a_room = float(((amax - d2 * v * v) / d1).min())
    j_left = jmax - d3 * v ** 3
    strained = d2 > 0  # half of the jerk left at most for the 3|q″|ṡs̈ term
    if strained.any():
        a_room = min(a_room, float((0.5 * j_left[strained] / (3 * d2[strained] * v)).min()))

    def jerk_bound(a: float) -> float:
        return float(((j_left - 3 * d2 * v * a) / d1).min())

    a = a_room
    for _ in range(4):  # the fixed point a = sqrt(dv J(a)), where the change is shortest
        a = min(a_room, math.sqrt(max(dv * jerk_bound(a), 0.0)))
    a = min(a_room, 1.001 * a)
    j = jerk_bound(a)
    if not (a > 0 and j > 0):
        raise CheckError("the joint acceleration or jerk limits leave no room to change the scanning "
                         "speed", stage="timing")
    return a, j


def _change(v1: float, v2: float, amax: float, jmax: float) -> list[tuple[float, float]]:
    """The time-optimal change of speed from v1 to v2 (zero acceleration at both ends) within
    |s̈| ≤ amax and |s⃛| ≤ jmax, by ruckig: its pieces (duration s, jerk m/s³)."""
    import ruckig

    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    out = ruckig.Trajectory(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v1], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [0.0], [v2], [0.0]
    inp.max_velocity = [max(v1, v2) + 1.0]  # unused by the velocity interface
    inp.max_acceleration, inp.max_jerk = [amax], [jmax]
    result = otg.calculate(inp, out)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise CheckError(f"ruckig could not plan a change of the scanning speed ({result})", stage="timing")
    prof = out.profiles[0][0]
    pieces = list(zip(prof.brake.t, prof.brake.j)) + list(zip(prof.t, prof.j))
    return [(float(d), float(j)) for d, j in pieces if d > 0.0]


def _distance(v0: float, pieces: list[tuple[float, float]]) -> float:
    """The distance covered by ``pieces`` (duration, jerk) from speed v0 at zero acceleration."""
    p, v, a = 0.0, v0, 0.0
    for h, j in pieces:
        p += h * (v + h * (a / 2 + h * j / 6))
        v += h * (a + h * j / 2)
        a += h * j
    return p


def _levels(der: _Derivatives, v_scan: float, vmax: np.ndarray, amax: np.ndarray,
            jmax: np.ndarray) -> np.ndarray:
    """(m,) int: the plateau speed at each derivative sample, as i in v_scan·LEVEL^i."""
    with np.errstate(divide="ignore"):
        w = np.minimum.reduce([
            np.full(len(der.s), v_scan),
            (vmax / der.d1).min(axis=1),
            ROOM_ACC * np.sqrt(amax / der.d2).min(axis=1),
            ROOM_JERK * np.cbrt(jmax / der.d3).min(axis=1)])
    if not np.isfinite(w).all() or (w <= 0).any():
        raise CheckError("the joint path has no finite derivative along the arc length (repeated "
                         "or coincident samples?)", stage="timing")
    i = np.ceil(np.log(v_scan / w) / -math.log(LEVEL) - 1e-9)
    return np.maximum(i, 0).astype(np.int64)


def _regions(der: _Derivatives, level: np.ndarray) -> list[list]:
    """[lo m, hi m, level] for the runs of equal level; a boundary is at the faster side's
    last sample, so that the slower speed covers the interval between the two samples."""
    cut = np.flatnonzero(np.diff(level)) + 1  # first sample of each new region
    starts = np.r_[0, cut]
    out = []
    for n, k in enumerate(starts):
        lo = 0.0 if n == 0 else (der.s[k] if level[k] < level[k - 1] else der.s[k - 1])
        out.append([float(lo), None, int(level[k])])
        if n:
            out[-2][1] = out[-1][0]
    out[-1][1] = float(der.s[-1])
    return out


def _merge(regions: list[list]) -> list[list]:
    out: list[list] = []
    for r in regions:
        if out and out[-1][2] == r[2]:
            out[-1][1] = r[1]
        else:
            out.append(list(r))
    return out


def _plan(der: _Derivatives, v_scan: float, vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray,
          ramps: tuple[float, float] = (0.0, 0.0)) -> list[tuple[float, float]]:
    """The law as pieces (duration s, jerk m/s³) from rest at s = 0 to rest at the end; the
    start from rest and the stop spread over EASE of the ``ramps`` distances (m) where the
    bounds allow a shorter one."""
    regions = _regions(der, _levels(der, v_scan, vmax, amax, jmax))
    for _ in range(1000):
        speed = [v_scan * LEVEL ** r[2] for r in regions]
        plans, short = [], []
        for n, (lo, hi, _) in enumerate(regions):
            v = speed[n]
            before = speed[n - 1] if n else 0.0
            after = speed[n + 1] if n + 1 < len(regions) else 0.0
            up = down = ()
            d_up = d_down = 0.0
            first, last = n == 0, n + 1 == len(regions)
            longest = 0.5 * min(EASE_TIME * v, hi - lo)  # a ramp's mean speed is v / 2
            if before < v:
                ease = min(EASE * ramps[0], longest) if first else 0.0
                up, d_up = _transition(der, lo, hi, before, v, amax, jmax, at_start=True, ease=ease)
            if after < v:
                ease = min(EASE * ramps[1], longest) if last else 0.0
                down, d_down = _transition(der, lo, hi, v, after, amax, jmax, at_start=False, ease=ease)
            if d_up + d_down > hi - lo:
                short.append(n)
            plans.append((up, (hi - lo - d_up - d_down) / v, down))
        if not short:
            break
        for n in short:
            regions[n][2] += 1
        regions = _merge(regions)
    else:
        raise CheckError("no jerk-limited timing of the run found", stage="timing")
    pieces: list[tuple[float, float]] = []
    for up, cruise, down in plans:
        pieces += list(up)
        if cruise > 0:
            pieces.append((cruise, 0.0))
        pieces += list(down)
    return pieces


def _transition(der: _Derivatives, lo: float, hi: float, v1: float, v2: float, amax: np.ndarray,
                jmax: np.ndarray, at_start: bool, ease: float = 0.0) -> tuple[list[tuple[float, float]], float]:
    """The change from v1 to v2 at the start (or end) of the stretch [lo, hi] of the faster
    of the two: its pieces and distance. The bounds are those of the whole stretch, then of
    the part the transition covers (a subset: the bounds only grow, the distance shrinks).
    ``ease`` > 0: where the bounds allow a shorter change, spread it over that distance (m)
    with a lower jerk instead (the bounds taken over that distance)."""
    v, dv = max(v1, v2), abs(v2 - v1)
    if ease > 0:
        sel = der.stretch(lo, lo + ease, (lo, hi)) if at_start else der.stretch(hi - ease, hi, (lo, hi))
        a, j = _bounds(der, sel, v, dv, amax, jmax)
        pieces = _change(v1, v2, a, j)
        if _distance(v1, pieces) < ease:
            pieces = _change(v1, v2, a, min(j, _jerk_over(v1, v2, a, ease)))
            return pieces, _distance(v1, pieces)
    sel = der.stretch(lo, hi, (lo, hi))
    for _ in range(2):
        a, j = _bounds(der, sel, v, dv, amax, jmax)
        pieces = _change(v1, v2, a, j)
        d = _distance(v1, pieces)
        sel = der.stretch(lo, lo + d, (lo, hi)) if at_start else der.stretch(hi - d, hi, (lo, hi))
    return pieces, d


def _jerk_over(v1: float, v2: float, a: float, distance: float) -> float:
    """The jerk bound at which the time-optimal change from v1 to v2 (|s̈| ≤ a, zero
    acceleration at both ends: its mean speed is (v1 + v2)/2) covers ``distance``, m/s³."""
    dv = abs(v2 - v1)
    t = 2 * distance / (v1 + v2)
    j = 4 * dv / (t * t)  # jerk phases only: t = 2 sqrt(dv / j), peak acceleration sqrt(dv j)
    return j if j * dv <= a * a else a / (t - dv / a)


def _law(pieces: list[tuple[float, float]]) -> PathLaw:
    n = len(pieces)
    t, p, v, a, j = (np.zeros(n + 1), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    pk = vk = ak = tk = 0.0
    for k, (h, jk) in enumerate(pieces):
        p[k], v[k], a[k], j[k], t[k] = pk, vk, ak, jk, tk
        pk += h * (vk + h * (ak / 2 + h * jk / 6))
        vk += h * (ak + h * jk / 2)
        ak += h * jk
        tk += h
    t[n] = tk
    return PathLaw(t=t, p=p, v=v, a=a, j=j)


def time_scan_run(q: np.ndarray, s: np.ndarray, vmax: np.ndarray, amax: np.ndarray,
                  jmax: np.ndarray, v_scan: float, ramps: tuple[float, float] = (0.0, 0.0),
                  pass_no: int | None = None) -> tuple[TimedRun, np.ndarray]:
    """Time one run from rest to rest with a jerk-limited law s(t) (module docstring).

    q: (n, 6) rad at the arc lengths s (n,) m, from 0, increasing. vmax, amax, jmax: (6,) joint
    limits (rad/s, rad/s², rad/s³). v_scan: the TCP speed to hold, m/s. ramps: the run-in up to
    the laser start and the run-out after its stop, m. Returns the timed run and its 1 kHz
    sample times. Raises CheckError where no retry holds the limits within 1 %.
    """
    from scipy.interpolate import CubicSpline

    if len(s) < 2 or (np.diff(s) <= 0).any():
        raise CheckError("the run's arc length does not increase", stage="timing", pass_index=pass_no)
    path = CubicSpline(s, q)  # as toppra's SplineInterpolator (not-a-knot)
    dense = np.interp(np.arange((len(s) - 1) * _SUB + 1) / _SUB, np.arange(len(s)), s)
    der = _Derivatives(dense, *(np.abs(path(dense, k)) for k in (1, 2, 3)))
    for scale in (1.0, 0.98, 0.95, 0.9, 0.8):
        try:
            law = _law(_plan(der, v_scan, vmax * scale, amax * scale, jmax * scale, ramps))
        except CheckError as exc:
            raise exc.located(pass_index=pass_no) from exc
        run = TimedRun(path=path, law=law, length=float(s[-1]))
        # 1 kHz, or where the run is slow (a small --override) 50 samples a path interval
        t_grid = np.linspace(0.0, law.duration, max(2, min(math.ceil(law.duration * 1000), 50 * len(dense)) + 1))
        problem = _verify(run, t_grid, vmax, amax, jmax)
        if problem is None:
            return run, t_grid
    name, j, excess, at = problem
    raise CheckError(f"the timed run exceeds the joint {name} limit by {100 * excess:.1f} % "
                     f"at t = {at:.3f} s", stage="timing", pass_index=pass_no, joint=j + 1)


def _verify(run: TimedRun, t_grid: np.ndarray, vmax: np.ndarray, amax: np.ndarray,
            jmax: np.ndarray) -> tuple[str, int, float, float] | None:
    """Sampled check: joint velocity, acceleration and jerk (the law's and the differences of
    the sampled acceleration) within the limits + 1 %. (what, joint, excess, time) or None."""
    _, qd, qdd = run.evaluate(t_grid)
    jerk = np.abs(run.jerk(t_grid))
    jerk[1:] = np.maximum(jerk[1:], np.abs(np.diff(qdd, axis=0)) / np.diff(t_grid)[:, None])
    for name, value, limit in (("velocity", qd, vmax), ("acceleration", qdd, amax), ("jerk", jerk, jmax)):
        ratio = np.abs(value) / limit
        if ratio.max() > 1.01:
            i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
            return name, int(j), float(ratio[i, j] - 1), float(t_grid[i])
    return None
