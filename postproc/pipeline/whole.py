"""Whole-part plans: the scannable surface segmented into patches, each planned, small
patches left to the others' passes where those digitize them, fill passes, the tour."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InputError, ScanpostError
from ..geometry.mesh import surface_of
from ..geometry.segment import facing_up, segment, split_by_normals, unit_up
from ..model import Flattening, Mesh, Patch, ScanPath, Surface
from ..planning.fill import groups, plan_fills
from ..planning.lines import refine
from ..planning.ordering import concatenate, order_patches, travel
from ..planning.views import ACCESS_ANGLE, choose_rest, segment_views
from ..scanner.simulate import sample_spacing, simulate
from .stages import Plan, PlanSettings, fov_clear, housing_check, mean_beam, plan_surface, stage

#: a patch smaller than this many laser footprints (Lopt × I3D) gets passes of its own only
#: where the passes of the others leave it undigitized ...
SMALL_PATCH = 1.0
#: ... which they do when they digitize at least this share of it; and never below this many
#: footprints (a counterbore ring, a facet of scan noise)
COVERED_BY_OTHERS = 0.9
MIN_PATCH = 0.02
#: with view planning, a piece of the faces of one view smaller than this many footprints
#: joins a neighbouring piece's view where that view sees all of it
MERGE = 0.5
#: the view cone of a whole-part plan is at most this wide (a face looking sideways or down
#: is not seen from above), rad
MAX_CONE = math.radians(89.0)


def plan_part(part, mesh: Mesh, settings: PlanSettings, timings: dict[str, float], solid: Mesh | None = None) -> Plan:
    """Plan the whole part as it rests (``settings.up``, default +z): its scannable surface
    segmented into patches (:mod:`postproc.geometry.segment`), each planned with the
    strategy along its own long side (a patch that cannot be flattened is split by its
    normals); patches smaller than a laser footprint get passes of their own only where the
    others' leave them undigitized, the largest first; the patches are ordered to shorten the
    linking moves (:mod:`postproc.planning.ordering`). mesh: the part as read; solid: the
    part with its faces wound outwards (where the scanner may be is judged on it)."""
    src, read = mesh.source, mesh
    s = settings
    if s.max_angle > MAX_CONE:
        raise InputError(f"--max-angle {math.degrees(s.max_angle):g}° is too wide for a whole-part plan: a face "
                         f"more than {math.degrees(MAX_CONE):g}° from up is not seen from above (give --view "
                         "to plan one surface)", file=src, stage="select")
    with stage("select", timings, src):
        rest, scored = s.rest or ("as given (--up, or the cell's [part] up)" if s.up is not None else
                                  "as the file has it (+z up)"), []
        if s.up is None and s.choose_rest:  # the resting pose that lets the scanner reach the most
            up, rest, scored = choose_rest(part, Mesh(part.vertices, part.faces, src))
            s = dataclasses.replace(s, up=tuple(float(x) for x in up), rest=rest)
        up = unit_up(s.up if s.up is not None else (0.0, 0.0, 1.0))
        part = facing_up(part, up)
        solid = Mesh(part.vertices, part.faces, src, deviation=read.deviation, faces_read=read.faces_read)
        if s.views == "up":
            seg = segment(part, up, s.max_angle)
    if s.views == "all":
        with stage("views", timings, src):
            skip = None
            if s.skip_faces:
                done = np.zeros(max(int(part.face_ids.max()), max(s.skip_faces)) + 1, dtype=bool)
                done[list(s.skip_faces)] = True
                skip = done[part.face_ids]
            seg = segment_views(part, solid, up, s.scanner, s.clearance + s.table_margin + read.deviation,
                                merge=MERGE * s.scanner.laser_width * s.interval, skip=skip)
    with stage("select", timings, src):
        scannable = surface_of(part, np.flatnonzero(seg.scannable))
    mesh = solid  # the planning judges clearance and visibility on the oriented part
    footprint = s.scanner.laser_width * s.interval
    area = [float(part.areas[f].sum()) for f in seg.patches]
    views = [_view_of(seg, i, part) for i in range(len(seg.patches))]
    n_big = sum(x >= SMALL_PATCH * footprint for x in area) or min(1, len(area))
    big, small = list(zip(seg.patches[:n_big], views[:n_big])), list(zip(seg.patches[n_big:], views[n_big:]))
    planned: list[tuple[Surface, Flattening | None, ScanPath]] = []
    notes: list[tuple[Surface, str]] = []
    hits: list[ScanPath] = []  # what the scanner's housing would hit
    turned: list[bool] = []  # a patch planned otherwise than with the paper's orientation
    origin: list[int] = []  # the segmentation's patch each entry of planned comes from
    for i, (faces, view) in enumerate(big):
        _plan_patch(part, faces, mesh, s.for_patch(i), timings, planned, notes, hits, turned, view=view)
        origin += [i] * (len(planned) - len(origin))
    if small:
        with stage("passes", timings, src):
            _plan_small(part, small, mesh, s, timings, planned, notes, MIN_PATCH * footprint, hits, turned,
                        origin, n_big)
    if not planned:
        raise InputError("no patch of the part could be planned: " +
                         "; ".join(n for _, n in notes[:3]), file=src, stage="passes")
    with stage("passes", timings, src):
        fills = _plan_fills(part, seg, scannable, mesh, [p for _, _, p in planned], s)
        n_patches = len(planned)
        planned += fills
        tour = order_patches([p for _, _, p in planned], seg.up)
        paths = [travel(planned[k][2], rev, back) for k, rev, back in tour]
        path = concatenate(paths, list(range(len(tour))))
    patches = [Patch(surface=planned[k][0], flattening=planned[k][1], view=mean_beam(p, planned[k][0]),
                     passes=p.n_passes, fill=k >= n_patches, segment=origin[k] if k < n_patches else None)
               for (k, _, _), p in zip(tour, paths)]
    patches += [Patch(surface=surf, flattening=None, view=mean_beam(None, surf), passes=0, note=note)
                for surf, note in notes]
    flat = patches[0].flattening if len(patches) == 1 else None
    return Plan(surface=scannable, flattening=flat, path=path, settings=s, timings=timings, mesh=read,
                patches=tuple(patches), segmentation=seg, up=seg.up, solid=solid, rest=rest, rest_poses=tuple(scored),
                collided=concatenate(hits, list(range(len(hits)))) if hits else None,
                paper=not turned or s.orientation == "normal")


def _view_of(seg, i: int, part) -> tuple[np.ndarray, float] | None:
    """(view direction, cap) of patch ``i`` for :func:`~.stages.plan_surface`: the beam held
    along the view where the patch's normals are not open (0), else within the view angle of
    it; None without view planning."""
    if seg.views is None:
        return None
    faces = seg.patches[i]
    hold = seg.views.hold(faces, part.areas)
    return seg.views.directions[seg.patch_view[i]], 0.0 if hold else ACCESS_ANGLE


def _plan_patch(part, faces: np.ndarray, mesh: Mesh, s: PlanSettings, timings: dict[str, float],
                planned: list, notes: list, hits: list, turned: list, depth: int = 0,
                view: tuple[np.ndarray, float] | None = None) -> bool:
    """Plan one patch into ``planned`` (surface, flattening, path); a patch that cannot be
    flattened (or folds) is split by its normals and its pieces planned; what cannot be
    planned goes to ``notes`` with the reason, the points left out for the housing to ``hits``,
    True to ``turned`` where the whole-line orientation changed the paper's plan. view: the
    patch's view and beam cap (:func:`_view_of`). True if anything was planned."""
    surf = surface_of(part, faces)
    # coarse CAD faces: finer, so that driven points (where the lines cross edges) are close
    # enough for the beam axis between them to follow the surface
    fine = s.scanner.laser_width / 8
    edges = surf.vertices[surf.faces] - surf.vertices[np.roll(surf.faces, -1, axis=1)]
    work = refine(surf, np.zeros((len(surf.vertices), 2)), fine)[0] \
        if float(np.linalg.norm(edges, axis=2).max()) > fine else surf
    try:
        flat, path, hit, paper = plan_surface(work, mesh, s, timings, run_on=True,
                                              up=s.up if s.up is not None else (0, 0, 1), view=view)
        if not paper:
            turned.append(True)
        if hit is not None:
            hits.append(hit)
        problem = None if flat is None or flat.flipped_faces == 0 else \
            f"its flattening folds ({flat.flipped_faces} faces turned over)"
    except ScanpostError as exc:
        flat, path, problem = None, None, exc.problem
    if problem is not None and depth < 3:
        pieces = split_by_normals(part, faces)
        if len(pieces) > 1:
            results = [_plan_patch(part, p, mesh, s, timings, planned, notes, hits, turned, depth + 1, view)
                       for p in pieces]
            return any(results)
    if problem is None and path.n_passes == 0:
        problem = "no pass fits on it"
    if problem is not None:
        notes.append((surf, f"not planned: {problem}"))
        return False
    planned.append((surf, flat, path))
    return True


#: groups of area left undigitized smaller than this get no fill pass, m²
FILL_MIN_AREA = 15e-6
#: a fill pass is kept when it digitizes at least this share of what it was planned for, and
#: at least this share of the scannable area (a pass costs its linking moves)
FILL_GAIN = 0.5
FILL_WORTH = 0.003


def _plan_fills(part, seg, scannable: Surface, mesh: Mesh, paths: list[ScanPath],
                s: PlanSettings) -> list[tuple[Surface, None, ScanPath]]:
    """Fill passes (:mod:`postproc.planning.fill`) over what ``paths`` leave undigitized on
    the scannable surface (faces open to the scanner only), each kept if it digitizes at least
    ``FILL_GAIN`` of its groups and ``FILL_WORTH`` of the scannable area: (the faces of its
    groups, None, its path)."""
    cov = simulate(mesh, scannable, concatenate(paths, list(range(len(paths)))), s.scanner)
    smp = cov.samples
    part_face = np.flatnonzero(seg.scannable)[smp.face]  # sample → face of the part
    missed = (cov.sample_passes == 0) & ~seg.occluded[part_face]
    found = groups(smp.points, smp.normals, smp.weight, missed, sample_spacing(scannable), FILL_MIN_AREA)
    if not found:
        return []
    fov = fov_clear(mesh, s.scanner)
    housing = housing_check(mesh, seg.up, s)

    def clear(points: np.ndarray, beam: np.ndarray, laser: np.ndarray) -> np.ndarray:
        ok = fov(points, beam)
        if ok.any():
            ok &= housing(points, beam, laser)
        return ok
    cands = plan_fills(smp.points, found, s.scanner, s.interval, clear, s.strategy, up=seg.up,
                       normals=smp.normals, spacing=sample_spacing(scannable))
    if not cands:
        return []
    trial = simulate(mesh, scannable, concatenate([p for p, _ in cands], list(range(len(cands)))), s.scanner)
    pairs = trial.sample_pass_pairs
    kept: dict[tuple[int, ...], tuple[float, ScanPath]] = {}  # the better pass of each group
    for k, (path, members) in enumerate(cands):
        ids = np.concatenate([found[m].ids for m in members])
        got = np.isin(ids, pairs[pairs[:, 0] == k, 1])
        gain = smp.weight[ids][got].sum()
        if gain >= FILL_GAIN * smp.weight[ids].sum() and gain >= FILL_WORTH * scannable.area:
            if gain > kept.get(tuple(members), (0.0, None))[0]:
                kept[tuple(members)] = gain, path
    return [(surface_of(part, np.unique(part_face[np.concatenate([found[m].ids for m in members])])), None, path)
            for members, (_, path) in kept.items()]


def _plan_small(part, small_views: list, mesh: Mesh, s: PlanSettings, timings: dict[str, float],
                planned: list, notes: list, min_area: float, hits: list, turned: list, origin: list,
                first: int) -> None:
    """The patches smaller than a footprint: each is left to the passes planned so far where
    they digitize ``COVERED_BY_OTHERS`` of it (simulated); otherwise the largest left is
    planned (at least ``min_area``, m²) and the rest judged again with its passes. origin:
    the segmentation's patch of each entry of ``planned``, extended here; first: the
    segmentation's index of the first small patch."""
    small = [f for f, _ in small_views]
    union = surface_of(part, np.concatenate(small))
    which = np.repeat(np.arange(len(small)), [len(f) for f in small])
    done = None
    todo = set(range(len(small)))
    new = [p for _, _, p in planned]
    while True:
        if new:
            cov = simulate(mesh, union, concatenate(new, list(range(len(new)))), s.scanner)
            hit = cov.sample_passes > 0
            done = hit if done is None else done | hit
            w, of = cov.samples.weight, which[cov.samples.face]
            total = np.bincount(of, weights=w, minlength=len(small))
            share = np.bincount(of, weights=w * done, minlength=len(small)) / np.maximum(total, 1e-300)
        elif done is None:
            share = np.zeros(len(small))
        areas = [float(part.areas[small[i]].sum()) for i in range(len(small))]
        wanted = [i for i in sorted(todo) if share[i] < COVERED_BY_OTHERS and areas[i] >= min_area]
        if not wanted:
            break
        i = max(wanted, key=lambda j: (areas[j], -j))
        todo.discard(i)
        before = len(planned)
        _plan_patch(part, small[i], mesh, s.for_patch(first + i), timings, planned, notes, hits, turned,
                    view=small_views[i][1])
        origin += [first + i] * (len(planned) - len(origin))
        new = [p for _, _, p in planned[before:]]
    for i in sorted(todo):
        why = "covered by the passes of other patches" if share[i] >= COVERED_BY_OTHERS else \
            "smaller than a laser footprint and not covered by the passes of other patches"
        notes.append((surface_of(part, small[i]), f"{why} ({100 * share[i]:.0f} % digitized by them)"))
