"""The obstacles round the robot that are not its own bodies: the table the part rests on
(:func:`table_box`) and the part's BVH for coal, kept for meshes of the same contents
(:func:`part_bvh`)."""

from __future__ import annotations

import hashlib

import numpy as np

# coal is imported where used: heavy to load, and `import postproc` stays fast

#: the table reaches this far beyond the part's footprint, m, and this deep below it
TABLE_MARGIN = 0.10
TABLE_DEPTH = 1.0

#: the BVHs of the last few meshes, by their contents: the patches of a part, and its plans
#: again (the paper's orientation, a wider margin), share them
_BVHS: dict = {}
_BVHS_KEPT = 4


def part_bvh(vertices: np.ndarray, faces: np.ndarray):
    """A coal BVH of a mesh, kept for meshes of the same contents (``_BVHS``)."""
    import coal

    vertices = np.ascontiguousarray(vertices, dtype=float)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    digest = hashlib.blake2b(digest_size=16)
    digest.update(np.asarray(vertices.shape).tobytes())
    digest.update(vertices.data)
    digest.update(faces.data)
    key = digest.digest()
    if key in _BVHS:
        _BVHS[key] = _BVHS.pop(key)  # the most recent last
        return _BVHS[key]
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(vertices)
    bvh.addTriangles(faces)
    bvh.endModel()
    _BVHS[key] = bvh
    while len(_BVHS) > _BVHS_KEPT:
        del _BVHS[next(iter(_BVHS))]
    return bvh


def table_box(vertices: np.ndarray, up: np.ndarray, rest: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The table the part rests on: (frame (3, 3), its columns the table's axes, z = up;
    centre (3,); size (3,)), m, in the frame of ``vertices``: a slab ``TABLE_DEPTH`` deep with
    its top at height ``rest`` along ``up``, ``TABLE_MARGIN`` wider than the part's footprint
    on each side."""
    v = np.asarray(vertices, float)
    up = np.asarray(up, float) / np.linalg.norm(up)
    e1 = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    frame = np.stack([e1, e2, up], 1)
    local = (v - v.mean(axis=0)) @ frame
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = v.mean(axis=0) + frame @ np.r_[0.5 * (lo[:2] + hi[:2]), 0.0]
    centre = centre + (rest - centre @ up - 0.5 * TABLE_DEPTH) * up
    return frame, centre, np.r_[hi[:2] - lo[:2] + 2 * TABLE_MARGIN, TABLE_DEPTH]
