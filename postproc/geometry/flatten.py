"""Flattening stage: least-squares conformal map (LSCM) of a surface onto the plane.

The map is written with complex vertex coordinates U = u + i·v. In the orthonormal basis of
face T_j, with its corners at complex positions w_1, w_2, w_3, the Cauchy–Riemann residual of
the piecewise-linear map (paper eq. 8) has squared norm weighted by the face area (eq. 9)

    A_j ‖∇v − R90 ∇u‖² = |Σ_k U_k (w_{k+2} − w_{k+1})|² / (4 A_j),

so the conformal energy is ‖C U‖² with one complex row per face. Two boundary vertices far
apart are pinned; the free ones solve the Hermitian positive definite normal equations
(C_f^H C_f) U_f = −C_f^H C_p U_p, a V×V complex system that scipy's SuperLU factorises in
symmetric mode, with BLAS held to one thread (faster here, and the same bits on every run),
in a nested-dissection order of the mesh (:func:`dissection_order`) above 50k unknowns: at
1M faces it solves in about 0.6 times the time of SuperLU's own minimum-degree order, with
the same map (below, minimum degree is as fast). The real
2V×2V form of the same system factorises several times slower, and so does CHOLMOD without
BLAS (cholespy) on it (``benchmarks/bench_solvers.py``).
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import InputError
from ..model import Flattening, Surface, bounds
from .mesh import edge_topology, used_vertices

# scipy and threadpoolctl are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")


def face_coefficients(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) complex row of the energy matrix C for each face (see module docstring).

    vertices: (V, 3) m. faces: (F, 3). Faces must not be degenerate.
    """
    p0, p1, p2 = (vertices[faces[:, i]] for i in range(3))
    e1, e2 = p1 - p0, p2 - p0
    n = np.cross(e1, e2)
    dbl_area = np.linalg.norm(n, axis=1)
    len1 = np.linalg.norm(e1, axis=1)
    ex = e1 / len1[:, None]
    ey = np.cross(n / dbl_area[:, None], ex)
    w1 = len1.astype(np.complex128)
    w2 = np.einsum("ij,ij->i", e2, ex) + 1j * np.einsum("ij,ij->i", e2, ey)
    dw = np.stack([w2 - w1, -w2, w1], axis=1)  # w_{k+2} - w_{k+1}, with w_0 = 0
    return dw / np.sqrt(2.0 * dbl_area)[:, None]  # 4 A_j = 2 |n|


def conformal_energy(vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray) -> float:
    """Conformal energy Σ_j A_Tj ‖∇v − R90 ∇u‖² (paper eq. 9) of the map ``uv`` (V, 2), m²."""
    c = face_coefficients(vertices, faces)
    z = uv[:, 0] + 1j * uv[:, 1]
    r = np.einsum("ij,ij->i", c, z[faces])
    return float(np.vdot(r, r).real)


def far_boundary_pair(vertices: np.ndarray, faces: np.ndarray, topo=None) -> np.ndarray:
    """(2,) ids of two boundary vertices far apart (two farthest-point sweeps); ``topo`` the
    faces' :class:`~postproc.model.EdgeTopology`, if known."""
    topo = edge_topology(faces) if topo is None else topo
    boundary = np.flatnonzero(used_vertices(topo.edges[topo.edge_face_count == 1], len(vertices)))
    if len(boundary) < 2:
        raise InputError("the surface has no boundary to pin the flattening to", stage="flatten")
    pts = vertices[boundary]
    a = int(np.argmax(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
    b = int(np.argmax(np.linalg.norm(pts - pts[a], axis=1)))
    a = int(np.argmax(np.linalg.norm(pts - pts[b], axis=1)))
    return np.array(sorted((boundary[a], boundary[b])), dtype=np.int64)


def lscm(vertices: np.ndarray, faces: np.ndarray, pinned: np.ndarray | None = None,
         pinned_uv: np.ndarray | None = None, topo=None) -> np.ndarray:
    """Least-squares conformal map of a triangle mesh with pinned vertices.

    Parameters
    ----------
    vertices: (V, 3) float64, m. faces: (F, 3) int64, a connected mesh with a boundary and
        no degenerate faces.
    pinned: (P,) vertex ids to hold (P ≥ 2); by default two boundary vertices far apart.
    pinned_uv: (P, 2) their positions; by default the first at the origin and the second on
        the +u axis at their 3D distance, which gives the map a scale close to one.
    topo: the faces' :class:`~postproc.model.EdgeTopology`, if known.

    Returns
    -------
    uv: (V, 2) float64, m.
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    n_vert = len(vertices)
    if pinned is None:
        topo = edge_topology(faces) if topo is None else topo
        pinned = far_boundary_pair(vertices, faces, topo)
    pinned = np.asarray(pinned, dtype=np.int64)
    if pinned_uv is None:
        if len(pinned) != 2:
            raise ValueError("pinned_uv is needed unless exactly two vertices are pinned")
        d = float(np.linalg.norm(vertices[pinned[1]] - vertices[pinned[0]]))
        pinned_uv = np.array([[0.0, 0.0], [d, 0.0]])
    pinned_uv = np.asarray(pinned_uv, dtype=np.float64)
    if len(np.unique(pinned)) < 2:
        raise ValueError("at least two distinct vertices must be pinned")

    c = face_coefficients(vertices, faces)
    free = np.ones(n_vert, dtype=bool)
    free[pinned] = False
    index = np.cumsum(free) - 1  # free-vertex number of each vertex (in vertex order)
    z_pin = np.zeros(n_vert, dtype=np.complex128)
    z_pin[pinned] = pinned_uv[:, 0] + 1j * pinned_uv[:, 1]
    n_free = int(free.sum())

    # the unknowns in a nested-dissection order (any order gives the same solution; an edge
    # missed would only cost fill)
    if n_free > DISSECTION_ABOVE:
        edges = (edge_topology(faces) if topo is None else topo).edges  # each once
        order = dissection_order(vertices[free], index[edges[free[edges[:, 0]] & free[edges[:, 1]]]])
    else:  # SuperLU's minimum degree is as good on small meshes
        order = np.arange(n_free)
    rank = np.empty(n_vert, dtype=np.int64)  # each vertex's unknown; the pinned ones last
    rank[np.flatnonzero(free)[order]] = np.arange(n_free)
    rank[~free] = n_free + np.arange(n_vert - n_free)
    # C^H C, one 3 × 3 block per face; the pinned columns move to the right-hand side
    corner = rank[faces]
    rows = np.repeat(corner, 3, axis=1).ravel()
    cols = np.tile(corner, (1, 3)).ravel()
    vals = (np.conj(c)[:, :, None] * c[:, None, :]).ravel()
    full = sp.csc_matrix((vals, (rows, cols)), shape=(n_vert, n_vert))
    normal = full[:n_free, :n_free]
    rhs = -(full[:n_free, n_free:] @ z_pin[~free])
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        try:
            lu = splu(normal, permc_spec="NATURAL" if n_free > DISSECTION_ABOVE else "MMD_AT_PLUS_A",
                      diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        except RuntimeError as exc:  # singular: disconnected or degenerate input
            raise InputError(f"the flattening system is singular ({exc}); is the surface "
                             "connected and free of degenerate faces?", stage="flatten") from exc
        z_free = lu.solve(rhs)[rank[free]]
    z = z_pin.copy()
    z[free] = z_free
    uv = np.stack([z.real, z.imag], axis=1)
    if not np.isfinite(uv).all():
        raise InputError("the flattening produced non-finite coordinates", stage="flatten")
    return uv


#: parts of the mesh graph this small are not dissected further; parts this small take
#: their parent's box, cut, rather than their own; systems with more unknowns than this are
#: put in the nested-dissection order (below, SuperLU's minimum degree is as fast)
DISSECTION_LEAF, BOX_BELOW, DISSECTION_ABOVE = 32, 512, 50_000


def dissection_order(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """A fill-reducing elimination order (n,) of the n vertices of a mesh graph (``points``
    (n, 3), ``edges`` (E, 2) vertex pairs): nested dissection by coordinate bisection — each
    part is cut at the median of its widest coordinate, the vertices of one side with a
    neighbour on the other (the separator) go after both sides, and each side is ordered the
    same way, down to ``DISSECTION_LEAF`` vertices. For a surface mesh the separators are
    about √n long, which keeps the factor's fill near n log n. All the parts of a level are
    cut at once: the vertices sorted by (part, rank along the part's axis)."""
    n = len(points)
    coords = np.asarray(points, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64)
    rank = np.empty((3, n), dtype=np.int64)  # each vertex's rank along each axis
    for a in range(3):
        rank[a, np.argsort(coords[:, a], kind="stable")] = np.arange(n)
    out = np.empty(n, dtype=np.int64)
    side = np.zeros(n, dtype=np.int8)  # scratch: 1 low, 2 high
    cut = np.zeros(n, dtype=bool)  # scratch: the separator
    alive = np.ones(n, dtype=bool)  # not yet placed
    verts, part = np.arange(n), np.zeros(n, dtype=np.int64)  # grouped by part
    lo, hi = np.array([0]), np.array([n])  # each part's place in out
    box_lo, box_hi = bounds(coords)  # the parent's box, cut
    box_lo, box_hi = box_lo[None], box_hi[None]
    e0, e1 = edges[:, 0], edges[:, 1]
    while len(verts):
        size = np.bincount(part, minlength=len(lo))
        start = np.cumsum(size) - size
        leaf = size <= DISSECTION_LEAF
        if leaf.any():  # small parts: placed as they are
            m = leaf[part]
            out[lo[part[m]] + (np.arange(len(verts)) - start[part])[m]] = verts[m]
            alive[verts[m]] = False
            keep = alive[e0] & alive[e1]
            e0, e1 = e0[keep], e1[keep]
            renumber = np.cumsum(~leaf) - 1
            verts, part = verts[~m], renumber[part[~m]]
            lo, hi, box_lo, box_hi, size = lo[~leaf], hi[~leaf], box_lo[~leaf], box_hi[~leaf], size[~leaf]
            start = np.cumsum(size) - size
            if not len(verts):
                break
        big = np.flatnonzero(size > BOX_BELOW)  # the true box: a better cut; the parent's, cut, below
        if len(big):
            p = coords[verts]
            box_lo[big] = np.minimum.reduceat(p, start)[big]
            box_hi[big] = np.maximum.reduceat(p, start)[big]
        axis = np.argmax(box_hi - box_lo, axis=1)
        order = np.argsort(part * n + rank[axis[part], verts])  # by part, then along its axis
        verts = verts[order]
        within = np.arange(len(verts)) - start[part]
        half = size // 2
        high = within >= half[part]
        mid = coords[verts[start + half], axis]
        side[verts] = np.where(high, 2, 1)
        a, b = side[e0], side[e1]
        across = a != b
        cut[np.where(a[across] == 1, e0[across], e1[across])] = True
        sep = cut[verts]
        n_sep = np.bincount(part[sep], minlength=len(lo))
        sp = part[sep]
        out[hi[sp] - n_sep[sp] + np.arange(len(sp)) - (np.cumsum(n_sep) - n_sep)[sp]] = verts[sep]
        alive[verts[sep]] = False
        keep = (a == b) & ~cut[e0] & ~cut[e1]
        e0, e1 = e0[keep], e1[keep]
        side[verts] = 0
        cut[verts] = False
        rest = ~sep
        n_low = np.bincount(part[rest & ~high], minlength=len(lo))
        n_high = np.bincount(part[rest & high], minlength=len(lo))
        # the children: low then high of each part, in the order the vertices already are
        verts, part = verts[rest], 2 * part[rest] + high[rest]
        lo = np.stack([lo, lo + n_low], 1).reshape(-1)
        hi = np.stack([lo[0::2] + n_low, lo[0::2] + n_low + n_high], 1).reshape(-1)
        low_hi, high_lo = box_hi.copy(), box_lo.copy()
        low_hi[np.arange(len(axis)), axis] = mid
        high_lo[np.arange(len(axis)), axis] = mid
        box_lo = np.stack([box_lo, high_lo], 1).reshape(-1, 3)
        box_hi = np.stack([low_hi, box_hi], 1).reshape(-1, 3)
    return out


def signed_areas_2d(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F,) signed area of each face in the plane, positive when counter-clockwise."""
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def flatten(surface: Surface) -> Flattening:
    """LSCM flattening of ``surface`` with its scale factors and error (paper eq. 10–15)."""
    pinned = far_boundary_pair(surface.vertices, surface.faces, surface.topology)
    uv = lscm(surface.vertices, surface.faces, pinned, topo=surface.topology)
    area2d = signed_areas_2d(uv, surface.faces)
    flipped_mask = area2d <= 0
    flipped = int(flipped_mask.sum())
    if surface.areas[flipped_mask].sum() > 1e-3 * surface.area:
        raise InputError(f"the flattening folds {flipped} faces over: the surface is too far "
                         "from a disk (a tube, or a cap closing on itself) to be mapped onto the "
                         "plane; narrow it with --view and --max-angle", stage="flatten",
                         file=surface.source)
    with np.errstate(divide="ignore"):
        face_scale = np.sqrt(surface.areas / np.abs(area2d))
    if not np.isfinite(face_scale).all():
        raise InputError("the flattening collapsed some faces to zero area", stage="flatten",
                         file=surface.source)
    k = float(face_scale.mean())
    e_lscm = float(np.mean(np.abs(face_scale - k)) / k)
    if e_lscm > 0.5:
        raise InputError(f"e_LSCM = {100 * e_lscm:.0f} %: the surface is too far from developable "
                         "(a tube, a closed cap) for one flattening to space the passes; narrow it "
                         "with --view and --max-angle", stage="flatten", file=surface.source)
    if e_lscm > 0.2:
        log.warning("%s: flatten: e_LSCM = %.0f %%: the surface is far from developable, so the "
                    "pass spacing will vary much; consider scanning it in parts",
                    surface.source, 100 * e_lscm)
    energy = conformal_energy(surface.vertices, surface.faces, uv)
    return Flattening(uv=uv, pinned=pinned, face_scale=face_scale, k=k, e_lscm=e_lscm,
                      energy=energy, flipped_faces=flipped)
