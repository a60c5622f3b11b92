"""Data passed between the pipeline stages: frozen dataclasses of numpy arrays.

Units are SI everywhere inside scanpost: metres, radians, seconds. Shapes are given as
(N, 3) etc.; V is the number of vertices, F of faces, N of driven points.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np


def _frozen(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.flags.writeable = False


@dataclasses.dataclass(frozen=True)
class Mesh:
    """A triangle mesh as read from a file, in metres.

    vertices: (V, 3) float64, m. faces: (F, 3) int64 indices into ``vertices``.
    source: the file it came from (for messages). cad_face: (F,) int64, the CAD face (B-rep
    face tag) each triangle tessellates, for a part read from STEP or IGES; None for a mesh
    file. cad: what the CAD reader found (:class:`CadInfo`), None for a mesh file.
    deviation: for the planning copy of a large part (:mod:`postproc.geometry.simplify`), an
    upper bound on the distance from any point of the part as read to this mesh, m; 0 for the
    part itself. faces_read: the part's face count where this is such a copy, else 0.
    """

    vertices: np.ndarray
    faces: np.ndarray
    source: str = "<mesh>"
    cad_face: np.ndarray | None = None
    cad: CadInfo | None = None
    deviation: float = 0.0
    faces_read: int = 0

    def __post_init__(self) -> None:
        _frozen(self.vertices, self.faces, *(() if self.cad_face is None else (self.cad_face,)))


@dataclasses.dataclass(frozen=True)
class CadInfo:
    """A CAD file as read and tessellated (:mod:`postproc.geometry.cad`).

    format: "STEP" or "IGES". solids: the names of the solids read (an assembly's parts);
    empty for a file of surfaces only. sheets: surfaces that belong to no solid. faces: CAD
    faces tessellated. tessellation: the chordal tolerance, m. max_edge: the longest
    triangle edge asked for, m. ignored: what was read and left out, {what: count} (PMI,
    annotation curves, empty shapes, faces that could not be tessellated). read_s,
    tessellate_s: seconds the two stages took.
    """

    format: str
    solids: tuple[str, ...]
    sheets: int
    faces: int
    tessellation: float
    max_edge: float
    ignored: tuple[tuple[str, int], ...] = ()
    read_s: float = 0.0
    tessellate_s: float = 0.0


@dataclasses.dataclass(frozen=True)
class Part:
    """The part mesh repaired and oriented (:func:`postproc.geometry.mesh.prepare`).

    vertices: (V, 3) float64, m (as read). faces: (F, 3) int64, wound so that the normals of
    closed pieces point out (open sheets: the side most of their area had in the file).
    normals: (F, 3) unit face normals. areas: (F,) m². face_ids: (F,) index of each face in
    the mesh as read. piece: (F,) connected piece of each face. solid: (P,) per piece, closed
    or nearly closed. source: the file it came from. cad_face: (F,) the CAD face of each face
    (a part read from STEP or IGES), else None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    face_ids: np.ndarray
    piece: np.ndarray
    solid: np.ndarray
    source: str = "<mesh>"
    cad_face: np.ndarray | None = None

    def __post_init__(self) -> None:
        _frozen(self.vertices, self.faces, self.normals, self.areas, self.face_ids, self.piece, self.solid,
                *(() if self.cad_face is None else (self.cad_face,)))


@dataclasses.dataclass(frozen=True)
class Surface:
    """The disk-like patch to scan: connected, manifold, with at least one boundary loop.

    vertices: (V, 3) float64, m. faces: (F, 3) int64, consistently wound so that
    ``normals`` point to the side the scanner looks from.
    normals: (F, 3) unit face normals (outward, towards the scanner). areas: (F,) m².
    boundary_loops: number of boundary loops (1 = outline only, more = holes).
    source: the file it came from. face_ids: (F,) index of each face in the input mesh.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    boundary_loops: int
    source: str = "<mesh>"
    face_ids: np.ndarray | None = None

    def __post_init__(self) -> None:
        _frozen(self.vertices, self.faces, self.normals, self.areas)
        if self.face_ids is not None:
            _frozen(self.face_ids)

    @property
    def area(self) -> float:
        """Total area, m²."""
        return float(self.areas.sum())

    @functools.cached_property
    def topology(self):
        """Unique edges and their faces (:class:`EdgeTopology`), computed once."""
        return edge_topology(self.faces)

    @property
    def mean_normal(self) -> np.ndarray:
        """(3,) unit area-weighted mean normal: the side the scanner looks from."""
        n = self.areas @ self.normals
        with np.errstate(invalid="ignore", divide="ignore"):
            return n / np.linalg.norm(n)  # NaN when the normals cancel out (a closed piece)


@dataclasses.dataclass(frozen=True)
class EdgeTopology:
    """Unique edges of a triangle mesh.

    edges: (E, 2) int64 vertex ids, smaller first, sorted.
    face_edges: (F, 3) id of the edge from corner i to corner (i + 1) % 3 of each face.
    edge_face_count: (E,) faces using each edge (1 boundary, 2 interior, more non-manifold).
    """

    edges: np.ndarray
    face_edges: np.ndarray
    edge_face_count: np.ndarray


def bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) corners, (D,) each, of the box round ``points`` (N, D). Reduced a column at
    a time: numpy's ``min(axis=0)`` over a narrow array is about 8× slower (0.10 s against
    0.013 s on 3M points)."""
    lo = np.array([points[:, i].min() for i in range(points.shape[1])])
    hi = np.array([points[:, i].max() for i in range(points.shape[1])])
    return lo, hi


def used_vertices(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """(V,) bool mask of the vertices that faces use."""
    used = np.zeros(n_vertices, dtype=bool)
    used[faces.reshape(-1)] = True
    return used


def edge_topology(faces: np.ndarray) -> EdgeTopology:
    """Unique edges of ``faces`` (F, 3) and which faces use them."""
    faces = np.asarray(faces, dtype=np.int64)
    a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)
    n = int(faces.max()) + 1 if faces.size else 1
    keys = np.minimum(a, b) * n + np.maximum(a, b)  # one int64 per edge: fast 1D unique
    uniq, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    edges = np.stack([uniq // n, uniq % n], axis=1)
    return EdgeTopology(edges=edges, face_edges=inverse.reshape(-1, 3),
                        edge_face_count=counts)


def face_pairs(topo: EdgeTopology) -> tuple[np.ndarray, np.ndarray]:
    """(u, v): the faces on either side of each edge two faces share (for a non-manifold edge,
    each face with the next one round it)."""
    edge_of = topo.face_edges.reshape(-1)
    face_of = np.repeat(np.arange(len(topo.face_edges)), 3)
    order = np.argsort(edge_of, kind="stable")
    e_sorted, f_sorted = edge_of[order], face_of[order]
    pair = np.flatnonzero(e_sorted[1:] == e_sorted[:-1])
    return f_sorted[pair], f_sorted[pair + 1]


@dataclasses.dataclass(frozen=True)
class Flattening:
    """The least-squares conformal map of a :class:`Surface` onto the plane.

    uv: (V, 2) float64, m — the 2D position of each vertex (the two pinned vertices are
    placed at their 3D distance apart, so the map is close to unit scale).
    pinned: (2,) int64 vertex ids held fixed.
    face_scale: (F,) k_j = sqrt(A_Tj / a_tj), the 3D/2D scale of each face (paper eq. 14).
    k: mean of ``face_scale`` = I3D / I2D (paper eq. 10).
    e_lscm: mean of |k_j - k| / k (paper eq. 13, 15), a fraction (0.0104 = 1.04 %).
    energy: conformal energy Σ_j A_Tj ‖∇v − R90 ∇u‖² of the map (paper eq. 9), m².
    flipped_faces: number of faces whose orientation the map reverses (0 for a valid map).
    """

    uv: np.ndarray
    pinned: np.ndarray
    face_scale: np.ndarray
    k: float
    e_lscm: float
    energy: float
    flipped_faces: int

    def __post_init__(self) -> None:
        _frozen(self.uv, self.pinned, self.face_scale)


@dataclasses.dataclass(frozen=True)
class Scanner:
    """A laser-line scanner's settings, SI units.

    laser_width: Lopt, the laser-line width at the standoff, m.
    standoff: d*, the scanning distance from the scanner origin C0 to the surface, m.
    distance_min, distance_max: admissible scanning-distance range, m.
    fov_depth: H, depth of the field of view, m.
    overlap: the wanted overlap between adjacent passes, fraction of ``laser_width``.
    frame_rate: laser-line frames per second, Hz.
    noise_threshold: the noise the admissible range was chosen for, m.
    line_pitch: wanted distance between successive laser lines along a pass, m; the scan
    speed is frame_rate × line_pitch.
    body: the housing, boxes ((centre (3,), size (3,)) m) in the scanner frame — origin at C0,
    z along the beam towards the part, x along the laser line. The Zephyr II's is an estimate
    (no public drawing gives its dimensions): 70 × 110 × 90 mm behind C0.
    fan_apex: how far behind C0 the laser fan's apex (the emitter) lies, m: the line is
    ``laser_width · (fan_apex + d) / (fan_apex + standoff)`` wide at the distance d from C0
    along the beam. The Zephyr II's 60 mm is an assumption (no public drawing; the emitter is
    inside the 90 mm deep housing): 38.5 mm wide at the top of the field of view, 112 mm at
    its bottom (H = 115 mm).
    camera_base, camera_angle: the triangulation camera sits ``camera_base`` (m) from the
    laser plane along the scanner's y and looks at the laser plane at ``camera_angle`` (rad,
    its line of sight to the driven point against the beam): in the scanner frame at
    (0, ±camera_base, standoff − camera_base / tan camera_angle). camera_side: "+y", "-y" or
    "both" (two cameras; a point is seen by either). camera_max_angle: the largest angle
    between a surface normal and the line of sight to the camera at which the camera still
    sees the laser there, rad. The Zephyr II's (45 mm, 30°, "+y", 80°) are assumptions.
    noise_distance, noise_sigma: the digitizing noise (standard deviation, m) at distances
    from C0 (m, increasing), at normal incidence; noise_angle, noise_factor: its growth with
    the view angle (rad, increasing; factors ≥ 0), multiplied in; linear between the values,
    constant beyond. The Zephyr II's distance curve is drawn to the facts of the paper (§4.1,
    Fig. 13: 0.015 mm at 35 and 79 mm, least at 60 mm; the figure's values are not in its
    text); its angle factors are assumptions.
    mass: the scanner's mass, kg; cog: (3,) its centre of gravity in the scanner frame, m;
    inertia: (3,) its principal moments of inertia about the centre of gravity along the
    scanner frame's axes, kg·m² (zeros: not given) — the payload the programs set. The Zephyr
    II's are estimates: about 0.5 kg (no datasheet at hand), centred in the housing box.
    """

    name: str = "Kreon Zephyr II"
    laser_width: float = 0.077
    standoff: float = 0.060
    distance_min: float = 0.035
    distance_max: float = 0.079
    fov_depth: float = 0.115
    overlap: float = 0.15
    frame_rate: float = 30.0
    noise_threshold: float = 0.000015
    line_pitch: float = 0.001
    body: tuple = (((0.0, 0.0, -0.045), (0.070, 0.110, 0.090)),)
    fan_apex: float = 0.060
    camera_base: float = 0.045
    camera_angle: float = math.radians(30.0)
    camera_side: str = "+y"
    camera_max_angle: float = math.radians(80.0)
    noise_distance: tuple = (0.0, 0.015, 0.030, 0.045, 0.060, 0.075, 0.090, 0.105, 0.115)
    noise_sigma: tuple = (40e-6, 26e-6, 16.75e-6, 11.5e-6, 9e-6, 13e-6, 20.5e-6, 30e-6, 38e-6)
    noise_angle: tuple = tuple(math.radians(a) for a in (0.0, 30.0, 45.0, 60.0, 75.0, 90.0))
    noise_factor: tuple = (1.0, 1.05, 1.15, 1.35, 1.8, 3.0)
    mass: float = 0.5
    cog: tuple = (0.0, 0.0, -0.045)
    inertia: tuple = (0.0, 0.0, 0.0)

    def line_width(self, depth):
        """The laser line's width at ``depth`` (m, from C0 along the beam; array or float), m."""
        return self.laser_width * (self.fan_apex + depth) / (self.fan_apex + self.standoff)

    def camera_offsets(self) -> tuple[tuple[float, float], ...]:
        """Each camera's (y, z) in the scanner frame, m (x = 0)."""
        z = self.standoff - self.camera_base / math.tan(self.camera_angle)
        sides = {"+y": (1.0,), "-y": (-1.0,), "both": (1.0, -1.0)}[self.camera_side]
        return tuple((s * self.camera_base, z) for s in sides)

    def noise(self, depth, view):
        """Predicted noise (standard deviation, m) at ``depth`` (m from C0) and ``view`` angle
        (rad): the distance curve times the angle factor."""
        return (np.interp(depth, self.noise_distance, self.noise_sigma)
                * np.interp(view, self.noise_angle, self.noise_factor))


@dataclasses.dataclass(frozen=True)
class ScanPath:
    """The planned scan path, one row per driven point, in the part frame (mesh coordinates).

    position: (N, 3) CE, the driven point, m: on the surface, the scanner origin d* behind it
    along the beam — or, where the whole-line orientation moved the scanner nearer or farther
    within its range (:mod:`~postproc.planning.orientation`), that far off the surface along
    the paper's beam.
    laser_dir: (N, 3) VL, unit laser-line direction, perpendicular to ``beam_axis``.
    beam_axis: (N, 3) VC, unit beam axis pointing from the scanner to the part.
    pass_index: (N,) int64, 0-based pass number in travel order.
    segment_index: (N,) int64, 0-based segment number inside its pass, in travel order
    (a pass that crosses a hole or a concave outline has several segments).
    strategy: "isovscan", "zigzag" or "adaptive". pass_interval: I3D, m. laser_width: Lopt, m.
    standoff: d*, m. on_part: (N,) bool, False for the points scanned off the part: across a
    bridged gap, or past a pass's end beyond the outline (the adaptive strategy's overscan);
    None: every point is on the part. patch_index: (N,) int64, 0-based patch of each point
    (whole-part plans); None: one patch.
    """

    position: np.ndarray
    laser_dir: np.ndarray
    beam_axis: np.ndarray
    pass_index: np.ndarray
    segment_index: np.ndarray
    strategy: str
    pass_interval: float
    laser_width: float
    standoff: float
    on_part: np.ndarray | None = None
    patch_index: np.ndarray | None = None

    def __post_init__(self) -> None:
        _frozen(self.position, self.laser_dir, self.beam_axis, self.pass_index,
                self.segment_index, *[a for a in (self.on_part, self.patch_index) if a is not None])

    @property
    def scanner_origin(self) -> np.ndarray:
        """(N, 3) C0 = CE − d*·VC, the scanner origin for each driven point, m."""
        return self.position - self.standoff * self.beam_axis

    @property
    def n_passes(self) -> int:
        return int(self.pass_index.max()) + 1 if len(self.pass_index) else 0

    def runs(self) -> list[np.ndarray]:
        """Index arrays of the continuous runs (one per pass segment), in travel order."""
        return runs_of(self.pass_index, self.segment_index)


@dataclasses.dataclass(frozen=True)
class Patch:
    """One patch of a plan: a piece of the part's surface planned on its own.

    surface: its faces (``face_ids`` index the mesh as read). flattening: its LSCM map, or
    None (the zigzag, or no passes of its own). view: (3,) unit mean beam direction of its
    passes, from the scanner to the part (the reversed mean normal when it has none).
    passes: how many passes it has. note: why it has none ("" when it has). fill: a fill pass
    (:mod:`postproc.planning.fill`) over what the other patches' passes leave undigitized on
    ``surface`` (faces of those patches), not a patch of its own. segment: the index of the
    segmentation's patch it was planned from (its pieces share it), None for a fill pass or
    a plan of one surface.
    """

    surface: Surface
    flattening: Flattening | None
    view: np.ndarray
    passes: int
    note: str = ""
    fill: bool = False
    segment: int | None = None

    def __post_init__(self) -> None:
        _frozen(self.view)


def runs_of(pass_index: np.ndarray, segment_index: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the runs — consecutive rows of one pass and segment — in order."""
    if len(pass_index) == 0:
        return []
    key = pass_index * (int(segment_index.max()) + 1) + segment_index
    return np.split(np.arange(len(key)), np.flatnonzero(np.diff(key)) + 1)


@dataclasses.dataclass(frozen=True)
class JointPath:
    """The scan path in joint space, one row per driven point, in travel order.

    q: (N, 6) joint values, rad (the controller's). pass_index, segment_index: (N,) as in
    :class:`ScanPath`. config: (N,) arm configuration of the closed-form IK (0..7, constant
    within a pass; −1 for the numeric IK). flipped: (N,) bool, the scanner turned 180° about
    its beam axis (constant within a pass). tcp: (N, 4, 4) TCP poses in the robot base frame
    (z = beam axis, x = laser line, origin the driven point), m. part_pose: (4, 4) part frame
    in the robot base frame. tool: (4, 4) flange → TCP. home: (6,) rad. robot_model: name.
    limit_margin: (N,) smallest distance to a joint limit, rad. wrist: (N,) |θ5| of the
    wrist (distance to the wrist singularity), rad. links: per run, how far its via poses back
    off along the beam axis before and after it (:class:`~postproc.robot.links.RunLinks`).
    parked: the runs (from 0) whose crossing from the run before goes through home (a remedy
    of a collision on it).
    """

    q: np.ndarray
    pass_index: np.ndarray
    segment_index: np.ndarray
    config: np.ndarray
    flipped: np.ndarray
    tcp: np.ndarray
    part_pose: np.ndarray
    tool: np.ndarray
    home: np.ndarray
    robot_model: str
    limit_margin: np.ndarray
    wrist: np.ndarray
    links: tuple = ()
    parked: tuple = ()

    def __post_init__(self) -> None:
        _frozen(self.q, self.pass_index, self.segment_index, self.config, self.flipped,
                self.tcp, self.part_pose, self.tool, self.home, self.limit_margin, self.wrist)
