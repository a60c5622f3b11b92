"""The obstacles round the robot that are not its own bodies: the table the part rests on
(:func:`table_box`), the part's BVH for coal, kept for meshes of the same contents
(:func:`part_bvh`), and the points spread over the part for cheap distance bounds
(:func:`surface_cloud`, :func:`coarser_clouds`)."""

from __future__ import annotations

import hashlib
import math

import numpy as np

from ..model import bounds

# scipy and coal are imported where used: heavy to load, and `import postproc` stays fast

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


#: the points spread over the part for the distance bounds are about this far apart, m: any
#: point of the part is within 0.6 of it of one of them (when its triangles are not larger
#: than 64 times this)
CLOUD_SPACING = 4e-3


def surface_cloud(v: np.ndarray, f: np.ndarray, spacing: float = CLOUD_SPACING):
    """A KD-tree of points over the mesh (its vertices and points on its faces about
    ``spacing`` apart) and how far any point of the surface can be from the nearest of them."""
    from scipy.spatial import cKDTree

    tri = v[f]
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)  # (F,)
    m = np.clip(np.ceil(longest / spacing), 1, 64).astype(int)
    pts = [v]
    for k in np.unique(m[m > 1]):
        sel = tri[m == k]
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = (i + j) <= k
        a, b = i[keep] / k, j[keep] / k
        bary = np.stack([1 - a - b, a, b], 1)
        pts.append(np.einsum("sc,fcx->fsx", bary, sel).reshape(-1, 3))
    cloud = np.vstack(pts)
    # a point of a triangle is within its longest edge / √3 of a corner: of the sub-triangles
    # (similar, 1/m the size) for the points spread on it
    spread = float((longest / m).max()) if len(longest) else 0.0
    return cKDTree(cloud), 0.6 * spread


def coarser_clouds(cloud, spread: float, edges: tuple[float, ...] = (0.002, 0.004, 0.008, 0.016, 0.032)):
    """[(KD-tree, points, spread)] of the cloud and of one point per cube of each edge in
    ``edges`` (m) — any point of the part within the cloud's spread plus the cube's diagonal
    of one — finest first, those that thin the cloud by half or more."""
    from scipy.spatial import cKDTree

    points = np.asarray(cloud.data)
    out = [(cloud, points, spread)]
    lo = bounds(points)[0]
    for edge in edges:
        q = np.floor((points - lo) / edge).astype(np.int64)
        key = (q[:, 0] * (q[:, 1].max() + 1) + q[:, 1]) * (q[:, 2].max() + 1) + q[:, 2]
        first = np.unique(key, return_index=True)[1]
        if 2 * len(first) > len(out[-1][1]):
            continue
        kept = points[np.sort(first)]
        out.append((cKDTree(kept), kept, spread + math.sqrt(3.0) * edge))
    return out
