"""Digitizing simulator: sweep the laser line along a scan path and see what it digitizes.

At every laser frame (one per line pitch along each run, or closer where the mesh is finer)
the scanner sits at C0 = CE − d*·VC and fans its laser in the plane of VC and VL, wide
enough to be Lopt across at the standoff d*. Rays are cast against the whole part (so the
part occludes itself; embree is used when the ``embreex`` package is there). A face of the
scanned surface is digitized by a pass when a ray of that pass hits it first, with the hit
inside the admissible distance range (depth along the beam axis) and the view angle (between
the ray and the face normal) at most ``max_view_angle``. The camera's own line of sight is
not modelled. Per face: the number of passes, the mean distance, the smallest view angle and
the class missed / once / overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import Mesh, Scanner, ScanPath, Surface

MISSED, ONCE, OVERLAP = 0, 1, 2


@dataclass(frozen=True)
class SimSettings:
    """max_view_angle: rad. frame_spacing: m between laser frames (None: the scanner's line
    pitch, or 0.3 × the median edge where the mesh is finer). ray_spacing: m between rays at
    the standoff (None: the same)."""

    max_view_angle: float = math.radians(60.0)
    frame_spacing: float | None = None
    ray_spacing: float | None = None


@dataclass(frozen=True)
class Coverage:
    """The simulation's result, per face of the scanned surface (F,).

    passes: how many passes digitized the face. distance: mean scanning distance of its
    valid hits, m (NaN if none). view_angle: smallest view angle of its valid hits, rad.
    klass: MISSED, ONCE or OVERLAP. digitized: (P, F) bool, face digitized by pass p.
    frames: number of laser frames, rays: rays cast.
    """

    passes: np.ndarray
    distance: np.ndarray
    view_angle: np.ndarray
    klass: np.ndarray
    digitized: np.ndarray
    frames: int
    rays: int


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
    t = np.full(len(origins), np.inf)
    if len(origins) == 0:
        return t
    loc, ray, _ = _caster(mesh).intersects_location(origins, directions, multiple_hits=False)
    t[ray] = np.einsum("ij,ij->i", loc - origins[ray], directions[ray])
    return t


def _frames(path: ScanPath, spacing: float, mask: np.ndarray | None):
    """Laser frames along each run at ``spacing``: (pass, CE, VC, VL) arrays, interpolated
    linearly between path points (directions renormalised). mask: points where the laser is
    on (None: everywhere)."""
    out_p, out_c, out_vc, out_vl = [], [], [], []
    for run in path.runs():
        if mask is not None:
            run = run[mask[run]]
        if len(run) < 2:
            continue
        pos = path.position[run]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
        si = np.arange(0.0, s[-1] + 1e-12, spacing)
        interp = lambda a: np.stack([np.interp(si, s, a[:, k]) for k in range(3)], 1)  # noqa: E731
        vc, vl = interp(path.beam_axis[run]), interp(path.laser_dir[run])
        vc /= np.linalg.norm(vc, axis=1, keepdims=True)
        vl -= np.einsum("ij,ij->i", vl, vc)[:, None] * vc
        vl /= np.linalg.norm(vl, axis=1, keepdims=True)
        out_p.append(np.full(len(si), path.pass_index[run[0]]))
        out_c.append(interp(pos))
        out_vc.append(vc)
        out_vl.append(vl)
    return (np.concatenate(out_p), np.vstack(out_c), np.vstack(out_vc), np.vstack(out_vl))


def simulate(mesh: Mesh, surface: Surface, path: ScanPath, scanner: Scanner,
             settings: SimSettings = SimSettings(), scanning: np.ndarray | None = None) -> Coverage:
    """Simulate the digitizing of ``surface`` (part of ``mesh``) along ``path``.

    scanning: (N,) bool, where the laser is on along the path (None: all of it).
    """
    edges = np.linalg.norm(surface.vertices[surface.faces[:, 1]] - surface.vertices[surface.faces[:, 0]], axis=1)
    fine = 0.3 * float(np.median(edges))
    frame_step = settings.frame_spacing or min(scanner.line_pitch, fine)
    ray_step = settings.ray_spacing or min(scanner.line_pitch, fine)
    pas, ce, vc, vl = _frames(path, frame_step, scanning)
    d_star = path.standoff
    half = math.atan(0.5 * path.laser_width / d_star)
    n_rays = max(3, int(math.ceil(path.laser_width / ray_step)) + 1)
    phi = np.linspace(-half, half, n_rays)
    origin = ce - d_star * vc
    dirs = (np.cos(phi)[None, :, None] * vc[:, None, :] + np.sin(phi)[None, :, None] * vl[:, None, :])
    origins = np.repeat(origin, n_rays, axis=0)
    dirs = dirs.reshape(-1, 3)
    ray_pass = np.repeat(pas, n_rays)
    ray_axis = np.repeat(vc, n_rays, axis=0)

    caster = _caster(mesh)
    hit_face = np.full(len(dirs), -1, dtype=np.int64)
    hit_point = np.full((len(dirs), 3), np.nan)
    chunk = 200_000
    for a in range(0, len(dirs), chunk):
        loc, ray, tri = caster.intersects_location(origins[a:a + chunk], dirs[a:a + chunk],
                                                   multiple_hits=False)
        hit_face[a + ray] = tri
        hit_point[a + ray] = loc

    # map part faces to surface faces
    to_surface = np.full(len(mesh.faces), -1, dtype=np.int64)
    to_surface[surface.face_ids] = np.arange(len(surface.faces))
    f = np.where(hit_face >= 0, to_surface[np.maximum(hit_face, 0)], -1)
    ok = f >= 0
    depth = np.einsum("ij,ij->i", hit_point - origins, ray_axis)
    normals = surface.normals[np.maximum(f, 0)]
    view = np.arccos(np.clip(-np.einsum("ij,ij->i", dirs, normals), -1, 1))
    ok &= (depth >= scanner.distance_min) & (depth <= scanner.distance_max)
    ok &= view <= settings.max_view_angle
    n_pass = int(pas.max()) + 1 if len(pas) else 0
    n_face = len(surface.faces)
    digitized = np.zeros((n_pass, n_face), dtype=bool)
    digitized[ray_pass[ok], f[ok]] = True
    count = np.bincount(f[ok], minlength=n_face)
    with np.errstate(invalid="ignore"):
        distance = np.bincount(f[ok], weights=depth[ok], minlength=n_face) / count
    view_min = np.full(n_face, np.nan)
    if ok.any():
        order = np.lexsort((view[ok], f[ok]))
        ff = f[ok][order]
        first = np.r_[True, ff[1:] != ff[:-1]]
        view_min[ff[first]] = view[ok][order][first]
    passes = digitized.sum(axis=0)
    klass = np.where(passes == 0, MISSED, np.where(passes == 1, ONCE, OVERLAP))
    return Coverage(passes=passes, distance=distance, view_angle=view_min, klass=klass,
                    digitized=digitized, frames=len(pas), rays=len(dirs))


def coverage_metrics(surface: Surface, path: ScanPath, cov: Coverage, bin_length: float = 0.01) -> dict:
    """coverage and overlap_fraction (area fractions), the overlap width between adjacent
    passes (mean, std in mm over ``bin_length`` stretches along the pass, zeros included)."""
    from scipy.spatial import cKDTree

    area = surface.areas
    total = float(area.sum())
    widths = []
    centroids = surface.vertices[surface.faces].mean(axis=1)
    for p in range(cov.digitized.shape[0] - 1):
        rows = np.flatnonzero(path.pass_index == p)
        if len(rows) < 2:
            continue
        pos = path.position[rows]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
        both = cov.digitized[p] & cov.digitized[p + 1]
        n_bins = max(1, int(s[-1] / bin_length))
        w = np.zeros(n_bins)
        if both.any():
            _, j = cKDTree(pos).query(centroids[both])
            b = np.minimum((s[j] / bin_length).astype(int), n_bins - 1)
            w = np.bincount(b, weights=area[both], minlength=n_bins) / bin_length
        widths.append(w[1:-1] if n_bins > 2 else w)  # the end bins are cut by the outline
    widths = np.concatenate(widths) if widths else np.zeros(0)
    return {
        "coverage": float(area[cov.klass != MISSED].sum() / total),
        "overlap_fraction": float(area[cov.klass == OVERLAP].sum() / total),
        "missed_fraction": float(area[cov.klass == MISSED].sum() / total),
        "overlap_width_mean_mm": float(widths.mean() * 1e3) if len(widths) else None,
        "overlap_width_std_mm": float(widths.std() * 1e3) if len(widths) else None,
        "laser_frames": cov.frames,
        "rays": cov.rays,
    }
