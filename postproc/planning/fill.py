"""Fill passes: straight passes over what the patches' passes leave undigitized.

The passes of a patch see the floor of a narrow slot, the step of a counterbore or the strip
at the foot of a wall only from the side, where the walls hide them. The simulation of the
plan finds those places (:mod:`postproc.scanner.simulate`); this stage groups the samples left
undigitized (near each other, on one level) and plans a straight pass over each group — or
over a row of them: a line through the centres of several groups on one level, so that one
pass sweeps its laser plane straight down into each slot or hole of a row. Such a pass runs
along the group's long side (its laser line across it) at the group's level with the beam
along its mean normal, a little past its ends; it is kept where the part stays beyond the
near end of the field of view, and only if the simulation shows that it digitizes a good part
of what it was planned for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import Scanner, ScanPath

#: samples closer than this many sample spacings belong to one group
_LINK = 2.5
#: groups whose levels differ by more than this are not scanned by one pass, m
_LEVEL = 1.5e-3
#: a row's pass reaches groups whose centres are this far beside its line, fraction of Lopt
_BESIDE = 0.15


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


def plan_fills(points: np.ndarray, found: list[Group], scanner: Scanner, i3d: float,
               clear, strategy: str, step: float = 1e-3) -> list[tuple[ScanPath, list[int]]]:
    """A straight pass for each row of groups (a line through the centres of groups on one
    level with normals alike) or single group: (the pass as a one-pass path, the groups it is
    for). ``clear``: (points, beam axes) → bool, where the scanner may be. strategy: the name
    the paths carry (the plan's)."""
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
        if width > 0.8 * lopt and len(best) == 1:
            continue  # too wide for one pass: a patch's business
        level = float(np.median(pts @ normal))
        s = np.arange(lo - 2 * step, hi + 2 * step + 1e-12, step)
        if len(s) < 3:
            continue
        pos = origin + level * normal + np.outer(s, d)
        beam = np.tile(-normal, (len(s), 1))
        ok = clear(pos, beam)
        runs = np.split(np.flatnonzero(ok), np.flatnonzero(np.diff(np.flatnonzero(ok)) != 1) + 1)
        runs = [r for r in runs if len(r) >= 3]
        if not runs:
            continue
        rows = np.concatenate(runs)
        seg = np.concatenate([np.full(len(r), i) for i, r in enumerate(runs)])
        path = ScanPath(position=pos[rows], laser_dir=np.tile(np.cross(normal, d), (len(rows), 1)),
                        beam_axis=beam[rows], pass_index=np.zeros(len(rows), dtype=np.int64),
                        segment_index=seg.astype(np.int64), strategy=strategy, pass_interval=i3d,
                        laser_width=lopt, standoff=scanner.standoff, on_part=np.ones(len(rows), dtype=bool))
        out.append((path, best))
    return out
