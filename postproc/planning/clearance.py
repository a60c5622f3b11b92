"""The scanner kept clear of the part along a path: leaning it away from what its housing
would hit (:func:`lean_clear`), leaving out what no lean clears (:func:`keep_clear`,
:func:`clear_housing`), and capping the beam's tilt towards up (:func:`tilt_towards`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model import ScanPath
from .lines import _normalize

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: the scanner leans away from what its housing would hit by at most this much, in these steps,
#: rad, and its lean changes by at most ``LEAN_RATE`` (rad per m along the run) in and out
LEAN_MAX = math.radians(30.0)


LEAN_STEP = math.radians(10.0)


LEAN_RATE = math.radians(1.0) / 1e-3


def lean_clear(path: ScanPath, clear, ok: np.ndarray | None = None) -> tuple[ScanPath, np.ndarray]:
    """Lean the scanner where its housing would hit the part, about the laser line (the beam
    tilts along the pass, the line stays on the surface: a post ahead) or about the pass (the
    laser plane tilts sideways: a wall beside the pass), the TCP kept and the standoff along
    the new beam: by the smallest of ``LEAN_STEP``, 2·``LEAN_STEP``… up to ``LEAN_MAX`` that
    makes ``clear`` (points, beam axes, laser lines → bool) true, one way for each stretch of
    a run that hits (the way that clears more of it, then with less lean, about the laser
    line first), the lean ramped in and out smoothly, at most at ``LEAN_RATE``. Returns (the path, (N,) bool:
    clear there after leaning). The points that no lean clears are left to
    :func:`keep_clear`. ok: ``clear`` on the path as it is, if known."""
    ok = clear(path.position, path.beam_axis, path.laser_dir) if ok is None else ok
    if ok.all():
        return path, ok
    steps = np.arange(LEAN_STEP, LEAN_MAX + 1e-9, LEAN_STEP)

    def leaned(rows: np.ndarray, angle: np.ndarray, about: int) -> tuple[np.ndarray, np.ndarray]:
        """(beam, laser) turned by ``angle`` about the laser line (about=0) or the pass (1)."""
        b, x = path.beam_axis[rows], path.laser_dir[rows]
        c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
        if about == 0:
            return c * b + s * np.cross(x, b), x
        return c * b + s * x, c * x - s * b

    ways = [(about, sign) for about in (0, 1) for sign in (1.0, -1.0)]
    for r in path.runs():
        bad = ~ok[r]
        if not bad.any():
            continue
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path.position[r], axis=0), axis=1))]
        lean = np.zeros((2, len(r)))  # per way of turning
        edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            rows = r[a:b]
            best = None
            for about, sign in ways:
                need = np.full(len(rows), np.inf)
                for step in steps:
                    todo = np.isinf(need)
                    if not todo.any():
                        break
                    t = rows[todo]
                    vb, vl = leaned(t, np.full(len(t), sign * step), about)
                    need[np.flatnonzero(todo)[clear(path.position[t], vb, vl)]] = step
                key = (int(np.isinf(need).sum()), float(need[np.isfinite(need)].max(initial=0.0)))
                if best is None or key < best[0]:
                    best = (key, about, sign, np.where(np.isinf(need), LEAN_MAX, need))
            _, about, sign, need = best
            # ramp: a smooth step (3x² − 2x³) down from each point's need, its steepest slope
            # LEAN_RATE, so that the smoothing B-spline follows it
            width = 1.5 * need / LEAN_RATE
            x = np.clip(1.0 - np.abs(s[:, None] - s[a:b][None, :]) / width[None, :], 0.0, 1.0)
            env = (need[None, :] * x * x * (3.0 - 2.0 * x)).max(axis=1)
            lean[about] = np.where(env > np.abs(lean[about]), sign * env, lean[about])
        for about in (0, 1):
            moved = np.flatnonzero(lean[about] != 0.0)
            if len(moved):
                vb, vl = leaned(r[moved], lean[about, moved], about)
                path = dataclasses.replace(path, beam_axis=_set(path.beam_axis, r[moved], vb),
                                           laser_dir=_set(path.laser_dir, r[moved], vl))
    return path, clear(path.position, path.beam_axis, path.laser_dir)


def _set(a: np.ndarray, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    out = a.copy()
    out[rows] = values
    return out


def keep_clear(path: ScanPath, clear, index: bool = False, step: float | None = None):
    """The path without its points where the scanner may not be (``clear``: points, beam axes
    → bool; a boss the pass runs under, the scanner inside the part), each run split where
    they were; runs left with fewer than two points go, segments renumbered. index: return
    (the path, the rows of ``path`` it kept) instead. step: check the runs at most this far
    apart (m), so that a straight run with a blocked end is cut short, not lost; of the
    points added for the check only the new ends of runs stay."""
    if step is not None:
        if index:
            raise ValueError("keep_clear: index and step do not go together")
        if not len(path.position):
            return path
        dense, added = densify(path, step)
        kept, idx = keep_clear(dense, clear, index=True)
        ends = np.zeros(len(idx), dtype=bool)
        for r in kept.runs():
            ends[r[0]] = ends[r[-1]] = True
        return _rows(kept, np.flatnonzero(~added[idx] | ends))
    ok = clear(path.position, path.beam_axis)
    if ok.all():
        return (path, np.arange(len(path.position))) if index else path
    rows, seg = [], []
    for r in path.runs():
        keep = ok[r]
        edges = np.flatnonzero(np.diff(np.r_[0, keep.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a >= 2:
                rows.append(r[a:b])
    if not rows:
        empty = _rows(path, np.zeros(0, dtype=np.int64))
        return (empty, np.zeros(0, dtype=np.int64)) if index else empty
    count: dict[int, int] = {}
    for r in rows:
        p = int(path.pass_index[r[0]])
        seg.append(np.full(len(r), count.get(p, 0)))
        count[p] = count.get(p, 0) + 1
    idx = np.concatenate(rows)
    pas = path.pass_index[idx]
    _, new = np.unique(pas, return_inverse=True)  # passes left with no point close up
    out = dataclasses.replace(path, position=path.position[idx], laser_dir=path.laser_dir[idx],
                              beam_axis=path.beam_axis[idx], pass_index=new.astype(np.int64),
                              segment_index=np.concatenate(seg).astype(np.int64),
                              on_part=None if path.on_part is None else path.on_part[idx],
                              patch_index=None if path.patch_index is None else path.patch_index[idx])
    return (out, idx) if index else out


def densify(path: ScanPath, step: float) -> tuple[ScanPath, np.ndarray]:
    """The path with points added along each run so that none is more than ``step`` (m) from
    the next: positions interpolated, beam axes and laser lines blended (and made unit and
    square again). Returns (the path, (N',) bool: True for the added points)."""
    if not len(path.position):
        return path, np.zeros(0, dtype=bool)
    rows, weights = [], []
    for r in path.runs():
        d = np.linalg.norm(np.diff(path.position[r], axis=0), axis=1)
        k = np.maximum(1, np.ceil(d / step).astype(int))  # pieces between point i and i + 1
        a = np.repeat(np.arange(len(r) - 1), k)  # within the run
        w = np.concatenate([np.arange(n) / n for n in k]) if len(k) else np.zeros(0)
        rows.append((np.r_[r[a], r[-1]], np.r_[r[a + 1], r[-1]]))
        weights.append(np.r_[w, 0.0])
    i = np.concatenate([x[0] for x in rows])
    j = np.concatenate([x[1] for x in rows])
    w = np.concatenate(weights)[:, None]
    pos = (1 - w) * path.position[i] + w * path.position[j]
    beam = _normalize((1 - w) * path.beam_axis[i] + w * path.beam_axis[j])
    laser = (1 - w) * path.laser_dir[i] + w * path.laser_dir[j]
    laser = _normalize(laser - (laser * beam).sum(axis=1, keepdims=True) * beam)
    added = w[:, 0] > 0
    on = None if path.on_part is None else path.on_part[i] & path.on_part[j]
    return dataclasses.replace(path, position=pos, laser_dir=laser, beam_axis=beam,
                               pass_index=path.pass_index[i], segment_index=path.segment_index[i],
                               on_part=on, patch_index=None if path.patch_index is None else path.patch_index[i]
                               ), added


def clear_housing(path: ScanPath, housing, step: float = 2e-3) -> tuple[ScanPath, ScanPath | None]:
    """Keep the scanner's housing off the part (``housing``: points, beam axes, laser lines →
    bool, as :func:`~postproc.robot.housing.housing_clear`), checked at most ``step`` (m)
    apart along the runs: the scanner leans away where that clears it (:func:`lean_clear`),
    the rest is left out, the runs split there. Returns (the path, the points left out or
    None); the points added for the check stay only where they lean or end a run."""
    if not len(path.position):
        return path, None
    dense, added = densify(path, step)
    ok = housing(dense.position, dense.beam_axis, dense.laser_dir)
    if ok.all():
        return path, None
    before = dense.beam_axis
    dense, ok = lean_clear(dense, housing, ok)
    leaned = np.abs(dense.beam_axis - before).max(axis=1) > 1e-12
    hit = keep_clear(dense, lambda p, b: ~ok) if not ok.all() else None
    kept, idx = keep_clear(dense, lambda p, b: ok, index=True)
    if not len(idx):
        return kept, hit
    ends = np.zeros(len(idx), dtype=bool)
    for r in kept.runs():
        ends[r[0]] = ends[r[-1]] = True
    return _rows(kept, np.flatnonzero(~added[idx] | leaned[idx] | ends)), hit


def _rows(path: ScanPath, idx: np.ndarray) -> ScanPath:
    """The rows ``idx`` of a path (whole runs or points inside them: the runs stay as they are)."""
    def take(a):
        return None if a is None else a[idx]
    return dataclasses.replace(path, position=path.position[idx], laser_dir=path.laser_dir[idx],
                               beam_axis=path.beam_axis[idx], pass_index=path.pass_index[idx],
                               segment_index=path.segment_index[idx], on_part=take(path.on_part),
                               patch_index=take(path.patch_index))


def tilt_towards(path: ScanPath, up: np.ndarray, max_tilt: float) -> ScanPath:
    """The path with every beam axis that leans more than ``max_tilt`` (rad) from straight
    down (−up) turned towards it until it leans ``max_tilt``, the laser line turned with it
    (about the axis VC × up): a steep flank is then scanned from higher, at a view angle of
    the difference, which the arm reaches more easily."""
    from scipy.spatial.transform import Rotation

    up = np.asarray(up, float) / np.linalg.norm(up)
    vc = path.beam_axis
    tilt = np.arccos(np.clip(-(vc @ up), -1.0, 1.0))
    over = tilt > max_tilt + 1e-12
    if not over.any():
        return path
    axis = np.cross(vc[over], -up)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    turn = Rotation.from_rotvec(axis * (tilt[over] - max_tilt)[:, None])
    beam, laser = vc.copy(), path.laser_dir.copy()
    beam[over] = turn.apply(vc[over])
    laser[over] = turn.apply(path.laser_dir[over])
    return dataclasses.replace(path, beam_axis=beam, laser_dir=laser)
