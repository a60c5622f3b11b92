"""Pass stage: driven points and scanner orientations (ISOvScan and the zigzag baseline).

Both strategies cut a planar image of the surface with parallel, equidistant lines running
along the long side of its minimum-area bounding rectangle and take the driven points where
the lines cross the mesh edges (paper §3.2). They differ in the planar image and the
orientation:

* ``isovscan`` (paper §3.2–3.4): the image is the LSCM flattening; lines are I2D = I3D / k
  apart. At each driven point the laser segment across the pass (length lopt = Lopt / k in
  2D) gives VL from its mapped end points and VC from the area-weighted mean normal of the
  faces it crosses.
* ``zigzag`` (paper §3.5): the image is the orthogonal projection along one constant beam
  axis (the reversed area-weighted mean normal); lines are I3D·cos θ̄ apart, θ̄ the
  area-weighted mean angle between the face normals and that axis; orientation constant.

A driven point on edge (a, b) at fraction t maps to 3D as (1 − t)·P_a + t·P_b: the
barycentric coordinates of a point on an edge. Passes run boustrophedon.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import EdgeTopology, Flattening, Scanner, ScanPath, Surface

#: more passes than this is taken for a unit mistake in the settings
MAX_PASSES = 2000

# --------------------------------------------------------------------------- geometry helpers

def long_axis_frame(xy: np.ndarray) -> np.ndarray:
    """(2, 2) rotation R whose first row is the long side of the minimum-area rectangle.

    ``xy @ R.T`` puts the rectangle's long side along x. Rotating calipers over the convex
    hull; the sign is fixed so that the axis has a positive first non-zero component.
    """
    from scipy.spatial import ConvexHull

    try:
        hull = xy[ConvexHull(xy).vertices]
    except Exception as exc:  # qhull: all points on a line
        raise InputError(f"the surface is degenerate in the plane ({exc})", stage="passes") from exc
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.arctan2(edges[:, 1], edges[:, 0]) % (math.pi / 2)
    best = None
    for ang in np.unique(np.round(angles, 12)):
        d = np.array([math.cos(ang), math.sin(ang)])
        p = hull @ np.stack([d, [-d[1], d[0]]]).T
        ext = np.ptp(p, axis=0)
        area = ext[0] * ext[1]
        if best is None or area < best[0] * (1 - 1e-12):
            best = (area, d, ext)
    _, d, ext = best
    if ext[1] > ext[0]:
        d = np.array([-d[1], d[0]])
    if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
        d = -d
    return np.stack([d, [-d[1], d[0]]])


def line_levels(y: np.ndarray, step: float, width: float) -> np.ndarray:
    """Levels of equidistant lines ``step`` apart covering [min y, max y] with a band of
    ``width`` centred on each line, the set centred on the range."""
    lo, hi = float(y.min()), float(y.max())
    span = hi - lo
    n = 1 if span <= width else int(math.ceil((span - width) / step - 1e-9)) + 1
    n = min(n, int(math.floor(span / step + 1e-9)) + 1)  # never a line outside the part
    if n > MAX_PASSES:
        raise InputError(f"{n} passes {step * 1e3:.4g} mm apart would be needed; the limit is "
                         f"{MAX_PASSES} (check --pass-interval and --laser-width, in mm)",
                         stage="passes")
    first = lo + 0.5 * (span - (n - 1) * step)
    return first + step * np.arange(n)


@dataclass(frozen=True)
class Cut:
    """Crossings of horizontal lines y = level with the mesh edges, in travel order.

    line: (N,) level index. segment: (N,) 0-based segment number within the line (by x).
    edge: (N,) edge id. t: (N,) fraction along the edge from its first to its second vertex.
    x: (N,) coordinate along the line.
    """

    line: np.ndarray
    segment: np.ndarray
    edge: np.ndarray
    t: np.ndarray
    x: np.ndarray


def _ranges(lo: np.ndarray, hi: np.ndarray, levels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All (item, level) pairs with lo[item] < level <= hi[item]; levels ascending."""
    start = np.searchsorted(levels, lo, side="right")
    stop = np.searchsorted(levels, hi, side="right")
    count = np.maximum(stop - start, 0)
    item = np.repeat(np.arange(len(lo)), count)
    offset = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    return item, start[item] + offset


def cut_lines(xy: np.ndarray, faces: np.ndarray, topo: EdgeTopology,
              levels: np.ndarray) -> Cut:
    """Cut the planar mesh ``xy`` (V, 2) with the lines y = levels (ascending).

    A vertex exactly on a line counts as above it, so every face crossed by a line has
    exactly two crossed edges; the chords they span are linked into segments.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    ea, eb = topo.edges[:, 0], topo.edges[:, 1]
    ya, yb = xy[ea, 1], xy[eb, 1]
    edge, line = _ranges(np.minimum(ya, yb), np.maximum(ya, yb), levels)
    n_lines = len(levels)
    key = edge * n_lines + line  # sorted, as _ranges yields edges in order
    if len(key) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return Cut(empty, empty, empty, np.zeros(0), np.zeros(0))
    c = levels[line]
    t = (c - ya[edge]) / (yb[edge] - ya[edge])
    x = xy[ea[edge], 0] + t * (xy[eb[edge], 0] - xy[ea[edge], 0])

    # chords: each crossed face links its two crossed edges
    fy = xy[faces, 1]
    face, fline = _ranges(fy.min(axis=1), fy.max(axis=1), levels)
    fe = topo.face_edges[face]  # (M, 3)
    keys = fe * n_lines + fline[:, None]
    pos = np.searchsorted(key, keys)
    hit = key[np.minimum(pos, len(key) - 1)] == keys
    if not (hit.sum(axis=1) == 2).all():  # pragma: no cover - guarded by the half-open rule
        raise InputError("inconsistent line/face crossings", stage="passes")
    nodes = pos[hit].reshape(-1, 2)
    graph = sp.coo_matrix((np.ones(len(nodes)), (nodes[:, 0], nodes[:, 1])),
                          shape=(len(key), len(key)))
    _, comp = connected_components(graph, directed=False)

    # order: by line, segments by their smallest x, points along the chain of chords (which
    # is also by x where the planar image does not fold over)
    comp_min = np.full(comp.max() + 1, np.inf)
    np.minimum.at(comp_min, comp, x)
    along = _chain_order(nodes, comp, x)
    order = np.lexsort((along, comp, comp_min[comp], line))
    line, comp, edge, t, x = line[order], comp[order], edge[order], t[order], x[order]
    new_seg = np.r_[True, (comp[1:] != comp[:-1]) | (line[1:] != line[:-1])]
    seg_id = np.cumsum(new_seg) - 1
    first_of_line = np.r_[True, line[1:] != line[:-1]]
    line_first_seg = np.maximum.accumulate(np.where(first_of_line, seg_id, 0))
    return Cut(line=line, segment=seg_id - line_first_seg, edge=edge, t=t, x=x)


def _chain_order(links: np.ndarray, comp: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rank of each node along its chain (a path, or a loop), walked from its end with the
    smaller x. links: (M, 2) node pairs; each node has at most two links."""
    n = len(comp)
    nbr = np.full((n, 2), -1, dtype=np.int64)
    deg = np.zeros(n, dtype=np.int64)
    for a, b in links:
        nbr[a, deg[a]] = b
        deg[a] += 1
        nbr[b, deg[b]] = a
        deg[b] += 1
    rank = np.full(n, -1, dtype=np.int64)
    # start of each chain: an end (degree ≤ 1) with the smallest x, else the smallest x
    key = np.lexsort((x, deg > 1, comp))
    first = np.r_[True, comp[key][1:] != comp[key][:-1]]
    for start in key[first]:
        prev, cur, k = -1, int(start), 0
        while cur >= 0 and rank[cur] < 0:
            rank[cur] = k
            k += 1
            a, b = nbr[cur]
            prev, cur = cur, (int(b) if a == prev else int(a))
    return rank


def _travel_order(cut: Cut, positions: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Boustrophedon order, duplicate points merged, runs of one point dropped.

    Returns (index into the cut, pass index, segment index), all (N,).
    """
    out_idx, out_pass, out_seg = [], [], []
    lines = np.unique(cut.line)
    for p, ln in enumerate(lines):
        sel = np.flatnonzero(cut.line == ln)
        segs = cut.segment[sel]
        groups = [sel[segs == s] for s in np.unique(segs)]
        if p % 2 == 1:
            groups = [g[::-1] for g in groups[::-1]]
        s_out = 0
        for g in groups:
            step = np.linalg.norm(np.diff(positions[g], axis=0), axis=1)
            g = g[np.r_[True, step > tol]]
            if len(g) < 2:
                continue
            out_idx.append(g)
            out_pass.append(np.full(len(g), p))
            out_seg.append(np.full(len(g), s_out))
            s_out += 1
    if not out_idx:
        raise InputError("no pass crosses the surface; is the pass interval larger than the part?",
                         stage="passes")
    idx = np.concatenate(out_idx)
    pas = np.concatenate(out_pass)
    # compact pass numbers (a line may have lost all its segments)
    _, pas = np.unique(pas, return_inverse=True)
    return idx, pas.astype(np.int64), np.concatenate(out_seg).astype(np.int64)


def _normalize(v: np.ndarray) -> np.ndarray:
    """Unit vectors; NaN for zero vectors (the callers check)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --------------------------------------------------------------------------- strategies

def isovscan(surface: Surface, flat: Flattening, scanner: Scanner, i3d: float, across: bool = False,
             band: float | None = None) -> ScanPath:
    """ISOvScan passes (paper §3.2–3.4) on the LSCM flattening ``flat`` of ``surface``.

    i3d: the pass interval I3D, m. across: the passes across the long side of the flattened
    outline's minimum-area rectangle, not along it (the paper's). band: the width each pass
    digitizes, which sets how many passes cover the part, m (None: the laser width Lopt).
    """
    lopt3d = scanner.laser_width
    i2d, lopt = i3d / flat.k, lopt3d / flat.k
    rot = long_axis_frame(flat.uv)
    if across:
        rot = np.array([[0.0, 1.0], [-1.0, 0.0]]) @ rot
    xy = flat.uv @ rot.T
    levels = line_levels(xy[:, 1], i2d, (lopt3d if band is None else band) / flat.k)
    pts = _driven_points(surface, xy, levels)
    beam, laser = _laser_frames(surface, xy, pts.line, pts.x, levels[pts.line], lopt)
    return _oriented_path(pts, beam, laser, "isovscan", scanner, i3d)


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


def overscan(path: ScanPath, surface: Surface, clear=None) -> ScanPath:
    """Prolong each run past its ends along its end tangent, keeping the end's orientation,
    as far as the surface beside the end (within half the laser width of the pass line)
    reaches forward: where a pass meets the outline at a slant, the corner beside its end is
    then swept too. At most the laser width. The end tangent is taken over the last 5 % of a
    laser width of the run (half the run if shorter). Only the surface nearer to this end than
    to any other point of the path counts, so no run overscans across a gap onto surface that
    another run scans. Apply it after :func:`bridge_gaps`, so that only the ends left are
    prolonged. The points added have ``on_part`` False. clear: as for :func:`bridge_gaps`; a
    prolongation stops before the first point that is not clear (it would run into a boss)."""
    from scipy.spatial import cKDTree

    if not len(path.position):  # nothing left to prolong (every point kept out)
        return path
    lopt3d = path.laser_width
    # the surface sampled finely enough to find the corners beside the run ends
    v = refine(surface, np.zeros((len(surface.vertices), 2)), 0.25 * lopt3d)[0].vertices
    _, nearest = cKDTree(path.position).query(v, workers=-1)  # the path point each vertex is nearest
    pos, index, on_part = [], [], []
    for r in path.runs():
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path.position[r], axis=0), axis=1))]
        back = min(0.05 * lopt3d, 0.5 * float(arc[-1]))  # the end tangent over this length
        first_back = r[int(np.searchsorted(arc, back))]
        last_back = r[int(np.searchsorted(arc, arc[-1] - back, side="right")) - 1]
        step = float(np.clip(np.median(np.diff(arc)), 0.5e-3, 2e-3)) if len(r) > 1 else 1e-3
        ext = []
        for end, nb in ((r[0], first_back), (r[-1], last_back)):
            t = path.position[end] - path.position[nb]
            t /= max(float(np.linalg.norm(t)), 1e-12)
            rel = v - path.position[end]
            ahead = rel @ t
            near = ((ahead > 0) & (np.abs(rel @ path.laser_dir[end]) < 0.5 * lopt3d)
                    & (np.abs(rel @ path.beam_axis[end]) < 0.5 * lopt3d)
                    & (nearest == end))  # not surface that another run (across a gap) is nearer
            reach = min(float(ahead[near].max(initial=0.0)), lopt3d)
            n = int(math.ceil(reach / max(step, 1e-6))) if reach > 1e-3 * lopt3d else 0
            more = path.position[end] + np.outer(reach * np.arange(1, n + 1) / max(n, 1), t)
            if clear is not None and n:
                ok = clear(more, np.tile(path.beam_axis[end], (n, 1)))
                more = more[:int(np.argmin(ok)) if not ok.all() else n]
            ext.append(more)
        pos.append(np.vstack([ext[0][::-1], path.position[r], ext[1]]))
        index.append(np.r_[np.full(len(ext[0]), r[0]), r, np.full(len(ext[1]), r[-1])])
        on = np.ones(len(pos[-1]), dtype=bool) if path.on_part is None else path.on_part[index[-1]].copy()
        on[:len(ext[0])] = False
        on[len(on) - len(ext[1]):] = False
        on_part.append(on)
    idx = np.concatenate(index)
    return dataclasses.replace(path, position=np.vstack(pos), beam_axis=path.beam_axis[idx],
                               laser_dir=path.laser_dir[idx], pass_index=path.pass_index[idx],
                               segment_index=path.segment_index[idx],
                               on_part=np.concatenate(on_part))


def refine(surface: Surface, uv: np.ndarray, max_edge: float,
           max_faces: int = 3_000_000) -> tuple[Surface, np.ndarray]:
    """Split the edges longer than ``max_edge`` (m) at their midpoints until none is left,
    conformingly (a face with one, two or three split edges becomes two, three or four; its
    neighbours split the same edges), with the flattening ``uv`` (V, 2) carried along
    linearly. The geometry is unchanged: coarse CAD meshes get faces small enough for a
    distance field interpolated linearly over them to be one. Returns (surface, uv)."""
    from ..geometry.mesh import edge_topology

    v, f, n, ids, uv = surface.vertices, surface.faces, surface.normals, surface.face_ids, uv
    for _ in range(64):
        topo = edge_topology(f)
        e = topo.edges
        split = np.linalg.norm(v[e[:, 1]] - v[e[:, 0]], axis=1) > max_edge
        if not split.any():
            break
        mid = np.full(len(e), -1, dtype=np.int64)
        mid[split] = len(v) + np.arange(int(split.sum()))
        v = np.vstack([v, 0.5 * (v[e[split, 0]] + v[e[split, 1]])])
        uv = np.vstack([uv, 0.5 * (uv[e[split, 0]] + uv[e[split, 1]])])
        fe = topo.face_edges
        m = split[fe]
        count = m.sum(axis=1)
        # rotate each face so that its split edges come first (one: edge 0; two: edges 0, 1)
        rot = np.zeros(len(f), dtype=np.int64)
        rot[count == 1] = np.argmax(m[count == 1], axis=1)
        rot[count == 2] = (np.argmin(m[count == 2], axis=1) + 1) % 3
        k = (np.arange(3)[None, :] + rot[:, None]) % 3
        c = np.take_along_axis(f, k, axis=1)
        mm = mid[np.take_along_axis(fe, k, axis=1)]
        v0, v1, v2, m0, m1, m2 = c[:, 0], c[:, 1], c[:, 2], mm[:, 0], mm[:, 1], mm[:, 2]
        pieces, parent = [f[count == 0]], [np.flatnonzero(count == 0)]
        one = count == 1
        pieces += [np.stack([v0, m0, v2], 1)[one], np.stack([m0, v1, v2], 1)[one]]
        parent += [np.flatnonzero(one)] * 2
        two = count == 2
        # the quad v0, m0, m1, v2 split along its shorter diagonal
        short = np.linalg.norm(v[v0] - v[np.maximum(m1, 0)], axis=1) <= \
            np.linalg.norm(v[np.maximum(m0, 0)] - v[v2], axis=1)
        a, b = two & short, two & ~short
        pieces += [np.stack([m0, v1, m1], 1)[two], np.stack([v0, m0, m1], 1)[a],
                   np.stack([v0, m1, v2], 1)[a], np.stack([v0, m0, v2], 1)[b],
                   np.stack([m0, m1, v2], 1)[b]]
        parent += [np.flatnonzero(two), np.flatnonzero(a), np.flatnonzero(a), np.flatnonzero(b),
                   np.flatnonzero(b)]
        three = count == 3
        pieces += [np.stack([v0, m0, m2], 1)[three], np.stack([m0, v1, m1], 1)[three],
                   np.stack([m2, m1, v2], 1)[three], np.stack([m0, m1, m2], 1)[three]]
        parent += [np.flatnonzero(three)] * 4
        order = np.concatenate(parent)
        f, n = np.vstack(pieces), n[order]
        ids = None if ids is None else ids[order]
        if len(f) > max_faces:
            raise InputError(f"refining the mesh to edges of {max_edge * 1e3:.3g} mm for the passes "
                             f"would need more than {max_faces} faces: the passes are too close for a part this "
                             "size (a larger --pass-interval or laser width needs fewer)",
                             stage="passes")
    areas = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    refined = dataclasses.replace(surface, vertices=v, faces=f, normals=n, areas=areas, face_ids=ids)
    return refined, uv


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

    from .metrics import densify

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


def _oriented_path(pts, beam, laser, strategy: str, scanner: Scanner, i3d: float) -> ScanPath:
    bad = ~(np.isfinite(beam).all(axis=1) & np.isfinite(laser).all(axis=1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        p = int(pts.pass_index[i])
        raise InputError("the laser line has no extent on the surface here (the flattening is "
                         "degenerate: folded or zero-area faces)", stage="passes",
                         pass_index=p + 1, point_index=i - int(np.flatnonzero(pts.pass_index == p)[0]) + 1)
    return ScanPath(position=pts.position, laser_dir=laser, beam_axis=beam,
                    pass_index=pts.pass_index, segment_index=pts.segment_index,
                    strategy=strategy, pass_interval=i3d, laser_width=scanner.laser_width,
                    standoff=scanner.standoff)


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


def bridge_gaps(path: ScanPath, max_gap: float, step: float = 2e-3,
                max_turn: float = math.radians(30.0), clear=None) -> ScanPath:
    """Scan straight across the gaps of a pass (holes, notches of the outline) instead of
    splitting it, where the gap between a segment's end and the next segment's start is at
    most ``max_gap`` (m) and the beam axis turns by at most ``max_turn`` (rad) across it.

    A laser line wider than the hole then digitizes the surface beside it, and the robot does
    not leave and approach the part again. The points across a gap are ``step`` (m) apart on
    the straight line, their beam axis and laser line interpolated between the two ends,
    ``on_part`` False. clear: a function (points (n, 3), beam axes (n, 3)) → (n,) bool, True
    where the scanner may be (the planner's: the part no nearer to the scanner than the near
    end of its field of view); a gap whose chord is not clear throughout (a tall boss over it)
    is not bridged.
    """
    runs = path.runs()
    if max_gap <= 0 or len(runs) < 2:
        return path
    merged: list[list[np.ndarray]] = [[runs[0]]]
    chords: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for r in runs[1:]:
        prev = merged[-1][-1]
        a, b = prev[-1], r[0]
        gap = float(np.linalg.norm(path.position[b] - path.position[a]))
        turn = math.acos(float(np.clip(path.beam_axis[a] @ path.beam_axis[b], -1.0, 1.0)))
        ok = path.pass_index[a] == path.pass_index[b] and gap <= max_gap and turn <= max_turn
        if ok:
            chord = _chord(path, int(a), int(b), step)
            ok = clear is None or bool(np.all(clear(chord[0], chord[1])))
            chords[(int(a), int(b))] = chord
        if ok:
            merged[-1].append(r)
        else:
            merged.append([r])
    if all(len(m) == 1 for m in merged):
        return path
    pos, beam, laser, pas, seg, on = [], [], [], [], [], []
    seg_no: dict[int, int] = {}
    for group in merged:
        p_no = int(path.pass_index[group[0][0]])
        s_no = seg_no.get(p_no, 0)
        seg_no[p_no] = s_no + 1
        for i, r in enumerate(group):
            if i:
                cp, vc, vl = chords[(int(group[i - 1][-1]), int(r[0]))]
                pos.append(cp)
                beam.append(vc)
                laser.append(vl)
                pas.append(np.full(len(cp), p_no))
                seg.append(np.full(len(cp), s_no))
                on.append(np.zeros(len(cp), dtype=bool))
            pos.append(path.position[r])
            on.append(np.ones(len(r), dtype=bool) if path.on_part is None else path.on_part[r])
            beam.append(path.beam_axis[r])
            laser.append(path.laser_dir[r])
            pas.append(np.full(len(r), p_no))
            seg.append(np.full(len(r), s_no))
    return dataclasses.replace(path, position=np.vstack(pos), beam_axis=np.vstack(beam),
                               laser_dir=np.vstack(laser), pass_index=np.concatenate(pas),
                               segment_index=np.concatenate(seg), on_part=np.concatenate(on))


def _chord(path: ScanPath, a: int, b: int, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (n, 3) at most ``step`` apart strictly between path points a and b, with their
    beam axes and laser lines interpolated between the two."""
    gap = float(np.linalg.norm(path.position[b] - path.position[a]))
    n = max(2, math.ceil(gap / step))
    f = np.arange(1, n)[:, None] / n
    pos = path.position[a] + f * (path.position[b] - path.position[a])
    vc = _normalize(path.beam_axis[a] + f * (path.beam_axis[b] - path.beam_axis[a]))
    vl = path.laser_dir[a] + f * (path.laser_dir[b] - path.laser_dir[a])
    vl = _normalize(vl - np.einsum("ij,ij->i", vl, vc)[:, None] * vc)
    return pos, vc, vl


def zigzag(surface: Surface, scanner: Scanner, i3d: float) -> ScanPath:
    """Zigzag baseline (paper §3.5): constant orientation, constant step I3D·cos θ̄.

    i3d: the pass interval I3D, m.
    """
    mean_n = surface.mean_normal
    cos_theta = np.clip(surface.normals @ mean_n, -1.0, 1.0)
    theta = float(np.average(np.arccos(cos_theta), weights=surface.areas))
    step = i3d * math.cos(theta)
    if step <= 1e-9:
        raise InputError("the surface faces every way (mean normal angle ≥ 90°); "
                         "a zigzag with one orientation cannot scan it", stage="passes")
    beam = -mean_n
    e1 = _normalize(np.cross(beam, [1.0, 0.0, 0.0] if abs(beam[0]) < 0.9 else [0.0, 1.0, 0.0]))
    e2 = np.cross(beam, e1)
    proj = surface.vertices @ np.stack([e1, e2]).T
    rot = long_axis_frame(proj)
    xy = proj @ rot.T
    across = rot[1, 0] * e1 + rot[1, 1] * e2
    pts = _driven_points(surface, xy, line_levels(xy[:, 1], step, scanner.laser_width))
    n = len(pts.position)
    return ScanPath(position=pts.position, laser_dir=np.tile(across, (n, 1)),
                    beam_axis=np.tile(beam, (n, 1)), pass_index=pts.pass_index,
                    segment_index=pts.segment_index, strategy="zigzag", pass_interval=i3d,
                    laser_width=scanner.laser_width, standoff=scanner.standoff)


@dataclass(frozen=True)
class _Driven:
    """Driven points in travel order: position (N, 3) m, the line and 2D x of each point,
    pass and segment numbers (from 0), and the mesh edge each lies on with the fraction t
    along it (from its first vertex)."""

    position: np.ndarray
    line: np.ndarray
    x: np.ndarray
    pass_index: np.ndarray
    segment_index: np.ndarray
    edge: np.ndarray
    t: np.ndarray

    def values(self, per_vertex: np.ndarray, surface: Surface) -> np.ndarray:
        """Per-vertex values (V,) interpolated at the points along their edges."""
        e = surface.topology.edges[self.edge]
        return (1.0 - self.t) * per_vertex[e[:, 0]] + self.t * per_vertex[e[:, 1]]


def _driven_points(surface: Surface, xy: np.ndarray, levels: np.ndarray) -> _Driven:
    """Cut the planar image ``xy`` of the surface at ``levels``; points on the 3D edges."""
    topo = surface.topology
    cut = cut_lines(xy, surface.faces, topo, levels)
    a = surface.vertices[topo.edges[cut.edge, 0]]
    b = surface.vertices[topo.edges[cut.edge, 1]]
    positions = a + cut.t[:, None] * (b - a)
    tol = 1e-9 * max(1.0, float(np.ptp(surface.vertices)))
    idx, pas, seg = _travel_order(cut, positions, tol)
    return _Driven(positions[idx], cut.line[idx], cut.x[idx], pas, seg, cut.edge[idx], cut.t[idx])


def _laser_frames(surface: Surface, xy: np.ndarray, line: np.ndarray, px: np.ndarray,
                  py: np.ndarray, lopt: float) -> tuple[np.ndarray, np.ndarray]:
    """VC and VL for each driven point (px, py) of the 2D image ``xy``; ``line`` groups the
    points of one pass.

    The laser segment is x = px, |y − py| ≤ lopt / 2. VC = −(Σ A_j n_j) over the faces
    the segment runs through (a stretch of positive length), normalised: area weighting, as
    DESIGN.md fixes it, where the paper's eq. 12 is garbled in the text; VL joins the
    3D images of the segment's end points (clipped to the part where the segment leaves it),
    made perpendicular to VC.
    """
    faces = surface.faces
    tri = xy[faces]  # (F, 3, 2)
    fxlo, fxhi = tri[:, :, 0].min(axis=1), tri[:, :, 0].max(axis=1)
    fylo, fyhi = tri[:, :, 1].min(axis=1), tri[:, :, 1].max(axis=1)
    n_pts = len(px)
    beam = np.zeros((n_pts, 3))
    laser = np.zeros((n_pts, 3))
    half = 0.5 * lopt
    # tolerance for touching faces: a driven point on the outline sees all faces along it
    eps = 1e-6 * float(np.ptp(xy, axis=0).max())
    weighted_normals = surface.normals * surface.areas[:, None]
    for ln in np.unique(line):
        pts = np.flatnonzero(line == ln)
        order = np.argsort(px[pts], kind="stable")
        pts = pts[order]
        xs = px[pts]
        band = np.flatnonzero((fyhi >= py[pts].min() - half) & (fylo <= py[pts].max() + half))
        # (face, point) pairs with the point's x inside the face's x range (± eps)
        k, pp = _ranges(fxlo[band] - eps, fxhi[band] + eps, xs)
        pf = band[k]
        x = xs[pp]
        c = py[pts]  # centre of each point's laser segment
        ylo, yhi = _vertical_chord(tri[pf], x, eps)
        # faces the segment runs through; faces it only touches at a point are left out
        ok = np.isfinite(ylo) & (np.minimum(yhi, c[pp] + half) - np.maximum(ylo, c[pp] - half) > eps)
        pf, pp, x, ylo, yhi = pf[ok], pp[ok], x[ok], ylo[ok], yhi[ok]
        m = len(pts)
        acc = np.zeros((m, 3))
        np.add.at(acc, pp, weighted_normals[pf])
        lonely = np.flatnonzero(np.bincount(pp, minlength=m) == 0)
        if len(lonely):  # every driven point is on an edge, so on a face: a broken map
            raise InputError("a driven point lies on no face of the flattened surface (folded "
                             "flattening)", stage="passes", pass_index=int(ln) + 1)
        vc = -_normalize(acc)
        # end points of the laser segment, clipped to what the crossed faces cover
        top = np.full(m, -np.inf)
        bot = np.full(m, np.inf)
        np.maximum.at(top, pp, yhi)
        np.minimum.at(bot, pp, ylo)
        top = np.minimum(top, c + half)
        bot = np.maximum(bot, c - half)
        chords = _Chords(face=pf, point=pp, x=x, ylo=ylo, yhi=yhi)
        p_top = _map_point(surface, tri, chords, top)
        p_bot = _map_point(surface, tri, chords, bot)
        vl = p_top - p_bot
        vl -= np.einsum("ij,ij->i", vl, vc)[:, None] * vc
        beam[pts] = vc
        laser[pts] = _normalize(vl)
    return beam, laser


def _vertical_chord(tri: np.ndarray, x: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """y-range where the vertical line x meets each triangle (M, 3, 2), edges within ``eps``
    counting as met; NaN where it misses."""
    ylo = np.full(len(x), np.inf)
    yhi = np.full(len(x), -np.inf)
    for i in range(3):
        p, q = tri[:, i], tri[:, (i + 1) % 3]
        dx = q[:, 0] - p[:, 0]
        inside = ((np.minimum(p[:, 0], q[:, 0]) - eps <= x) & (x <= np.maximum(p[:, 0], q[:, 0]) + eps)
                  & (dx != 0))
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.clip((x - p[:, 0]) / dx, 0.0, 1.0)
        y = p[:, 1] + s * (q[:, 1] - p[:, 1])
        ylo = np.where(inside, np.minimum(ylo, y), ylo)
        yhi = np.where(inside, np.maximum(yhi, y), yhi)
    miss = ~np.isfinite(ylo)
    ylo[miss] = np.nan
    yhi[miss] = np.nan
    return ylo, yhi


@dataclass(frozen=True)
class _Chords:
    """Where vertical lines through driven points meet faces of the planar image:
    face and point (M,) ids, the line's x (M,), the met y-range [ylo, yhi] (M,)."""

    face: np.ndarray
    point: np.ndarray
    x: np.ndarray
    ylo: np.ndarray
    yhi: np.ndarray


def _map_point(surface: Surface, tri: np.ndarray, chords: _Chords, y: np.ndarray) -> np.ndarray:
    """3D images (m, 3) of the 2D points (x, y[point]), each located in the first face whose
    chord contains it (tri: (F, 3, 2) the planar faces)."""
    pp = chords.point
    target = y[pp]
    eps = 1e-12 + 1e-9 * np.abs(chords.yhi - chords.ylo)
    cand = np.flatnonzero((chords.ylo - eps <= target) & (target <= chords.yhi + eps))
    first = np.full(len(y), len(pp))
    np.minimum.at(first, pp[cand], cand)
    f = chords.face[first]
    bary = _barycentric(tri[f], np.stack([chords.x[first], y], axis=1))
    return np.einsum("ij,ijk->ik", bary, surface.vertices[surface.faces[f]])


def _barycentric(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(M, 3) barycentric coordinates of points p (M, 2) in triangles t (M, 3, 2), clamped."""
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    v0, v1, v2 = b - a, c - a, p - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    l1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    l2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    bary = np.clip(np.stack([1 - l1 - l2, l1, l2], axis=1), 0.0, 1.0)
    return bary / bary.sum(axis=1, keepdims=True)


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
