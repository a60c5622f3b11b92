"""The adaptive strategy: passes as offsets of the previous pass on the surface (an offset
field solved on a refined copy of the surface), each the laser's effective width from the last,
instead of straight lines in the flattening."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model import Flattening, Scanner, ScanPath, Surface
from .lines import (
    MAX_PASSES,
    _Driven,
    _driven_points,
    _laser_frames,
    _oriented_path,
    line_levels,
    long_axis_frame,
    refine,
)
from .metrics import densify

# scipy is imported where used: heavy to load, and `import postproc` stays fast


def adaptive(surface: Surface, flat: Flattening, scanner: Scanner, i3d: float,
             bridge: float | None = None, across: bool = False, band: float | None = None) -> ScanPath:
    """Passes I3D apart in 3D everywhere, on non-developable surfaces too (beyond the paper).

    ISOvScan spaces straight 2D lines by one mean scale k, so the 3D spacing drifts where the
    local scale k_j differs from it (paper §4.4). Here the passes are offset curves on the
    surface: each pass is the set of surface points at the 3D distance I3D from the pass
    before it, on the side away from it — so every point of a pass has its nearest point of
    the next pass exactly I3D away, the spacing the metric measures. The first pass is the
    middle one, placed as ISOvScan places its middle line (h = k·y, the flattening's
    cross-pass coordinate in 3D units on average); the others follow it both ways until the
    laser band covers the part (the set shifted half an interval, or closed by a nearer pass,
    where a strip would be left over). The side of a pass and the order along it come from
    the flattening; beyond the ends of a pass the next one keeps ISOvScan's straight course
    (see :func:`_offset_field`). Coarse meshes are refined first (:func:`refine`).
    Orientation as in ISOvScan. The planner then scans past slanted pass ends
    (:func:`overscan`). bridge: the gaps (m) the planner will scan across
    (:func:`bridge_gaps`; default twice the laser width), which the next pass follows straight.
    across, band: as :func:`isovscan` (the band also sets where the outermost passes leave
    a strip uncovered).
    """
    lopt3d = scanner.laser_width if band is None else band
    bridge = 2.0 * scanner.laser_width if bridge is None else bridge
    rot = long_axis_frame(flat.uv)
    if across:
        rot = np.array([[0.0, 1.0], [-1.0, 0.0]]) @ rot
    surface, uv = refine(surface, flat.uv, i3d / 4.0)  # the offset field is linear per face
    xy = uv @ rot.T
    height = flat.k * xy[:, 1]  # across the passes, in 3D units on average
    levels = line_levels(height, i3d, lopt3d)
    seed = float(levels[len(levels) // 2])
    k_ratio = max(1.0, float(flat.k / max(float(flat.face_scale.min()), 1e-12)))
    passes = _offset_passes(surface, xy, height, seed, i3d, lopt3d, bridge, k_ratio, close=False)
    # centre the set: move the middle pass by half the difference of the uncovered margins;
    # where strips stay uncovered on both sides, try the set half an interval off (one pass
    # more or less, as ISOvScan's line count changes parity) and keep the one that covers more
    lo_margin, hi_margin = passes[1]
    if np.isfinite([lo_margin, hi_margin]).all():
        seeds = [seed + float(np.clip(0.5 * (hi_margin - lo_margin), -0.5 * i3d, 0.5 * i3d))]
        if min(lo_margin, hi_margin) > 0:
            seeds += [seed + 0.5 * i3d, seed - 0.5 * i3d]
        tried = [(max(passes[1]), len(np.unique(passes[0].line)), 0.0, seed)]
        for sd in seeds:
            if abs(sd - seed) > 1e-3 * i3d:
                trial = _offset_passes(surface, xy, height, sd, i3d, lopt3d, bridge, k_ratio, close=False)
                tried.append((max(trial[1]), len(np.unique(trial[0].line)), abs(sd - seed), sd))
        covered = [t for t in tried if t[0] <= 0]
        best = min(covered, key=lambda t: (t[1], t[2])) if covered else min(tried)
        if best[3] != seed or best[0] > 0:  # else the first set stands: nothing to close
            seed = best[3]
            passes = _offset_passes(surface, xy, height, seed, i3d, lopt3d, bridge, k_ratio)
    elif max(lo_margin, hi_margin) > 0:
        passes = _offset_passes(surface, xy, height, seed, i3d, lopt3d, bridge, k_ratio)
    pts = passes[0]
    py = pts.values(xy[:, 1], surface)
    beam, laser = _laser_frames(surface, xy, pts.line, pts.x, py, scanner.laser_width / flat.k)
    return _oriented_path(pts, beam, laser, "adaptive", scanner, i3d)


def _offset_passes(surface: Surface, xy: np.ndarray, height: np.ndarray, seed: float,
                   i3d: float, lopt3d: float, bridge: float, k_ratio: float,
                   close: bool = True) -> tuple[_Driven, tuple[float, float]]:
    """The adaptive passes from the level ``seed`` of ``height`` (see :func:`adaptive`), in
    travel order; and the distances from the outermost passes to the farthest surface beyond
    them, less half the laser width (positive where a strip is left uncovered; inf where the
    passes stopped for want of progress), m. With ``close``, where the surface ends less than
    I3D but more than half a laser width beyond the last pass, a closing pass nearer than I3D
    covers the strip. k_ratio: mean over smallest face scale of the flattening, ≥ 1."""
    first = _driven_points(surface, np.stack([xy[:, 0], height - seed], axis=1), np.zeros(1))
    found = {0: first}
    margins = []
    for direction in (1, -1):
        current, previous, k = first, None, 0
        while True:
            field, reach, exact = _offset_field(surface, height, current, i3d, lopt3d, direction,
                                                bridge, k_ratio)
            if previous is not None:  # not back towards the pass before (folds, outline ends)
                ahead = np.flatnonzero((field > 0) & exact)  # far vertices are never behind
                back, _, known = _offset_field(surface, height, previous, i3d, lopt3d, direction,
                                               bridge, k_ratio, rows=ahead, with_reach=False)
                behind = ahead[known & (back < field[ahead] + 1e-9)]
                field[behind], reach[behind] = -np.inf, 0.0
            beyond = float(reach.max())  # farthest surface beyond the pass, from the pass itself
            level = i3d
            strip = float(field.max()) - 0.5 * lopt3d  # beyond the band, the pass ends prolonged
            if close and beyond > 0.5 * lopt3d and float(field.max()) < i3d and strip > 0.1 * lopt3d:
                # the surface ends less than I3D beyond the pass but a strip of more than a
                # tenth of the laser width lies outside its band: one closing pass, nearer,
                # with the farthest surface at the edge of its band
                level = strip
            if beyond <= 0.5 * lopt3d or float(field.max()) < level or len(found) >= MAX_PASSES:
                margins.append(beyond - 0.5 * lopt3d)
                break
            try:
                nxt = _driven_points(surface, np.stack([xy[:, 0], np.maximum(field, -1.0)], axis=1),
                                     np.array([level]))
            except InputError:  # no run of two points or more: nothing left to scan this way
                margins.append(beyond - 0.5 * lopt3d)
                break
            h_now = float(current.values(height, surface).mean())
            h_next = float(nxt.values(height, surface).mean()) \
                if len(nxt.position) else h_now
            if direction * (h_next - h_now) < 0.25 * level:  # no progress across the part: stop
                margins.append(beyond - 0.5 * lopt3d)
                break
            k += direction
            found[k], previous, current = nxt, current, nxt
    if len(found) >= MAX_PASSES:
        raise InputError(f"more than {MAX_PASSES} adaptive passes {i3d * 1e3:.4g} mm apart would be "
                         "needed (check --pass-interval and --laser-width, in mm)", stage="passes")
    rows, line, seg = [], [], []
    ordered = [found[key] for key in sorted(found)]
    offset = np.cumsum([0] + [len(d.position) for d in ordered])
    for p, d in enumerate(ordered):
        runs = [np.flatnonzero(d.segment_index == s) for s in np.unique(d.segment_index)]
        if p % 2 == 1:  # boustrophedon: every other pass backwards
            runs = [r[::-1] for r in runs[::-1]]
        for s, r in enumerate(runs):
            rows.append(offset[p] + r)
            line.append(np.full(len(r), p))
            seg.append(np.full(len(r), s))
    idx, line_a = np.concatenate(rows), np.concatenate(line)

    def cat(name: str) -> np.ndarray:
        return np.concatenate([getattr(d, name) for d in ordered])[idx]

    pts = _Driven(cat("position"), line_a, cat("x"), line_a.copy(), np.concatenate(seg),
                  cat("edge"), cat("t"))
    return pts, (margins[1], margins[0])


def _offset_field(surface: Surface, height: np.ndarray, current: _Driven, i3d: float,
                  lopt3d: float, direction: int, bridge: float, k_ratio: float = 1.0,
                  rows: np.ndarray | None = None,
                  with_reach: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """(V,) signed 3D distance from each vertex to the pass ``current``, m, positive on the
    ``direction`` side (+1: where the height h = k·y is above the pass). And (V,) the distance
    of the vertices on that side to the pass (0 on the other side): what its laser band must
    reach.

    Runs of the pass less than ``bridge`` (m) apart are joined straight across the gap, as the
    scan will cross it. Each run is prolonged at both ends along its end tangent by the laser
    width. Where a
    vertex lies beyond that — its nearest point is the far end of a prolongation — or its
    nearest pass point is much farther in height than in 3D (across a fold of the part), the
    field is the height difference instead: there the passes carry on straight as ISOvScan's
    do, rather than curling round the run's end (concave outlines, slots)."""
    from scipy.spatial import cKDTree

    step = i3d / 50.0  # nearest-sample error ≤ step² / (8 d): 6e-5 I3D at d = I3D
    h_pts = current.values(height, surface)
    dense, dense_h, dense_real, real = [], [], [], []
    # runs joined across the gaps that the scan will bridge (holes): one polyline each
    chains: list[np.ndarray] = []
    for s in np.unique(current.segment_index):
        r = np.flatnonzero(current.segment_index == s)
        if chains and np.linalg.norm(current.position[r[0]] - current.position[chains[-1][-1]]) <= bridge:
            chains[-1] = np.r_[chains[-1], r]
        else:
            chains.append(r)
    for r in chains:
        p, h = current.position[r], h_pts[r]
        pts, _ = densify(p, step)
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
        arc_d = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
        on = np.ones(len(pts), dtype=bool)
        hd = np.interp(arc_d, arc, h)
        real.append(pts)
        if len(p) >= 2:  # prolong both ends along their tangents by the laser width
            ext = []
            for a, b, ha in ((p[0], p[1], h[0]), (p[-1], p[-2], h[-1])):
                t = a - b
                t = t / max(float(np.linalg.norm(t)), 1e-12)
                ext.append((a + np.outer(np.arange(1, 51) / 50 * lopt3d, t), ha))
            pts = np.vstack([ext[0][0][::-1], pts, ext[1][0]])
            hd = np.r_[np.full(50, ext[0][1]), hd, np.full(50, ext[1][1])]
            on = np.r_[False, np.ones(49, bool), on, np.ones(49, bool), False]
        dense.append(pts)
        dense_h.append(hd)
        dense_real.append(on)
    dense_a, dense_ha, on_run = np.vstack(dense), np.concatenate(dense_h), np.concatenate(dense_real)
    rows = np.arange(len(height)) if rows is None else rows
    hv = height[rows]
    # far in height, far away: along the surface the distance is at least (smallest face
    # scale / k) × the height difference, so beyond this band a vertex is more than
    # 2 (I3D + Lopt) away, and that bound stands for its distance (the cut and the coverage
    # need no more; shortcuts across folds are not taken either, as below)
    lo, hi = float(h_pts.min()), float(h_pts.max())
    band = 2.0 * (i3d + lopt3d) * k_ratio
    gap_h = np.where(hv > hi, hv - hi, np.where(hv < lo, hv - lo, 0.0))
    inside = np.abs(gap_h) <= band
    field = direction * gap_h / k_ratio
    reach = np.abs(field)
    sub = surface.vertices[rows[inside]]
    d, j = cKDTree(dense_a).query(sub, workers=-1)
    dh = direction * (hv[inside] - dense_ha[j])
    d = np.where(~on_run[j] | (np.abs(dh) > 2.0 * d + i3d), np.abs(dh), d)
    field[inside] = np.where(dh >= 0, d, -d)
    if not with_reach:
        return field, None, inside
    reach[inside], _ = cKDTree(np.vstack(real)).query(sub, workers=-1)
    return field, np.where(field > 0, reach, 0.0), inside
