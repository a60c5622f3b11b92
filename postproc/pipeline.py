"""Composition of the stages: mesh → surface → flattening → passes → joint path, with
stage-named errors."""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import os
import time
from collections.abc import Iterator

import numpy as np

from .config import validate_scanner
from .errors import InputError, ScanpostError
from .model import Flattening, JointPath, Mesh, Scanner, ScanPath, Surface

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
    """

    scanner: Scanner = Scanner()
    strategy: str = "isovscan"
    pass_interval: float | None = None
    view: tuple[float, float, float] | None = None
    max_angle: float = math.radians(60.0)
    units: str = "mm"
    flatten_always: bool = False
    bridge: float | None = None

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
    """The planner's result: the surface, its flattening (None if not computed), the path,
    the seconds each stage took (``timings``, for logs; not part of any output file), and
    the part mesh the surface was selected from."""

    surface: Surface
    flattening: Flattening | None
    path: ScanPath
    settings: PlanSettings
    timings: dict[str, float]
    mesh: Mesh | None = None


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
    """Select the surface, flatten it if needed, and plan the passes."""
    from .geometry.flatten import flatten
    from .geometry.mesh import select_surface
    from .planning.passes import adaptive, bridge_gaps, isovscan, overscan, zigzag

    settings.validate()
    timings = {} if timings is None else timings
    src = mesh.source
    with stage("select", timings, src):
        surface = select_surface(mesh, settings.view, settings.max_angle)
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
        path = bridge_gaps(path, settings.max_bridge, clear=_clear_of(mesh, settings.scanner.standoff))
        if settings.strategy == "adaptive":  # its passes meet the outline at a slant
            path = overscan(path, surface)
    return Plan(surface=surface, flattening=flat, path=path, settings=settings, timings=timings,
                mesh=mesh)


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
    }


def _clear_of(mesh: Mesh, standoff: float, tolerance: float = 2e-3):
    """For bridge_gaps: a point is clear when the ray from the scanner (``standoff`` back
    along the beam axis) meets no face of the part more than ``tolerance`` before it."""
    def clear(points: np.ndarray, beam: np.ndarray) -> np.ndarray:
        from .scanner.simulate import first_hits

        return first_hits(mesh, points - standoff * beam, beam) >= standoff - tolerance
    return clear


def _rounded(x: float | None, digits: int = 6) -> float | None:
    """A report number: rounded, or None where there is none (or it is not finite)."""
    return None if x is None or not math.isfinite(x) else float(round(x, digits))


def _isovscan_beside(plan: Plan) -> dict:
    """Plain ISOvScan's pass spacing on the same surface (gaps bridged the same way), to show
    beside the adaptive one."""
    from .planning.metrics import pass_spacing
    from .planning.passes import bridge_gaps, isovscan

    s = plan.settings
    plain = pass_spacing(bridge_gaps(isovscan(plan.surface, plan.flattening, s.scanner, s.interval),
                                     s.max_bridge, clear=_clear_of(plan.mesh, s.scanner.standoff)))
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
    from .robot.branches import place_part, solve_path
    from .robot.cell import Cell, default_mount, translation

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
    with stage("ik", timings, plan.surface.source):
        if part is None:
            placement, joints = place_part(robot, path or plan.path, tool, cell.motion, home)
            where = f"placed automatically ({placement.feasible} of {placement.tried} tried " \
                    f"placements feasible): {placement.description}"
        else:
            joints = solve_path(robot, path or plan.path, part, tool, cell.motion, home)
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


def plan_timed(plan: Plan, robot_model: str, cell=None, conditioning=None,
               scan_speed: float | None = None, override: float = 1.0,
               rate: float = 250.0) -> TimedPlan:
    """Condition the path, solve the IK on it, and time it (TOPP-RA + ruckig)."""
    from .motion.conditioning import Conditioning, condition
    from .motion.timing import TimingSettings, time_path

    timings = plan.timings
    settings = TimingSettings(scan_speed=scan_speed or scan_speed_of(plan.settings.scanner),
                              override=override, rate=rate)
    cond = conditioning or Conditioning()
    if cond.run_in is None:  # enough to reach scan speed at 1 m/s²; doubled below if short
        v = settings.scan_speed
        cond = dataclasses.replace(cond, run_in=max(2e-3, v * v / (2 * 1.0)))
    placement = ""
    for _ in range(6):  # lengthen the run-in until every run is at speed when the laser starts
        with stage("conditioning", timings, plan.surface.source):
            toolpath = condition(plan.path, cond)
        rp = plan_robot(plan, robot_model, cell, timings, path=toolpath.path)
        placement = placement if cell is not None and cell.part is not None and placement else rp.placement
        rp = dataclasses.replace(rp, placement=placement)
        # a longer run-in keeps the part where the search put it
        cell = dataclasses.replace(rp.cell, part=rp.cell.base @ rp.joints.part_pose)
        with stage("timing", timings, plan.surface.source):
            traj = time_path(rp.robot, rp.joints, toolpath.arc, toolpath.scanning, settings,
                             rp.cell.motion.approach)
        if not traj.short_run_in:
            break
        cond = dataclasses.replace(cond, run_in=2 * cond.run_in)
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
    ``scanning``; laser frames ``frame_spacing`` m apart) and return (coverage, metrics)."""
    from .scanner.simulate import SimSettings, coverage_metrics, simulate

    path = plan.path if path is None else path
    cov = simulate(plan.mesh, plan.surface, path, plan.settings.scanner,
                   SimSettings(max_view_angle=max_view_angle, frame_spacing=frame_spacing), scanning)
    metrics = coverage_metrics(plan.surface, path, cov)
    return cov, {k: (round(v, 6) if isinstance(v, float) else v) for k, v in metrics.items()}
