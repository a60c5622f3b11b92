"""The plan's report (its JSON figures before the robot) and its figure."""

from __future__ import annotations

import math
import os

import numpy as np

from .stages import Plan, fov_clear, rounded


def plan_report(plan: Plan) -> dict:
    """The plan's figures as a JSON-ready dict (lengths in mm, areas in mm²)."""
    from .. import __version__
    from ..planning.metrics import link_length, pass_spacing, scan_length

    s, flat, path = plan.settings, plan.flattening, plan.path
    spacing = pass_spacing(path)

    r = rounded
    return {
        "scanpost_version": __version__,
        "part": os.path.basename(plan.surface.source),
        "strategy": s.strategy,
        "orientation": s.orientation,
        "scanner": s.scanner.name,
        "surface_faces": len(plan.surface.faces),
        "surface_area_mm2": r(plan.surface.area * 1e6, 3),
        "boundary_loops": plan.surface.boundary_loops,
        "mean_normal": [r(float(x), 6) for x in plan.surface.mean_normal],
        "e_lscm": r(flat.e_lscm, 9) if flat else None,
        "k": r(flat.k, 9) if flat else None,
        "lscm_energy_mm2": r(flat.energy * 1e6, 9) if flat else None,
        "flipped_faces": flat.flipped_faces if flat else None,
        "laser_width_mm": r(s.scanner.laser_width * 1e3),
        "overlap": r(s.scanner.overlap),
        "pass_interval_mm": r(path.pass_interval * 1e3),
        "pass_interval_2d_mm": r(path.pass_interval / flat.k * 1e3) if flat and s.strategy == "isovscan" else None,
        "standoff_mm": r(s.scanner.standoff * 1e3),
        "standoff_range_mm": standoff_range(plan),
        "scanner_model": {
            "fan_apex_mm": r(s.scanner.fan_apex * 1e3),
            "distance_range_mm": [r(s.scanner.distance_min * 1e3), r(s.scanner.distance_max * 1e3)],
            "cameras_mm": [[0.0, r(y * 1e3), r(z * 1e3)] for y, z in s.scanner.camera_offsets()],
            "camera_max_angle_deg": r(math.degrees(s.scanner.camera_max_angle)),
            "noise_threshold_mm": r(s.scanner.noise_threshold * 1e3, 9),
        },
        "bridge_mm": r(s.max_bridge * 1e3),
        "passes": path.n_passes,
        "segments": len(path.runs()),
        "points": len(path.position),
        "path_length_mm": r(scan_length(path) * 1e3, 3),
        "link_length_mm": r(link_length(path) * 1e3, 3),
        "pass_spacing_mean_mm": r(spacing.mean * 1e3, 4),
        "pass_spacing_cv": r(spacing.cv, 6),
        **(_isovscan_beside(plan) if s.strategy == "adaptive" else {}),
        "up": None if plan.up is None else [r(float(x), 6) for x in plan.up],
        "beam_tilt_cap_deg": None if plan.tilt_cap is None else r(math.degrees(plan.tilt_cap), 3),
        "unreachable_passes": 0 if plan.dropped is None else plan.dropped.n_passes,
        "scannable_area_mm2": r(plan.surface.area * 1e6, 3),
        "cad": cad_report(plan),
        "planning_copy": None if plan.mesh is None or not plan.mesh.faces_read else {
            "faces": len(plan.mesh.faces), "faces_read": plan.mesh.faces_read,
            "deviation_mm": r(plan.mesh.deviation * 1e3, 4)},
        "rest": {"why": plan.rest, "poses": list(plan.rest_poses)} if plan.rest else None,
        "views": views_report(plan),
        "patches": [{"patch": i + 1, "faces": len(p.surface.faces),
                     **({"cad_faces": _cad_faces(plan, p)} if cad_of(plan) is not None else {}),
                     "area_mm2": r(p.surface.area * 1e6, 3),
                     "view": [r(float(x), 6) for x in p.view], "passes": p.passes,
                     "e_lscm": r(p.flattening.e_lscm, 9) if p.flattening else None,
                     **({"fill": True} if p.fill else {}),
                     **({"note": p.note} if p.note else {})} for i, p in enumerate(plan.patches)],
    }


def views_report(plan: Plan) -> list[dict] | None:
    """The views a plan with view planning chose (None without): each one's direction (part
    → scanner), the area it gained when chosen (mm², on the faces it was chosen on) and the
    area of the faces given it (mm²)."""
    seg = plan.segmentation
    v = getattr(seg, "views", None) if seg is not None else None
    if v is None:
        return None
    part_area = np.zeros(len(v.label))
    solid = plan.solid if plan.solid is not None else plan.mesh
    tri = solid.vertices[solid.faces]
    part_area[:] = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return [{"view": k + 1, "direction": [rounded(float(x), 6) for x in d], "gain_mm2": rounded(float(g) * 1e6, 3),
             "area_mm2": rounded(float(part_area[v.label == k].sum()) * 1e6, 3)}
            for k, (d, g) in enumerate(zip(v.directions, v.gains))]


def standoff_range(plan: Plan) -> list[float] | None:
    """[least, largest] distance from the scanner origin to the part along the beam at the
    driven points on the part, mm (the standoff d* everywhere but where the whole-line
    orientation moved the scanner within its range); None without such points."""
    from ..geometry.rays import first_hit_faces

    path = plan.path
    rows = np.arange(len(path.position)) if path.on_part is None else np.flatnonzero(path.on_part)
    if not len(rows) or plan.mesh is None:
        return None
    t = first_hit_faces(plan.solid or plan.mesh, path.scanner_origin[rows], path.beam_axis[rows])[0]
    t = t[np.isfinite(t)]
    return [rounded(float(t.min()) * 1e3, 3), rounded(float(t.max()) * 1e3, 3)] if len(t) else None


def cad_of(plan: Plan):
    """The :class:`~postproc.model.CadInfo` of a plan of a STEP or IGES part, else None."""
    return None if plan.mesh is None else plan.mesh.cad


def cad_report(plan: Plan) -> dict | None:
    """What the CAD reader found and how long it took (None for a mesh file). The two times
    are the only figures of a report that change from one run to the next."""
    cad = cad_of(plan)
    if cad is None:
        return None
    return {"format": cad.format, "solids": list(cad.solids), "sheets": cad.sheets, "cad_faces": cad.faces,
            "triangles": len(plan.mesh.faces), "tessellation_mm": rounded(cad.tessellation * 1e3),
            "max_edge_mm": rounded(cad.max_edge * 1e3, 3), "ignored": dict(cad.ignored),
            "read_s": rounded(cad.read_s, 2), "tessellate_s": rounded(cad.tessellate_s, 2)}


def _cad_faces(plan: Plan, patch) -> list[int]:
    """The CAD faces (tags) a patch's triangles belong to."""
    return [int(t) for t in np.unique(plan.mesh.cad_face[patch.surface.face_ids])]


def _isovscan_beside(plan: Plan) -> dict:
    """Plain ISOvScan's pass spacing on the same surface (gaps bridged the same way), to show
    beside the adaptive one (plans of one flattened patch)."""
    from ..planning.bridging import bridge_gaps
    from ..planning.metrics import pass_spacing
    from ..planning.passes import isovscan

    if plan.flattening is None or len(plan.patches) > 1:
        return {"isovscan_pass_spacing_mean_mm": None, "isovscan_pass_spacing_cv": None}
    s = plan.settings
    plain = pass_spacing(bridge_gaps(isovscan(plan.surface, plan.flattening, s.scanner, s.interval),
                                     s.max_bridge, clear=fov_clear(plan.solid or plan.mesh, s.scanner)))
    return {"isovscan_pass_spacing_mean_mm": rounded(plain.mean * 1e3, 4),
            "isovscan_pass_spacing_cv": rounded(plain.cv, 6)}


def plan_figure(plan: Plan, cov, title: str = "") -> bytes:
    """The plan's figure (:func:`~postproc.export.coverage_figure`): seen along the part's up
    for whole-part plans, faces coloured by patch, fill passes dashed; the predicted noise
    beside the coverage."""
    from ..export import coverage_figure

    patch_of = np.full(len(plan.mesh.faces), -1, dtype=np.int64)
    fills = []
    for i, p in enumerate(plan.patches):
        if p.fill:
            fills += list(np.unique(plan.path.pass_index[plan.path.patch_index == i]))
        elif p.passes:
            patch_of[p.surface.face_ids] = i
    view = None if plan.up is None else -plan.up
    return coverage_figure(plan.surface, plan.path, cov.klass, title, view=view,
                           patch_of_face=patch_of[plan.surface.face_ids] if plan.up is not None else None,
                           fill=fills, noise=cov.face_noise, noise_threshold=plan.settings.scanner.noise_threshold)
