"""Lines across a planar image of the surface, and the driven points and laser frames on
them (paper §3.2–3.4): the frame along the long side of the minimum-area bounding rectangle,
the equidistant levels, the cut of the mesh edges by the lines (the driven points, in travel
order, boustrophedon), and at each driven point the laser segment across the pass, mapped
back to 3D (VL from its end points, VC from the faces it crosses)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry.mesh import edge_topology
from ..model import EdgeTopology, Scanner, ScanPath, Surface

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: more passes than this is taken for a unit mistake in the settings
MAX_PASSES = 2000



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


def refine(surface: Surface, uv: np.ndarray, max_edge: float,
           max_faces: int = 3_000_000) -> tuple[Surface, np.ndarray]:
    """Split the edges longer than ``max_edge`` (m) at their midpoints until none is left,
    conformingly (a face with one, two or three split edges becomes two, three or four; its
    neighbours split the same edges), with the flattening ``uv`` (V, 2) carried along
    linearly. The geometry is unchanged: coarse CAD meshes get faces small enough for a
    distance field interpolated linearly over them to be one. Returns (surface, uv)."""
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
