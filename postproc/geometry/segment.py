"""Segmentation stage: the scannable surface of a whole part, cut into patches to plan.

The part rests on its lowest point with ``up`` towards the scanner. A face is *scannable* when
its outward normal is within the view cone of up (``max_angle``, 60° by default): a scanner
above the part can digitize it within its view angle. It is *open* to the scanner when the ray
from the face's centre along its normal, or straight up, leaves the part without meeting it
again; faces under an overhang or inside a bore are scannable area that no pass from above can
be planned on (they are reported as occluded).

The patches are the connected pieces (faces sharing an edge) of the open scannable faces —
region growing on the normals with the cone of up as the criterion. Every face of a piece is
within the cone, so one run can orient the scanner on it; fillets and chamfers that meet a
face within the cone grow into it (they need no merging), while walls steeper than the cone
part the pieces at different heights (a pocket floor from the top around it, a boss top).
Pieces are ordered by area, largest first. A patch whose flattening fails or folds is split
further by :func:`split_by_normals` (the planner decides).
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import Mesh, Part, bounds, edge_topology, face_pairs, used_vertices
from .mesh import face_components
from .rays import first_hits


@dataclass(frozen=True)
class Segmentation:
    """The scannable surface of a part and its patches.

    up: (3,) unit, from the part towards the scanner. scannable: (F,) bool over the part's
    faces, within the view cone of up. occluded: (F,) bool, scannable faces that are not open
    to the scanner. patches: face index arrays (into the part's faces), largest area first.
    rest: lowest height of the part along up, m (it rests there); top: highest, m.
    face_ids: (F,) the index of each of the part's faces in the mesh as read.
    views: with view planning (:func:`~postproc.planning.views.segment_views`), the
    :class:`~postproc.planning.views.Views`, and patch_view: the view of each patch (index
    into ``views.directions``); else None and ().
    """

    up: np.ndarray
    scannable: np.ndarray
    occluded: np.ndarray
    patches: list[np.ndarray]
    rest: float
    top: float
    face_ids: np.ndarray
    views: object | None = None
    patch_view: tuple[int, ...] = ()


def unit_up(up) -> np.ndarray:
    """(3,) the unit vector of ``up``; InputError for anything else."""
    v = np.asarray(up, dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.isfinite(v).all() or not np.abs(v).max() > 0:
        shown = ", ".join(f"{x:g}" for x in v) if v.dtype.kind == "f" else repr(up)
        raise InputError(f"up (--up, or the cell's [part] up) must be three numbers, not all zero: ({shown})",
                         stage="select")
    v = v / np.abs(v).max()  # 1e-300 or 1e300 in a part are still directions
    return v / np.linalg.norm(v)


def facing_up(part: Part, up) -> Part:
    """The part with each open sheet among its pieces turned to face ``up`` (most of its area
    looking up; solids keep their outward normals)."""
    up = unit_up(up)
    faces, normals = part.faces.copy(), part.normals.copy()
    turned = False
    for c in np.flatnonzero(~part.solid):
        sel = part.piece == c
        if float(part.areas[sel] @ normals[sel] @ up) < 0:
            faces[sel], normals[sel] = faces[sel][:, ::-1], -normals[sel]
            turned = True
    return dataclasses.replace(part, faces=faces, normals=normals) if turned else part


def heights(part: Part, up: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The vertices' heights along ``up`` (V,), m, and the lowest and highest of those the
    faces use; InputError where no face is left (every one degenerate or dropped)."""
    height = part.vertices @ up
    used = used_vertices(part.faces, len(part.vertices))
    if not used.any():
        raise InputError("no usable face is left (every face is degenerate or was dropped)",
                         file=part.source, stage="select")
    return height, float(height[used].min()), float(height[used].max())


def segment(part: Part, up, max_angle: float = math.radians(60.0)) -> Segmentation:
    """Scannable faces of ``part`` seen from ``up`` and their patches (module docstring).

    max_angle: the view cone, rad.
    """
    up = unit_up(up)
    height, rest, top = heights(part, up)
    scannable = part.normals @ up >= math.cos(max_angle) - 1e-12
    if not scannable.any():
        raise InputError(f"no face of the part looks up within {math.degrees(max_angle):g}° of "
                         f"up = ({', '.join(f'{x:g}' for x in up)}); is --up right?",
                         file=part.source, stage="select")
    idx = np.flatnonzero(scannable)
    centre = part.vertices[part.faces[idx]].mean(axis=1)
    n = part.normals[idx]
    lo, hi = bounds(part.vertices[used_vertices(part.faces, len(part.vertices))])
    scale = float(np.linalg.norm(hi - lo))
    start = centre + 1e-6 * scale * n  # just off the face itself
    mesh = Mesh(part.vertices, part.faces, part.source)
    occluded = np.zeros(len(part.faces), dtype=bool)  # open: a ray straight up or along the normal escapes
    occluded[idx] = np.isfinite(first_hits(mesh, start, n)) & np.isfinite(first_hits(mesh, start, np.tile(up, (len(idx), 1))))
    open_ = np.flatnonzero(scannable & ~occluded)
    patches: list[np.ndarray] = []
    if len(open_):
        labels = face_components(part.faces[open_])
        area = np.bincount(labels, weights=part.areas[open_])
        for c in np.argsort(-area, kind="stable"):
            patches.append(open_[labels == c])
    return Segmentation(up=up, scannable=scannable, occluded=occluded, patches=patches,
                        rest=rest, top=top, face_ids=part.face_ids)


def split_by_normals(part: Part, faces: np.ndarray, k: int = 2, iterations: int = 10) -> list[np.ndarray]:
    """Split a patch into ``k`` connected regions of similar normals: variational shape
    approximation with normal proxies (Cohen-Steiner, Alliez, Desbrun 2004, the L²,¹ metric).
    Seeds start at the most different normals; each round grows the regions from their seeds
    over the adjacency (a priority queue on the distortion Σ area·|n − N|², so every region
    is connected), re-fits each proxy N to its region's area-weighted mean normal and re-seeds
    at the element that fits it best.

    The elements are the triangles; on a part read from CAD they are the patch's CAD faces
    when it has several (a patch is not cut through a CAD face; a face's distortion against N,
    Σ a·|n − N|² over its triangles, is A·|n̄ − N|² + Σ a·|n − n̄|² with n̄ its area-weighted
    mean normal), and the triangles of a patch of one face.

    Returns the face index arrays (into the part's faces) of the regions, largest first; the
    patch itself when it cannot be split.
    """
    n, a = part.normals[faces], part.areas[faces]
    if len(faces) < 2 * k:
        return [faces]
    # neighbouring faces: the two faces of each interior edge of the patch
    u, v = face_pairs(edge_topology(part.faces[faces]))
    if part.cad_face is not None:
        ids, element = np.unique(part.cad_face[faces], return_inverse=True)
        if len(ids) >= k:
            area = np.bincount(element, weights=a, minlength=len(ids))
            mean = np.stack([np.bincount(element, weights=a * n[:, j], minlength=len(ids)) for j in range(3)], 1)
            mean /= area[:, None]
            spread = np.bincount(element, weights=a * np.sum((n - mean[element]) ** 2, axis=1), minlength=len(ids))
            eu, ev = element[u], element[v]
            cut = eu != ev
            label = _grow_regions(area, mean, spread, eu[cut], ev[cut], k, iterations)
            regions = [faces] if label is None else _regions(part, faces, label[element], k)
            if len(regions) > 1:
                return regions
    label = _grow_regions(a, n, np.zeros(len(a)), u, v, k, iterations)
    return [faces] if label is None else _regions(part, faces, label, k)


def _grow_regions(area: np.ndarray, normal: np.ndarray, spread: np.ndarray, u: np.ndarray, v: np.ndarray,
                  k: int, iterations: int) -> np.ndarray | None:
    """The VSA rounds of :func:`split_by_normals` over elements of ``area`` (E,), area-weighted
    mean normal ``normal`` (E, 3) and spread Σ a·|n − normal|² (E,) (0 for a triangle),
    adjacent in pairs (u, v). An element's distortion against a proxy N is
    area·|normal − N|² + spread. Returns the region of each element, or None where an element
    is not reached (the elements are not connected)."""
    nbr: list[list[int]] = [[] for _ in range(len(area))]
    for x, y in zip(u.tolist(), v.tolist()):
        nbr[x].append(y)
        nbr[y].append(x)
    mean = area @ normal
    seeds = [int(np.argmin(normal @ (mean / np.linalg.norm(mean))))]
    while len(seeds) < k:  # the next seed: the normal farthest from all seeds so far
        nxt = int(np.argmin(np.max(normal @ normal[seeds].T, axis=1)))
        if nxt in seeds:  # every normal alike: nothing to split
            return None
        seeds.append(nxt)
    proxy = normal[seeds].copy()
    label = np.full(len(area), -1, dtype=np.int64)
    for _ in range(iterations):
        label[:] = -1
        err = area[:, None] * np.sum((normal[:, None, :] - proxy[None]) ** 2, axis=2) + spread[:, None]  # (E, k)
        heap = [(0.0, s, r) for r, s in enumerate(seeds)]
        while heap:
            _, f, r = heapq.heappop(heap)
            if label[f] >= 0:
                continue
            label[f] = r
            for g in nbr[f]:
                if label[g] < 0:
                    heapq.heappush(heap, (float(err[g, r]), g, r))
        if (label < 0).any():
            return None
        new = []
        for r in range(k):
            sel = label == r
            if not sel.any():  # a region lost all its elements: keep what there is
                return label
            m = area[sel] @ normal[sel]
            proxy[r] = m / np.linalg.norm(m)
            idx = np.flatnonzero(sel)
            new.append(int(idx[np.argmin(err[idx, r] / area[idx])]))
        if new == seeds:
            break
        seeds = new
    return label


def _regions(part: Part, faces: np.ndarray, label: np.ndarray, k: int) -> list[np.ndarray]:
    out = [faces[label == r] for r in range(k) if (label == r).any()]
    out.sort(key=lambda f: -float(part.areas[f].sum()))
    return out if len(out) > 1 else [faces]
