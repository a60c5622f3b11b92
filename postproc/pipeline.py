"""Composition of the stages: mesh → surface → flattening → passes → joint path, with
stage-named errors."""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import logging
import math
import os
import time
from collections.abc import Iterator

import numpy as np

from .config import validate_scanner
from .errors import CheckError, InputError, ScanpostError
from .model import Flattening, JointPath, Mesh, Patch, Scanner, ScanPath, Surface

log = logging.getLogger("scanpost")

STRATEGIES = ("isovscan", "zigzag", "adaptive")


@dataclasses.dataclass(frozen=True)
class PlanSettings:
    """Everything the planner needs besides the part.

    scanner: the scanner (SI units). strategy: one of ``STRATEGIES``.
    pass_interval: I3D in m, or None for Lopt·(1 − overlap).
    view: direction from the part towards the scanner, for selecting a face of a closed part.
    max_angle: radians, the selection cone around ``view``.
    units: length unit of the mesh file.
    flatten_always: compute the LSCM flattening even for the zigzag (e.g. for ``--uv-mesh``).
    bridge: largest gap in a pass (m) that is scanned straight across (holes, notches) rather
    than splitting the pass; None: twice the laser width; 0: never.
    up: direction from the part towards the scanner for whole-part plans (the part rests with
    it up); None: +z of the file. Without ``view``, closed parts, meshes of several pieces
    and sheets that wrap round are planned whole, in patches; ``up`` asks for that on an
    open sheet too.
    """

    scanner: Scanner = Scanner()
    strategy: str = "isovscan"
    pass_interval: float | None = None
    view: tuple[float, float, float] | None = None
    max_angle: float = math.radians(60.0)
    units: str = "mm"
    flatten_always: bool = False
    bridge: float | None = None
    up: tuple[float, float, float] | None = None

    def validate(self) -> PlanSettings:
        validate_scanner(self.scanner)
        if self.strategy not in STRATEGIES:
            raise InputError(f"unknown strategy {self.strategy!r}; choose one of "
                             f"{', '.join(STRATEGIES)}", stage="settings")
        if self.pass_interval is not None and not (math.isfinite(self.pass_interval)
                                                   and self.pass_interval > 0):
            raise InputError(f"the pass interval (--pass-interval) must be positive, not "
                             f"{self.pass_interval * 1e3:g} mm", stage="settings")
        if self.bridge is not None and not (math.isfinite(self.bridge) and self.bridge >= 0):
            raise InputError(f"--bridge must be 0 or more, not {self.bridge * 1e3:g} mm", stage="settings")
        if not (0 < self.max_angle <= math.pi):
            raise InputError(f"--max-angle must be in (0, 180] degrees, not "
                             f"{math.degrees(self.max_angle):g}", stage="settings")
        if self.up is not None:
            from .geometry.segment import unit_up

            unit_up(self.up)
        if self.view is not None and self.up is not None:
            raise InputError("--view plans one patch and --up the whole part: give one of them",
                             stage="settings")
        return self

    @property
    def max_bridge(self) -> float:
        """The largest gap bridged, m."""
        return 2.0 * self.scanner.laser_width if self.bridge is None else self.bridge

    @property
    def interval(self) -> float:
        """I3D, m."""
        if self.pass_interval is not None:
            return self.pass_interval
        return self.scanner.laser_width * (1.0 - self.scanner.overlap)


@dataclasses.dataclass(frozen=True)
class Plan:
    """The planner's result.

    surface: the surface the plan is judged on: its one patch, or for a whole-part plan every
    scannable face of the part. flattening: the one patch's (None if not computed, or with
    several patches). path: the scan path (``patch_index`` set). settings. timings: seconds per
    stage (for logs; not in any output file). mesh: the part as read. patches: the
    :class:`Patch` list, in travel order of those with passes. segmentation: a whole-part
    plan's :class:`~postproc.geometry.segment.Segmentation` (None for one patch). up: (3,)
    the part's up for placement (None: the path's mean beam axis reversed).
    """

    surface: Surface
    flattening: Flattening | None
    path: ScanPath
    settings: PlanSettings
    timings: dict[str, float]
    mesh: Mesh | None = None
    patches: tuple[Patch, ...] = ()
    segmentation: object | None = None
    up: np.ndarray | None = None
    tilt_cap: float | None = None
    dropped: ScanPath | None = None


#: called with each stage's name when it starts (the CLI's progress bar listens here)
progress: contextvars.ContextVar = contextvars.ContextVar("scanpost_progress", default=None)


@contextlib.contextmanager
def stage(name: str, timings: dict[str, float] | None = None, file: str | None = None) -> Iterator[None]:
    """Time a stage and fill the stage name (and file) into any ScanpostError it raises."""
    hook = progress.get()
    if hook is not None:
        hook(name)
    t0 = time.perf_counter()
    try:
        yield
    except ScanpostError as exc:
        raise exc.located(stage=name, file=file) from exc.__cause__
    finally:
        if timings is not None:
            timings[name] = timings.get(name, 0.0) + time.perf_counter() - t0


def plan_file(part: str | os.PathLike, settings: PlanSettings = PlanSettings()) -> Plan:
    """Read ``part`` and plan its scan path (see :func:`plan_mesh`)."""
    from .geometry.mesh import load_mesh

    settings.validate()  # before reading a large file for nothing
    timings: dict[str, float] = {}
    with stage("read", timings, os.fspath(part)):
        mesh = load_mesh(part, settings.units)
    return plan_mesh(mesh, settings, timings)


def plan_mesh(mesh: Mesh, settings: PlanSettings = PlanSettings(),
              timings: dict[str, float] | None = None) -> Plan:
    """Plan the scan path of ``mesh``: one surface (``settings.view``, or an open sheet seen
    from one side), or else the whole part in patches (:func:`plan_part`)."""
    from .geometry.mesh import is_sheet, prepare, select_surface

    settings.validate()
    timings = {} if timings is None else timings
    src = mesh.source
    with stage("select", timings, src):
        part = prepare(mesh)
        whole = settings.view is None and (settings.up is not None or not is_sheet(part))
        surface = None if whole else select_surface(part, settings.view, settings.max_angle)
    if whole:
        return plan_part(part, mesh, settings, timings)
    flat, path = _plan_surface(surface, mesh, settings, timings)
    path = dataclasses.replace(path, patch_index=np.zeros(len(path.position), dtype=np.int64))
    patch = Patch(surface=surface, flattening=flat, view=_mean_beam(path, surface), passes=path.n_passes)
    return Plan(surface=surface, flattening=flat, path=path, settings=settings, timings=timings,
                mesh=mesh, patches=(patch,))


def _plan_surface(surface: Surface, mesh: Mesh, settings: PlanSettings,
                  timings: dict[str, float], run_on: bool = False) -> tuple[Flattening | None, ScanPath]:
    """Flatten one surface if the strategy needs it and plan its passes (gaps bridged).
    run_on: prolong the pass ends over the outline where the surface beside them reaches on
    (:func:`~postproc.planning.passes.overscan`) with every strategy, not only the adaptive one:
    patches cut out of a whole part have notched outlines."""
    from .geometry.flatten import flatten
    from .planning.passes import adaptive, bridge_gaps, isovscan, overscan, zigzag

    src = mesh.source
    flat = None
    if settings.strategy in ("isovscan", "adaptive") or settings.flatten_always:
        with stage("flatten", timings, src):
            flat = flatten(surface)
    with stage("passes", timings, src):
        if settings.strategy == "isovscan":
            path = isovscan(surface, flat, settings.scanner, settings.interval)
        elif settings.strategy == "adaptive":
            path = adaptive(surface, flat, settings.scanner, settings.interval, settings.max_bridge)
        else:
            path = zigzag(surface, settings.scanner, settings.interval)
        clear = _fov_clear(mesh, settings.scanner)
        path = bridge_gaps(path, settings.max_bridge, clear=clear)
        if settings.strategy == "adaptive" or run_on:  # passes that meet the outline at a slant
            path = overscan(path, surface, clear=clear if run_on else None)
    return flat, path


def _mean_beam(path: ScanPath | None, surface: Surface) -> np.ndarray:
    """(3,) unit mean beam direction of a path, or the reversed mean normal without one."""
    v = path.beam_axis.sum(axis=0) if path is not None and len(path.position) else -(surface.areas @ surface.normals)
    return v / np.linalg.norm(v)


#: a patch smaller than this many laser footprints (Lopt × I3D) gets passes of its own only
#: where the passes of the others leave it undigitized ...
SMALL_PATCH = 1.0
#: ... which they do when they digitize at least this share of it; and never below this many
#: footprints (a counterbore ring, a facet of scan noise)
COVERED_BY_OTHERS = 0.9
MIN_PATCH = 0.02


def plan_part(part, mesh: Mesh, settings: PlanSettings, timings: dict[str, float]) -> Plan:
    """Plan the whole part as it rests (``settings.up``, default +z): its scannable surface
    segmented into patches (:mod:`postproc.geometry.segment`), each planned with the
    strategy along its own long side (a patch that cannot be flattened is split by its
    normals); patches smaller than a laser footprint get passes of their own only where the
    others' leave them undigitized, the largest first; the patches are ordered to shorten the
    linking moves (:mod:`postproc.planning.ordering`)."""
    from .geometry.mesh import surface_of
    from .geometry.segment import segment
    from .planning.ordering import concatenate, order_patches, travel

    src = mesh.source
    s = settings
    with stage("select", timings, src):
        seg = segment(part, s.up if s.up is not None else (0.0, 0.0, 1.0), s.max_angle, s.scanner.distance_max)
        scannable = surface_of(part, np.flatnonzero(seg.scannable))
    footprint = s.scanner.laser_width * s.interval
    area = [float(part.areas[f].sum()) for f in seg.patches]
    big = [f for f, x in zip(seg.patches, area) if x >= SMALL_PATCH * footprint] or seg.patches[:1]
    small = seg.patches[len(big):]
    planned: list[tuple[Surface, Flattening | None, ScanPath]] = []
    notes: list[tuple[Surface, str]] = []
    for faces in big:
        _plan_patch(part, faces, mesh, s, timings, planned, notes)
    if small:
        with stage("passes", timings, src):
            _plan_small(part, small, mesh, s, timings, planned, notes, MIN_PATCH * footprint)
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
    patches = [Patch(surface=planned[k][0], flattening=planned[k][1], view=_mean_beam(p, planned[k][0]),
                     passes=p.n_passes, fill=k >= n_patches) for (k, _, _), p in zip(tour, paths)]
    patches += [Patch(surface=surf, flattening=None, view=_mean_beam(None, surf), passes=0, note=note)
                for surf, note in notes]
    flat = patches[0].flattening if len(patches) == 1 else None
    return Plan(surface=scannable, flattening=flat, path=path, settings=s, timings=timings, mesh=mesh,
                patches=tuple(patches), segmentation=seg, up=seg.up)


def _plan_patch(part, faces: np.ndarray, mesh: Mesh, s: PlanSettings, timings: dict[str, float],
                planned: list, notes: list, depth: int = 0) -> bool:
    """Plan one patch into ``planned`` (surface, flattening, path); a patch that cannot be
    flattened (or folds) is split by its normals and its pieces planned; what cannot be
    planned goes to ``notes`` with the reason. True if anything was planned."""
    from .geometry.mesh import surface_of
    from .geometry.segment import split_by_normals
    from .planning.passes import refine

    surf = surface_of(part, faces)
    # coarse CAD faces: finer, so that driven points (where the lines cross edges) are close
    # enough for the beam axis between them to follow the surface
    fine = s.scanner.laser_width / 8
    edges = surf.vertices[surf.faces] - surf.vertices[np.roll(surf.faces, -1, axis=1)]
    work = refine(surf, np.zeros((len(surf.vertices), 2)), fine)[0] \
        if float(np.linalg.norm(edges, axis=2).max()) > fine else surf
    try:
        flat, path = _plan_surface(work, mesh, s, timings, run_on=True)
        problem = None if flat is None or flat.flipped_faces == 0 else \
            f"its flattening folds ({flat.flipped_faces} faces turned over)"
    except ScanpostError as exc:
        flat, path, problem = None, None, exc.problem
    if problem is not None and depth < 3:
        pieces = split_by_normals(part, faces)
        if len(pieces) > 1:
            results = [_plan_patch(part, p, mesh, s, timings, planned, notes, depth + 1) for p in pieces]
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
    from .geometry.mesh import surface_of
    from .planning.fill import groups, plan_fills
    from .planning.ordering import concatenate
    from .scanner.simulate import sample_spacing, simulate

    cov = simulate(mesh, scannable, concatenate(paths, list(range(len(paths)))), s.scanner)
    smp = cov.samples
    part_face = np.flatnonzero(seg.scannable)[smp.face]  # sample → face of the part
    missed = (cov.sample_passes == 0) & ~seg.occluded[part_face]
    found = groups(smp.points, smp.normals, smp.weight, missed, sample_spacing(scannable), FILL_MIN_AREA)
    if not found:
        return []
    clear = _fov_clear(mesh, s.scanner)
    cands = plan_fills(smp.points, found, s.scanner, s.interval, clear, s.strategy)
    if not cands:
        return []
    trial = simulate(mesh, scannable, concatenate([p for p, _ in cands], list(range(len(cands)))), s.scanner)
    pairs = trial.sample_pass_pairs
    out = []
    for k, (path, members) in enumerate(cands):
        ids = np.concatenate([found[m].ids for m in members])
        got = np.isin(ids, pairs[pairs[:, 0] == k, 1])
        gain = smp.weight[ids][got].sum()
        if gain >= FILL_GAIN * smp.weight[ids].sum() and gain >= FILL_WORTH * scannable.area:
            faces = np.unique(part_face[ids])
            out.append((surface_of(part, faces), None, path))
    return out


def _plan_small(part, small: list[np.ndarray], mesh: Mesh, s: PlanSettings, timings: dict[str, float],
                planned: list, notes: list, min_area: float) -> None:
    """The patches smaller than a footprint: each is left to the passes planned so far where
    they digitize ``COVERED_BY_OTHERS`` of it (simulated); otherwise the largest left is
    planned (at least ``min_area``, m²) and the rest judged again with its passes."""
    from .geometry.mesh import surface_of
    from .planning.ordering import concatenate
    from .scanner.simulate import simulate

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
        _plan_patch(part, small[i], mesh, s, timings, planned, notes)
        new = [p for _, _, p in planned[before:]]
    for i in sorted(todo):
        why = "covered by the passes of other patches" if share[i] >= COVERED_BY_OTHERS else \
            "smaller than a laser footprint and not covered by the passes of other patches"
        notes.append((surface_of(part, small[i]), f"{why} ({100 * share[i]:.0f} % digitized by them)"))


def plan_report(plan: Plan) -> dict:
    """The plan's figures as a JSON-ready dict (lengths in mm, areas in mm²)."""
    from . import __version__
    from .planning.metrics import link_length, pass_spacing, scan_length

    s, flat, path = plan.settings, plan.flattening, plan.path
    spacing = pass_spacing(path)

    r = _rounded
    return {
        "scanpost_version": __version__,
        "part": os.path.basename(plan.surface.source),
        "strategy": s.strategy,
        "scanner": s.scanner.name,
        "surface_faces": int(len(plan.surface.faces)),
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
        "bridge_mm": r(s.max_bridge * 1e3),
        "passes": path.n_passes,
        "segments": len(path.runs()),
        "points": int(len(path.position)),
        "path_length_mm": r(scan_length(path) * 1e3, 3),
        "link_length_mm": r(link_length(path) * 1e3, 3),
        "pass_spacing_mean_mm": r(spacing.mean * 1e3, 4),
        "pass_spacing_cv": r(spacing.cv, 6),
        **(_isovscan_beside(plan) if s.strategy == "adaptive" else {}),
        "up": None if plan.up is None else [r(float(x), 6) for x in plan.up],
        "beam_tilt_cap_deg": None if plan.tilt_cap is None else r(math.degrees(plan.tilt_cap), 3),
        "unreachable_passes": 0 if plan.dropped is None else plan.dropped.n_passes,
        "scannable_area_mm2": r(plan.surface.area * 1e6, 3),
        "patches": [{"patch": i + 1, "faces": int(len(p.surface.faces)),
                     "area_mm2": r(p.surface.area * 1e6, 3),
                     "view": [r(float(x), 6) for x in p.view], "passes": p.passes,
                     "e_lscm": r(p.flattening.e_lscm, 9) if p.flattening else None,
                     **({"fill": True} if p.fill else {}),
                     **({"note": p.note} if p.note else {})} for i, p in enumerate(plan.patches)],
    }


def _fov_clear(mesh: Mesh, scanner: Scanner):
    """For bridging, run-ons and fill passes: a point (with its beam axis) is clear when, from
    the scanner origin (the standoff back along the beam), the part is no nearer than the near
    end of the field of view — a pass may cross a boss lower than d* − d_min, whose top it then
    digitizes, but the scanner never comes down onto the part."""
    def clear(points: np.ndarray, beam: np.ndarray) -> np.ndarray:
        from .geometry.rays import first_hits

        return first_hits(mesh, points - scanner.standoff * beam, beam) >= scanner.distance_min
    return clear


def _rounded(x: float | None, digits: int = 6) -> float | None:
    """A report number: rounded, or None where there is none (or it is not finite)."""
    return None if x is None or not math.isfinite(x) else float(round(x, digits))


def _isovscan_beside(plan: Plan) -> dict:
    """Plain ISOvScan's pass spacing on the same surface (gaps bridged the same way), to show
    beside the adaptive one (plans of one flattened patch)."""
    from .planning.metrics import pass_spacing
    from .planning.passes import bridge_gaps, isovscan

    if plan.flattening is None or len(plan.patches) > 1:
        return {"isovscan_pass_spacing_mean_mm": None, "isovscan_pass_spacing_cv": None}
    s = plan.settings
    plain = pass_spacing(bridge_gaps(isovscan(plan.surface, plan.flattening, s.scanner, s.interval),
                                     s.max_bridge, clear=_fov_clear(plan.mesh, s.scanner)))
    return {"isovscan_pass_spacing_mean_mm": _rounded(plain.mean * 1e3, 4),
            "isovscan_pass_spacing_cv": _rounded(plain.cv, 6)}


@dataclasses.dataclass(frozen=True)
class RobotPlan:
    """A plan carried into joint space: the robot, the cell, the tool and the joint path.

    tool: (4, 4) flange → TCP, m. placement: how the part was placed, in words.
    """

    plan: Plan
    robot: object  # postproc.robot.arm.Robot (kept loose to avoid importing Pinocchio here)
    cell: object   # postproc.robot.cell.Cell
    tool: np.ndarray
    joints: JointPath
    placement: str


def plan_robot(plan: Plan, robot_model: str, cell=None,
               timings: dict[str, float] | None = None, path: ScanPath | None = None) -> RobotPlan:
    """Solve the IK of a plan on a robot in a cell (default cell: automatic placement).

    path: the path to solve, by default the plan's own (the conditioned path for timing).
    """
    from .robot.arm import load_robot
    from .robot.branches import solve_path
    from .robot.cell import Cell, default_mount, translation
    from .robot.links import backoffs
    from .robot.placement import place_part

    timings = plan.timings if timings is None else timings
    cell = Cell() if cell is None else cell
    with stage("robot", timings):
        robot = load_robot(cell.robot_model if robot_model is None else robot_model)
    mount = cell.mount if cell.mount is not None else default_mount(robot.dialect == "krl")
    tool = mount @ translation(0.0, 0.0, plan.settings.scanner.standoff)
    home = cell.home
    if home is not None and ((home < robot.limits.lower) | (home > robot.limits.upper)).any():
        j = int(np.flatnonzero((home < robot.limits.lower) | (home > robot.limits.upper))[0])
        raise InputError(f"the cell's home puts joint {j + 1} at {math.degrees(home[j]):.1f}°, "
                         f"outside its limits {math.degrees(robot.limits.lower[j]):.1f}°.."
                         f"{math.degrees(robot.limits.upper[j]):.1f}°", stage="cell", joint=j + 1)
    part = cell.part_in_base()
    path = path or plan.path
    up = plan.up if plan.up is not None else -_mean_beam(path, plan.surface)
    top = float((plan.mesh.vertices @ up).max())
    links = backoffs(path, up, top, cell.motion.approach, cell.motion.clearance)
    with stage("ik", timings, plan.surface.source):
        if part is None:
            placement, joints = place_part(robot, path, tool, cell.motion, home, links, up)
            where = f"placed automatically ({placement.feasible} of {placement.tried} scored " \
                    f"placements reach every pass): {placement.description}"
        else:
            joints = solve_path(robot, path, part, tool, cell.motion, home, links)
            where = "placed as the cell file says"
    return RobotPlan(plan=plan, robot=robot, cell=cell, tool=tool, joints=joints, placement=where)


def robot_report(rp: RobotPlan) -> dict:
    """Figures of the joint path (lengths mm, angles deg) for JSON reports."""
    j = rp.joints
    lim = rp.robot.limits
    steps = np.abs(np.diff(j.q, axis=0))
    same_pass = np.diff(j.pass_index) == 0
    margins = np.minimum(j.q - lim.lower, lim.upper - j.q).min(axis=0)

    def mm(t: np.ndarray) -> list[list[float]]:
        out = np.array(t, float)
        out[:3, 3] *= 1e3
        return (np.round(out, 9) + 0.0).tolist()

    return {
        "robot_model": rp.robot.name,
        "placement": rp.placement,
        "part_pose": mm(j.part_pose),
        "tool_pose": mm(rp.tool),
        "configurations": sorted({int(c) for c in j.config}),
        "laser_flipped_passes": sorted({int(p) + 1 for p in np.unique(j.pass_index[j.flipped])}),
        "joint_limit_margin_deg": [round(math.degrees(float(m)), 3) for m in margins],
        "wrist_singularity_margin_deg": round(math.degrees(float(j.wrist.min())), 3),
        "max_joint_step_in_pass_deg": round(math.degrees(float(steps[same_pass].max())), 3)
        if same_pass.any() else 0.0,
    }


@dataclasses.dataclass(frozen=True)
class TimedPlan:
    """The plan smoothed (``toolpath``), solved on the robot (``robot_plan``) and timed."""

    robot_plan: RobotPlan
    toolpath: object   # postproc.motion.conditioning.ToolPath
    trajectory: object  # postproc.motion.timing.Trajectory
    timing: object     # postproc.motion.timing.TimingSettings


def scan_speed_of(scanner: Scanner) -> float:
    """The scanner's natural scan speed: frame rate × line pitch, m/s."""
    return scanner.frame_rate * scanner.line_pitch


#: leans of the beam axis from straight down tried, in turn, when no placement reaches the path
TILT_CAPS = (math.radians(60.0), math.radians(45.0))


def solve_reachable(plan: Plan, robot_model: str | None, cell=None, to_path=None,
                    timings: dict[str, float] | None = None):
    """Place the part and solve the IK, remedying a path that no placement reaches: first the
    beam axes are turned to lean at most 60°, then 45°, from straight down
    (:func:`~postproc.planning.passes.tilt_towards`); then, for a whole-part plan, the passes
    that are still out of reach are left out (``Plan.dropped``, reported as unreachable).

    to_path: plan → (the path to solve, anything to return with it), e.g. the conditioning
    (default: the plan's own path). Returns (plan as solved, to_path's second value, RobotPlan).
    """
    from .planning.passes import tilt_towards
    from .robot.placement import PlacementError

    to_path = to_path or (lambda p: (p.path, None))
    up = plan.up if plan.up is not None else -_mean_beam(plan.path, plan.surface)
    failure = None
    for cap in (None,) + TILT_CAPS:
        tried = plan if cap is None else dataclasses.replace(
            plan, path=tilt_towards(plan.path, up, cap), tilt_cap=cap)
        path, extra = to_path(tried)
        try:
            return tried, extra, plan_robot(tried, robot_model, cell, timings, path=path)
        except PlacementError as exc:
            failure = failure or exc
            last = (tried, exc)
    tried, exc = last
    left = sorted(set(exc.unreachable))
    if plan.segmentation is None or not left or len(left) >= tried.path.n_passes:
        raise failure
    kept = _drop_passes(tried, left)
    log.warning("%s: placement: %s; leaving %d of %d passes out (their area is reported as "
                "unreachable)", os.path.basename(plan.surface.source), exc.problem, len(left),
                tried.path.n_passes)
    path, extra = to_path(kept)
    return kept, extra, plan_robot(kept, robot_model, cell, timings, path=path)


def _drop_passes(plan: Plan, passes: list[int]) -> Plan:
    """The plan without ``passes`` (0-based), the others renumbered; they go to ``dropped``."""
    path = plan.path
    out = np.isin(path.pass_index, passes)

    def subset(rows: np.ndarray) -> ScanPath:
        pas = path.pass_index[rows]
        _, new = np.unique(pas, return_inverse=True)
        return dataclasses.replace(
            path, position=path.position[rows], laser_dir=path.laser_dir[rows], beam_axis=path.beam_axis[rows],
            pass_index=new.astype(np.int64), segment_index=path.segment_index[rows],
            on_part=None if path.on_part is None else path.on_part[rows],
            patch_index=None if path.patch_index is None else path.patch_index[rows])

    kept = subset(np.flatnonzero(~out))
    patches = []
    for i, p in enumerate(plan.patches):
        n = len(np.unique(kept.pass_index[kept.patch_index == i])) if kept.patch_index is not None else p.passes
        note = p.note if n == p.passes else \
            (p.note or (f"{p.passes - n} of its {p.passes} passes out of reach" if n else "out of reach"))
        patches.append(dataclasses.replace(p, passes=n, note=note))
    return dataclasses.replace(plan, path=kept, patches=tuple(patches), dropped=subset(np.flatnonzero(out)))


def plan_timed(plan: Plan, robot_model: str, cell=None, conditioning=None,
               scan_speed: float | None = None, override: float = 1.0,
               rate: float = 250.0) -> TimedPlan:
    """Condition the path, solve the IK on it (:func:`solve_reachable`), and time it
    (TOPP-RA + ruckig). The plan as solved is ``TimedPlan.robot_plan.plan``."""
    from .motion.conditioning import Conditioning, condition
    from .motion.timing import TimingSettings, time_path

    timings = plan.timings
    settings = TimingSettings(scan_speed=scan_speed or scan_speed_of(plan.settings.scanner),
                              override=override, rate=rate)
    cond = conditioning or Conditioning()
    if cond.run_in is None:  # enough to reach scan speed at 1 m/s²; doubled below if short
        v = settings.scan_speed
        cond = dataclasses.replace(cond, run_in=max(2e-3, v * v / (2 * 1.0)))

    def conditioned(p: Plan):
        with stage("conditioning", timings, p.surface.source):
            tp = condition(p.path, cond)
        return tp.path, tp

    plan, toolpath, rp = solve_reachable(plan, robot_model, cell, conditioned, timings)
    placement = rp.placement
    for _ in range(6):  # lengthen the run-in until every run is at speed when the laser starts
        with stage("timing", timings, plan.surface.source):
            traj = time_path(rp.robot, rp.joints, toolpath.arc, toolpath.scanning, settings,
                             rp.cell.motion.approach)
        if not traj.short_run_in:
            break
        cond = dataclasses.replace(cond, run_in=2 * cond.run_in)
        # a longer run-in keeps the part where the search put it, if the arm still reaches it
        fixed = dataclasses.replace(rp.cell, part=rp.cell.base @ rp.joints.part_pose)
        _, toolpath = conditioned(plan)
        try:
            rp = dataclasses.replace(plan_robot(plan, robot_model, fixed, timings, path=toolpath.path),
                                     placement=placement)
        except CheckError:
            if cell is not None and cell.part is not None:
                raise
            plan, toolpath, rp = solve_reachable(plan, robot_model, cell, conditioned, timings)
            placement = rp.placement
    return TimedPlan(robot_plan=rp, toolpath=toolpath, trajectory=traj, timing=settings)


def timing_report(tp: TimedPlan) -> dict:
    """Cycle time, its lower bound, speeds and the peak joint loads as fractions of limits."""
    traj, rp = tp.trajectory, tp.robot_plan
    lim = rp.robot.limits
    k = tp.timing.override

    def peak(x: np.ndarray, limit: np.ndarray) -> list[float]:
        return [round(float(v), 4) for v in np.abs(x).max(axis=0) / limit]

    link = [m for m in traj.moves if m.kind == "link"]
    jerk_link = np.zeros(6)
    if link:
        sel = np.zeros(len(traj.t), dtype=bool)
        for m in link:
            sel |= (traj.t > m.start + 2 / tp.timing.rate) & (traj.t < m.start + m.duration - 2 / tp.timing.rate)
        if sel.any():
            jerk_link = np.abs(traj.jerk[sel]).max(axis=0)
    return {
        "cycle_time_s": round(float(traj.cycle_time), 3),
        "cycle_time_lower_bound_s": round(float(traj.lower_bound), 3),
        "run_in_mm": round(tp.toolpath.run_in * 1e3, 3),
        "scan_speed_mm_s": round(tp.timing.scan_speed * 1e3, 3),
        "override": k,
        "sample_rate_hz": tp.timing.rate,
        "joint_velocity_limits": [round(float(v), 6) for v in lim.velocity * k],
        "joint_acc_limits": [round(float(v), 6) for v in lim.acceleration * k],
        "joint_jerk_limits": [round(float(v), 6) for v in lim.jerk * k],
        "peak_velocity_fraction": peak(traj.qd, lim.velocity * k),
        "peak_acceleration_fraction": peak(traj.qdd, lim.acceleration * k),
        "peak_jerk_fraction_linking_moves": [round(float(v), 4) for v in jerk_link / (lim.jerk * k)],
        "smoothing_deviation_mm": round(tp.toolpath.deviation_position * 1e3, 4),
        "smoothing_deviation_deg": round(math.degrees(tp.toolpath.deviation_angle), 4),
        "slow_scanning": [{"pass": p, "segment": s, "from_mm": a, "to_mm": b} for p, s, a, b in traj.slow],
        "scanner_events": [{"t_s": round(t, 4), "on": on, "pass": p, "segment": s}
                           for t, on, p, s in traj.events],
    }


def simulation_report(plan: Plan, path: ScanPath | None = None, scanning: np.ndarray | None = None,
                      max_view_angle: float = math.radians(60.0), frame_spacing: float | None = None):
    """Simulate the digitizing of the plan's path (or ``path``, with the laser on where
    ``scanning``; laser frames ``frame_spacing`` m apart) on the plan's surface and return
    (coverage, metrics): the coverage metrics, the area left undigitized by reason
    (``uncovered_area_mm2``: the simulator's reasons; area not swept on faces of no planned
    patch counts as ``not in any patch``) and each patch's share digitized."""
    from .scanner.simulate import NOT_SWEPT, REASONS, SimSettings, coverage_metrics, simulate

    path = plan.path if path is None else path
    cov = simulate(plan.mesh, plan.surface, path, plan.settings.scanner,
                   SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing), scanning)
    metrics = coverage_metrics(plan.surface, path, cov)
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
    if plan.dropped is not None:  # what the passes left out of reach would have digitized
        lost = simulate(plan.mesh, plan.surface, plan.dropped, plan.settings.scanner,
                        SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing))
        why[missed & (lost.sample_passes > 0)] = "unreachable"
    uncovered = {k: 0.0 for k in ("not swept", "not in any patch", "unreachable", "occluded", "out of range",
                                  "view angle")}
    for k in uncovered:
        uncovered[k] = round(float(w[missed & (why == k)].sum()) * 1e6, 3)
    patch_area = np.bincount(sample_patch + 1, weights=w, minlength=len(plan.patches) + 1)[1:]
    patch_done = np.bincount(sample_patch + 1, weights=w * ~missed, minlength=len(plan.patches) + 1)[1:]
    metrics = {k: (round(v, 6) if isinstance(v, float) else v) for k, v in metrics.items()}
    metrics["uncovered_area_mm2"] = uncovered
    metrics["patch_coverage"] = [round(float(d / a), 6) if a > 0 else None for d, a in zip(patch_done, patch_area)]
    return cov, metrics


def plan_figure(plan: Plan, cov, title: str = "") -> bytes:
    """The plan's figure (:func:`~postproc.export.coverage_figure`): seen along the part's up
    for whole-part plans, faces coloured by patch, fill passes dashed."""
    from .export import coverage_figure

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
                           fill=fills)


def report_with_coverage(report: dict, metrics: dict) -> dict:
    """The plan report with the simulated figures, each patch's coverage inside its entry."""
    out = {**report, **{k: v for k, v in metrics.items() if k != "patch_coverage"}}
    out["patches"] = [{**p, "coverage": c} for p, c in zip(report["patches"], metrics["patch_coverage"])]
    return out
