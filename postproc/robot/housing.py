"""For the planner: where the scanner's housing keeps clear of the part and of the table under
it (:func:`housing_clear`, :func:`with_table`), before any robot is solved."""

from __future__ import annotations

import numpy as np

from ..model import used_vertices
from .obstacles import part_bvh, table_box

# coal is imported where used: heavy to load, and `import postproc` stays fast

#: the planner keeps the scanner's housing this much farther from the table than from the
#: part, m: where the beam turns fast (a pass running onto a fillet or a slope at its ends)
#: the smoothing turns the scanner by a few degrees, and the housing is long
PLAN_TABLE_MARGIN = 0.008


def table_under(vertices: np.ndarray, faces: np.ndarray, up: np.ndarray,
                lift: float = PLAN_TABLE_MARGIN) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The table under the part (:func:`table_box`: frame, centre, size), its top at the
    part's lowest point along ``up``, raised by ``lift``, m."""
    up = np.asarray(up, float) / np.linalg.norm(up)
    used = used_vertices(faces, len(vertices))
    return table_box(vertices[used], up, float((vertices[used] @ up).min()) + lift)


def with_table(vertices: np.ndarray, faces: np.ndarray, up: np.ndarray,
               lift: float = PLAN_TABLE_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """The part's triangles and the 12 of the table under it (:func:`table_under`): what the
    scanner's housing must keep clear of, for the planner, as one mesh."""
    frame, centre, size = table_under(vertices, faces, up, lift)
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]) * size
    box_v = centre + corners @ frame.T
    box_f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return np.vstack([vertices, box_v]), np.vstack([faces, box_f + len(vertices)])


def housing_clear(vertices: np.ndarray, faces: np.ndarray, body: tuple, standoff: float, clearance: float,
                  table: tuple | None = None):
    """For the planner: (points (n, 3), beam axes (n, 3), laser lines (n, 3)) → (n,) bool,
    True where the scanner's housing (``body``: :attr:`~postproc.model.Scanner.body`, its
    origin ``standoff`` (m) back from the point along the beam) keeps ``clearance`` (m) from
    the part (``vertices``, ``faces``, in the points' frame) and from the ``table``
    (:func:`table_under`: a box apart from the part's BVH, which is then shared with the
    checks without it). Collision queries with that
    margin (cheap where the housing is far). The robot may turn the scanner half a turn about
    its beam (the laser line reversed: the line is the same), so a housing that is not the
    same both ways is checked both ways."""
    import coal

    bvh = part_bvh(vertices, faces)
    turned = tuple(((-c[0], -c[1], c[2]), tuple(size)) for c, size in body)
    both = tuple((tuple(c), tuple(size)) for c, size in body)
    both += tuple(b for b in turned if not any(np.allclose(np.r_[b[0], b[1]], np.r_[a[0], a[1]]) for a in both))
    shapes = [coal.Box(*size) for _, size in both]
    centres = np.array([centre for centre, _ in both], float).reshape(-1, 3)  # in the scanner frame
    request = coal.CollisionRequest()
    request.security_margin = clearance
    result = coal.CollisionResult()
    identity = coal.Transform3s()
    obstacles = [(bvh, identity)]
    if table is not None:
        frame, centre, size = table
        obstacles.append((coal.Box(*np.asarray(size, float)), coal.Transform3s(np.asarray(frame, float),
                                                                                np.asarray(centre, float))))

    def clear(points: np.ndarray, beam: np.ndarray, laser: np.ndarray) -> np.ndarray:
        z = beam
        x = laser - np.einsum("ij,ij->i", laser, z)[:, None] * z
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        frames = np.ascontiguousarray(np.stack([x, np.cross(z, x), z], 2))  # (n, 3, 3)
        at = (points - standoff * z)[:, None, :] + np.einsum("nij,kj->nki", frames, centres)  # (n, k, 3)
        ok = np.ones(len(points), dtype=bool)
        for i in range(len(points)):
            for k, shape in enumerate(shapes):
                tf = coal.Transform3s(frames[i], at[i, k])
                for other, other_tf in obstacles:
                    result.clear()
                    if coal.collide(shape, tf, other, other_tf, request, result):
                        ok[i] = False
                        break
                if not ok[i]:
                    break
        return ok
    return clear
