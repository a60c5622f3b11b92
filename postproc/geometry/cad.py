"""CAD stage: STEP and IGES parts read through gmsh's OpenCASCADE kernel and tessellated.

read: the file is checked first (a STEP file starts with ``ISO-10303-21;`` and ends with
``END-ISO-10303-21;``; an IGES file is made of 80-column records from its Start to its
Terminate section), then read by OpenCASCADE, which brings every length to millimetres from
the unit the file declares (SI, inch, ...). The solids, and the surfaces that belong to no
solid, are kept; PMI (dimensions, tolerances, datums and their annotations), free curves and
points, and solids without faces are counted and left out with a warning.

tessellate: every CAD face is meshed by gmsh's Frontal-Delaunay mesher to a chordal
tolerance t (``--tessellation``): at each point the mesher sizes, gmsh finds the largest
principal curvature κ there (of the face; of an edge, its own and its faces'), and the
triangles get edges h = min(h_max, 0.7·√(8 t / κ)) (a chord h of a circle of radius 1/κ
lies h²κ/8 inside the arc; gmsh makes edges up to about 1.4 times the size asked), never
less than t. h_max is the part's diagonal over 50, within 1 mm to 20 mm. Before that, a
first mesh at h_max gives the curvature at its nodes, from which the number of triangles is
estimated: a tolerance that would make more than ``MAX_TRIANGLES`` is refused. The mesh is
conforming (faces share the nodes of their common edges), so a solid comes out closed; a
file of loose faces (IGES) is sewn first, edges within 1 µm joined. Every triangle keeps the tag of its CAD face
(:attr:`postproc.model.Mesh.cad_face`). gmsh runs in a forked child process: OpenCASCADE
can crash on a broken file, and its crash becomes one error.

gmsh's and OpenCASCADE's console output is caught (it would otherwise reach stdout) and
passed to the log at debug level (``-vv``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import os
import re
import signal
import sys
import tempfile
import time
from collections.abc import Iterator

import numpy as np

from .. import signals
from ..errors import InputError
from ..fileio import check_readable
from ..model import CadInfo, Mesh
from .units import SIZE_RANGE

# gmsh is imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

FORMATS = {".step": "STEP", ".stp": "STEP", ".iges": "IGES", ".igs": "IGES"}
#: the default chordal tolerance of the tessellation, m
TESSELLATION = 0.1e-3
#: the tolerances accepted, m
TESSELLATION_RANGE = (0.001e-3, 5e-3)
#: h_max = diagonal / MAX_EDGE_DIVISIONS, within MAX_EDGE_RANGE (m)
MAX_EDGE_DIVISIONS = 50
MAX_EDGE_RANGE = (1e-3, 20e-3)
#: gmsh's triangles come out with edges up to about 1.4 times the size asked: the size asked
#: is this share of the chord that meets the tolerance
EDGE_SAFETY = 0.7
#: loose faces whose edges are this close are sewn together, m
SEW_TOLERANCE = 1e-6
#: gmsh's curvature sizing, N elements a full turn: its size 2π/(N κ) tells the callback κ
CURVATURE_N = 20
#: a tessellation estimated to need more triangles than this is refused before it is made
MAX_TRIANGLES = 3_000_000

_SEMANTIC_PMI = {"DIMENSIONAL_SIZE", "DIMENSIONAL_LOCATION", "ANGULAR_SIZE", "ANGULAR_LOCATION",
                 "DIMENSIONAL_SIZE_WITH_PATH", "DIMENSIONAL_LOCATION_WITH_PATH",
                 "DIRECTED_DIMENSIONAL_LOCATION", "DATUM", "DATUM_FEATURE", "DATUM_TARGET",
                 "DATUM_SYSTEM", "GEOMETRIC_TOLERANCE"}
_PRESENTED_PMI = {"ANNOTATION_CURVE_OCCURRENCE", "ANNOTATION_OCCURRENCE", "ANNOTATION_PLACEHOLDER_OCCURRENCE",
                  "TESSELLATED_ANNOTATION_OCCURRENCE", "ANNOTATION_FILL_AREA_OCCURRENCE",
                  "ANNOTATION_TEXT_OCCURRENCE", "ANNOTATION_SYMBOL_OCCURRENCE", "DRAUGHTING_CALLOUT"}
#: IGES drafting entities (dimensions, notes, leaders, labels, symbols)
_IGES_ANNOTATION = {202, 204, 206, 208, 210, 212, 213, 214, 216, 218, 220, 222, 228, 230}


def is_cad(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a STEP or IGES file (by its suffix)."""
    return os.path.splitext(os.fspath(path))[1].lower() in FORMATS


def load_cad(path: str | os.PathLike, tessellation: float | None = None,
             timings: dict[str, float] | None = None) -> Mesh:
    """Read a STEP or IGES file and tessellate it (module docstring).

    tessellation: the chordal tolerance, m (default ``TESSELLATION``). timings: the seconds of
    the "read" and "tessellate" stages are added to it.

    Returns the :class:`~postproc.model.Mesh` in metres, with ``cad_face`` and ``cad`` set.
    Raises InputError (stage "read" or "tessellate"): a missing, empty, cut short or unreadable
    file, no solid or surface in it, a tolerance out of range, a part of absurd size.
    """
    name = os.fspath(path)
    fmt = FORMATS.get(os.path.splitext(name)[1].lower())
    tol = TESSELLATION if tessellation is None else float(tessellation)
    lo, hi = TESSELLATION_RANGE
    if not (math.isfinite(tol) and lo <= tol <= hi):
        raise InputError(f"--tessellation must be {lo * 1e3:g} to {hi * 1e3:g} mm, not {tol * 1e3:g} mm",
                         stage="settings")
    if fmt is None:
        raise InputError(f"not a STEP or IGES file name (they end in {', '.join(FORMATS)})",
                         file=name, stage="read")
    _check_file(name, fmt)
    timings = {} if timings is None else timings
    ignored, mesh_parts, (read_s, tessellate_s), notes = _in_child(_read_and_tessellate, name, fmt, tol)
    for level, message in notes:
        log.log(level, "%s", message)
    timings["read"] = timings.get("read", 0.0) + read_s
    timings["tessellate"] = timings.get("tessellate", 0.0) + tessellate_s
    vertices, faces, cad_face, solids, sheets, n_faces, h_max, failed = mesh_parts
    if failed:
        ignored.append(("faces that could not be tessellated", failed))
    ignored = [(what, n) for what, n in ignored if n]
    if ignored:
        log.warning("%s: read: left out %s", name, ", ".join(f"{n} {what}" for what, n in ignored))
    info = CadInfo(format=fmt, solids=tuple(solids), sheets=sheets, faces=n_faces, tessellation=tol,
                   max_edge=h_max, ignored=tuple(ignored), read_s=read_s, tessellate_s=tessellate_s)
    log.info("%s: tessellate: %d CAD faces, %d triangles at %g mm chordal tolerance (edges at most %.3g mm) "
             "in %.2f s; read in %.2f s", name, n_faces, len(faces), tol * 1e3, h_max * 1e3,
             info.tessellate_s, info.read_s)
    return Mesh(vertices=vertices, faces=faces, source=name, cad_face=cad_face, cad=info)


#: the stage the child process is in (shared with the parent), where there is a child
_stage = None
#: what the reader has to say, (level, message): logged by the parent (a child's log would go
#: round the parent's handlers)
_notes: list[tuple[int, str]] = []


def _read_and_tessellate(name: str, fmt: str, tol: float):
    """(what was left out, the tessellation (:func:`_tessellate`), (read s, tessellate s), the
    reader's notes to log)."""
    _notes.clear()
    with _gmsh(name) as gmsh:
        t0 = time.perf_counter()
        ignored = _read(gmsh, name, fmt)
        t1 = time.perf_counter()
        if _stage is not None:
            _stage.value = 1
        parts = _tessellate(gmsh, name, tol)
        seconds = (t1 - t0, time.perf_counter() - t1)
    return ignored, parts, seconds, list(_notes)


#: the longest a CAD file's read and tessellation may take, s: a read that hangs (it happens
#: in OpenCASCADE on some broken files) is stopped then
CAD_TIME_LIMIT = 900.0


def _in_child(work, name: str, *args):
    """``work(name, *args)`` in a forked child process where fork is available: OpenCASCADE
    can crash on a broken file (a segmentation fault), and the child's crash becomes an
    InputError here. The child's exceptions (InputError, an interrupt) are raised again here."""
    if "fork" not in multiprocessing.get_all_start_methods():  # pragma: no cover - Windows
        return work(name, *args)
    ctx = multiprocessing.get_context("fork")
    mine, theirs = ctx.Pipe(duplex=False)
    global _stage
    _stage = ctx.Value("i", 0)  # the child's stage: 0 read, 1 tessellate
    proc = ctx.Process(target=_child, args=(theirs, work, name, args))
    proc.start()
    theirs.close()

    deadline = time.monotonic() + CAD_TIME_LIMIT
    try:
        while not mine.poll(0.1) and proc.is_alive():
            if time.monotonic() > deadline:
                where = "tessellate" if _stage.value else "read"
                raise InputError(f"gmsh (OpenCASCADE) did not finish {'tessellating' if _stage.value else 'reading'} "
                                 f"the file in {CAD_TIME_LIMIT:g} s and was stopped; the file may be broken: check "
                                 "it in a CAD viewer, or export it again", file=name, stage=where)
        try:
            status, value = mine.recv()
        except EOFError:  # the child died without an answer
            proc.join()
            code = proc.exitcode
            how = f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 else f"exit status {code}"
            where = "tessellate" if _stage.value else "read"
            raise InputError(f"gmsh (OpenCASCADE) crashed {'tessellating' if _stage.value else 'reading'} the file "
                             f"({how}); the file may be broken: check it in a CAD viewer, or export it again",
                             file=name, stage=where) from None
    finally:
        mine.close()
        if proc.is_alive():
            proc.kill()
        proc.join()
    if status == "raise":
        raise value
    return value


def _child(conn, work, name: str, args: tuple) -> None:  # pragma: no cover - runs in the child
    try:
        try:
            conn.send(("ok", work(name, *args)))
        except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
            conn.send(("raise", exc))
    finally:
        conn.close()
        os._exit(0)


def _check_file(name: str, fmt: str) -> None:
    """Refuse, before OpenCASCADE sees it, a file that is not what its name says or is cut short."""
    check_readable(name, what=f"{fmt} file")
    size = os.path.getsize(name)
    if size == 0:
        raise InputError("the file is empty", file=name, stage="read")
    with open(name, "rb") as fh:
        head = fh.read(4096)
        fh.seek(max(0, size - 4096))
        tail = fh.read()
    if head[:2] == b"\x1f\x8b" or head[:4] == b"PK\x03\x04":
        kind = "gzip" if head[:2] == b"\x1f\x8b" else "zip"
        raise InputError(f"the file is compressed ({kind}); unpack the {fmt} file first", file=name, stage="read")
    if fmt == "STEP":
        if not head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"ISO-10303-21;"):
            raise InputError("not a STEP file: it does not start with ISO-10303-21;", file=name, stage="read")
        if not tail.rstrip().endswith(b"END-ISO-10303-21;"):
            raise InputError("the STEP file is cut short: it does not end with END-ISO-10303-21; "
                             "(an interrupted download or copy?)", file=name, stage="read")
        with open(name, "rb") as fh:
            data = fh.read()
        if _has_tessellated(data) and not re.search(rb"\b(ADVANCED_FACE|FACE_SURFACE)\s*\(", data):
            raise InputError(_TESSELLATED, file=name, stage="read")  # OpenCASCADE would crash on it
        return
    lined = re.search(rb"[\r\n]", head) is not None  # records on lines, or 80 bytes each without breaks
    first = re.split(rb"\r\n|\r|\n", head, maxsplit=1)[0] if lined else head[:80]
    if len(first) < 73 or first[72:73] != b"S":
        raise InputError("not an IGES file: its first record is not an 80-column Start (S) record",
                         file=name, stage="read")
    end = tail.rstrip(b" \t\r\n\x1a\x00")
    last = re.split(rb"\r\n|\r|\n", end)[-1] if lined else end[-80:]
    if len(last) < 73 or last[72:73] != b"T":
        raise InputError("the IGES file is cut short: it does not end with its Terminate (T) record "
                         "(an interrupted download or copy?)", file=name, stage="read")


@contextlib.contextmanager
def _gmsh(name: str) -> Iterator[object]:
    """gmsh, initialised afresh and quietly for one file (a session already running is
    finalised first: its options must not change the tessellation; in the forked child this
    is the child's copy): its console output caught, one thread (the same tessellation every
    time), Ctrl-C left to scanpost. Its log goes to scanpost's at debug level, its errors (a
    face it could not mesh) in one warning."""
    with _caught_output(name):
        try:
            import gmsh
        except (ImportError, OSError) as exc:  # the wheel's shared library did not load
            raise InputError(f"reading STEP and IGES needs gmsh, which could not be loaded ({exc})",
                             file=name, stage="read") from exc
        if gmsh.isInitialized():
            gmsh.finalize()
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        try:
            gmsh.model.add("scanpost")
            for option, value in (("General.Terminal", 0), ("General.Verbosity", 2), ("General.NumThreads", 1),
                                  ("Mesh.MaxNumThreads2D", 1)):
                gmsh.option.setNumber(option, value)
            gmsh.logger.start()
            yield gmsh
        finally:
            with contextlib.suppress(Exception):
                lines = gmsh.logger.get()
                errors = [line for line in lines if line.startswith("Error")]
                _notes.extend((logging.DEBUG, f"{name}: gmsh: {line}") for line in lines)
                if errors:
                    _notes.append((logging.WARNING, f"{name}: tessellate: gmsh reported {len(errors)} error(s), "
                                                    f"the first: {' '.join(errors[0].split())}"))
            gmsh.finalize()


@contextlib.contextmanager
def _caught_output(name: str) -> Iterator[None]:
    """Point file descriptors 1 and 2 at a temporary file while OpenCASCADE works (it writes
    to them directly); what it wrote goes to the debug log."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved: list[tuple[int, int]] = []
    with tempfile.TemporaryFile() as sink:
        for fd in (1, 2):
            with contextlib.suppress(OSError):
                saved.append((fd, os.dup(fd)))
                os.dup2(sink.fileno(), fd)
        try:
            yield
        finally:
            for fd, copy in saved:
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            text = re.sub(r"\x1b\[[0-9;]*m", "", text)
            for line in text.splitlines():
                if line.strip(" *\t"):
                    _notes.append((logging.DEBUG, f"{name}: gmsh: {line.strip()}"))


def _gmsh_error(gmsh, exc: Exception) -> str:
    """gmsh's last error in one line."""
    text = str(exc) or ""
    with contextlib.suppress(Exception):
        text = text or gmsh.logger.getLastError()
    return " ".join(text.split()) or "no reason given"


def _read(gmsh, name: str, fmt: str) -> list[tuple[str, int]]:
    """Import the file into gmsh's model; returns what was left out, [(what, count)]."""
    ignored = _pmi_count(name, fmt)
    try:
        gmsh.model.occ.importShapes(name, highestDimOnly=False)
        gmsh.model.occ.synchronize()
        if not gmsh.model.getEntities(3) and len(gmsh.model.getEntities(2)) > 1:
            gmsh.model.remove()  # loose faces (IGES, surface models): sew them into shells
            gmsh.model.add("scanpost")
            gmsh.option.setNumber("Geometry.OCCSewFaces", 1)
            gmsh.option.setNumber("Geometry.Tolerance", SEW_TOLERANCE * 1e3)
            gmsh.model.occ.importShapes(name, highestDimOnly=False)
            gmsh.model.occ.synchronize()
    except Exception as exc:  # gmsh raises a bare Exception with OpenCASCADE's message
        raise InputError(f"not a readable {fmt} file (OpenCASCADE: {_gmsh_error(gmsh, exc)})",
                         file=name, stage="read") from exc
    surfaces = [t for _, t in gmsh.model.getEntities(2)]
    if not surfaces:
        counts = f"{len(gmsh.model.getEntities(1))} curves and {len(gmsh.model.getEntities(0))} points"
        raise InputError(f"it holds no solid or surface, only {counts}", file=name, stage="read")
    bounding = set()
    for s in surfaces:
        bounding.update(int(c) for c in gmsh.model.getAdjacencies(2, s)[1])
    free_curves = [c for _, c in gmsh.model.getEntities(1) if c not in bounding]
    on_curves = set()
    for _, c in gmsh.model.getEntities(1):
        on_curves.update(int(p) for p in gmsh.model.getAdjacencies(1, c)[1])
    free_points = [p for _, p in gmsh.model.getEntities(0) if p not in on_curves]
    empty = [v for _, v in gmsh.model.getEntities(3) if len(gmsh.model.getAdjacencies(3, v)[1]) == 0]
    return ignored + [("free (annotation) curves", len(free_curves)), ("free points", len(free_points)),
                      ("solids without faces", len(empty))]


def _pmi_count(name: str, fmt: str) -> list[tuple[str, int]]:
    """PMI in the file, which the geometry reader passes over: [(what, count)]."""
    with open(name, "rb") as fh:
        data = fh.read()
    if fmt == "IGES":
        n = 0
        for line in data.splitlines():
            if len(line) >= 73 and line[72:73] == b"D" and line[73:80].strip().isdigit() \
                    and int(line[73:80]) % 2 == 1 and line[:8].strip().isdigit():
                n += int(line[:8]) in _IGES_ANNOTATION
        return [("drafting annotations (dimensions, notes, leaders)", n)]
    semantic = presented = 0
    for m in re.finditer(rb"#\d+\s*=\s*([^;]*);", data):
        types = {t.decode() for t in re.findall(rb"([A-Z][A-Z0-9_]*)\s*\(", m.group(1))}
        if types & _PRESENTED_PMI:
            presented += 1
        elif types & _SEMANTIC_PMI or any(t.endswith("_TOLERANCE") and t != "TOLERANCE_VALUE" for t in types):
            semantic += 1
    return [("PMI items (dimensions, tolerances, datums)", semantic),
            ("PMI annotations", presented)]


_TESSELLATED = ("its shapes are only triangulated (AP242 tessellated geometry), which this reader does not take: "
                "export the part as a B-rep STEP, or as STL")


def _has_tessellated(data: bytes) -> bool:
    return any(k in data for k in (b"TRIANGULATED_FACE", b"TESSELLATED_SHELL", b"TESSELLATED_SOLID"))


def _solid_name(label: str, index: int) -> str:
    """A solid's name from its STEP label path ('Shapes/Bracket/=>[0:1:1:2]/SOLID' → 'Bracket')."""
    parts = [p.strip() for p in label.split("/")[1:] if p.strip()]
    parts = [p for p in parts if not p.startswith("=>[") and p.upper() != "SOLID"]
    return parts[-1] if parts else f"solid {index}"


def _tessellate(gmsh, name: str, tol: float):
    """Mesh every surface (module docstring). Returns (vertices m, faces, cad_face, solid names,
    sheets, CAD faces, h_max m, faces that could not be meshed)."""
    surfaces = sorted(t for _, t in gmsh.model.getEntities(2))
    boxes = np.array([gmsh.model.getBoundingBox(2, s) for s in surfaces]) * 1e-3
    diag = float(np.linalg.norm(boxes[:, 3:].max(axis=0) - boxes[:, :3].min(axis=0)))

    if not SIZE_RANGE[0] <= diag <= SIZE_RANGE[1]:
        raise InputError(f"the part measures {diag * 1e3:.4g} mm across (in the file's own units), outside "
                         f"the {SIZE_RANGE[0] * 1e3:g} mm to {SIZE_RANGE[1]:g} m that scanpost accepts",
                         file=name, stage="read")
    h_max = float(np.clip(diag / MAX_EDGE_DIVISIONS, *MAX_EDGE_RANGE))
    t_mm, hmax_mm = tol * 1e3, h_max * 1e3

    def size(kappa: float) -> float:
        if not kappa > 0:
            return hmax_mm
        return float(np.clip(EDGE_SAFETY * math.sqrt(8 * t_mm / kappa), t_mm, hmax_mm))

    areas = {s: gmsh.model.occ.getMass(2, s) for s in surfaces}
    coarse = sum(areas.values()) / (0.433 * hmax_mm ** 2)
    if coarse > MAX_TRIANGLES:
        raise InputError(f"the part's {sum(areas.values()) * 1e-6:.4g} m² of faces would make about {coarse / 1e6:.1f} "
                         f"million triangles even {hmax_mm:g} mm wide (at most {MAX_TRIANGLES / 1e6:g} million)",
                         file=name, stage="tessellate")
    for option, value in (("Mesh.MeshSizeMax", hmax_mm), ("Mesh.MeshSizeMin", 0.0),
                          ("Mesh.MeshSizeFromPoints", 0), ("Mesh.MeshSizeFromCurvature", 0),
                          ("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.Algorithm", 6)):
        gmsh.option.setNumber(option, value)
    try:
        gmsh.model.mesh.generate(2)  # a first mesh at h_max: the curvature at its nodes estimates the count
        estimate = 0.0
        for s in surfaces:
            _, _, uv = gmsh.model.mesh.getNodes(2, s, includeBoundary=False, returnParametricCoord=True)
            if len(uv):
                k1, k2, _, _ = gmsh.model.getPrincipalCurvatures(s, uv)
                kappa = np.nan_to_num(np.maximum(np.abs(k1), np.abs(k2)), nan=0.0, posinf=0.0)
                h = np.array([size(float(k)) for k in kappa])
                estimate += areas[s] * float(np.mean(1.0 / (0.433 * h ** 2)))
            else:
                estimate += areas[s] / (0.433 * hmax_mm ** 2)
        if estimate > MAX_TRIANGLES:
            raise InputError(f"--tessellation {t_mm:g} mm would make about {estimate / 1e6:.1f} million "
                             f"triangles (at most {MAX_TRIANGLES / 1e6:g} million): give a coarser tolerance",
                             file=name, stage="tessellate")
        # gmsh sizes each point from its own curvature, 2π/(N κ); the callback turns that into
        # the chord that meets the tolerance. No other size may come in under it: the largest
        # size is applied here
        for option, value in (("Mesh.MeshSizeMax", 1e22), ("Mesh.MeshSizeFromCurvature", CURVATURE_N),
                              ("Mesh.MeshSizeFromCurvatureIsotropic", 1)):
            gmsh.option.setNumber(option, value)
        per_turn = CURVATURE_N / (2 * math.pi)

        def callback(dim: int, tag: int, x: float, y: float, z: float, lc: float) -> float:
            try:  # called from C++: an exception here would be lost and the size become 0
                if not lc < 1e20:
                    return hmax_mm
                return min(hmax_mm, max(t_mm, EDGE_SAFETY * math.sqrt(8.0 * t_mm * lc * per_turn)))
            except BaseException:  # noqa: BLE001 - a signal's exception: signals.checkpoint raises it after
                return hmax_mm

        gmsh.model.mesh.clear()
        gmsh.model.mesh.setSizeCallback(callback)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.removeSizeCallback()
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"gmsh could not tessellate the part ({_gmsh_error(gmsh, exc)})",
                         file=name, stage="tessellate") from exc
    signals.checkpoint()
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = np.asarray(tags, dtype=np.int64)
    order = np.argsort(tags)
    tags, coords = tags[order], np.asarray(coords, dtype=np.float64).reshape(-1, 3)[order]
    tris, owner, failed = [], [], 0
    for s in surfaces:
        types, _, nodes = gmsh.model.mesh.getElements(2, s)
        t = [np.asarray(n, dtype=np.int64).reshape(-1, 3) for ty, n in zip(types, nodes) if ty == 2]
        t = np.concatenate(t) if t else np.zeros((0, 3), dtype=np.int64)
        failed += len(t) == 0
        tris.append(t)
        owner.append(np.full(len(t), s, dtype=np.int64))
    faces = np.searchsorted(tags, np.concatenate(tris))
    if len(faces) == 0:
        raise InputError("gmsh made no triangle of any face of the part", file=name, stage="tessellate")
    used, faces = np.unique(faces, return_inverse=True)
    vertices = coords[used] * 1e-3
    if not np.isfinite(vertices).all():
        raise InputError("the tessellation has NaN or infinite coordinates", file=name, stage="tessellate")
    volumes = sorted(t for _, t in gmsh.model.getEntities(3))
    solids = [_solid_name(gmsh.model.getEntityName(3, v), i + 1) for i, v in enumerate(volumes)]
    in_solid = set()
    for v in volumes:
        in_solid.update(int(s) for s in gmsh.model.getAdjacencies(3, v)[1])
    sheets = sum(1 for s in surfaces if s not in in_solid)
    return (vertices, faces.reshape(-1, 3).astype(np.int64), np.concatenate(owner), solids, sheets,
            len(surfaces), h_max, failed)
