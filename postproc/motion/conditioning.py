"""Conditioning stage: smooth each run of the scan path with B-splines and resample it.

The driven points of ISOvScan sit where pass lines cross mesh edges: irregularly spaced, and
the orientation turns in jumps (the paper's own stated limit). Each run (a pass, or a
segment of a pass split by a hole) is approximated, in least squares, by one cubic B-spline
(splipy) of its positions and of its two direction vectors VC and VL, over the chord-length
parameter. The knot vector is uniform; knots are added until the fit is within the
tolerances at every driven point (0.05 mm and 0.5° by default) or the knots are
``min_knot_spacing`` apart (5 mm: closer knots would follow the jumps the smoothing is
there to remove, and ring between them). The deviation reached is reported (and, with -v,
the runs where the tolerance could not be met). A straight run-in and
run-out with the end orientation are added to the data before the fit, so that the curve
blends into them smoothly and the robot reaches scan speed before the laser starts; the
fitted run is then resampled at uniform arc length.

``splipy.curve_factory.fit_points`` is not used: it refines until it interpolates, keeping
the noise.
"""

from __future__ import annotations

import hashlib
import logging
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import ScanPath

# splipy is imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")


@dataclass(frozen=True)
class Conditioning:
    """Settings: tolerances (m, rad), closest knot spacing (m), resampling step (m),
    run-in/run-out length (m; None: chosen from the scan speed by ``pipeline.plan_timed``,
    10 mm when conditioning alone). up: (3,) the part's up (part frame); a run-in or run-out
    never goes down along it (a pass that ends on a fillet or a slope would otherwise carry
    the scanner on down towards the table): its end tangent loses its downward part. None:
    straight along the end tangents."""

    position_tolerance: float = 0.05e-3
    angle_tolerance: float = math.radians(0.5)
    min_knot_spacing: float = 5.0e-3
    step: float = 1.0e-3
    run_in: float | None = None
    up: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class ToolPath:
    """The conditioned path.

    path: a :class:`ScanPath` of the resampled points (runs with their run-in and run-out),
    each keeping its patch.
    arc: (M,) arc length of each point from the start of its run, m.
    scanning: (M,) bool, True where the laser is on (between run-in and run-out).
    deviation_position: largest distance between a driven point and the fit, m.
    deviation_angle: largest angle between a driven point's VC or VL and the fit's, rad.
    run_in: the run-in and run-out length used, m.
    """

    path: ScanPath
    arc: np.ndarray
    scanning: np.ndarray
    deviation_position: float
    deviation_angle: float
    run_in: float


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _level(t: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The unit tangent ``t`` without its part along ``up`` (straight along up: kept as it is)."""
    flat = t - (t @ up) * up
    n = float(np.linalg.norm(flat))
    return flat / n if n > 1e-6 else t


def _fit(t: np.ndarray, data: np.ndarray, n_ctrl: int):
    from splipy import BSplineBasis, curve_factory

    order = min(4, n_ctrl)
    inner = np.linspace(t[0], t[-1], n_ctrl - order + 2)
    knots = np.r_[[t[0]] * (order - 1), inner, [t[-1]] * (order - 1)]
    return curve_factory.least_square_fit(data, BSplineBasis(order, knots), t)


def _fill_gaps(t: np.ndarray, data: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, data) with rows interpolated linearly where consecutive t are more than ``step`` apart."""
    k = np.maximum(1, np.ceil(np.diff(t) / step).astype(int))
    if (k == 1).all():
        return t, data
    a = np.repeat(np.arange(len(t) - 1), k)
    w = np.concatenate([np.arange(n) / n for n in k])
    tt = np.r_[(1 - w) * t[a] + w * t[a + 1], t[-1]]
    rows = np.vstack([(1 - w)[:, None] * data[a] + w[:, None] * data[a + 1], data[-1:]])
    return tt, rows


def _deviation(curve, t, pos, vc, vl) -> tuple[float, float]:
    f = curve(t)
    d_pos = float(np.linalg.norm(f[:, :3] - pos, axis=1).max())
    c = _normalize(f[:, 3:6])
    l_ = f[:, 6:9] - np.einsum("ij,ij->i", f[:, 6:9], c)[:, None] * c
    l_ = _normalize(l_)
    ang = max(float(np.arccos(np.clip(np.einsum("ij,ij->i", c, vc), -1, 1)).max()),
              float(np.arccos(np.clip(np.einsum("ij,ij->i", l_, vl), -1, 1)).max()))
    return d_pos, ang


#: the runs conditioned last, by their contents and the settings: a plan solved again with
#: passes left out, leaned or placed again conditions the same runs again
_RUNS: dict = {}
_RUNS_KEPT = 2048


def condition(path: ScanPath, settings: Conditioning = Conditioning()) -> ToolPath:
    """Smooth, resample and extend every run of ``path`` (see the module docstring)."""
    run_in = 10.0e-3 if settings.run_in is None else settings.run_in
    out = {k: [] for k in ("pos", "vc", "vl", "pas", "seg", "arc", "scan", "patch")}
    patch = np.zeros(len(path.position), dtype=np.int64) if path.patch_index is None else path.patch_index
    dev_pos = dev_ang = 0.0
    for run in path.runs():
        pos, vc, vl = path.position[run], path.beam_axis[run], path.laser_dir[run]
        label = (int(path.pass_index[run[0]]) + 1, int(path.segment_index[run[0]]) + 1)
        digest = hashlib.blake2b(digest_size=16)
        for a in (pos, vc, vl):
            digest.update(np.ascontiguousarray(a, dtype=np.float64).data)
        key = (settings, run_in, digest.digest())
        if key not in _RUNS:
            _RUNS[key] = _condition_run(pos, vc, vl, settings, run_in)
            while len(_RUNS) > _RUNS_KEPT:
                del _RUNS[next(iter(_RUNS))]
        got = _RUNS[key]
        if isinstance(got, float):  # too short to scan at speed: left out
            log.info("conditioning: pass %d segment %d is %.2f mm long: left out", *label, got * 1e3)
            continue
        f_pos, c, l_, arc, scan, dp, da = got
        if dp > settings.position_tolerance or da > settings.angle_tolerance:
            log.info("conditioning: pass %d segment %d: the smoothed run deviates %.3f mm and "
                     "%.2f° from the driven points (tolerances %.3f mm, %.2f°)", *label, dp * 1e3,
                     math.degrees(da), settings.position_tolerance * 1e3, math.degrees(settings.angle_tolerance))
        dev_pos, dev_ang = max(dev_pos, dp), max(dev_ang, da)
        count = len(arc)
        out["pos"].append(f_pos)
        out["vc"].append(c)
        out["vl"].append(l_)
        out["pas"].append(np.full(count, path.pass_index[run[0]]))
        out["seg"].append(np.full(count, path.segment_index[run[0]]))
        out["patch"].append(np.full(count, patch[run[0]]))
        out["arc"].append(arc)
        out["scan"].append(scan)
    if not out["pos"]:
        raise InputError("the path has no run of positive length to condition", stage="conditioning")
    cat = {k: np.concatenate(v) for k, v in out.items()}
    smooth = ScanPath(position=cat["pos"], laser_dir=cat["vl"], beam_axis=cat["vc"],
                      pass_index=cat["pas"].astype(np.int64), segment_index=cat["seg"].astype(np.int64),
                      strategy=path.strategy, pass_interval=path.pass_interval,
                      laser_width=path.laser_width, standoff=path.standoff,
                      patch_index=None if path.patch_index is None else cat["patch"].astype(np.int64))
    return ToolPath(path=smooth, arc=cat["arc"], scanning=cat["scan"],
                    deviation_position=dev_pos, deviation_angle=dev_ang, run_in=run_in)


def _condition_run(pos: np.ndarray, vc: np.ndarray, vl: np.ndarray, settings: Conditioning, run_in: float):
    """One run (driven points (n, 3), beam axes, laser lines) fitted and resampled: (points,
    beam axes, laser lines, arc length from the run's start (m), laser on, the deviations (m,
    rad)); for a run too short to scan at speed its length (m)."""
    t = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
    length = float(t[-1])
    if length < 2 * settings.step:  # too short to scan at speed
        return length
    # run-in and run-out: straight along the end tangents with the end orientation, added
    # to the data before the fit so that the curve blends into them smoothly (C²)
    n_ext = max(1, int(math.ceil(run_in / settings.step)))
    ext = np.arange(1, n_ext + 1) * (run_in / n_ext)
    k = min(3, len(pos) - 1)
    t0, t1 = _normalize(pos[k] - pos[0]), _normalize(pos[-1] - pos[-1 - k])
    if settings.up is not None:  # neither the run-in (along -t0) nor the run-out (t1) goes down
        up = _normalize(np.asarray(settings.up, dtype=np.float64))
        t0 = _level(t0, up) if t0 @ up > 0 else t0
        t1 = _level(t1, up) if t1 @ up < 0 else t1
    # where driven points are far apart (a flat stretch), points on the chord between them:
    # least squares leaves a knot span with no data free to ring
    t_fit, fit = _fill_gaps(t, np.hstack([pos, vc, vl]), 0.25 * settings.min_knot_spacing)
    data = np.vstack([
        np.hstack([pos[0] - ext[::-1, None] * t0, np.tile(vc[0], (n_ext, 1)), np.tile(vl[0], (n_ext, 1))]),
        fit,
        np.hstack([pos[-1] + ext[:, None] * t1, np.tile(vc[-1], (n_ext, 1)), np.tile(vl[-1], (n_ext, 1))])])
    te = np.r_[-ext[::-1], t_fit, length + ext]
    t_raw = t - te[0]
    te = te - te[0]
    span = float(te[-1])
    most = max(2, min(len(te) // 2, int(math.ceil(span / settings.min_knot_spacing)) + 3))
    n_ctrl = min(most, max(4, int(math.ceil(span / 0.05)) + 3))
    while True:
        curve = _fit(te, data, n_ctrl)
        dp, da = _deviation(curve, t_raw, pos, vc, vl)
        if (dp <= settings.position_tolerance and da <= settings.angle_tolerance) or n_ctrl >= most:
            break
        n_ctrl = min(most, int(math.ceil(n_ctrl * 1.5)))
    # resample at uniform arc length of the fitted curve
    dense_t = np.linspace(0.0, span, max(200, 20 * int(span / settings.step) + 1))
    dense = curve(dense_t)[:, :3]
    arc_dense = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))]
    # a uniform grid with the laser's on and off points on it, so that the scan covers
    # exactly the driven run (the run-in and run-out shortened by less than a step)
    on, off = np.interp([t_raw[0], t_raw[-1]], dense_t, arc_dense)
    n_scan = max(1, int(math.ceil((off - on) / settings.step)))
    h = (off - on) / n_scan
    k_in, k_out = int(math.floor(on / h + 1e-9)), int(math.floor((arc_dense[-1] - off) / h + 1e-9))
    arc_abs = on + h * np.arange(-k_in, n_scan + k_out + 1)
    arc = arc_abs - arc_abs[0]
    f = curve(np.interp(arc_abs, arc_dense, dense_t))
    c = _normalize(f[:, 3:6])
    l_ = _normalize(f[:, 6:9] - np.einsum("ij,ij->i", f[:, 6:9], c)[:, None] * c)
    on, off = on - arc_abs[0], off - arc_abs[0]
    return f[:, :3], c, l_, arc, (arc >= on - 1e-12) & (arc <= off + 1e-12), dp, da
