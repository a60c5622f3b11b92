"""Ray casting against a mesh (embree through trimesh when ``embreex`` is installed)."""

from __future__ import annotations

import numpy as np

from ..model import Mesh
from .memo import per_mesh

# trimesh is imported where used: heavy to load, and `import postproc` stays fast

def caster_of(mesh: Mesh):
    """The ray caster of ``mesh``, built once while the mesh lives."""
    return per_mesh(mesh, "caster", lambda: _caster(mesh))


def _caster(mesh: Mesh):
    import trimesh

    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False, validate=False)
    try:
        from trimesh.ray.ray_pyembree import RayMeshIntersector

        return RayMeshIntersector(tm)
    except Exception:  # no embree here: trimesh's own (slower) intersector
        from trimesh.ray.ray_triangle import RayMeshIntersector

        return RayMeshIntersector(tm)


def first_hits(mesh: Mesh, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(n,) distance along each ray (origins, unit directions (n, 3)) to the first face of
    ``mesh`` it hits, m; inf where it hits none."""
    return first_hit_faces(mesh, origins, directions)[0]


def first_hit_faces(mesh: Mesh, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`first_hits`, and (n,) the face each ray hits first (−1 for none)."""
    t = np.full(len(origins), np.inf)
    face = np.full(len(origins), -1, dtype=np.int64)
    if len(origins) == 0:
        return t, face
    caster = caster_of(mesh)
    for a in range(0, len(origins), 500_000):
        o, d = origins[a:a + 500_000], directions[a:a + 500_000]
        loc, ray, tri = caster.intersects_location(o, d, multiple_hits=False)
        t[a + ray] = np.einsum("ij,ij->i", loc - o[ray], d[ray])
        face[a + ray] = tri
    return t, face
