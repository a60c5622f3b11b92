"""The plan's settings and result, stage timing and errors, and the planning of one surface
(flattening, passes, bridges) that both the one-surface and the whole-part plans use."""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import time
from collections.abc import Iterator

import numpy as np

from .. import signals
from ..config import validate_scanner
from ..errors import InputError, ScanpostError
from ..geometry.cad import TESSELLATION_RANGE
from ..geometry.flatten import flatten
from ..geometry.memo import per_mesh
from ..geometry.rays import first_hit_faces
from ..geometry.segment import unit_up
from ..geometry.simplify import PLAN_FACES, PLAN_FACES_RANGE
from ..geometry.units import SCALE_RANGE, UNITS
from ..model import Flattening, Mesh, Patch, Scanner, ScanPath, Surface
from ..planning.adaptive import adaptive
from ..planning.bridging import bridge_gaps, overscan
from ..planning.clearance import clear_housing, keep_clear, tilt_towards
from ..planning.orientation import MODES, orient
from ..planning.passes import isovscan, zigzag
from ..robot.housing import PLAN_TABLE_MARGIN, housing_clear, table_under
from ..scanner.simulate import SimSettings, overlap_obtained, sample_spacing, simulate

STRATEGIES = ("isovscan", "zigzag", "adaptive")
VIEWS = ("all", "up")

#: the planner keeps the housing this much farther from the part than the clearance checked
#: on the timed trajectory, m: the smoothing and the run-in and run-out move it a little
PLAN_MARGIN = 0.003


@dataclasses.dataclass(frozen=True)
class PlanSettings:
    """Everything the planner needs besides the part.

    scanner: the scanner (SI units). strategy: one of ``STRATEGIES``.
    pass_interval: I3D in m, or None for Lopt·(1 − overlap) — narrowed, with the
    "visibility" orientation, where the strips the passes digitize overlap less than asked
    for (:func:`corrected_intervals`).
    view: direction from the part towards the scanner, for selecting a face of a closed part.
    max_angle: radians, the selection cone around ``view``.
    units: length unit of a mesh file (None: mm; a STEP or IGES file declares its own).
    scale: a factor on the part file's coordinates, beside the units (``SCALE_RANGE``).
    tessellation: chordal tolerance of a CAD file's tessellation, m (None: 0.1 mm).
    flatten_always: compute the LSCM flattening even for the zigzag (e.g. for ``--uv-mesh``).
    bridge: largest gap in a pass (m) that is scanned straight across (holes, notches) rather
    than splitting the pass; None: twice the laser width; 0: never.
    up: direction from the part towards the scanner for whole-part plans (the part rests with
    it up); None: +z of the file. Without ``view``, closed parts, meshes of several pieces
    and sheets that wrap round are planned whole, in patches; ``up`` asks for that on an
    open sheet too. clearance: how far the scanner's housing keeps from the part while
    scanning, m (the cell's [collision] clearance_mm); points nearer are not scanned.
    margin: how much farther than ``clearance`` the planner keeps the housing from the part,
    m (the smoothing turns the scanner a little; the main command widens it where the timed
    trajectory still comes too near the part). table_margin: the same from the table (widened
    where the timed trajectory still comes too near the table); a view sees a wall's foot only
    where the housing keeps ``clearance + table_margin`` above it. patch_margins: (patch,
    margin) pairs, the ``margin`` of those patches of a whole-part plan (their index in the
    segmentation's order): the main command widens it for the patches whose scanning still
    came too near the part.
    plan_faces: a mesh of more faces is planned on a copy simplified to this many
    (:mod:`~postproc.geometry.simplify`); 0: on the mesh as read.
    views: a whole-part plan's views (``VIEWS``): "all" (every side the scanner can reach,
    each patch from its own view, :mod:`~postproc.planning.views`) or "up" (only the faces
    within ``max_angle`` of up, seen from above). skip_faces: faces of the mesh as read (their
    indices) that no view is planned for: digitized in an earlier set-up
    (:mod:`~postproc.pipeline.setups`). rest: how ``up`` was chosen, in words, where the
    planner chose it (:func:`~postproc.planning.views.choose_rest`); "" where it was given.
    choose_rest: where ``up`` is None, a closed part rests on the pose
    :func:`~postproc.planning.views.choose_rest` chooses (its file's own where that rests on a
    table and no stable pose scores clearly better); False: as its file has it (+z up).
    orientation: "visibility" (the scanner turned to see the most of its whole laser line,
    :mod:`~postproc.planning.orientation`; ISOvScan and adaptive) or "normal" (the paper's:
    the beam along the surface normal at the driven point). The zigzag keeps its constant
    orientation either way.
    """

    scanner: Scanner = Scanner()
    strategy: str = "isovscan"
    pass_interval: float | None = None
    view: tuple[float, float, float] | None = None
    max_angle: float = math.radians(60.0)
    units: str | None = None
    scale: float = 1.0
    flatten_always: bool = False
    bridge: float | None = None
    up: tuple[float, float, float] | None = None
    clearance: float = 0.005
    tessellation: float | None = None
    margin: float = PLAN_MARGIN
    table_margin: float = PLAN_MARGIN
    patch_margins: tuple[tuple[int, float], ...] = ()
    orientation: str = "visibility"
    plan_faces: int = PLAN_FACES
    views: str = "all"
    skip_faces: tuple[int, ...] = ()
    rest: str = ""
    choose_rest: bool = True

    def validate(self) -> PlanSettings:
        validate_scanner(self.scanner)
        if self.units is not None and self.units not in UNITS:
            raise InputError(f"unknown units {self.units!r}; choose one of {', '.join(UNITS)}", stage="settings")
        if not (math.isfinite(self.scale) and SCALE_RANGE[0] <= self.scale <= SCALE_RANGE[1]):
            raise InputError(f"--scale must be {SCALE_RANGE[0]:g} to {SCALE_RANGE[1]:g}, not {self.scale:g}",
                             stage="settings")
        lo, hi = TESSELLATION_RANGE
        if self.tessellation is not None and not (math.isfinite(self.tessellation) and lo <= self.tessellation <= hi):
            raise InputError(f"--tessellation must be {lo * 1e3:g} to {hi * 1e3:g} mm, not "
                             f"{self.tessellation * 1e3:g} mm", stage="settings")

        if self.orientation not in MODES:
            raise InputError(f"unknown orientation {self.orientation!r}; choose one of {', '.join(MODES)}",
                             stage="settings")
        if self.views not in VIEWS:
            raise InputError(f"unknown views {self.views!r}; choose one of {', '.join(VIEWS)}", stage="settings")
        if self.strategy not in STRATEGIES:
            raise InputError(f"unknown strategy {self.strategy!r}; choose one of "
                             f"{', '.join(STRATEGIES)}", stage="settings")
        lo, hi = max(1e-4, 0.01 * self.scanner.laser_width), 10.0 * self.scanner.laser_width
        if self.pass_interval is not None and not (math.isfinite(self.pass_interval)
                                                   and lo <= self.pass_interval <= hi):
            raise InputError(f"the pass interval (--pass-interval) must be {lo * 1e3:g} to {hi * 1e3:g} mm "
                             f"(1 % to 10 times the laser width, at least 0.1 mm), not "
                             f"{self.pass_interval * 1e3:g} mm", stage="settings")
        if self.bridge is not None and not (math.isfinite(self.bridge) and 0 <= self.bridge <= 1.0):
            raise InputError(f"--bridge must be 0 to 1000 mm, not {self.bridge * 1e3:g} mm", stage="settings")
        if not (0 < self.max_angle <= math.pi):
            raise InputError(f"--max-angle must be in (0, 180] degrees, not "
                             f"{math.degrees(self.max_angle):g}", stage="settings")
        if self.up is not None:
            unit_up(self.up)
        for name, value in (("", self.margin), (" from the table", self.table_margin),
                            *((f" of patch {i + 1}", m) for i, m in self.patch_margins)):
            if not (0.0 <= value <= 0.05):
                raise InputError(f"the planner's housing margin{name} must be 0 to 50 mm, not {value * 1e3:g} mm",
                                 stage="settings")
        if not (0.0 <= self.clearance <= 0.1):
            raise InputError(f"the clearance ([collision] clearance_mm) must be 0 to 100 mm, not "
                             f"{self.clearance * 1e3:g} mm", stage="settings")

        lo, hi = PLAN_FACES_RANGE
        if self.plan_faces != 0 and not lo <= self.plan_faces <= hi:
            raise InputError(f"--plan-faces must be 0 or {lo} to {hi}, not {self.plan_faces}", stage="settings")
        if self.view is not None and self.up is not None:
            raise InputError("--view plans one patch and --up the whole part: give one of them",
                             stage="settings")
        return self

    def for_patch(self, index: int) -> PlanSettings:
        """These settings for patch ``index`` of a whole-part plan: its own margin, if it has one."""
        own = dict(self.patch_margins)
        return self if index not in own else dataclasses.replace(self, margin=own[index], patch_margins=())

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
    the part's up for placement (None: the path's mean beam axis reversed). paper: the plan
    is the one ``orientation="normal"`` gives (the whole-line orientation changed nothing).
    rest: how a whole part's resting pose was chosen, in words; rest_poses: the poses scored
    (:func:`~postproc.planning.views.choose_rest`; dicts).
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
    solid: Mesh | None = None
    collided: ScanPath | None = None
    paper: bool = False
    rest: str = ""
    rest_poses: tuple = ()


#: called with each stage's name when it starts (the CLI's progress bar listens here)
progress: contextvars.ContextVar = contextvars.ContextVar("scanpost_progress", default=None)


@contextlib.contextmanager
def stage(name: str, timings: dict[str, float] | None = None, file: str | None = None) -> Iterator[None]:
    """Time a stage and fill the stage name (and file) into any ScanpostError it raises."""
    signals.checkpoint()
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


def plan_surface(surface: Surface, mesh: Mesh, settings: PlanSettings,
                  timings: dict[str, float], run_on: bool = False, up: np.ndarray | None = None,
                  view: tuple[np.ndarray, float] | None = None
                  ) -> tuple[Flattening | None, ScanPath, ScanPath | None, bool]:
    """Flatten one surface if the strategy needs it and plan its passes (gaps bridged).
    run_on: prolong the pass ends over the outline where the surface beside them reaches on
    (:func:`~postproc.planning.bridging.overscan`) with every strategy, not only the adaptive one:
    patches cut out of a whole part have notched outlines. Where the scanner's housing would
    come nearer the part than ``settings.clearance`` the scanner leans away
    (:func:`~postproc.planning.clearance.lean_clear`); the points no lean clears are left out,
    the runs split there, and returned third (None where there are none). up: a whole part's
    up as it rests on the table, which the housing keeps clear of too; None (one surface, the
    paper's case): the part only. view: (direction part → scanner (3,), cap rad): the beam
    axes are turned to lean at most the cap from the view (0: held along it) before anything
    is judged (:func:`~postproc.planning.clearance.tilt_towards`). With ``settings.orientation``
    "visibility" (ISOvScan and adaptive; the zigzag keeps its constant orientation) the paper's plan, the same passes
    turned to see their whole line (:func:`~postproc.planning.orientation.orient`) and both
    again with the passes across the flattened outline's long side are simulated: the one that
    digitizes the most is kept (:func:`best_of`), the paper's where it digitizes ``ENOUGH``.
    Then, without ``settings.pass_interval``, where the strips that plan's passes digitize
    overlap less than ``Scanner.overlap``
    (:func:`~postproc.scanner.simulate.overlap_obtained`), the same plan with the interval
    narrowed to give it (:func:`corrected_intervals`), where that digitizes as much. The
    fourth value is True where the plan returned is the paper's orientation's plan."""
    src = mesh.source
    flat = None
    if settings.strategy in ("isovscan", "adaptive") or settings.flatten_always:
        with stage("flatten", timings, src):
            flat = flatten(surface)
    with stage("passes", timings, src):
        clear = fov_clear(mesh, settings.scanner)
        housing = housing_check(mesh, up, settings)

    made: dict[tuple[bool, float, float | None], ScanPath] = {}

    def passes(across: bool, interval: float, band: float | None = None) -> ScanPath:
        if (across, interval, band) in made:
            return made[across, interval, band]
        with stage("passes", timings, src):
            if settings.strategy == "isovscan":
                path = isovscan(surface, flat, settings.scanner, interval, across=across, band=band)
            elif settings.strategy == "adaptive":
                path = adaptive(surface, flat, settings.scanner, interval, settings.max_bridge, across=across,
                                band=band)
            else:
                path = zigzag(surface, settings.scanner, interval)
            if view is not None:
                path = tilt_towards(path, view[0], view[1])
            path = keep_clear(path, clear, step=2e-3)
            path = bridge_gaps(path, settings.max_bridge, clear=clear)
            if settings.strategy == "adaptive" or run_on:  # passes that meet the outline at a slant
                path = overscan(path, surface, clear=clear)
            made[across, interval, band] = path
            return path

    def housed(path: ScanPath) -> tuple[ScanPath, ScanPath | None]:
        with stage("passes", timings, src):
            return clear_housing(path, housing)

    def option(across: bool, turned: bool, interval: float, band: float | None = None
               ) -> tuple[ScanPath, ScanPath | None]:
        """The passes along (or across) the outline's long side, turned or not."""
        path = passes(across, interval, band)
        if turned:
            with stage("orient", timings, src):
                path = orient(path, mesh, settings.scanner, clear=clear, housing=housing).path
        return housed(path)

    paper = option(False, False, settings.interval)
    if settings.orientation != "visibility" or settings.strategy == "zigzag":  # the zigzag's is constant
        return (flat, *paper, True)
    with stage("orient", timings, src):
        done, cov = digitized(mesh, surface, [paper[0]], settings.scanner)
    kinds = [(False, False)]
    options = [paper]
    if done[0] < ENOUGH * surface.area:  # else the paper's plan leaves (almost) nothing to see
        # the whole-line orientation's, with the passes along and across the flattened
        # outline's long side: the one that digitizes the most (by ORIENT_GAIN), the paper's before
        kinds += [(False, True), (True, False), (True, True)]
        options += [option(a, t, settings.interval) for a, t in kinds[1:]]
        with stage("orient", timings, src):
            more, more_cov = digitized(mesh, surface, [p for p, _ in options[1:]], settings.scanner)
        done, cov = np.r_[done, more], cov + more_cov
    best = best_of(done, [p.n_passes for p, _ in options], surface.area)
    if settings.pass_interval is not None or cov[best] is None:  # the user's interval is kept
        return (flat, *options[best], best == 0)
    # where the strips overlap less than asked for, a narrower interval (with a pass more, or
    # halfway, where that digitizes less); else the interval stays

    got = overlap_obtained(options[best][0], cov[best])
    for interval, band in corrected_intervals(settings.interval, settings.scanner.overlap, got):
        again = option(*kinds[best], interval, band=band)
        with stage("orient", timings, src):
            area = digitized(mesh, surface, [again[0]], settings.scanner)[0][0]
        if area >= done[best] - ORIENT_GAIN * surface.area:  # never at the cost of coverage
            return (flat, *again, False)
    return (flat, *options[best], best == 0)


#: the pass interval is set again from the effective width where that gives one at least
#: this share narrower, by at most the factor INTERVAL_MIN
INTERVAL_TOLERANCE, INTERVAL_MIN = 0.03, 0.5


def corrected_intervals(interval: float, overlap: float, obtained: float | None
                        ) -> list[tuple[float, float]]:
    """(interval, band) to try instead of ``interval`` (m) where the strips overlap
    ``obtained`` (:func:`~postproc.scanner.simulate.overlap_obtained`; None: not known), less
    than the ``overlap`` asked for: their width is w = interval / (1 − obtained), and
    w · (1 − overlap) (at least ``INTERVAL_MIN`` times ``interval``) gives the overlap asked
    for, with the band w setting how many passes cover the part; then the same interval with
    one pass more (the band w · overlap: where the outer passes, nearer, would leave the
    outline's flanks); then halfway to it. None where the interval would narrow by less than
    ``INTERVAL_TOLERANCE``. The passes are never spread wider than ``interval`` (the paper's
    Lopt · (1 − overlap)): where the strips digitize more than Lopt, the overlap obtained is
    more than the one asked for."""
    if obtained is None or not (math.isfinite(obtained) and 0.0 <= obtained < 1.0):
        return []
    width = interval / (1.0 - obtained)
    want = interval * max(width * (1.0 - overlap) / interval, INTERVAL_MIN)
    if want > interval * (1.0 - INTERVAL_TOLERANCE):
        return []
    return [(want, width), (want, width * overlap), (0.5 * (interval + want), width)]


#: the whole-line orientation is kept where it digitizes at least this share more, and this
#: share where it has more passes
ORIENT_GAIN, MORE_PASSES_GAIN = 0.001, 0.01
#: the paper's plan is kept without trying others where it digitizes this share or more
ENOUGH = 0.995
#: the simulations that choose among the plans: samples and laser lines this far apart, m
CHOICE_SPACING = 0.0025


def digitized(mesh: Mesh, surface: Surface, paths: list[ScanPath], scanner: Scanner):
    """The area of ``surface`` each of ``paths`` digitizes in the simulator, m² (samples and
    laser lines ``CHOICE_SPACING`` apart: to compare plans), and each one's
    :class:`~postproc.scanner.simulate.Coverage` (None for an empty path)."""
    spacing = max(CHOICE_SPACING, sample_spacing(surface, SimSettings(max_samples=100_000)))
    area = np.zeros(len(paths))
    covs = []
    for i, p in enumerate(paths):
        cov = None
        if len(p.position):
            cov = simulate(mesh, surface, p, scanner, SimSettings(sample_spacing=spacing, frame_spacing=CHOICE_SPACING))
            area[i] = float(cov.samples.weight[cov.sample_passes > 0].sum())
        covs.append(cov)
    return area, covs


def best_of(area: np.ndarray, passes: list[int], total: float) -> int:
    """Which plan to keep: the first (the paper's) unless another digitizes ``ORIENT_GAIN``
    of the ``total`` area more — ``MORE_PASSES_GAIN`` more where it has more passes (a pass
    run twice costs its cycle time); among those within ``ORIENT_GAIN`` of the best of them,
    the one with the fewest passes (``area``: what each digitizes, m²). The orientation is
    judged by what it digitizes, not by its own footprints."""
    need = np.array([(MORE_PASSES_GAIN if n > passes[0] else ORIENT_GAIN) * total for n in passes])
    ok = np.flatnonzero(area >= area[0] + need)
    if not len(ok):
        return 0
    near = ok[area[ok] >= area[ok].max() - ORIENT_GAIN * total]
    return int(min(near, key=lambda i: (passes[i], -area[i], i)))


def mean_beam(path: ScanPath | None, surface: Surface) -> np.ndarray:
    """(3,) unit mean beam direction of a path, or the reversed mean normal without one."""
    v = path.beam_axis.sum(axis=0) if path is not None and len(path.position) else -(surface.areas @ surface.normals)
    return v / np.linalg.norm(v)


#: the scanner origin keeps at least this far from the part sideways, m (its housing is not
#: modelled yet: this keeps a pass from running along a wall with the scanner touching it)
SIDE_CLEARANCE = 0.005


def fov_clear(mesh: Mesh, scanner: Scanner):
    """Where the scanner may be, for every planned point, bridges, run-ons and fill passes: a
    point (with its beam axis) is clear when, from the scanner origin (the standoff back along
    the beam), the part is no nearer than the near end of the field of view and the first face
    met ahead, and behind, is met from the front — the scanner is not inside the part (also
    where solids touch with faces on faces), nor behind a surface — and sideways the part is
    ``SIDE_CLEARANCE`` away at least. A
    pass may cross a boss lower than d* − d_min, whose top it then digitizes, but the scanner
    never comes down onto the part. ``mesh``: the part with its faces wound outwards (the
    prepared part)."""
    v, f = mesh.vertices, mesh.faces
    normals = per_mesh(mesh, "normals", lambda: np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]))

    def clear(points: np.ndarray, beam: np.ndarray) -> np.ndarray:
        origin = points - scanner.standoff * beam
        ok = np.ones(len(points), dtype=bool)
        for sign in (1.0, -1.0):  # ahead along the beam, and back from the scanner
            t, face = first_hit_faces(mesh, origin, sign * beam)
            ok &= (face < 0) | (np.einsum("ij,ij->i", normals[np.maximum(face, 0)], sign * beam) < 0)
            if sign > 0:
                ok &= t >= scanner.distance_min
        side = np.cross(beam, [1.0, 0.0, 0.0])
        side[np.linalg.norm(side, axis=1) < 0.5] = np.cross(beam[np.linalg.norm(side, axis=1) < 0.5], [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side, axis=1, keepdims=True)
        for d in (side, -side, np.cross(beam, side), -np.cross(beam, side)):  # not against a wall
            ok &= first_hit_faces(mesh, origin, d)[0] >= SIDE_CLEARANCE
        return ok
    return clear


def housing_check(mesh: Mesh, up: np.ndarray | None, settings: PlanSettings):
    """The planner's check of the scanner's housing (:func:`~postproc.robot.housing.housing_clear`)
    on the part (``mesh``) and, where ``up`` is given, the table under it: the housing kept
    ``clearance + margin`` from the part and ``clearance + table_margin`` from the table (raised
    by the planner's ``PLAN_TABLE_MARGIN``), both plus the mesh's deviation."""
    keep = settings.clearance + settings.margin + mesh.deviation
    lift = PLAN_TABLE_MARGIN + (settings.table_margin - settings.margin)
    body, standoff = settings.scanner.body, settings.scanner.standoff

    def make():
        table = None if up is None else table_under(mesh.vertices, mesh.faces, up, lift)
        return housing_clear(mesh.vertices, mesh.faces, body, standoff, keep, table)
    key = ("housing", None if up is None else np.asarray(up, float).tobytes(), keep, lift, body, standoff)
    return per_mesh(mesh, key, make)  # once per part: every patch asks
