"""The planning copy of a large mesh: the part simplified to ``PLAN_FACES`` faces, with a
bound on how far the part lies from it.

A scan path does not need a 1M-face mesh: the laser line is tens of millimetres wide and the
passes are as far apart. Above ``PLAN_FACES`` faces the planner (flattening, passes,
orientation, placement, collision, simulation) works on a copy simplified by quadric edge
collapse (``pyfqmr``, the outline kept), and everything that must hold for the part as read
allows for the copy's **deviation** δ: no point of the part is farther than δ from the copy,
so a body's distance to the part is at least its distance to the copy less δ (the collision
checks subtract it; the planner keeps the housing δ farther).

δ is bounded, not sampled: each vertex of the part gets an upper bound on its distance to the
copy (the nearer of the points where the lines along its normal meet the copy, or where
those are not near, its nearest point on the faces round its nearest vertices of the copy).
A point of a triangle whose three corners meet one face of the copy is as near as its
farthest corner (the points they meet, combined alike, lie on that face); a point of any
other triangle is within the triangle's longest edge / √3 of one of its corners (the
distance to a set is 1-Lipschitz).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from ..model import Mesh, Part, used_vertices
from .rays import first_hit_faces

# pyfqmr, trimesh and scipy are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

#: parts with more faces than this are planned on a copy simplified to this many faces
PLAN_FACES = 100_000
#: the range of ``--plan-faces`` (0: plan on the part as read, whatever its size)
PLAN_FACES_RANGE = (10_000, 10_000_000)
#: a copy farther than this from the part (m) is not used: the part is planned as read; nor
#: is one tried where more than LONG_SHARE of the triangles are longer than √3 times it
DEVIATION_MAX, LONG_SHARE = 0.001, 0.01
#: the lines along the vertex normals start this far (m) on either side of the vertex; a
#: vertex whose lines meet the copy farther than _NEAR off gets its nearest point instead
_PROBE, _NEAR = 0.002, 5e-5


def simplified(vertices: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V', 3), faces (F', 3)) of the mesh (m) simplified to about ``target`` faces
    by quadric edge collapse, the boundary vertices kept in place. It runs in millimetres: its
    error thresholds are absolute, and in metres it lets a wavy 1M-face sheet's copy stray 25
    times farther (0.26 mm rather than 0.01 mm)."""
    import pyfqmr

    s = pyfqmr.Simplify()
    s.setMesh(np.array(vertices, dtype=np.float64) * 1e3, np.array(faces, dtype=np.int32))  # writable arrays
    s.simplify_mesh(target_count=int(target), aggressiveness=7, max_iterations=30, preserve_border=True, verbose=False)
    v, f, _ = s.getMesh()
    return np.asarray(v, dtype=np.float64) * 1e-3, np.asarray(f, dtype=np.int64)


def vertex_normals(part: Part) -> np.ndarray:
    """(V, 3) area-weighted unit vertex normals of ``part`` (zero at unused vertices)."""
    n = len(part.vertices)
    w = part.normals * part.areas[:, None]
    out = np.zeros((n, 3))
    for c in range(3):
        for k in range(3):
            out[:, k] += np.bincount(part.faces[:, c], weights=w[:, k], minlength=n)
    norm = np.linalg.norm(out, axis=1)
    return np.divide(out, norm[:, None], out=np.zeros_like(out), where=norm[:, None] > 0)


def longest_edges(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F,) each triangle's longest edge, m."""
    v, f = vertices, faces
    return np.maximum(np.maximum(np.linalg.norm(v[f[:, 1]] - v[f[:, 0]], axis=1),
                                 np.linalg.norm(v[f[:, 2]] - v[f[:, 1]], axis=1)),
                      np.linalg.norm(v[f[:, 0]] - v[f[:, 2]], axis=1))


def _near_faces(copy: Mesh, points: np.ndarray, k: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """(distance (n,), face (n,)): for each point the nearest of the copy's faces round its
    ``k`` nearest vertices — an upper bound on its distance to the copy (any of its faces
    gives one)."""
    import trimesh
    from scipy.spatial import cKDTree

    _, near = cKDTree(copy.vertices).query(points, k=min(k, len(copy.vertices)))
    near = near.reshape(len(points), -1)
    corner = copy.faces.reshape(-1)
    order = np.argsort(corner, kind="stable")
    start = np.searchsorted(corner[order], np.arange(len(copy.vertices) + 1))
    counts = (start[near + 1] - start[near]).reshape(-1)  # faces round each near vertex
    owner = np.repeat(np.repeat(np.arange(len(points)), near.shape[1]), counts)
    first = np.repeat(start[near.reshape(-1)], counts)
    offset = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    faces = order[first + offset] // 3
    d = np.linalg.norm(trimesh.triangles.closest_point(copy.vertices[copy.faces[faces]], points[owner])
                       - points[owner], axis=1)
    best = np.full(len(points), np.inf)
    np.minimum.at(best, owner, d)
    face = np.full(len(points), -1, dtype=np.int64)
    at = np.flatnonzero(d == best[owner])
    face[owner[at]] = faces[at]
    return best, face


def deviation(part: Part, copy: Mesh, longest: np.ndarray | None = None) -> float:
    """An upper bound on the distance from any point of ``part``'s surface to ``copy``'s, m
    (module docstring). longest: (F,) the part's triangles' longest edges, if known."""
    n_v = len(part.vertices)
    used = np.flatnonzero(used_vertices(part.faces, n_v))
    p = part.vertices[used]
    normals = vertex_normals(part)
    n = normals[used]
    bound = np.zeros(n_v)  # per vertex: an upper bound on its distance to the copy
    hit = np.full(n_v, -1, dtype=np.int64)  # and the copy's face where the bound was found
    t, face = first_hit_faces(copy, p + _PROBE * n, -n)  # from outside, along −n
    bound[used], hit[used] = np.abs(t - _PROBE), face
    far = used[~(bound[used] <= _PROBE)]
    if len(far):  # from inside, along +n
        m = normals[far]
        t, face = first_hit_faces(copy, part.vertices[far] - _PROBE * m, m)
        better = np.abs(t - _PROBE) < bound[far]
        bound[far[better]], hit[far[better]] = np.abs(t - _PROBE)[better], face[better]
    far = used[~(bound[used] <= _NEAR)]
    for a in range(0, len(far), 50_000):  # the lines miss (at the outline) or meet the copy aslant
        some = far[a:a + 50_000]  # (a noisy normal): the nearest of the faces round it
        d, tri = _near_faces(copy, part.vertices[some])
        better = d < bound[some]
        bound[some[better]], hit[some[better]] = d[better], tri[better]
    # a point of a face: its corners' points on the copy, combined alike, lie on the copy where
    # the three are on one face of it (convex); else within the longest edge / √3 of a corner
    f = part.faces
    corners = np.maximum(np.maximum(bound[f[:, 0]], bound[f[:, 1]]), bound[f[:, 2]])
    longest = longest_edges(part.vertices, f) if longest is None else longest
    one = (hit[f[:, 0]] >= 0) & (hit[f[:, 0]] == hit[f[:, 1]]) & (hit[f[:, 1]] == hit[f[:, 2]])
    return float(np.where(one, corners, corners + longest / math.sqrt(3.0)).max())


def planning_copy(part: Part, target: int = PLAN_FACES) -> Mesh | None:
    """The copy of ``part`` the planner works on (module docstring): a :class:`Mesh` with
    ``deviation`` and ``faces_read`` set, or None where the part has at most ``target`` faces,
    comes from a CAD file (its CAD faces must be kept) or the copy would deviate more than
    ``DEVIATION_MAX``."""
    if target <= 0 or len(part.faces) <= target or part.cad_face is not None:
        return None
    longest = longest_edges(part.vertices, part.faces)
    long = np.mean(longest / math.sqrt(3.0) > DEVIATION_MAX)
    if long > LONG_SHARE:  # most of them would be bounded by their size: no use simplifying
        log.info("%s: select: %.1f %% of the part's triangles are longer than %.2f mm: planned as "
                 "read, not on a simplified copy", part.source, 100 * long, math.sqrt(3.0) * DEVIATION_MAX * 1e3)
        return None
    v, f = simplified(part.vertices, part.faces, target)
    copy = Mesh(v, f, part.source, faces_read=len(part.faces))
    delta = deviation(part, copy, longest)
    if not delta <= DEVIATION_MAX:
        log.info("%s: select: the part's %d-face copy would lie up to %.3f mm off it (more than "
                 "%.3f mm): planned as read", part.source, len(f), delta * 1e3, DEVIATION_MAX * 1e3)
        return None
    return Mesh(v, f, part.source, deviation=delta, faces_read=len(part.faces))
