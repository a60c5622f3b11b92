"""The plan's report (its JSON figures before the robot) and its figure."""

from __future__ import annotations

import os

import numpy as np

from .. import __version__
from ..export import coverage_figure
from ..geometry.rays import first_hit_faces
from ..planning.bridging import bridge_gaps
from ..planning.metrics import link_length, pass_spacing, scan_length
from ..planning.passes import isovscan
from ..report.plan import CadFigures, PatchFigures, PlanFigures, ViewFigures
from .stages import Plan, fov_clear


def plan_report(plan: Plan) -> dict:
    """The plan's figures as a JSON-ready dict (lengths in mm, areas in mm²):
    :func:`plan_figures`, as the report gives them."""
    return plan_figures(plan).to_dict()


def plan_figures(plan: Plan) -> PlanFigures:
    """The plan's figures before the robot (:class:`~postproc.report.plan.PlanFigures`)."""
    s, flat, path = plan.settings, plan.flattening, plan.path
    spacing = pass_spacing(path)
    cad = cad_of(plan)
    return PlanFigures(
        version=__version__, part=os.path.basename(plan.surface.source), strategy=s.strategy,
        orientation=s.orientation, scanner=s.scanner.name, surface_faces=len(plan.surface.faces),
        surface_area=plan.surface.area, boundary_loops=plan.surface.boundary_loops,
        mean_normal=plan.surface.mean_normal,
        e_lscm=flat.e_lscm if flat else None, k=flat.k if flat else None,
        lscm_energy=flat.energy if flat else None, flipped_faces=flat.flipped_faces if flat else None,
        laser_width=s.scanner.laser_width, overlap=s.scanner.overlap, pass_interval=path.pass_interval,
        pass_interval_2d=path.pass_interval / flat.k if flat and s.strategy == "isovscan" else None,
        standoff=s.scanner.standoff, standoff_range=standoff_range(plan), fan_apex=s.scanner.fan_apex,
        distance_min=s.scanner.distance_min, distance_max=s.scanner.distance_max,
        cameras=tuple(s.scanner.camera_offsets()), camera_max_angle=s.scanner.camera_max_angle,
        noise_threshold=s.scanner.noise_threshold, bridge=s.max_bridge, passes=path.n_passes,
        segments=len(path.runs()), points=len(path.position), path_length=scan_length(path),
        link_length=link_length(path), pass_spacing_mean=spacing.mean, pass_spacing_cv=spacing.cv,
        isovscan_spacing=_isovscan_beside(plan) if s.strategy == "adaptive" else None,
        up=plan.up, tilt_cap=plan.tilt_cap,
        unreachable_passes=0 if plan.dropped is None else plan.dropped.n_passes, cad=cad_figures(plan),
        planning_copy=None if plan.mesh is None or not plan.mesh.faces_read else (
            len(plan.mesh.faces), plan.mesh.faces_read, plan.mesh.deviation),
        rest=(plan.rest, tuple(plan.rest_poses)) if plan.rest else None,
        views=views_figures(plan),
        patches=tuple(PatchFigures(
            faces=len(p.surface.faces), cad_faces=tuple(_cad_faces(plan, p)) if cad is not None else None,
            area=p.surface.area, view=p.view, passes=p.passes,
            e_lscm=p.flattening.e_lscm if p.flattening else None, fill=p.fill, note=p.note)
            for p in plan.patches))


def views_figures(plan: Plan) -> tuple[ViewFigures, ...] | None:
    """The views a plan with view planning chose (None without): each one's direction (part
    → scanner), the area it gained when chosen (on the faces it was chosen on) and the area
    of the faces given it."""
    seg = plan.segmentation
    v = getattr(seg, "views", None) if seg is not None else None
    if v is None:
        return None
    solid = plan.solid if plan.solid is not None else plan.mesh
    tri = solid.vertices[solid.faces]
    part_area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return tuple(ViewFigures(direction=d, gain=float(g), area=float(part_area[v.label == k].sum()))
                 for k, (d, g) in enumerate(zip(v.directions, v.gains)))


def standoff_range(plan: Plan) -> tuple[float, float] | None:
    """(least, largest) distance from the scanner origin to the part along the beam at the
    driven points on the part, m (the standoff d* everywhere but where the whole-line
    orientation moved the scanner within its range); None without such points."""
    path = plan.path
    rows = np.arange(len(path.position)) if path.on_part is None else np.flatnonzero(path.on_part)
    if not len(rows) or plan.mesh is None:
        return None
    t = first_hit_faces(plan.solid or plan.mesh, path.scanner_origin[rows], path.beam_axis[rows])[0]
    t = t[np.isfinite(t)]
    return (float(t.min()), float(t.max())) if len(t) else None


def cad_of(plan: Plan):
    """The :class:`~postproc.model.CadInfo` of a plan of a STEP or IGES part, else None."""
    return None if plan.mesh is None else plan.mesh.cad


def cad_figures(plan: Plan) -> CadFigures | None:
    """What the CAD reader found and how long it took (None for a mesh file)."""
    cad = cad_of(plan)
    if cad is None:
        return None
    return CadFigures(format=cad.format, solids=tuple(cad.solids), sheets=cad.sheets, cad_faces=cad.faces,
                      triangles=len(plan.mesh.faces), tessellation=cad.tessellation, max_edge=cad.max_edge,
                      ignored=dict(cad.ignored), read_s=cad.read_s, tessellate_s=cad.tessellate_s)


def _cad_faces(plan: Plan, patch) -> list[int]:
    """The CAD faces (tags) a patch's triangles belong to."""
    return [int(t) for t in np.unique(plan.mesh.cad_face[patch.surface.face_ids])]


def _isovscan_beside(plan: Plan) -> tuple[float | None, float | None]:
    """Plain ISOvScan's pass spacing (mean m, cv) on the same surface (gaps bridged the same
    way), to show beside the adaptive one (plans of one flattened patch; (None, None)
    otherwise)."""
    if plan.flattening is None or len(plan.patches) > 1:
        return None, None
    s = plan.settings
    plain = pass_spacing(bridge_gaps(isovscan(plan.surface, plan.flattening, s.scanner, s.interval),
                                     s.max_bridge, clear=fov_clear(plan.solid or plan.mesh, s.scanner)))
    return plain.mean, plain.cv


def plan_figure(plan: Plan, cov, title: str = "") -> bytes:
    """The plan's figure (:func:`~postproc.export.coverage_figure`): seen along the part's up
    for whole-part plans, faces coloured by patch, fill passes dashed; the predicted noise
    beside the coverage."""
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
