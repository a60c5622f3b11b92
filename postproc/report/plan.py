"""The plan's figures before the robot (:func:`~postproc.pipeline.report.plan_figures`) as
records: the surface, its flattening, the passes, the scanner model, the CAD file read, the
views and the patches."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .numbers import rounded as _r


def _vector(v: np.ndarray) -> list[float | None]:
    return [_r(float(x), 6) for x in v]


@dataclass(frozen=True)
class CadFigures:
    """What the CAD reader found: format ("STEP" or "IGES"), solids (their names), sheets
    (faces in no solid), cad_faces, triangles (of the tessellation), tessellation (the chordal
    tolerance, m), max_edge (m), ignored (entity → count), read_s and tessellate_s (s: the
    only figures of a report that change from one run to the next)."""

    format: str
    solids: tuple[str, ...]
    sheets: int
    cad_faces: int
    triangles: int
    tessellation: float
    max_edge: float
    ignored: dict
    read_s: float
    tessellate_s: float

    def to_dict(self) -> dict:
        return {"format": self.format, "solids": list(self.solids), "sheets": self.sheets,
                "cad_faces": self.cad_faces, "triangles": self.triangles,
                "tessellation_mm": _r(self.tessellation * 1e3), "max_edge_mm": _r(self.max_edge * 1e3, 3),
                "ignored": dict(self.ignored), "read_s": _r(self.read_s, 2), "tessellate_s": _r(self.tessellate_s, 2)}


@dataclass(frozen=True)
class ViewFigures:
    """A view chosen by view planning: direction (3,) part → scanner, gain (the area it added
    when chosen, on the faces it was chosen on, m²), area (of the faces given it, m²)."""

    direction: np.ndarray
    gain: float
    area: float


@dataclass(frozen=True)
class PatchFigures:
    """A patch of the plan: faces, cad_faces (the CAD faces its triangles belong to; None for
    a mesh file), area (m²), view (3,) its mean beam, passes, e_lscm (None: not flattened),
    fill (a fill pass), note (why it has no passes; "" when it has)."""

    faces: int
    cad_faces: tuple[int, ...] | None
    area: float
    view: np.ndarray
    passes: int
    e_lscm: float | None
    fill: bool
    note: str

    def to_dict(self, number: int) -> dict:
        return {"patch": number, "faces": self.faces,
                **({"cad_faces": list(self.cad_faces)} if self.cad_faces is not None else {}),
                "area_mm2": _r(self.area * 1e6, 3), "view": _vector(self.view), "passes": self.passes,
                "e_lscm": _r(self.e_lscm, 9), **({"fill": True} if self.fill else {}),
                **({"note": self.note} if self.note else {})}


@dataclass(frozen=True)
class PlanFigures:
    """The plan's figures (SI, unrounded; angles rad).

    version: scanpost's; part: the file's name; strategy, orientation, scanner: as planned.
    surface: its faces, area (m²), boundary loops, mean normal (3,). The flattening (None
    without one): e_lscm, k, lscm_energy (m²), flipped_faces. laser_width, overlap,
    pass_interval, pass_interval_2d (ISOvScan's I2D; None otherwise), standoff: the scanner's
    and the passes' (m); standoff_range: (least, largest) distance from the scanner origin to
    the part at the driven points, m (None: no such point). The scanner model: fan_apex,
    distance_min, distance_max (m), cameras ((y, z) m each, from the scanner origin),
    camera_max_angle, noise_threshold (m). bridge: the longest gap scanned across, m. passes,
    segments, points, path_length and link_length (m), pass_spacing_mean (m) and its cv;
    isovscan_spacing: (mean m, cv) of plain ISOvScan beside an adaptive plan (None each where
    not one flattened patch; None: not adaptive). up (3,) and tilt_cap (None: none);
    unreachable_passes; cad; planning_copy: (faces, faces read, deviation m) or None; rest:
    (why, the poses scored) or None; views (None without view planning); patches.
    """

    version: str
    part: str
    strategy: str
    orientation: str
    scanner: str
    surface_faces: int
    surface_area: float
    boundary_loops: int
    mean_normal: np.ndarray
    e_lscm: float | None
    k: float | None
    lscm_energy: float | None
    flipped_faces: int | None
    laser_width: float
    overlap: float
    pass_interval: float
    pass_interval_2d: float | None
    standoff: float
    standoff_range: tuple[float, float] | None
    fan_apex: float
    distance_min: float
    distance_max: float
    cameras: tuple[tuple[float, float], ...]
    camera_max_angle: float
    noise_threshold: float
    bridge: float
    passes: int
    segments: int
    points: int
    path_length: float
    link_length: float
    pass_spacing_mean: float
    pass_spacing_cv: float
    isovscan_spacing: tuple[float | None, float | None] | None
    up: np.ndarray | None
    tilt_cap: float | None
    unreachable_passes: int
    cad: CadFigures | None
    planning_copy: tuple[int, int, float] | None
    rest: tuple[str, tuple] | None
    views: tuple[ViewFigures, ...] | None
    patches: tuple[PatchFigures, ...]

    def to_dict(self) -> dict:
        """The figures as the JSON report gives them: lengths in mm, areas in mm², angles in
        degrees, rounded."""
        flat = self.e_lscm is not None
        spacing = {} if self.isovscan_spacing is None else {
            "isovscan_pass_spacing_mean_mm": None if self.isovscan_spacing[0] is None
            else _r(self.isovscan_spacing[0] * 1e3, 4),
            "isovscan_pass_spacing_cv": _r(self.isovscan_spacing[1], 6)}
        return {
            "scanpost_version": self.version,
            "part": self.part,
            "strategy": self.strategy,
            "orientation": self.orientation,
            "scanner": self.scanner,
            "surface_faces": self.surface_faces,
            "surface_area_mm2": _r(self.surface_area * 1e6, 3),
            "boundary_loops": self.boundary_loops,
            "mean_normal": _vector(self.mean_normal),
            "e_lscm": _r(self.e_lscm, 9) if flat else None,
            "k": _r(self.k, 9) if flat else None,
            "lscm_energy_mm2": _r(self.lscm_energy * 1e6, 9) if flat else None,
            "flipped_faces": self.flipped_faces if flat else None,
            "laser_width_mm": _r(self.laser_width * 1e3),
            "overlap": _r(self.overlap),
            "pass_interval_mm": _r(self.pass_interval * 1e3),
            "pass_interval_2d_mm": None if self.pass_interval_2d is None else _r(self.pass_interval_2d * 1e3),
            "standoff_mm": _r(self.standoff * 1e3),
            "standoff_range_mm": None if self.standoff_range is None
            else [_r(self.standoff_range[0] * 1e3, 3), _r(self.standoff_range[1] * 1e3, 3)],
            "scanner_model": {
                "fan_apex_mm": _r(self.fan_apex * 1e3),
                "distance_range_mm": [_r(self.distance_min * 1e3), _r(self.distance_max * 1e3)],
                "cameras_mm": [[0.0, _r(y * 1e3), _r(z * 1e3)] for y, z in self.cameras],
                "camera_max_angle_deg": _r(math.degrees(self.camera_max_angle)),
                "noise_threshold_mm": _r(self.noise_threshold * 1e3, 9),
            },
            "bridge_mm": _r(self.bridge * 1e3),
            "passes": self.passes,
            "segments": self.segments,
            "points": self.points,
            "path_length_mm": _r(self.path_length * 1e3, 3),
            "link_length_mm": _r(self.link_length * 1e3, 3),
            "pass_spacing_mean_mm": _r(self.pass_spacing_mean * 1e3, 4),
            "pass_spacing_cv": _r(self.pass_spacing_cv, 6),
            **spacing,
            "up": None if self.up is None else _vector(self.up),
            "beam_tilt_cap_deg": None if self.tilt_cap is None else _r(math.degrees(self.tilt_cap), 3),
            "unreachable_passes": self.unreachable_passes,
            "scannable_area_mm2": _r(self.surface_area * 1e6, 3),
            "cad": None if self.cad is None else self.cad.to_dict(),
            "planning_copy": None if self.planning_copy is None else {
                "faces": self.planning_copy[0], "faces_read": self.planning_copy[1],
                "deviation_mm": _r(self.planning_copy[2] * 1e3, 4)},
            "rest": None if self.rest is None else {"why": self.rest[0], "poses": list(self.rest[1])},
            "views": None if self.views is None else [
                {"view": k + 1, "direction": _vector(v.direction), "gain_mm2": _r(v.gain * 1e6, 3),
                 "area_mm2": _r(v.area * 1e6, 3)} for k, v in enumerate(self.views)],
            "patches": [p.to_dict(i + 1) for i, p in enumerate(self.patches)],
        }
