"""Mesh stage: read a part mesh, validate it, and select the surface to scan.

``load_mesh`` reads STL (binary or ASCII), OBJ or PLY through trimesh and returns a
:class:`~postproc.model.Mesh` in metres. ``select_surface`` turns it into the disk-like
:class:`~postproc.model.Surface` that the flattening needs: optionally the faces that look
towards a view direction, then the largest connected component, checked to be manifold and
to have a boundary.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os

import numpy as np

from ..errors import InputError
from ..fileio import check_readable
from ..model import EdgeTopology, Mesh, Part, Surface, bounds, edge_topology, used_vertices
from .cad import is_cad, load_cad
from .formats import check_obj, check_ply
from .units import _UNIT_NAMES, SCALE_RANGE, SIZE_RANGE, UNITS  # noqa: F401 - UNITS, SCALE_RANGE: the API's

# trimesh and scipy are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

SUFFIXES = (".stl", ".obj", ".ply")  # and the CAD files of :mod:`.cad`


def load_mesh(path: str | os.PathLike, units: str | None = None, tessellation: float | None = None,
              timings: dict[str, float] | None = None, scale: float = 1.0) -> Mesh:
    """Read a part file and return its triangle mesh in metres.

    Parameters
    ----------
    path: an STL (binary or ASCII), OBJ or PLY mesh, or a STEP or IGES CAD file
        (:func:`postproc.geometry.cad.load_cad`: tessellated, CAD face of each triangle kept).
    units: the length unit of a mesh file's coordinates, one of ``UNITS`` (default mm); a CAD
        file declares its own, and ``units`` is then ignored with a warning.
    tessellation: a CAD file's chordal tolerance, m (default ``cad.TESSELLATION``).
    scale: a factor on the coordinates, beside the units (a unit-normalised scan, 1.0 long:
    ``scale=200`` for a part 200 mm long), within ``SCALE_RANGE``.
    timings: a CAD file's read and tessellate seconds are added to it.

    Raises
    ------
    InputError: the file is missing, unreadable, empty, not a triangle mesh, holds NaN or
    infinite coordinates, or has a size that the units make absurd.
    """
    name = os.fspath(path)
    if not (math.isfinite(scale) and SCALE_RANGE[0] <= scale <= SCALE_RANGE[1]):
        raise InputError(f"--scale must be {SCALE_RANGE[0]:g} to {SCALE_RANGE[1]:g}, not {scale:g}", stage="settings")
    if is_cad(name):
        if units is not None:
            log.warning("%s: read: --units %s is ignored: a CAD file declares its own units", name, units)
        mesh = load_cad(name, tessellation, timings)
        if scale == 1.0:
            return mesh
        _check_size(mesh.vertices * scale, "m", name, scale)
        return dataclasses.replace(mesh, vertices=mesh.vertices * scale)
    if tessellation is not None:
        log.warning("%s: read: --tessellation is ignored: it applies to STEP and IGES files", name)
    units = "mm" if units is None else units
    if units not in UNITS:
        raise InputError(f"unknown units {units!r}; choose one of {', '.join(UNITS)}",
                         file=name, stage="read")
    check_readable(name, what="mesh file")
    suffix = os.path.splitext(name)[1].lower()
    if suffix not in SUFFIXES:
        raise InputError(f"unsupported file type {suffix or '(none)'!r}; scanpost reads meshes "
                         f"({', '.join(SUFFIXES)}) and CAD files (.step, .stp, .iges, .igs)",
                         file=name, stage="read")
    if os.path.getsize(name) == 0:
        raise InputError("the file is empty", file=name, stage="read")

    single = _check_stl(name) == "binary" if suffix == ".stl" else suffix == ".ply" and _ply_float32(name)

    if suffix in (".ply", ".obj"):
        (check_ply if suffix == ".ply" else check_obj)(name)
    if suffix == ".stl" and single:  # binary STL: its records read as they are (a corner a vertex)
        vertices, faces = _read_binary_stl(name)
    else:
        import trimesh  # heavy: imported only when a mesh is read

        try:
            loaded = trimesh.load(name, file_type=suffix[1:], force="mesh", process=False)
        except Exception as exc:  # trimesh raises many kinds on garbage input
            raise InputError(f"not a readable {suffix[1:].upper()} mesh ({exc})",
                             file=name, stage="read") from exc
        vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
        faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or len(faces) == 0 or len(vertices) == 0:
        raise InputError(f"no triangles found: not a triangle mesh in {suffix[1:].upper()} "
                         "format, or an empty one", file=name, stage="read")
    if faces.shape[1] != 3:
        raise InputError(f"faces have {faces.shape[1]} corners; scanpost needs triangles",
                         file=name, stage="read")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError("faces refer to vertices that do not exist", file=name, stage="read")
    bad = None if np.isfinite(vertices).all() else ~np.isfinite(vertices).all(axis=1)
    used_bad = [] if bad is None else np.flatnonzero(bad[faces].any(axis=1))
    if len(used_bad):
        v = int(np.flatnonzero(bad)[0])
        raise InputError(f"{len(used_bad)} faces have NaN or infinite coordinates "
                         f"(first: face {int(used_bad[0])}, vertex {v})",
                         file=name, stage="read")

    vertices, faces = _merge_vertices(vertices, faces)
    used = used_vertices(faces, len(vertices))
    used = vertices if used.all() else vertices[used]
    _check_size(used * UNITS[units] * scale, units, name, scale)
    if single:
        _check_float32(used, units, name, scale)
    vertices = vertices * (UNITS[units] * scale)
    return Mesh(vertices=vertices, faces=faces, source=name)


def _ply_float32(name: str) -> bool:
    """Whether a PLY file stores its vertex coordinates as 32-bit floats."""
    with open(name, "rb") as fh:
        head = fh.read(4096)
    return b"end_header" in head and any(f"property {t} x".encode() in head for t in ("float", "float32"))


def _check_float32(vertices: np.ndarray, units: str, name: str, scale: float = 1.0) -> None:
    """Refuse a file whose 32-bit coordinates are coarser than the part's detail: far from
    the origin neighbouring float32 values are far apart (64 mm at 10⁹ mm)."""
    far = float(np.abs(vertices).max())
    lo, hi = bounds(vertices)
    extent = float(np.linalg.norm(hi - lo))
    gap = float(np.spacing(np.float32(far)))
    if gap * UNITS[units] * scale > min(1e-5, 1e-4 * extent * UNITS[units] * scale):  # 0.01 mm, or 1e-4 of it
        raise InputError(
            f"the file stores 32-bit coordinates and the part lies {far:.4g} {units} from the "
            f"origin, where they are only {gap:.3g} {units} apart (the part measures {extent:.4g} "
            f"{units}): its shape is not kept to 0.01 mm; move the part near the origin before exporting it",
            file=name, stage="read")


def _check_stl(name: str) -> str:
    """Tell garbage from STL before trimesh guesses: binary STL has 84 + 50·n bytes.
    Returns "binary" or "ascii"."""
    size = os.path.getsize(name)
    with open(name, "rb") as fh:
        head = fh.read(84)
        if len(head) == 84 and size == 84 + 50 * int.from_bytes(head[80:84], "little"):
            return "binary"
        fh.seek(0)
        text = fh.read(4096)
    if text.lstrip().lower().startswith(b"solid") and (b"facet" in text or len(text) < 4096):
        try:
            text.decode("ascii")
            return "ascii"  # trimesh reports what is wrong inside it
        except UnicodeDecodeError:
            pass
    raise InputError(f"not an STL file: neither binary STL (its {size} bytes do not match the "
                     "triangle count in its header) nor ASCII STL (text starting with 'solid')",
                     file=name, stage="read")


#: a binary STL triangle record: normal, three corners, attribute bytes
_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def _read_binary_stl(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (3n, 3) float32 as stored, a vertex per corner; faces (n, 3)) of a binary
    STL file whose size :func:`_check_stl` has checked. :func:`_merge_vertices` welds them
    before they become float64: 3M corners in float64 are 72 MB of fresh pages a copy."""
    records = np.fromfile(name, dtype=_STL_RECORD, offset=84)
    vertices = records["corners"].reshape(-1, 3)
    return vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)


def _merge_vertices(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weld vertices that fall in the same cell of a grid 2⁻²⁰ of the part size wide (about
    0.3 µm on a 300 mm part): STL stores a vertex per corner, and CAD exporters round the
    copies differently. Each kept vertex keeps the coordinates of its first copy, in float64.

    ``vertices`` may be float32 (a binary STL's corners): the grid is then computed in float32,
    exact to 1/8 of a cell, and the same stored corner always falls in the same cell."""
    mask = used_vertices(faces, len(vertices))
    used = vertices if mask.all() else vertices[mask]  # a binary STL's corners: all used
    lo, hi = bounds(used)
    cell = float(np.linalg.norm(hi.astype(np.float64) - lo)) / 2**20 or 1.0
    q = vertices - lo  # in place from here: each temporary of 3M corners costs 10-20 ms
    q *= vertices.dtype.type(1.0 / cell)
    np.rint(q, out=q)
    np.clip(q, 0, 2**21 - 1, out=q)
    key = q[:, 0].astype(np.int64)  # 21 bits a coordinate: one int64
    for axis in (1, 2):
        key <<= 21
        key |= q[:, axis].astype(np.int64)
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    return vertices[first].astype(np.float64), inverse.reshape(-1)[faces]


def _check_size(vertices: np.ndarray, units: str, name: str, scale: float = 1.0) -> None:
    low, high = bounds(vertices)
    diag = float(np.linalg.norm(high - low))
    lo, hi = SIZE_RANGE
    if lo <= diag <= hi:
        return
    in_file = diag / (UNITS[units] * scale)
    guesses = [u for u, s in UNITS.items() if u != units and lo <= in_file * s <= hi]
    # the likeliest unit gives a part closest (in ratio) to a typical 0.3 m part
    guesses.sort(key=lambda u: abs(math.log(in_file * UNITS[u] / 0.3)))
    hint = f"; if the file is in {_UNIT_NAMES[guesses[0]]}, pass --units {guesses[0]}" if guesses else ""
    hint += f"{' (or' if guesses else '; or'} scale it with --scale FACTOR{')' if guesses else ''}"
    read = f"read in {units}" + (f" × {scale:g}" if scale != 1.0 else "")
    raise InputError(
        f"the part measures {diag * 1e3:.4g} mm across when {read}, outside the "
        f"{lo * 1e3:g} mm to {hi:g} m that scanpost accepts{hint}", file=name, stage="read")


def face_components(faces: np.ndarray, topo: EdgeTopology | None = None) -> np.ndarray:
    """(F,) component label of each face, faces being connected through shared edges."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    topo = topo or edge_topology(faces)
    n_faces = len(faces)
    edge_of = topo.face_edges.reshape(-1)
    face_of = np.repeat(np.arange(n_faces), 3)
    # faces sharing an edge: link each face to the edge node (bipartite graph)
    graph = sp.coo_matrix((np.ones(len(edge_of)), (face_of, n_faces + edge_of)),
                          shape=(n_faces + len(topo.edges),) * 2)
    _, labels = connected_components(graph, directed=False)
    return labels[:n_faces]


def boundary_loop_count(topo: EdgeTopology) -> int:
    """Number of closed boundary loops (connected sets of boundary edges)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    b = topo.edges[topo.edge_face_count == 1]
    if len(b) == 0:
        return 0
    nodes, inv = np.unique(b, return_inverse=True)
    inv = inv.reshape(-1, 2)
    graph = sp.coo_matrix((np.ones(len(b)), (inv[:, 0], inv[:, 1])), shape=(len(nodes),) * 2)
    return int(connected_components(graph, directed=False)[0])


def _face_geometry(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, 3) unit normals (right-hand winding) and (F,) areas."""
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                     vertices[faces[:, 2]] - vertices[faces[:, 0]])
    norm = np.linalg.norm(cross, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = cross / norm[:, None]
    return normals, 0.5 * norm


def consistently_wound(faces: np.ndarray, topo: EdgeTopology) -> bool:
    """True where every edge that two faces share is run through in opposite directions by
    them (the winding is consistent)."""
    forward = (faces < np.roll(faces, -1, axis=1)).reshape(-1)  # each face's edge i → i+1, low → high
    runs = np.bincount(topo.face_edges.reshape(-1), weights=forward, minlength=len(topo.edges))
    return bool((runs[topo.edge_face_count == 2] == 1).all())


def _reversed_to_agree(faces: np.ndarray, topo: EdgeTopology, labels: np.ndarray) -> np.ndarray:
    """(F,) bool, the faces to reverse so that the two faces on each edge run through it in
    opposite directions: each piece (``labels``) keeps its first face as it is and the others
    follow it across their shared edges (breadth first from it; a piece that cannot be
    oriented, a Möbius band, keeps an edge that disagrees)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order

    n = len(faces)
    fe = topo.face_edges.reshape(-1)
    forward = (faces < np.roll(faces, -1, axis=1)).reshape(-1)  # each half-edge: low → high
    half = np.flatnonzero(topo.edge_face_count[fe] == 2)
    half = half[np.argsort(fe[half], kind="stable")]
    a, b = half[0::2], half[1::2]  # the two half-edges of each edge two faces share
    disagree = forward[a] == forward[b]
    first = np.unique(labels, return_index=True)[1]  # a root for each piece: node n links them all
    rows, cols = np.r_[a // 3, np.full(len(first), n)], np.r_[b // 3, first]
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    _, pred = breadth_first_order(graph, n, directed=False, return_predecessors=True)
    pred[n] = n
    # whether each face disagrees with its predecessor: look its edge up
    lo, hi = np.minimum(rows, cols), np.maximum(rows, cols)
    key = lo * (n + 1) + hi
    order = np.argsort(key)
    step_lo, step_hi = np.minimum(np.arange(n + 1), pred), np.maximum(np.arange(n + 1), pred)
    at = np.searchsorted(key[order], step_lo * (n + 1) + step_hi)
    parity = np.r_[disagree, np.zeros(len(first), dtype=bool)][order[np.minimum(at, len(key) - 1)]]
    parity[n] = False
    while True:  # pointer jumping: the parity of the whole path to the root, log(depth) steps
        up = pred[pred]
        if (up == pred).all():
            break
        parity, pred = parity ^ parity[pred], up
    return parity[:n]


def _orient(vertices: np.ndarray, faces: np.ndarray, closed: bool, topo: EdgeTopology, normals: np.ndarray,
            areas: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Consistent winding, and per connected piece the side that faces out.

    A piece that is closed — or nearly: its boundary (a crack, a dropped sliver) is short
    next to its size, boundary length < 0.5·sqrt(area) — is turned so that its signed
    volume is positive (outward normals). An open sheet keeps the winding most of its area
    had in the file. ``topo``, ``normals``, ``areas``: the faces' edges, unit normals and
    areas as read. Returns (faces, component label per face, solid flag per component, unit
    normals).
    """
    before = normals
    faces = faces.copy()
    labels = face_components(faces, topo)
    if not consistently_wound(faces, topo):
        back = _reversed_to_agree(faces, topo, labels)
        faces[back] = faces[back][:, ::-1]
        normals = np.where(back[:, None], -normals, normals)  # the edges stay: topo holds
    n_comp = int(labels.max()) + 1
    edge_len = np.linalg.norm(vertices[topo.edges[:, 0]] - vertices[topo.edges[:, 1]], axis=1)
    on_boundary = (topo.edge_face_count == 1)[topo.face_edges]  # (F, 3)
    boundary = np.bincount(labels, weights=(on_boundary * edge_len[topo.face_edges]).sum(axis=1),
                           minlength=n_comp)
    area = np.bincount(labels, weights=areas, minlength=n_comp)
    solid = closed | (boundary < 0.5 * np.sqrt(area))
    agree = np.einsum("ij,ij->i", normals, before) >= 0
    against = np.bincount(labels, weights=areas * ~agree, minlength=n_comp)
    turned = ~solid & (against > area - against)
    if solid.any():  # their signed volumes, about each piece's mean corner
        sel = np.flatnonzero(solid[labels])
        f, lab = faces[sel], labels[sel]
        corners = np.bincount(lab, minlength=n_comp) * 3.0
        centre = np.stack([np.bincount(lab, weights=vertices[f, k].sum(axis=1), minlength=n_comp)
                           for k in range(3)], 1) / np.maximum(corners, 1.0)[:, None]
        p0, p1, p2 = (vertices[f[:, k]] - centre[lab] for k in range(3))
        volume = np.bincount(lab, weights=np.einsum("ij,ij->i", p0, np.cross(p1, p2)), minlength=n_comp)
        turned |= solid & (volume < 0)
    if turned.any():
        sel = turned[labels]
        faces[sel] = faces[sel][:, ::-1]
        normals = np.where(sel[:, None], -normals, normals)
    return faces, labels, solid, normals


def _drop_duplicate_faces(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """Mask of the faces to keep: the first of faces with the same three vertices."""
    srt = np.sort(faces, axis=1)
    if n_vertices ** 3 < 2 ** 62:
        key = (srt[:, 0] * n_vertices + srt[:, 1]) * n_vertices + srt[:, 2]
        _, first = np.unique(key, return_index=True)
    else:  # pragma: no cover - meshes beyond two million vertices
        _, first = np.unique(srt, axis=0, return_index=True)
    keep = np.zeros(len(faces), dtype=bool)
    keep[first] = True
    return keep


#: separate pieces with less than this share of the part's area are taken for debris
TINY_PIECE = 0.002


def prepare(mesh: Mesh) -> Part:
    """Repair and orient the part mesh, warning with a count for everything it drops.

    Duplicate and degenerate (zero-area) faces are dropped; a non-manifold edge (more than
    two faces, as real scans and boolean exports have) keeps the two faces closest to
    coplanar and loses the others; separate pieces with less
    than ``TINY_PIECE`` of the area are ignored. The winding is made consistent and, per
    piece, closed (or nearly closed) pieces get outward normals; open sheets keep the side
    most of their area had in the file.

    Raises InputError when no face is left.
    """
    src = mesh.source
    vertices, faces = mesh.vertices, mesh.faces
    face_ids = np.arange(len(faces))

    normals = areas = None

    def drop(keep: np.ndarray, what: str) -> None:
        nonlocal faces, face_ids, normals, areas
        if not keep.all():
            log.warning("%s: select: %s", src, what)
            faces, face_ids = faces[keep], face_ids[keep]
            if normals is not None:
                normals, areas = normals[keep], areas[keep]
        if len(faces) == 0:
            raise InputError("no usable face is left after the repairs", file=src, stage="select")

    unique = _drop_duplicate_faces(faces, len(vertices))
    drop(unique, f"dropped {int((~unique).sum())} duplicate faces")
    topo = edge_topology(faces)
    closed = bool((topo.edge_face_count == 2).all())  # before dropping slivers

    normals, areas = _face_geometry(vertices, faces)
    lo, hi = bounds(vertices)
    scale = float(np.linalg.norm(hi - lo))
    degenerate = ~(areas > 1e-12 * scale * scale) | (faces[:, 0] == faces[:, 1]) | \
        (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    if degenerate.any():
        drop(~degenerate, f"dropped {int(degenerate.sum())} degenerate (zero-area) faces")
        topo = edge_topology(faces)

    n_bad = int((topo.edge_face_count > 2).sum())
    if n_bad:
        keep = _manifold_faces(topo, normals)
        drop(keep, f"{n_bad} non-manifold edges (shared by more than two faces): dropped "
                   f"{int((~keep).sum())} faces to leave two on each")
        topo = edge_topology(faces)

    faces, piece, solid, normals = _orient(vertices, faces, closed, topo, normals, areas)
    piece_area = np.bincount(piece, weights=areas)
    tiny = piece_area < TINY_PIECE * piece_area.sum()
    if tiny.all():  # a triangle soup (faces that share no edge), not debris around a part
        log.warning("%s: select: the part is %d separate pieces, none of %.1f %% of the area or more: its faces "
                    "share few edges (a triangle soup? export it with its faces joined)", src, len(tiny),
                    100 * TINY_PIECE)
        tiny[:] = False
    if tiny.any():
        keep = ~tiny[piece]
        log.warning("%s: select: ignored %d small separate pieces (%d faces, %.4g mm² in all)",
                    src, int(tiny.sum()), int((~keep).sum()), piece_area[tiny].sum() * 1e6)
        faces, face_ids, normals, areas = faces[keep], face_ids[keep], normals[keep], areas[keep]
        renumber = np.cumsum(~tiny) - 1
        piece, solid = renumber[piece[keep]], solid[~tiny]
    cad = None if mesh.cad_face is None else mesh.cad_face[face_ids]
    return Part(vertices=vertices, faces=faces, normals=normals, areas=areas, face_ids=face_ids,
                piece=piece, solid=solid, source=src, cad_face=cad)


def _manifold_faces(topo: EdgeTopology, normals: np.ndarray) -> np.ndarray:
    """(F,) mask of the faces to keep so that no edge has more than two faces: first a face
    on several over-full edges goes (one face mends them all), then on each edge left the two
    faces closest to coplanar (the surface going on through the edge; a fin or a flap stands
    off it) stay, the others go."""
    keep = np.ones(len(topo.face_edges), dtype=bool)
    count = topo.edge_face_count.copy()
    cand = np.flatnonzero((count > 2)[topo.face_edges].sum(axis=1) >= 2)
    while len(cand):
        score = (count[topo.face_edges[cand]] > 2).sum(axis=1) * keep[cand]
        worst = int(np.argmax(score))
        if score[worst] < 2:
            break
        keep[cand[worst]] = False
        count[topo.face_edges[cand[worst]]] -= 1
    bad = np.flatnonzero(count > 2)
    edge_of = topo.face_edges.reshape(-1)
    on = np.isin(edge_of, bad)
    edges, faces = edge_of[on], np.repeat(np.arange(len(topo.face_edges)), 3)[on]
    order = np.argsort(edges, kind="stable")
    edges, faces = edges[order], faces[order]
    for group in np.split(faces, np.flatnonzero(np.diff(edges)) + 1):
        group = group[keep[group]]
        if len(group) <= 2:
            continue
        n = normals[group]
        with np.errstate(invalid="ignore"):
            match = np.nan_to_num(np.abs(n @ n.T), nan=-1.0)
        np.fill_diagonal(match, -1.0)
        i, j = np.unravel_index(int(np.argmax(match)), match.shape)
        drop = np.ones(len(group), dtype=bool)
        drop[[i, j]] = False
        keep[group[drop]] = False
    return keep


def surface_of(part: Part, faces: np.ndarray) -> Surface:
    """The :class:`Surface` of the part's faces ``faces`` (indices into ``part.faces``), with
    its own vertices; raises InputError when it has no boundary."""
    sub = part.faces[faces]
    used, inverse = np.unique(sub, return_inverse=True)
    local = inverse.reshape(-1, 3).astype(np.int64)
    loops = boundary_loop_count(edge_topology(local))
    if loops == 0:
        raise InputError("the selected surface is closed (it has no boundary); narrow the "
                         "selection with --view and --max-angle", file=part.source, stage="select")
    return Surface(vertices=np.ascontiguousarray(part.vertices[used]), faces=local,
                   normals=np.ascontiguousarray(part.normals[faces]),
                   areas=np.ascontiguousarray(part.areas[faces]),
                   boundary_loops=loops, source=part.source, face_ids=part.face_ids[faces])


def is_sheet(part: Part, share: float = 0.95) -> bool:
    """True for one open piece that can be seen from one side: at least ``share`` of its
    area faces (within 90° of) its area-weighted mean normal, as a height field does.
    Closed solids, several pieces and sheets that wrap round (a tube, a scan of a whole
    object) are not."""
    if len(part.solid) != 1 or part.solid[0]:
        return False
    mean = part.areas @ part.normals
    if not np.linalg.norm(mean) > 0:
        return False
    facing = part.normals @ mean > 0
    return float(part.areas[facing].sum()) >= share * float(part.areas.sum())


def select_surface(mesh: Mesh | Part, view: tuple[float, float, float] | np.ndarray | None = None,
                   max_angle: float = math.radians(60.0)) -> Surface:
    """Select one surface to scan and check that it can be flattened.

    Parameters
    ----------
    mesh: the part, metres (read, or already prepared by :func:`prepare`).
    view: direction from the part towards the scanner (any length). When given, only the
        faces whose outward normal is within ``max_angle`` of it are kept; needed for closed
        parts. When omitted the whole mesh is used (it must have a boundary).
    max_angle: radians.

    The mesh is repaired and oriented (:func:`prepare`); the largest connected component (by
    area) of what is selected is returned, with normals pointing to the scanner side.

    Raises
    ------
    InputError: a closed surface without ``view``, an empty selection, a selection without
    boundary.
    """
    part = mesh if isinstance(mesh, Part) else prepare(mesh)
    src = part.source
    faces, normals, areas, piece = part.faces.copy(), part.normals.copy(), part.areas, part.piece
    keep = np.ones(len(faces), dtype=bool)
    if view is not None:
        v = np.asarray(view, dtype=np.float64).reshape(-1)
        if v.shape != (3,) or not np.isfinite(v).all() or np.linalg.norm(v) == 0:
            raise InputError(f"--view must be three numbers, not all zero: {view!r}",
                             file=src, stage="select")
        v = v / np.linalg.norm(v)
        for c in np.flatnonzero(~part.solid):  # an open sheet wound away from the view: turn it over
            sel = piece == c
            if float(areas[sel] @ normals[sel] @ v) < 0:
                faces[sel] = faces[sel][:, ::-1]
                normals[sel] = -normals[sel]
        keep = normals @ v >= math.cos(max_angle) - 1e-12
        if not keep.any():
            raise InputError(
                f"no face has its normal within {math.degrees(max_angle):g}° of the view "
                f"direction {_fmt_vec(v)}; check --view or raise --max-angle",
                file=src, stage="select")
    elif part.solid.all():
        raise InputError(
            "the mesh is a closed surface, which cannot be flattened as one patch; choose the "
            "face to scan with --view X,Y,Z (direction towards the scanner) and --max-angle DEG",
            file=src, stage="select")
    part = dataclasses.replace(part, faces=faces, normals=normals)
    chosen = np.flatnonzero(keep)
    labels = face_components(faces[chosen])
    n_comp = int(labels.max()) + 1
    if n_comp > 1:
        comp_area = np.bincount(labels, weights=areas[chosen])
        best = int(np.argmax(comp_area))
        log.warning("%s: select: the surface has %d separate pieces; scanning the largest "
                    "(%.1f %% of the area)", src, n_comp, 100 * comp_area[best] / comp_area.sum())
        chosen = chosen[labels == best]
    return surface_of(part, chosen)


def _fmt_vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
