"""Fill passes: straight passes over what the patches' passes leave undigitized.

The passes of a patch see the floor of a narrow slot, the step of a counterbore or the strip
at the foot of a wall only from the side, where the walls hide them. The simulation of the
plan finds those places (:mod:`postproc.scanner.simulate`); this stage groups the samples left
undigitized (near each other, on one level) and plans a straight pass over each group — or
over a row of them: a line through the centres of several groups on one level, so that one
pass sweeps its laser plane straight down into each slot or hole of a row — and, for a single
group, also a pass that follows it the long way, curved as it is (:func:`_spine`; the caller
keeps the one of the two that digitizes more). A straight pass runs
along the group's long side (its laser line across it) at the group's level with the beam
along its mean normal, a little past its ends; it is kept where the part stays beyond the
near end of the field of view, and only if the simulation shows that it digitizes a good part
of what it was planned for. Where the scanner's housing, so held, would not be clear (the foot
of a wall, where it would go below the table), the beam is leaned towards the table about the
pass's line, by the least of ``LEANS`` that clears the most of it (the view staying within
``LEANS[-1]`` of the normal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import Scanner, ScanPath

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: samples closer than this many sample spacings belong to one group
_LINK = 2.5
#: groups whose levels differ by more than this are not scanned by one pass, m
_LEVEL = 1.5e-3
#: a row's pass reaches groups whose centres are this far beside its line, fraction of Lopt
_BESIDE = 0.15
#: the leans of a fill pass's view from its mean normal towards up, tried in turn, rad
LEANS = tuple(math.radians(a) for a in (0.0, 10.0, 20.0, 30.0, 40.0, 50.0))
#: a pass that follows a group takes its centre line and normals over this share of Lopt
FOLLOW_REACH = 0.1


@dataclass(frozen=True)
class Group:
    """Samples left undigitized that lie together: their ids, area (m²), mean normal (3,),
    level (along the normal, m), centre (3,)."""

    ids: np.ndarray
    area: float
    normal: np.ndarray
    level: float
    centre: np.ndarray


def groups(points: np.ndarray, normals: np.ndarray, weight: np.ndarray, missed: np.ndarray,
           spacing: float, min_area: float) -> list[Group]:
    """The groups of missed samples (``missed`` (S,) bool) with at least ``min_area`` m²,
    largest first; samples link within ``_LINK`` sample spacings and at normals within 20°."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    ids = np.flatnonzero(missed)
    if len(ids) == 0:
        return []
    pairs = cKDTree(points[ids]).query_pairs(_LINK * spacing, output_type="ndarray")
    if len(pairs):
        same = np.einsum("ij,ij->i", normals[ids[pairs[:, 0]]], normals[ids[pairs[:, 1]]]) > math.cos(math.radians(20))
        pairs = pairs[same]
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(ids),) * 2)
    _, label = connected_components(graph, directed=False)
    out = []
    for c in np.unique(label):
        g = ids[label == c]
        area = float(weight[g].sum())
        if area < min_area:
            continue
        n = weight[g] @ normals[g]
        n /= np.linalg.norm(n)
        out.append(Group(ids=g, area=area, normal=n, level=float(np.median(points[g] @ n)),
                         centre=weight[g] @ points[g] / area))
    out.sort(key=lambda g: -g.area)
    return out


def _line(points: np.ndarray, normal: np.ndarray, direction: np.ndarray | None = None):
    """A line over ``points`` across ``normal``: (origin (3,), unit direction, extent (lo, hi),
    width across). The direction is the points' long axis unless given."""
    e1 = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    xy = np.stack([points @ e1, points @ e2], 1)
    if direction is None:
        c = xy - xy.mean(axis=0)
        w, v = np.linalg.eigh(c.T @ c)
        d2 = v[:, 1]
        direction = d2[0] * e1 + d2[1] * e2
    else:
        direction = direction - (direction @ normal) * normal
        direction /= np.linalg.norm(direction)
        d2 = np.array([direction @ e1, direction @ e2])
    across = np.array([-d2[1], d2[0]])
    s, u = xy @ d2, xy @ across
    mid = 0.5 * (u.min() + u.max())
    origin = (mid * across[0]) * e1 + (mid * across[1]) * e2
    return origin, direction, (float(s.min()), float(s.max())), float(np.ptp(u))


def _leaned(pos: np.ndarray, normal: np.ndarray, d: np.ndarray, up: np.ndarray | None, clear):
    """(views (n, 3), clear (n,) bool) of a fill pass at ``pos`` (n, 3) along ``d`` (n, 3), with
    normals ``normal`` (n, 3) across it: the normals where they clear every point, else the lean
    of ``LEANS`` towards ``up`` (about ``d``) that clears the most, the least lean among equals;
    never leaned without ``up``."""
    side = None
    if up is not None:
        side = up - (d @ up)[:, None] * d - (normal @ up)[:, None] * normal
        length = np.linalg.norm(side, axis=1, keepdims=True)
        side = np.where(length > 1e-6, side / np.maximum(length, 1e-12), 0.0)
    best = None
    for a in LEANS if side is not None else LEANS[:1]:
        view = normal if a == 0 else math.cos(a) * normal + math.sin(a) * side
        view = view / np.linalg.norm(view, axis=1, keepdims=True)
        ok = clear(pos, -view, np.cross(view, d))
        if best is None or ok.sum() > best[1].sum():
            best = view, ok
        if ok.all():
            break
    return best


def _spine(points: np.ndarray, normals: np.ndarray, spacing: float, step: float, reach: float):
    """A line that follows a group of samples ``points`` (m, 3) the long way, curved as the
    group is (the foot of a round wall): (positions (k, 3) every ``step``, normals (k, 3) across
    the line, directions (k, 3)), or None where the group is too short. The line is the longest
    of the shortest ways through the samples (linked within ``_LINK`` spacings), each point
    moved to the centroid of the samples within ``reach`` of it, smoothed over that length and
    run on half of it past both ends; its normals are the samples' mean there."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra
    from scipy.spatial import cKDTree

    if len(points) < 3:
        return None
    tree = cKDTree(points)
    pairs = tree.query_pairs(_LINK * spacing, output_type="ndarray")
    if len(pairs) == 0:
        return None
    length = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    graph = sp.coo_matrix((length, (pairs[:, 0], pairs[:, 1])), shape=(len(points),) * 2).tocsr()
    far = dijkstra(graph, directed=False, indices=0)
    a = int(np.argmax(np.where(np.isfinite(far), far, -1.0)))
    far, before = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
    b = int(np.argmax(np.where(np.isfinite(far), far, -1.0)))
    way = [b]
    while way[-1] != a:
        way.append(int(before[way[-1]]))
    line = points[way]
    for _ in range(2):  # into the middle of the group (the way runs from corner to corner)
        line = np.array([points[i].mean(axis=0) if i else p for p, i in zip(line, tree.query_ball_point(line, reach))])
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))]
    if arc[-1] < 3 * step:
        return None
    s = np.arange(0.0, arc[-1] + 1e-12, step)
    pos = np.stack([np.interp(s, arc, line[:, j]) for j in range(3)], 1)
    half = max(1, int(round(reach / step)))
    half = min(half, len(pos) - 1)
    kernel = np.ones(2 * half + 1)
    pad = np.vstack([2 * pos[0] - pos[half:0:-1], pos, 2 * pos[-1] - pos[-2:-half - 2:-1]])  # straight on
    pos = np.stack([np.convolve(pad[:, j], kernel, "valid") / len(kernel) for j in range(3)], 1)
    ends = int(round(0.5 * reach / step))  # run on past the ends, which the centroids pull in
    pos = np.vstack([pos[0] + np.outer(np.arange(ends, 0, -1), pos[0] - pos[1]), pos,
                     pos[-1] + np.outer(np.arange(1, ends + 1), pos[-1] - pos[-2])])
    d = np.gradient(pos, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    nearest = tree.query(pos)[1]  # where no sample is within reach (a long run-on): the nearest's
    nrm = np.array([normals[i].mean(axis=0) if i else normals[k]
                    for i, k in zip(tree.query_ball_point(pos, reach), nearest)])
    nrm -= np.einsum("ij,ij->i", nrm, d)[:, None] * d
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    return pos, nrm, d


def _fill_path(pos: np.ndarray, view: np.ndarray, d: np.ndarray, ok: np.ndarray, scanner: Scanner,
               i3d: float, strategy: str) -> ScanPath | None:
    """The one-pass path of a fill pass's clear runs (at least 3 points each), None if none."""
    runs = np.split(np.flatnonzero(ok), np.flatnonzero(np.diff(np.flatnonzero(ok)) != 1) + 1)
    runs = [r for r in runs if len(r) >= 3]
    if not runs:
        return None
    rows = np.concatenate(runs)
    seg = np.concatenate([np.full(len(r), i) for i, r in enumerate(runs)])
    laser = np.cross(view[rows], d[rows])
    return ScanPath(position=pos[rows], laser_dir=laser / np.linalg.norm(laser, axis=1, keepdims=True),
                    beam_axis=-view[rows], pass_index=np.zeros(len(rows), dtype=np.int64),
                    segment_index=seg.astype(np.int64), strategy=strategy, pass_interval=i3d,
                    laser_width=scanner.laser_width, standoff=scanner.standoff, on_part=np.ones(len(rows), dtype=bool))


def plan_fills(points: np.ndarray, found: list[Group], scanner: Scanner, i3d: float,
               clear, strategy: str, step: float = 1e-3, up: np.ndarray | None = None,
               normals: np.ndarray | None = None, spacing: float | None = None) -> list[tuple[ScanPath, list[int]]]:
    """A straight pass for each row of groups (a line through the centres of groups on one
    level with normals alike) or single group: (the pass as a one-pass path, the groups it is
    for). ``clear``: (points, beam axes, laser lines) → bool, where the scanner may be.
    strategy: the name the paths carry (the plan's). up: the set-up's up (3,), towards which a
    pass's view leans where its housing is not clear (None: never leaned). normals, spacing:
    the samples' normals (S, 3) and spacing (m); with them a single group also gets a pass that
    follows it (:func:`_spine`), listed after its straight one: the caller keeps the better."""
    lopt = scanner.laser_width
    left = list(range(len(found)))
    out = []
    while left:
        first = found[left[0]]
        peers = [j for j in left if abs(found[j].level - first.level) <= _LEVEL
                 and found[j].normal @ first.normal > math.cos(math.radians(10))]
        best = [left[0]]
        direction = None
        for j in peers[1:]:  # lines through the first group's centre and another's
            d = found[j].centre - first.centre
            d -= (d @ first.normal) * first.normal
            if np.linalg.norm(d) < 1e-6:
                continue
            d /= np.linalg.norm(d)
            rel = np.array([found[k].centre - first.centre for k in peers])
            off = np.linalg.norm(rel - np.outer(rel @ d, d) - np.outer(rel @ first.normal, first.normal), axis=1)
            members = [k for k, o in zip(peers, off) if o <= _BESIDE * lopt]
            if sum(found[k].area for k in members) > sum(found[k].area for k in best):
                best, direction = members, d
        pts = np.vstack([points[found[k].ids] for k in best])
        normal = sum(found[k].area * found[k].normal for k in best)
        normal /= np.linalg.norm(normal)
        origin, d, (lo, hi), width = _line(pts, normal, direction)
        left = [k for k in left if k not in best]
        if len(best) == 1 and normals is not None and spacing is not None:
            follow = _spine(pts, normals[found[best[0]].ids], spacing, step, FOLLOW_REACH * lopt)
        else:
            follow = None
        lines = []
        if not (width > 0.8 * lopt and len(best) == 1):  # too wide for one straight pass
            level = float(np.median(pts @ normal))
            s = np.arange(lo - 2 * step, hi + 2 * step + 1e-12, step)
            if len(s) >= 3:
                lines.append((origin + level * normal + np.outer(s, d), np.tile(normal, (len(s), 1)),
                              np.tile(d, (len(s), 1))))
        if follow is not None:
            lines.append(follow)
        for pos, nrm, dirs in lines:
            view, ok = _leaned(pos, nrm, dirs, up, clear)
            path = _fill_path(pos, view, dirs, ok, scanner, i3d, strategy)
            if path is not None:
                out.append((path, best))
    return out
