"""Digitizing simulator: sweep the laser line along a scan path and see what it digitizes.

The scanned surface is covered with area-uniform sample points (each face split into m²
equal sub-triangles, one sample at the centroid of each, m chosen from the face's area), so
that coverage is an area share that does not depend on how the part was meshed. The laser
line is swept continuously along each run of the path: at a point of the run the scanner
sits at C0 = CE − d*·VC and its laser fan lies in the plane of VC and VL, its apex
``fan_apex`` behind C0, Lopt wide at the standoff d* (:meth:`~postproc.model.Scanner.line_width`);
between path points C0, VC and VL are interpolated linearly. A laser-line scanner
triangulates: a sample is digitized by a pass when the fan of that pass sweeps over it and

- the laser reaches it: the ray from the fan's apex meets no face of the whole part before
  it (the part occludes itself; embree is used when the ``embreex`` package is there),
- its depth along the beam axis (from C0) is inside the admissible distance range,
- the view angle (between the laser ray and the sample's normal) is at most
  ``max_view_angle``,
- a camera sees it (:meth:`~postproc.model.Scanner.camera_offsets`): the segment from the
  camera to the sample meets no face, and the sample's face is turned towards the camera by
  at most ``camera_max_angle``.

Its predicted noise is the scanner's noise table at that depth and view angle, the least of
the passes that digitize it; it is of quality where that is at most the noise threshold. A
sample that no pass digitizes gets the reason of its nearest miss: ``camera`` (reached, in
range and angle, unseen by the camera) before ``view angle`` (swept, reached, in range,
seen too obliquely) before ``out of range`` (reached, too near or too far) before
``occluded`` (the part blocks the laser) before ``not swept`` (no laser line passed over it).
Per face the class (missed, once, overlap) is the one of most of its area.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..geometry.rays import first_hits
from ..model import Mesh, Scanner, ScanPath, Surface, bounds
from ..planning.metrics import pass_strips

# scipy is imported where used: heavy to load, and `import postproc` stays fast

MISSED, ONCE, OVERLAP = 0, 1, 2
#: why a sample was not digitized (index 0: it was)
REASONS = ("digitized", "not swept", "occluded", "out of range", "view angle", "camera")
DIGITIZED, NOT_SWEPT, OCCLUDED, OUT_OF_RANGE, VIEW_ANGLE, CAMERA = range(6)
#: the fan is followed in pieces of this many path steps (the samples near each piece tried)
_CHUNK = 32


@dataclass(frozen=True)
class SimSettings:
    """max_view_angle: rad. frame_spacing: largest step between interpolated laser lines
    along a run, m (None: the scanner's line pitch). sample_spacing: edge of the sub-triangles
    that carry one sample each, m (None: 1.5 mm, coarser on large parts so that there are at
    most ``max_samples``)."""

    max_view_angle: float = math.radians(60.0)
    frame_spacing: float | None = None
    sample_spacing: float | None = None
    max_samples: int = 200_000


@dataclass(frozen=True)
class Samples:
    """Sample points of a surface: points (S, 3) m, normals (S, 3) unit, face (S,) the face
    of the surface each lies on, weight (S,) the area each stands for, m² (sums to the
    surface's area). carrier: (F,) per face of the surface, the face whose samples stand for
    it: itself, or for a face smaller than half a sample's share, one of the small faces near
    it that face the same way (one sample for them all)."""

    points: np.ndarray
    normals: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    carrier: np.ndarray


@dataclass(frozen=True)
class Coverage:
    """The simulation's result.

    samples: the :class:`Samples`. sample_passes: (S,) how many passes digitized each sample.
    reason: (S,) index into ``REASONS`` (0: digitized). sample_pass_pairs: (K, 2) (pass,
    sample) for every pass that digitized a sample. depth: (S,) scanning depth along the beam
    axis of the first pass that digitized the sample, m (NaN if none). view: (S,) its
    smallest view angle, rad (NaN if none).
    Per face of the surface (F,): passes (the passes that digitized most of its area),
    distance (mean depth of its digitized samples, m, NaN if none), view_angle (smallest, rad),
    klass (MISSED, ONCE or OVERLAP, by most of its area); face_noise (mean predicted noise of
    its digitized samples, m, NaN if none); digitized (P, F) bool, most of the face digitized
    by pass p.
    frames: laser lines along the path at the frame spacing; rays: occlusion rays cast.
    why: (S,) object, the reason of each sample left undigitized as the report gives it
    (:func:`~postproc.pipeline.coverage.simulate_plan` sets it; "" where digitized; None
    until then).
    """

    samples: Samples
    sample_passes: np.ndarray
    reason: np.ndarray
    sample_pass_pairs: np.ndarray
    depth: np.ndarray
    view: np.ndarray
    noise: np.ndarray
    passes: np.ndarray
    distance: np.ndarray
    view_angle: np.ndarray
    klass: np.ndarray
    face_noise: np.ndarray
    digitized: np.ndarray
    frames: int
    rays: int
    why: np.ndarray | None = None

    def area(self, mask: np.ndarray) -> float:
        """Area of the samples in ``mask`` (S,) bool, m²."""
        return float(self.samples.weight[mask].sum())


#: the closest frames are simulated, m
MIN_FRAME_STEP = 2.5e-4


def _subdivision(m: int) -> np.ndarray:
    """(m², 3) barycentric centroids of the m² equal sub-triangles of a triangle."""
    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    up = (i + j) <= m - 1
    down = (i + j) <= m - 2
    a = np.r_[i[up] + 1 / 3, i[down] + 2 / 3] / m
    b = np.r_[j[up] + 1 / 3, j[down] + 2 / 3] / m
    return np.stack([1 - a - b, a, b], 1)


def sample_spacing(surface: Surface, settings: SimSettings = SimSettings()) -> float:
    """The edge of the sub-triangles that carry one sample each, m (see :class:`SimSettings`)."""
    total = float(surface.areas.sum())
    return settings.sample_spacing or max(1.5e-3, math.sqrt(total / settings.max_samples / (math.sqrt(3) / 4)))


def _small_face_groups(surface: Surface, small: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """(carrier (F,), area (F,)): the faces ``small`` (indices) grouped by the cube of edge
    √cell their first corner falls in and the octant of their normal (the two sides of a thin
    wall stay apart); one face of each group carries it and the group's area, the others
    point to it (deterministic)."""
    n = len(surface.faces)
    carrier, area = np.arange(n), surface.areas.copy()
    corner = surface.vertices[surface.faces[small, 0]]  # the cube a face's first corner is in
    lo, hi = bounds(corner)
    edge = max(math.sqrt(cell), float((hi - lo).max()) / (2**18 - 1))  # 18 bits a coordinate
    q = ((corner - lo) * (1.0 / edge)).astype(np.int64)
    octant = (surface.normals[small] > 0).astype(np.int64) @ np.array([1, 2, 4])
    key = (((q[:, 0] << 18 | q[:, 1]) << 18 | q[:, 2]) << 3) | octant
    order = np.argsort(key)  # by group
    sk = key[order]
    head = np.r_[True, sk[1:] != sk[:-1]]
    group = np.cumsum(head) - 1
    rep = small[order][head]
    carrier[small[order]] = rep[group]
    area[small] = 0.0
    area[rep] = np.bincount(group, weights=surface.areas[small[order]])
    return carrier, area


def sample_surface(surface: Surface, spacing: float) -> Samples:
    """Area-uniform samples of ``surface``: each face split into m² equal sub-triangles of
    about ``spacing`` (m) edge (m rounded), a sample at each centroid; faces smaller than half such a
    sub-triangle share one sample per cube of about its size (:func:`_small_face_groups`), so that the samples
    do not grow with the face count of a fine mesh (deterministic)."""
    cell = spacing * spacing * math.sqrt(3) / 4
    # m² sub-triangles of 0.25 to 2.25 cells each (rounded: ceil would put up to 4 times as many)
    m = np.clip(np.round(np.sqrt(surface.areas / cell)), 1, 256).astype(np.int64)
    small = np.flatnonzero(surface.areas < 0.5 * cell)  # a sample each would stand for less than half a cell
    carrier, carried = _small_face_groups(surface, small, cell) if len(small) > 1 else \
        (np.arange(len(surface.faces)), surface.areas)
    m[carrier != np.arange(len(carrier))] = 0  # carried by another face: no sample of its own
    points, normals, face, weight = [], [], [], []
    for k in np.unique(m[m > 0]):
        f = np.flatnonzero(m == k)
        bary = _subdivision(int(k))  # (k², 3)
        points.append(np.einsum("sc,fcx->fsx", bary, surface.vertices[surface.faces[f]]).reshape(-1, 3))
        normals.append(np.repeat(surface.normals[f], len(bary), axis=0))
        face.append(np.repeat(f, len(bary)))
        weight.append(np.repeat(carried[f] / len(bary), len(bary)))
    order = np.argsort(np.concatenate(face), kind="stable")  # samples grouped by face, in order
    return Samples(points=np.concatenate(points)[order], normals=np.concatenate(normals)[order],
                   face=np.concatenate(face)[order], weight=np.concatenate(weight)[order], carrier=carrier)


def _sweep(path: ScanPath, step: float, mask: np.ndarray | None):
    """The laser line along each run, at most ``step`` apart: a list of (pass, C0 (m, 3),
    VC, VL, W) per run, W the unit normal of the laser plane pointing along the travel (the
    scanner frame's y is VC × VL).
    mask: points where the laser is on (None: everywhere); each stretch of it is a run."""
    out = []
    for run in path.runs():
        on = np.ones(len(run), dtype=bool) if mask is None else mask[run]
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            rows = run[a:b]
            if len(rows) < 2:
                continue
            pos = path.position[rows]
            s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
            if s[-1] <= 0:
                continue
            n = max(2, int(math.ceil(s[-1] / step)) + 1)
            si = np.linspace(0.0, s[-1], n)

            def interp(a: np.ndarray) -> np.ndarray:
                return np.stack([np.interp(si, s, a[:, k]) for k in range(3)], 1)

            ce, vc, vl = interp(pos), interp(path.beam_axis[rows]), interp(path.laser_dir[rows])
            vc /= np.linalg.norm(vc, axis=1, keepdims=True)
            vl -= np.einsum("ij,ij->i", vl, vc)[:, None] * vc
            vl /= np.linalg.norm(vl, axis=1, keepdims=True)
            w = np.cross(vc, vl)
            tangent = np.gradient(ce, axis=0)
            w *= np.where(np.einsum("ij,ij->i", w, tangent) < 0, -1.0, 1.0)[:, None]
            out.append((int(path.pass_index[rows[0]]), ce - path.standoff * vc, vc, vl, w))
    return out


def _crossings(points: np.ndarray, ids: np.ndarray, c0: np.ndarray, w: np.ndarray):
    """Where the laser plane of one piece of a run (C0, W: (m, 3)) passes over the points
    ``ids`` from ahead to behind: (sample ids, frame index k, fraction t in [0, 1] towards
    k + 1), every crossing (a plane that turns fast can pass a point more than once)."""
    p = points[ids]
    side = p @ w.T - np.einsum("kx,kx->k", c0, w)[None, :]  # (n, m)
    s_id, k = np.nonzero((side[:, :-1] >= 0) & (side[:, 1:] < 0))
    a, b = side[s_id, k], side[s_id, k + 1]
    return ids[s_id], k, np.clip(a / (a - b), 0.0, 1.0)


def simulate(mesh: Mesh, surface: Surface, path: ScanPath, scanner: Scanner,
             settings: SimSettings = SimSettings(), scanning: np.ndarray | None = None) -> Coverage:
    """Simulate the digitizing of ``surface`` (part of ``mesh``) along ``path``.

    scanning: (N,) bool, where the laser is on along the path (None: all of it).
    """
    from scipy.spatial import cKDTree

    samples = sample_surface(surface, sample_spacing(surface, settings))
    n_s = len(samples.points)
    step = settings.frame_spacing or scanner.line_pitch
    # a sample is digitized where the laser plane crosses it between two frames, so frames
    # closer than a quarter millimetre only refine the plane's interpolation: a scanner with
    # a 10 µm line pitch does not make the simulation 100 times slower
    runs = _sweep(path, max(min(step, scanner.line_pitch), MIN_FRAME_STEP), scanning)
    scanner = dataclasses.replace(scanner, standoff=path.standoff, laser_width=path.laser_width)
    d_star, apex = path.standoff, scanner.fan_apex
    dmin, dmax = scanner.distance_min, scanner.distance_max
    # farthest a digitizable point can be from the driven point CE
    radius = max(math.hypot(dmax - d_star, 0.5 * scanner.line_width(dmax)),
                 math.hypot(d_star - dmin, 0.5 * scanner.line_width(dmin))) + 1e-3
    tree = cKDTree(samples.points)
    cos_view = math.cos(settings.max_view_angle)

    found: list[tuple[np.ndarray, ...]] = []  # per piece: sample, pass, C0, beam, line, depth, reason
    frames = 0
    for pas, c0, vc, vl, w in runs:
        frames += len(c0)
        for a in range(0, len(c0) - 1, _CHUNK):
            b = min(a + _CHUNK, len(c0) - 1)
            ce = c0[a:b + 1] + d_star * vc[a:b + 1]  # candidates: near the driven points of the piece
            reach = 0.5 * float(np.linalg.norm(np.diff(ce, axis=0), axis=1).sum()) + radius
            near = np.asarray(tree.query_ball_point(0.5 * (ce[0] + ce[-1]), reach), dtype=np.int64)
            if len(near) == 0:
                continue
            ids, k, t = _crossings(samples.points, near, c0[a:b + 1], w[a:b + 1])
            if len(ids) == 0:
                continue
            k = k + a
            o = c0[k] + t[:, None] * (c0[k + 1] - c0[k])
            axis = vc[k] + t[:, None] * (vc[k + 1] - vc[k])
            axis /= np.linalg.norm(axis, axis=1, keepdims=True)
            line = vl[k] + t[:, None] * (vl[k + 1] - vl[k])
            line -= np.einsum("ij,ij->i", line, axis)[:, None] * axis
            line /= np.linalg.norm(line, axis=1, keepdims=True)
            ray = samples.points[ids] - o
            depth = np.einsum("ij,ij->i", ray, axis)
            lateral = np.abs(np.einsum("ij,ij->i", ray, line))
            fan = (depth + apex > 0) & (lateral <= 0.5 * scanner.line_width(depth))
            found.append((ids[fan], np.full(int(fan.sum()), pas), o[fan], axis[fan], line[fan], depth[fan]))

    if found:
        ids, pas, o, axis, line, depth = (np.concatenate(x) for x in zip(*found))
    else:
        ids = pas = np.zeros(0, dtype=np.int64)
        o = axis = line = np.zeros((0, 3))
        depth = np.zeros(0)
    pts, normals = samples.points[ids], samples.normals[ids]
    source = o - apex * axis  # the fan's apex: where the laser comes from
    ray = pts - source
    dist = np.linalg.norm(ray, axis=1)
    u = ray / np.maximum(dist, 1e-12)[:, None]
    cos_v = -np.einsum("ij,ij->i", u, normals)
    reason = np.where((depth < dmin) | (depth > dmax), OUT_OF_RANGE,
                      np.where(cos_v < cos_view - 1e-12, VIEW_ANGLE, DIGITIZED))
    hit = first_hits(mesh, source, u)  # every ray of the fan that reaches a sample
    reason[hit < dist - (1e-4 + 1e-4 * dist)] = OCCLUDED
    n_rays = len(source)
    # the camera: it must see the lit point, from at least one of its places
    todo = np.flatnonzero(reason == DIGITIZED)
    seen = np.zeros(len(todo), dtype=bool)
    y_axis = np.cross(axis[todo], line[todo])
    cos_cam = math.cos(scanner.camera_max_angle)
    for y_off, z_off in scanner.camera_offsets():
        cam = o[todo] + y_off * y_axis + z_off * axis[todo]
        sight = pts[todo] - cam
        length = np.linalg.norm(sight, axis=1)
        sight /= np.maximum(length, 1e-12)[:, None]
        faces_it = -np.einsum("ij,ij->i", sight, normals[todo]) >= cos_cam
        rest = np.flatnonzero(faces_it & ~seen)
        hit = first_hits(mesh, cam[rest], sight[rest])
        n_rays += len(rest)
        seen[rest[hit >= length[rest] - (1e-4 + 1e-4 * length[rest])]] = True
    reason[todo[~seen]] = CAMERA
    good = reason == DIGITIZED
    noise = scanner.noise(depth, np.arccos(np.clip(cos_v, -1.0, 1.0)))

    n_pass = path.n_passes
    key = np.unique(pas[good].astype(np.int64) * n_s + ids[good])  # (pass, sample) pairs, sorted so
    pairs = np.stack([key // n_s, key % n_s], 1)
    sample_passes = np.bincount(pairs[:, 1], minlength=n_s) if len(pairs) else np.zeros(n_s, np.int64)
    # the reason of a sample never digitized: its nearest miss (camera > view > range > occluded > not swept)
    why = np.full(n_s, NOT_SWEPT, dtype=np.int64)
    bad = ~good
    if bad.any():
        np.maximum.at(why, ids[bad], reason[bad])
    why[sample_passes > 0] = DIGITIZED
    first = np.full(n_s, np.nan)
    view = np.full(n_s, np.nan)
    least = np.full(n_s, np.nan)
    if good.any():
        order = np.lexsort((-cos_v[good], ids[good]))
        g_ids = ids[good][order]
        head = np.r_[True, g_ids[1:] != g_ids[:-1]]
        first[g_ids[head]] = depth[good][order][head]
        view[g_ids[head]] = np.arccos(np.clip(cos_v[good][order][head], -1, 1))
        best = np.full(n_s, np.inf)
        np.minimum.at(best, ids[good], noise[good])
        least[np.isfinite(best)] = best[np.isfinite(best)]
    return _per_face(surface, samples, pairs, sample_passes, why, first, view, least, n_pass, frames, n_rays)


def _per_face(surface: Surface, samples: Samples, pairs: np.ndarray, sample_passes: np.ndarray,
              why: np.ndarray, depth: np.ndarray, view: np.ndarray, noise: np.ndarray, n_pass: int,
              frames: int, rays: int) -> Coverage:
    """The per-face summary of the samples: what holds for most of each face's area."""
    n_face = len(surface.faces)
    w, f = samples.weight, samples.face
    area = np.bincount(f, weights=w, minlength=n_face)
    half = 0.5 * area - 1e-18
    covered = np.bincount(f, weights=w * (sample_passes > 0), minlength=n_face) > half
    overlap = np.bincount(f, weights=w * (sample_passes > 1), minlength=n_face) > half
    digitized = np.zeros((n_pass, n_face), dtype=bool)
    if len(pairs):
        share = np.zeros((n_pass, n_face))
        np.add.at(share, (pairs[:, 0], f[pairs[:, 1]]), w[pairs[:, 1]])
        digitized = share > half[None, :]
    ok = sample_passes > 0
    with np.errstate(invalid="ignore"):
        distance = np.bincount(f[ok], weights=depth[ok], minlength=n_face) / np.bincount(f[ok], minlength=n_face)
        face_noise = (np.bincount(f[ok], weights=w[ok] * noise[ok], minlength=n_face)
                      / np.bincount(f[ok], weights=w[ok], minlength=n_face))
    view_angle = np.full(n_face, np.nan)
    if ok.any():
        order = np.lexsort((view[ok], f[ok]))
        ff = f[ok][order]
        head = np.r_[True, ff[1:] != ff[:-1]]
        view_angle[ff[head]] = view[ok][order][head]
    klass = np.where(overlap, OVERLAP, np.where(covered, ONCE, MISSED))
    c = samples.carrier  # a face carried by another has its summary
    return Coverage(samples=samples, sample_passes=sample_passes, reason=why, sample_pass_pairs=pairs,
                    depth=depth, view=view, noise=noise, passes=digitized.sum(axis=0)[c], distance=distance[c],
                    view_angle=view_angle[c], klass=klass[c], face_noise=face_noise[c], digitized=digitized[:, c],
                    frames=frames, rays=rays)


def _strip_bins(path: ScanPath, cov: Coverage, bin_length: float):
    """Per strip (:func:`~postproc.planning.metrics.pass_strips`: a pass with its tilted
    twin), along the first run of its pass in ``bin_length`` stretches (the end stretches,
    which the outline cuts, left out): (S, each (n,)) the width the strip digitizes, m, and
    (S − 1, each (n,)) the width it and the next strip both digitize, m — none where the next
    strip is in another patch (whole-part plans): passes of two patches are not neighbours."""
    from scipy.spatial import cKDTree

    w = cov.samples.weight
    pairs = cov.sample_pass_pairs
    strip = pass_strips(path)  # a pass run twice (tilted one way, then the other) is one strip
    n_strip = int(strip.max()) + 1 if len(strip) else 0
    pair_strip = strip[pairs[:, 0]] if len(pairs) else np.zeros(0, np.int64)
    mine = np.zeros((n_strip, len(w)), dtype=bool)
    for p in range(n_strip):
        mine[p, pairs[pair_strip == p, 1]] = True
    own, both = [], []
    for p in range(n_strip):
        rows = np.flatnonzero(strip[path.pass_index] == p)
        rows = rows[path.pass_index[rows] == path.pass_index[rows[0]]] if len(rows) else rows
        if len(rows) < 2:
            own.append(np.zeros(0))
            both.append(np.zeros(0))
            continue
        pos = path.position[rows]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
        n_bins = max(1, int(s[-1] / bin_length))
        tree = cKDTree(pos)

        def widths(samples: np.ndarray) -> np.ndarray:
            if not len(samples):
                width = np.zeros(n_bins)
            else:
                _, j = tree.query(cov.samples.points[samples])
                b = np.minimum((s[j] / bin_length).astype(int), n_bins - 1)
                width = np.bincount(b, weights=w[samples], minlength=n_bins) / bin_length
            return width[1:-1] if n_bins > 2 else width

        own.append(widths(np.flatnonzero(mine[p])))
        neighbour = p + 1 < n_strip and (path.patch_index is None or bool(
            (path.patch_index[strip[path.pass_index] == p + 1] == path.patch_index[rows[0]]).all()))
        both.append(widths(np.flatnonzero(mine[p] & mine[p + 1])) if neighbour else np.zeros(0))
    return own, both[:-1]


def overlap_widths(path: ScanPath, cov: Coverage, bin_length: float = 0.01) -> np.ndarray:
    """The width digitized by both of two adjacent strips (a pass with its tilted twin), m,
    over each ``bin_length`` stretch along the first one's pass (zeros included; the end
    stretches, which the outline cuts, left out)."""
    both = _strip_bins(path, cov, bin_length)[1]
    return np.concatenate(both) if both else np.zeros(0)


def _effective(own: list[np.ndarray]) -> float | None:
    """The strips' effective width, m, from :func:`_strip_bins`'s widths: the median, over the
    stretches along their passes, of the width of surface a strip digitizes — of the inner
    strips where there are three or more (the outer ones hang over the outline). A median, so
    that holes and notches, where there is no surface to digitize, do not count where they are
    a small part of the passes. None without a stretch."""
    inner = own if len(own) < 3 else own[1:-1]
    got = np.concatenate(inner) if inner else np.zeros(0)
    return float(np.median(got)) if len(got) else None


def overlap_obtained(path: ScanPath, cov: Coverage, bin_length: float = 0.01) -> float | None:
    """The overlap obtained, a fraction (what ``Scanner.overlap`` asks for): the median
    overlap width o between adjacent strips (along ``bin_length`` stretches) over the width
    the strips digitize as the overlap sees it, the pass interval I3D plus o — on a plate
    (Lopt − I3D) / Lopt. (Not over the effective width: the outer strips hang over the
    outline.) None with fewer than two strips."""
    return _obtained(overlap_widths(path, cov, bin_length), path.pass_interval)


def _obtained(widths: np.ndarray, interval: float) -> float | None:
    if not len(widths):
        return None
    o = float(np.median(widths))
    return o / (o + interval)


def coverage_metrics(surface: Surface, path: ScanPath, cov: Coverage, bin_length: float = 0.01,
                     noise_threshold: float | None = None) -> dict:
    """coverage, quality_coverage (the share digitized with a predicted noise at most
    ``noise_threshold``, m; None: not given), overlap_fraction and missed_fraction (area shares,
    from the samples; a sample a pass and its tilted twin both digitize counts as overlap), the
    overlap width between adjacent passes (mean, std
    in mm over ``bin_length`` stretches along the pass, zeros included), the strips'
    effective width (:func:`_effective`, mm) and the overlap obtained
    (:func:`overlap_obtained`: what ``Scanner.overlap`` asks for)."""
    w = cov.samples.weight
    total = float(w.sum())
    own, both = _strip_bins(path, cov, bin_length)  # once for all three
    widths = np.concatenate(both) if both else np.zeros(0)
    missed = cov.sample_passes == 0
    eff, got = _effective(own), _obtained(widths, path.pass_interval)
    return {
        "coverage": float(w[~missed].sum() / total),
        "quality_coverage": (None if noise_threshold is None else
                             float(w[~missed & (cov.noise <= noise_threshold * (1 + 1e-9))].sum() / total)),
        "overlap_fraction": float(w[cov.sample_passes > 1].sum() / total),
        "missed_fraction": float(w[missed].sum() / total),
        "overlap_width_mean_mm": float(widths.mean() * 1e3) if len(widths) else None,
        "overlap_width_std_mm": float(widths.std() * 1e3) if len(widths) else None,
        "effective_width_mm": None if eff is None else eff * 1e3,
        "overlap_obtained": got,
        "laser_frames": cov.frames,
        "coverage_samples": len(w),
        "rays": cov.rays,
    }
