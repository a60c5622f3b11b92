"""The plan's figures: the JSON report, the simulated coverage, the figure."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from ..errors import CheckError
from ..model import ScanPath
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


def simulation_report(plan: Plan, path: ScanPath | None = None, scanning: np.ndarray | None = None,
                      max_view_angle: float = math.radians(60.0), frame_spacing: float | None = None,
                      areas: bool = True):
    """Simulate the digitizing of the plan's path (or ``path``, with the laser on where
    ``scanning``; laser frames ``frame_spacing`` m apart) on the plan's surface and return
    (coverage, metrics): the coverage metrics, the area left undigitized by reason
    (``uncovered_area_mm2``: the simulator's reasons; area not swept on faces of no planned
    patch counts as ``not in any patch``) and each patch's share digitized; with ``areas``, the
    coverage of the up-facing, the not-table-facing and the accessible areas of a whole-part
    plan (``coverage_up``, ``coverage_sides``, ``coverage_accessible`` and their
    ``*_area_mm2``; :func:`denominators`; simulated on every side where the plan's surface is
    the up-facing faces only); ``coverage_of`` names the area ``coverage`` is a share of."""
    from ..scanner.simulate import NOT_SWEPT, REASONS, SimSettings, coverage_metrics, simulate

    path = plan.path if path is None else path
    cov = simulate(plan.mesh, plan.surface, path, plan.settings.scanner,
                   SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing), scanning)
    metrics = coverage_metrics(plan.surface, path, cov, noise_threshold=plan.settings.scanner.noise_threshold)
    # which patch each sample lies in (through the faces of the mesh as read)
    patch_of = np.full(len(plan.mesh.faces), -1, dtype=np.int64)
    for i, p in enumerate(plan.patches):
        if not p.fill:
            patch_of[p.surface.face_ids] = i
    sample_patch = patch_of[plan.surface.face_ids[cov.samples.face]]
    planned = np.array([p.passes > 0 for p in plan.patches] + [False])  # index -1: no patch
    w = cov.samples.weight
    missed = cov.sample_passes == 0
    why = np.array(REASONS, dtype=object)[cov.reason]
    why[missed & (cov.reason == NOT_SWEPT) & ~planned[sample_patch]] = "not in any patch"
    seg_part = plan.segmentation
    want, areas = areas, None
    viewed = seg_part is not None and getattr(seg_part, "views", None) is not None
    if viewed and want:  # per sample: one ray cast or more each, so only where the areas are wanted
        areas = denominators(plan, cov)
        why[missed & ~areas.pop("_accessible")] = "not accessible"
        why[missed & areas.pop("_no_view") & (why != "not accessible")] = "seen by no view chosen"
    elif seg_part is not None:  # faces no pass from above reaches: occluded, whatever swept
        occluded_face = np.zeros(len(plan.mesh.faces), dtype=bool)
        occluded_face[seg_part.face_ids[seg_part.occluded]] = True
        why[missed & occluded_face[plan.surface.face_ids[cov.samples.face]]] = "occluded"
    for left_out, reason in ((plan.dropped, "unreachable"), (plan.collided, "collision")):
        if left_out is not None and len(left_out.position):  # what the points left out would have digitized
            lost = simulate(plan.mesh, plan.surface, left_out, plan.settings.scanner,
                            SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing))
            why[missed & (lost.sample_passes > 0)] = reason
    uncovered = {k: 0.0 for k in ("not swept", "not in any patch", "unreachable", "collision", "occluded",
                                  "out of range", "view angle", "camera")}
    if areas is not None:
        uncovered = {"not accessible": 0.0, "seen by no view chosen": 0.0, **uncovered}
    for k in uncovered:
        uncovered[k] = round(float(w[missed & (why == k)].sum()) * 1e6, 3)
    patch_area = np.bincount(sample_patch + 1, weights=w, minlength=len(plan.patches) + 1)[1:]
    patch_done = np.bincount(sample_patch + 1, weights=w * ~missed, minlength=len(plan.patches) + 1)[1:]
    why[~missed] = ""
    cov = dataclasses.replace(cov, why=why)
    metrics = {k: (round(v, 6) if isinstance(v, float) else v) for k, v in metrics.items()}
    metrics["uncovered_area_mm2"] = uncovered
    if areas is not None:
        digitized = ~missed
        for key, mask in areas.pop("_masks").items():
            total = float(w[mask].sum())
            metrics[f"coverage_{key}"] = round(float(w[mask & digitized].sum()) / total, 6) if total > 0 else None
            metrics[f"{key}_area_mm2"] = round(total * 1e6, 3)
        metrics["coverage_of"] = COVERAGE_OF
    else:
        metrics["coverage_of"] = (COVERAGE_OF if viewed else "the faces within the view cone of up"
                                  if seg_part is not None else "the surface")
        if want and not viewed and seg_part is not None and plan.solid is not None:  # the other areas, on every side
            sides = sides_surface(plan)
            other = simulate(plan.mesh, sides, path, plan.settings.scanner,
                             SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing), scanning)
            w2, done2 = other.samples.weight, other.sample_passes > 0
            for key, mask in denominators(plan, other, sides)["_masks"].items():
                total = float(w2[mask].sum())
                metrics[f"coverage_{key}"] = round(float(w2[mask & done2].sum()) / total, 6) if total > 0 else None
                metrics[f"{key}_area_mm2"] = round(total * 1e6, 3)
    metrics["patch_coverage"] = [round(float(d / a), 6) if a > 0 else None for d, a in zip(patch_done, patch_area)]
    if not metrics["coverage"] > 0.0:
        raise CheckError("the passes digitize none of the surface (it is too small or too thin for the "
                         "laser line, or out of its range)")
    return cov, metrics


#: what the headline ``coverage`` of a plan with view planning is a share of
COVERAGE_OF = "every face not facing the table (n·up > -0.2)"


def sides_surface(plan: Plan):
    """Every face of a whole-part plan's part not facing the table (n·up > −0.2), as a
    surface for the simulator."""
    from ..model import Surface
    from ..planning.views import TABLE_FACING
    from .setups import whole_surface

    whole = whole_surface(plan)
    keep = whole.normals @ plan.segmentation.up > TABLE_FACING
    return Surface(vertices=whole.vertices, faces=whole.faces[keep], normals=whole.normals[keep],
                   areas=whole.areas[keep], boundary_loops=0, source=whole.source, face_ids=whole.face_ids[keep])


def denominators(plan: Plan, cov, surface=None) -> dict:
    """Per sample of a plan with view planning (the surface: every face not facing the table),
    the areas coverage is given of: {"_masks": {"up": within the view cone of up (the
    plan's ``max_angle``), "sides": all, "accessible": where some direction within 60° of the
    normal is free of the part for 100 mm above the table
    (:func:`~postproc.planning.views.accessible`, judged at the sample itself)},
    "_accessible": that mask, "_no_view": on a face that no chosen view sees (all False
    without view planning)}. surface: the surface ``cov`` was simulated on (default the
    plan's)."""
    from ..model import bounds, used_vertices
    from ..planning.views import accessible

    seg = plan.segmentation
    solid = plan.solid if plan.solid is not None else plan.mesh
    smp = cov.samples
    up = seg.up
    lo, hi = bounds(solid.vertices[used_vertices(solid.faces, len(solid.vertices))])
    acc = accessible(solid, smp.points, smp.normals, up, seg.rest, float(np.linalg.norm(hi - lo)))
    surface = plan.surface if surface is None else surface
    if seg.views is not None:
        part_of = np.full(len(plan.mesh.faces), -1, dtype=np.int64)
        part_of[seg.face_ids] = np.arange(len(seg.face_ids))
        no_view = seg.views.label[part_of[surface.face_ids[smp.face]]] < 0
    else:
        no_view = np.zeros(len(smp.weight), dtype=bool)
    masks = {"up": smp.normals @ up >= math.cos(plan.settings.max_angle) - 1e-12,
             "sides": np.ones(len(acc), dtype=bool), "accessible": acc}
    return {"_masks": masks, "_accessible": acc, "_no_view": no_view}


def orientation_report(plan: Plan, max_view_angle: float = math.radians(60.0)) -> dict:
    """Both orientations side by side: the part planned again with the other one
    (``PlanSettings.orientation``; not where the whole-line orientation kept the paper's plan
    and the robot changed nothing), each plan's path simulated as planned (before the robot):
    {"visibility": {"coverage", "quality_coverage", "passes", "overlap_obtained",
    "pass_interval_mm"}, "normal": {…}}."""
    from .plan import plan_mesh

    other = "normal" if plan.settings.orientation == "visibility" else "visibility"
    as_planned = plan.tilt_cap is None and (plan.dropped is None or not len(plan.dropped.position))
    if other == "normal" and plan.paper and as_planned:  # the paper's plan itself: not planned again
        again = dataclasses.replace(plan, settings=dataclasses.replace(plan.settings, orientation=other))
    else:
        again = plan_mesh(plan.mesh, dataclasses.replace(plan.settings, orientation=other))
    out = {}
    for p in (plan, again):
        if p is again and again.path is plan.path:
            out[other] = {**out[plan.settings.orientation]}
            continue
        _, m = simulation_report(p, max_view_angle=max_view_angle, areas=False)
        out[p.settings.orientation] = {"coverage": m["coverage"], "quality_coverage": m["quality_coverage"],
                                       "passes": p.path.n_passes, "overlap_obtained": m["overlap_obtained"],
                                       "pass_interval_mm": rounded(p.path.pass_interval * 1e3)}
    return {k: out[k] for k in ("visibility", "normal")}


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


def report_with_coverage(report: dict, metrics: dict) -> dict:
    """The plan report with the simulated figures, each patch's coverage inside its entry."""
    out = {**report, **{k: v for k, v in metrics.items() if k != "patch_coverage"}}
    out["patches"] = [{**p, "coverage": c} for p, c in zip(report["patches"], metrics["patch_coverage"])]
    return out
