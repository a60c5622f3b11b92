"""The plan's simulated coverage, for the reports: the digitizing simulated along the path
as the robot runs it (:func:`simulate_plan`), on every area a whole-part plan's coverage is
given of, the area left undigitized by reason; and the two orientations side by side
(:func:`compare_orientations`). They return the records of :mod:`postproc.report.coverage`."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import CheckError
from ..model import ScanPath, Surface, bounds, used_vertices
from ..planning.views import TABLE_FACING, accessible
from ..report.coverage import AreaCoverage, CoverageFigures, OrientationFigures
from ..scanner.simulate import NOT_SWEPT, REASONS, SimSettings, coverage_metrics, simulate
from .plan import plan_mesh
from .setups import whole_surface
from .stages import Plan


def simulate_plan(plan: Plan, path: ScanPath | None = None, scanning: np.ndarray | None = None,
                  max_view_angle: float = math.radians(60.0), frame_spacing: float | None = None,
                  areas: bool = True):
    """Simulate the digitizing of the plan's path (or ``path``, with the laser on where
    ``scanning``; laser frames ``frame_spacing`` m apart) on the plan's surface and return
    (coverage, :class:`~postproc.report.coverage.CoverageFigures`): the coverage metrics, the
    area left undigitized by reason (the simulator's reasons; area not swept on faces of no
    planned patch counts as ``not in any patch``) and each patch's share digitized; with
    ``areas``, the coverage of the up-facing, the not-table-facing and the accessible areas of
    a whole-part plan (``up``, ``sides``, ``accessible``; :func:`denominators`; simulated on
    every side where the plan's surface is the up-facing faces only); ``coverage_of`` names
    the area ``coverage`` is a share of."""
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
    reasons = ["not swept", "not in any patch", "unreachable", "collision", "occluded", "out of range",
               "view angle", "camera"]
    if areas is not None:
        reasons = ["not accessible", "seen by no view chosen", *reasons]
    uncovered = tuple((k, float(w[missed & (why == k)].sum())) for k in reasons)
    patch_area = np.bincount(sample_patch + 1, weights=w, minlength=len(plan.patches) + 1)[1:]
    patch_done = np.bincount(sample_patch + 1, weights=w * ~missed, minlength=len(plan.patches) + 1)[1:]
    why[~missed] = ""
    cov = dataclasses.replace(cov, why=why)
    shares: list[AreaCoverage] = []
    if areas is not None:
        shares = _shares(w, ~missed, areas.pop("_masks"))
        coverage_of = COVERAGE_OF
    else:
        coverage_of = (COVERAGE_OF if viewed else "the faces within the view cone of up"
                       if seg_part is not None else "the surface")
        if want and not viewed and seg_part is not None and plan.solid is not None:  # the other areas, on every side
            sides = sides_surface(plan)
            other = simulate(plan.mesh, sides, path, plan.settings.scanner,
                             SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing), scanning)
            shares = _shares(other.samples.weight, other.sample_passes > 0,
                             denominators(plan, other, sides)["_masks"])
    figures = CoverageFigures(
        coverage=metrics["coverage"], quality_coverage=metrics["quality_coverage"],
        overlap_fraction=metrics["overlap_fraction"], missed_fraction=metrics["missed_fraction"],
        overlap_width_mean_mm=metrics["overlap_width_mean_mm"], overlap_width_std_mm=metrics["overlap_width_std_mm"],
        effective_width_mm=metrics["effective_width_mm"], overlap_obtained=metrics["overlap_obtained"],
        laser_frames=metrics["laser_frames"], samples=metrics["coverage_samples"], rays=metrics["rays"],
        uncovered=uncovered, areas=tuple(shares), coverage_of=coverage_of,
        patch_coverage=tuple(float(d / a) if a > 0 else None for d, a in zip(patch_done, patch_area)))
    if not round(figures.coverage, 6) > 0.0:
        raise CheckError("the passes digitize none of the surface (it is too small or too thin for the "
                         "laser line, or out of its range)")
    return cov, figures


def _shares(weight: np.ndarray, digitized: np.ndarray, masks: dict[str, np.ndarray]) -> list[AreaCoverage]:
    """The coverage of each area (``masks``: key → (S,) bool) of samples of ``weight`` (S,) m²."""
    out = []
    for key, mask in masks.items():
        total = float(weight[mask].sum())
        out.append(AreaCoverage(key, float(weight[mask & digitized].sum()) / total if total > 0 else None, total))
    return out


#: what the headline ``coverage`` of a plan with view planning is a share of
COVERAGE_OF = "every face not facing the table (n·up > -0.2)"


def sides_surface(plan: Plan):
    """Every face of a whole-part plan's part not facing the table (n·up > −0.2), as a
    surface for the simulator."""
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


def compare_orientations(plan: Plan, max_view_angle: float = math.radians(60.0)) -> dict[str, OrientationFigures]:
    """Both orientations side by side: the part planned again with the other one
    (``PlanSettings.orientation``; not where the whole-line orientation kept the paper's plan
    and the robot changed nothing), each plan's path simulated as planned (before the robot):
    {"visibility": figures, "normal": figures}."""
    other = "normal" if plan.settings.orientation == "visibility" else "visibility"
    as_planned = plan.tilt_cap is None and (plan.dropped is None or not len(plan.dropped.position))
    if other == "normal" and plan.paper and as_planned:  # the paper's plan itself: not planned again
        again = dataclasses.replace(plan, settings=dataclasses.replace(plan.settings, orientation=other))
    else:
        again = plan_mesh(plan.mesh, dataclasses.replace(plan.settings, orientation=other))
    out = {}
    for p in (plan, again):
        if p is again and again.path is plan.path:
            out[other] = out[plan.settings.orientation]
            continue
        _, f = simulate_plan(p, max_view_angle=max_view_angle, areas=False)
        out[p.settings.orientation] = OrientationFigures(
            coverage=f.coverage, quality_coverage=f.quality_coverage, passes=p.path.n_passes,
            overlap_obtained=f.overlap_obtained, pass_interval=p.path.pass_interval)
    return {k: out[k] for k in ("visibility", "normal")}
