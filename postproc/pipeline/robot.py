"""The plan carried onto the robot: placement and IK (with the remedies when no placement
reaches the path), smoothing and timing; their report figures."""

from __future__ import annotations

import dataclasses
import logging
import math
import os

import numpy as np

from ..errors import CheckError, InputError
from ..model import JointPath, Scanner, ScanPath, used_vertices
from .stages import PLAN_MARGIN, Plan, mean_beam, stage

log = logging.getLogger("scanpost")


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
    from ..robot.arm import load_robot
    from ..robot.branches import solve_path
    from ..robot.cell import Cell, default_mount, translation
    from ..robot.links import backoffs
    from ..robot.placement import place_part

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
                         f"{math.degrees(robot.limits.upper[j]):.1f}°", file=cell.source, stage="cell",
                         joint=j + 1)
    part = cell.part_in_base()
    path = path or plan.path
    up = plan.up if plan.up is not None else -mean_beam(path, plan.surface)
    solid = plan.solid if plan.solid is not None else plan.mesh
    top = float((solid.vertices[used_vertices(solid.faces, len(solid.vertices))] @ up).max())  # the faces' top, not stray vertices
    keep_side = plan.settings.scanner.camera_side != "both"  # one camera: run each pass as planned
    links = backoffs(path, up, top, cell.motion.approach, cell.motion.clearance, mesh=solid,
                     keep=cell.motion.collision + PLAN_MARGIN, rise_always=cell.motion.rise_always,
                     body=plan.settings.scanner.body)
    with stage("ik", timings, plan.surface.source):
        if part is None:
            placement, joints = place_part(robot, path, tool, cell.motion, home, links, up,
                                           collides=_path_collides(robot, tool, plan, cell.motion.collision),
                                           keepout=_keepout(robot, tool, plan, solid, up, cell.motion.collision),
                                           keep_side=keep_side)
            where = f"placed automatically ({placement.feasible} of {placement.tried} scored " \
                    f"placements reach every pass): {placement.description}"
        else:
            joints = solve_path(robot, path, part, tool, cell.motion, home, links, keep_side)
            where = "placed as the cell file says"
    return RobotPlan(plan=plan, robot=robot, cell=cell, tool=tool, joints=joints, placement=where)


def _keepout(robot, tool: np.ndarray, plan: Plan, solid, up: np.ndarray, clearance: float):
    """The placement search's collision proxies (:class:`~postproc.robot.placement.Keepout`):
    the flange out of the base's box and the cylinder the first link sweeps (their bodies at
    zero joints), the scanner's corners and the arm above the table. Proxies, not bounds: the
    exact check follows on the placements they let through."""
    from ..robot.cell import translation
    from ..robot.collision import TABLE_MARGIN, robot_bodies, tool_bodies
    from ..robot.placement import Keepout

    def corners(b) -> np.ndarray:
        if b.kind == "box":
            half = 0.5 * np.asarray(b.dims)
            local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        else:
            r, length = b.dims
            local = np.array([[sx * r, sy * r, sz * (0.5 * length + r)] for sx in (-1, 1) for sy in (-1, 1)
                              for sz in (-1, 1)])
        return local @ b.pose[:3, :3].T + b.pose[:3, 3]

    import pinocchio as pin

    frames = robot.model.createData()
    pin.framesForwardKinematics(robot.model, frames, np.zeros(6))
    margin = 0.0
    base_pts, link1 = [], []
    for b in robot_bodies(robot):
        if b.link <= 1:
            frame = frames.oMf[robot.model.getFrameId("base" if b.link == 0 else "link_1")].homogeneous
            (base_pts if b.link == 0 else link1).append(corners(b) @ frame[:3, :3].T + frame[:3, 3])
    base_pts = np.vstack(base_pts) if base_pts else np.zeros((1, 3))
    box = np.eye(4)
    box[:3, 3] = 0.5 * (base_pts.min(axis=0) + base_pts.max(axis=0))
    half = 0.5 * (base_pts.max(axis=0) - base_pts.min(axis=0)) + margin
    link1 = np.vstack(link1) if link1 else np.zeros((1, 3))
    to_scanner = tool @ translation(0.0, 0.0, -plan.settings.scanner.standoff)
    tool_pts = np.vstack([corners(b) for b in tool_bodies(to_scanner, plan.settings.scanner)])
    used = solid.vertices[used_vertices(solid.faces, len(solid.vertices))]
    rest = float((used @ up).min())
    arm = max(((b.dims[0] if b.kind == "capsule" else 0.5 * float(min(b.dims)))
               for b in robot_bodies(robot) if 2 <= b.link <= 4), default=0.0)
    return Keepout(base=(box, half), radius=float(np.hypot(link1[:, 0], link1[:, 1]).max()) + margin,
                   bottom=float(link1[:, 2].min()) - margin, top=float(link1[:, 2].max()) + margin,
                   corners=tool_pts, rest=rest, margin=clearance, outline=_outline(used, up),
                   reach=TABLE_MARGIN, arm=arm)


def _outline(points: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The points (part frame) on the convex hull of ``points`` seen along ``up``."""
    from scipy.spatial import ConvexHull, QhullError

    e1 = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    flat = np.stack([points @ e1, points @ np.cross(up, e1)], 1)
    try:
        return points[ConvexHull(flat).vertices]
    except QhullError:  # a degenerate outline (a line): all of it
        return points


def _path_collides(robot, tool: np.ndarray, plan: Plan, clearance: float):
    """For the placement search: (part pose, joint path) → None, or a CheckError naming what
    comes nearer than ``clearance`` to what at the path's points (every fifth; the linking
    moves are checked on the timed trajectory)."""
    from ..robot.collision import check_samples
    from ..robot.placement import PlacementError

    def collides(part_pose: np.ndarray, jp: JointPath):
        scene = collision_scene(None, robot=robot, tool=tool, plan=plan, part_pose=part_pose)
        found = check_samples(scene, jp.q[::5], clearance)
        if not found.below:
            return None
        _, c = min(found.below, key=lambda b: b[1].distance)
        passes = sorted({int(jp.pass_index[::5][i]) for i, _ in found.below})
        return PlacementError(f"the {c.first} would come within {max(c.distance, 0.0) * 1e3:.1f} mm of the "
                              f"{c.second} (pass{'es' if len(passes) > 1 else ''} "
                              f"{', '.join(str(p + 1) for p in passes[:8])}{' …' if len(passes) > 8 else ''})",
                              unreachable=tuple(passes), stage="placement")
    return collides


def robot_report(rp: RobotPlan) -> dict:
    """Figures of the joint path (lengths mm, angles deg) for JSON reports."""
    j = rp.joints
    lim = rp.robot.limits
    steps = np.abs(np.diff(j.q, axis=0))
    same_pass = (np.diff(j.pass_index) == 0) & (np.diff(j.segment_index) == 0)  # within a run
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
    """The plan smoothed (``toolpath``), solved on the robot (``robot_plan``), timed, and
    checked for collisions (``clearance``)."""

    robot_plan: RobotPlan
    toolpath: object   # postproc.motion.conditioning.ToolPath
    trajectory: object  # postproc.motion.timing.Trajectory
    timing: object     # postproc.motion.timing.TimingSettings
    clearance: object = None  # postproc.robot.collision.Clearance of the trajectory


def executed_path(tp: TimedPlan) -> ScanPath:
    """The conditioned path as the robot carries the scanner: its laser line reversed on the
    passes the branch choice turned 180° about the beam axis (the laser line is symmetric, a
    camera on one side is not: it is then on the other side)."""
    path, flipped = tp.toolpath.path, tp.robot_plan.joints.flipped
    if not flipped.any():
        return path
    return dataclasses.replace(path, laser_dir=np.where(flipped[:, None], -path.laser_dir, path.laser_dir))


def scan_speed_of(scanner: Scanner) -> float:
    """The scanner's natural scan speed: frame rate × line pitch, m/s."""
    return scanner.frame_rate * scanner.line_pitch


#: leans of the beam axis from straight down tried, in turn, when no placement reaches the path
TILT_CAPS = (math.radians(60.0), math.radians(45.0), math.radians(30.0))


def solve_reachable(plan: Plan, robot_model: str | None, cell=None, to_path=None,
                    timings: dict[str, float] | None = None, warn: bool = True):
    """Place the part and solve the IK, remedying a path that no placement reaches: first the
    beam axes are turned to lean at most 60°, then 45°, then 30°, from straight down
    (:func:`~postproc.planning.passes.tilt_towards`) — from the first of these that keeps the
    scanner's housing above the table all along the path (a steep flank's foot scanned from the
    side puts the housing under the table's top); then, for a whole-part plan, the passes that
    are still out of reach are left out (``Plan.dropped``, reported as unreachable).

    to_path: plan → (the path to solve, anything to return with it), e.g. the conditioning
    (default: the plan's own path). warn: log the passes left out as a warning (else at info
    level). Returns (plan as solved, to_path's second value, RobotPlan).
    """
    from ..planning.passes import tilt_towards
    from ..robot.placement import PlacementError

    to_path = to_path or (lambda p: (p.path, None))
    up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
    failure = None
    viewed = plan.segmentation is not None and getattr(plan.segmentation, "views", None) is not None
    caps = (None,) if viewed else (None,) + TILT_CAPS  # a view's beam is not leaned back towards up
    margin = (cell.motion.collision if cell is not None else 0.005)
    clear = [k for k, cap in enumerate(caps) if _housing_above_table(
        plan, plan.path if cap is None else tilt_towards(plan.path, up, cap), up, margin)]
    for cap in caps[clear[0] if clear else 0:]:
        tried = plan if cap is None else dataclasses.replace(
            plan, path=tilt_towards(plan.path, up, cap), tilt_cap=cap)
        path, extra = to_path(tried)
        try:
            return tried, extra, plan_robot(tried, robot_model, cell, timings, path=path)
        except PlacementError as exc:
            log.debug("beam tilt capped at %s: %s", "no cap" if cap is None else f"{math.degrees(cap):.0f}°", exc)
            failure = failure or exc
            last = (tried, exc)
    tried, exc = last
    if exc.nothing:  # no pass within reach of any placement: nothing to lean or leave out
        raise failure
    if viewed and exc.unreachable:  # the passes out of reach, leaned over the part (the rest kept)
        lean = sorted(set(exc.unreachable))
        for _ in range(LEAN_ROUNDS):  # each try is a placement search; then those it names too
            rows = np.isin(tried.path.pass_index, lean)
            turned = tilt_towards(tried.path, up, TILT_CAPS[1])
            leaned = dataclasses.replace(tried.path, beam_axis=np.where(rows[:, None], turned.beam_axis,
                                                                        tried.path.beam_axis),
                                         laser_dir=np.where(rows[:, None], turned.laser_dir, tried.path.laser_dir))
            if not _housing_above_table(plan, leaned, up, margin):
                break
            again = dataclasses.replace(tried, path=leaned)
            path, extra = to_path(again)
            try:
                solved = again, extra, plan_robot(again, robot_model, cell, timings, path=path)
                log.info("%s: placement: passes %s leaned to %.0f° from straight down to be reached",
                         os.path.basename(plan.surface.source), _numbers(lean), math.degrees(TILT_CAPS[1]))
                return solved
            except PlacementError as other:
                log.debug("passes %s leaned to %.0f°: %s", _numbers(lean), math.degrees(TILT_CAPS[1]), other)
                if other.unreachable:  # what is left out next is left out of the leaned plan
                    tried, exc = again, other
                more = sorted(set(other.unreachable) - set(lean))
                if not more:
                    break
                lean = sorted(set(lean) | set(more))
    for attempt in range(DROP_ROUNDS):
        left = sorted(set(exc.unreachable))
        if plan.segmentation is None or not left or len(left) >= tried.path.n_passes:
            raise failure
        if viewed:  # the passes that look sideways go first: without them the tops may be reached
            path = tried.path
            facing = np.bincount(path.pass_index, weights=-(path.beam_axis @ up), minlength=path.n_passes) \
                / np.maximum(np.bincount(path.pass_index, minlength=path.n_passes), 1)
            sideways = [p for p in left if facing[p] < math.cos(TOP_VIEW)]
            left = sideways or left
        kept = _drop_passes(tried, left)
        log.log(logging.WARNING if warn else logging.INFO, "%s: placement: %s; leaving %d of %d passes out "
                "(their area is reported as unreachable)%s", os.path.basename(plan.surface.source), exc.problem,
                len(left), tried.path.n_passes, "; " + "; ".join(_lost_patches(tried, kept)) if viewed else "")
        path, extra = to_path(kept)
        try:
            return kept, extra, plan_robot(kept, robot_model, cell, timings, path=path)
        except PlacementError as again:
            if attempt == DROP_ROUNDS - 1:
                raise
            tried, exc = kept, again
    raise failure


#: how many times the passes that no placement reaches are left out before the job fails
DROP_ROUNDS = 3
#: rounds of leaning the passes out of reach (45° from straight down), each adding the passes
#: the last round's failure names
LEAN_ROUNDS = 2
#: with view planning, a pass whose mean beam is within this of straight down scans a top:
#: the passes out of reach that look more sideways are left out first
TOP_VIEW = math.radians(30.0)


def _lost_patches(before: Plan, after: Plan) -> list[str]:
    """The patches that lost passes between two plans, each with its view and area."""
    out = []
    for i, (a, b) in enumerate(zip(before.patches, after.patches)):
        if b.passes < a.passes:
            view = ", ".join(f"{-x:.2f}" for x in a.view)
            out.append(f"patch {i + 1} ({a.surface.area * 1e6:.0f} mm², view ({view})) "
                       f"{'left out' if b.passes == 0 else f'keeps {b.passes} of {a.passes} passes'}")
    return out


def paper_plan(plan: Plan) -> Plan | None:
    """The part planned again with the paper's orientation (``orientation="normal"``), or
    None where that is the plan itself (its passes kept the paper's beam axes)."""
    from .plan import plan_mesh

    if plan.paper:
        return None
    paper = plan_mesh(plan.mesh, dataclasses.replace(plan.settings, orientation="normal"), plan.timings)
    same = paper.path.n_passes == plan.path.n_passes and np.array_equal(paper.path.beam_axis, plan.path.beam_axis)
    return None if same else paper


def solve_oriented(plan: Plan, robot_model: str | None, cell=None, to_path=None,
                   timings: dict[str, float] | None = None):
    """:func:`solve_reachable`, and where a plan with the whole-line orientation loses passes
    to the robot's reach, or no placement reaches it, the paper's orientation's plan solved
    too: the one whose reachable path digitizes more of the surface (the turned beams and
    the passes run twice ask more of the wrist). Returns as :func:`solve_reachable`."""
    from .stages import best_of, digitized

    s = plan.settings
    if s.orientation != "visibility" or s.strategy == "zigzag" or plan.mesh is None:
        return solve_reachable(plan, robot_model, cell, to_path, timings)
    failure = None
    try:
        got = solve_reachable(plan, robot_model, cell, to_path, timings, warn=False)
    except CheckError as exc:
        got, failure = None, exc

    def dropped(solved: Plan) -> bool:
        return solved.dropped is not None and len(solved.dropped.position) > 0

    def warned(solved):
        if dropped(solved[0]):
            log.warning("%s: placement: %d of %d passes are out of the robot's reach and left out (their area "
                        "is reported as unreachable)", os.path.basename(plan.surface.source),
                        solved[0].dropped.n_passes, solved[0].dropped.n_passes + solved[0].path.n_passes)
        return solved

    if got is not None and not dropped(got[0]):
        return got
    if got is None and getattr(failure, "nothing", False):  # beyond reach: so is the paper's plan
        raise failure
    paper = paper_plan(plan)
    if paper is None:
        if got is None:
            raise failure
        return warned(got)
    try:
        other = solve_reachable(paper, robot_model, cell, to_path, timings, warn=False)
    except CheckError:
        if got is None:
            raise failure from None
        return warned(got)
    if got is None:
        log.info("the whole-line orientation's plan is out of the robot's reach (%s); the paper's "
                 "orientation is used", failure.problem)
        return warned(other)
    area = digitized(plan.solid or plan.mesh, plan.surface, [other[0].path, got[0].path], s.scanner)[0]
    pick = best_of(area, [other[0].path.n_passes, got[0].path.n_passes], plan.surface.area)
    log.info("the robot reaches %.1f %% of the surface with the whole-line orientation, %.1f %% with the "
             "paper's: the %s is used", 100 * area[1] / plan.surface.area, 100 * area[0] / plan.surface.area,
             "paper's" if pick == 0 else "whole-line orientation")
    return warned(other if pick == 0 else got)


def _housing_above_table(plan: Plan, path: ScanPath, up: np.ndarray, margin: float) -> bool:
    """True where the scanner's housing stays ``margin`` above the table (the part's lowest
    point along up) at every point of ``path``."""
    solid = plan.solid if plan.solid is not None else plan.mesh
    rest = float((solid.vertices[used_vertices(solid.faces, len(solid.vertices))] @ up).min())
    z, x = path.beam_axis, path.laser_dir
    frame = np.stack([x, np.cross(z, x), z], -1)  # (n, 3, 3): the scanner's axes as columns
    origin = path.position - path.standoff * z
    for centre, size in plan.settings.scanner.body:
        half = 0.5 * np.asarray(size)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half + centre
        low = (np.einsum("nij,kj->nki", frame, corners) @ up).min(axis=1) + origin @ up
        if (low < rest + margin).any():
            return False
    return True


def _numbers(passes: list[int]) -> str:
    """Pass numbers (0-based) as the user counts them, the first eight."""
    return ", ".join(str(p + 1) for p in passes[:8]) + (" …" if len(passes) > 8 else "")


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
               rate: float = 250.0, rise: int = 0, replan: int = 0) -> TimedPlan:
    """:func:`timed_plan`; where a plan with the whole-line orientation fails a check on the
    robot (a collision, the reach), the paper's orientation's plan is timed instead (its own
    failure, if it fails too, is the one raised); where a plan of every side (view planning)
    fails so, the plan of the faces within the view cone of up (``views="up"``), with a
    warning."""
    try:
        return _plan_timed(plan, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)
    except CheckError as exc:
        top = from_above(plan, exc)
        return _plan_timed(top, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)


def from_above(plan: Plan, exc: CheckError) -> Plan:
    """The plan of the faces within the view cone of up (``views="up"``) for a plan of every
    side that failed on the robot with ``exc`` (a warning says so); ``exc`` raised again for
    any other plan."""
    if plan.settings.views != "all" or plan.segmentation is None or plan.mesh is None \
            or getattr(exc, "nothing", False):  # no pass reached: the tops are not either
        raise exc
    from .plan import plan_mesh

    log.warning("%s: the plan of every side fails on the robot (%s); only the faces within %.0f° of up are "
                "scanned (as --views up)", os.path.basename(plan.surface.source), exc.problem,
                math.degrees(plan.settings.max_angle))
    return plan_mesh(plan.mesh, dataclasses.replace(plan.settings, views="up"), plan.timings)


def _plan_timed(plan: Plan, robot_model: str, cell=None, conditioning=None,
                scan_speed: float | None = None, override: float = 1.0,
                rate: float = 250.0, rise: int = 0, replan: int = 0) -> TimedPlan:
    """:func:`plan_timed` without the fallback to ``views="up"``."""
    s = plan.settings
    if s.orientation != "visibility" or s.strategy == "zigzag" or plan.mesh is None:
        return timed_plan(plan, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)
    try:
        return timed_plan(plan, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)
    except CheckError as exc:
        paper = None if getattr(exc, "nothing", False) else paper_plan(plan)
        if paper is None:
            raise
        log.warning("%s: the whole-line orientation's plan fails on the robot (%s); the paper's orientation "
                    "is used", os.path.basename(plan.surface.source), exc.problem)
        return timed_plan(paper, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)


def timed_plan(plan: Plan, robot_model: str, cell=None, conditioning=None,
               scan_speed: float | None = None, override: float = 1.0,
               rate: float = 250.0, rise: int = 0, replan: int = 0) -> TimedPlan:
    """Condition the path, solve the IK on it (:func:`solve_reachable`), time it (TOPP-RA +
    ruckig) and check it for collisions. Where only linking moves come too near, every
    crossing rises to the clearance height, then twice that (``rise``: how many times so
    far); where the scanner comes too near while scanning (the smoothing turned it), the part
    is planned again with the housing ``REPLAN_MARGIN`` farther, twice at most (``replan``);
    any other collision is a CheckError naming where. The plan as solved is
    ``TimedPlan.robot_plan.plan``."""
    from ..motion.conditioning import Conditioning, condition
    from ..motion.timing import TimingSettings, sampled, time_path
    from ..robot.collision import check_samples

    original = plan
    timings = plan.timings
    settings = TimingSettings(scan_speed=scan_speed or scan_speed_of(plan.settings.scanner),
                              override=override, rate=rate)
    cond = conditioning or Conditioning()
    if cond.up is None:  # run-ins and run-outs never go down towards the table
        up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
        cond = dataclasses.replace(cond, up=tuple(float(x) for x in up))
    if cond.run_in is None:  # enough to reach scan speed at 1 m/s², at most 50 mm; doubled below if short
        v = settings.scan_speed
        cond = dataclasses.replace(cond, run_in=min(0.05, max(2e-3, v * v / (2 * 1.0))))

    def conditioned(p: Plan):
        with stage("conditioning", timings, p.surface.source):
            tp = condition(p.path, cond)
        return tp.path, tp

    plan, toolpath, rp = solve_oriented(plan, robot_model, cell, conditioned, timings)
    placement = rp.placement
    for attempt in range(6):  # lengthen the run-in until every run is at speed when the laser starts
        with stage("timing", timings, plan.surface.source):
            traj = time_path(rp.robot, rp.joints, toolpath.arc, toolpath.scanning, settings,
                             rp.cell.motion.approach, plan.settings.scanner.standoff, sample=False)
        if not traj.short_run_in or attempt == 5:
            with stage("timing", timings, plan.surface.source):
                traj = sampled(traj, rp.robot, rp.joints.tool, settings.rate)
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
    with stage("collision", timings, plan.surface.source):
        clearance = check_samples(collision_scene(rp), traj.q, rp.cell.motion.collision)
    if clearance.below and _in_links(clearance, traj) and rise < 2:
        # a linking move too near: every crossing rises, higher each time, and all is solved again
        m = rp.cell.motion
        wider = dataclasses.replace(rp.cell, motion=dataclasses.replace(
            m, rise_always=True, clearance=m.clearance * (2.0 if m.rise_always else 1.0)))
        log.info("collision: %s; the linking moves rise higher (%.0f mm above the part)",
                 collision_message(clearance, traj, m.collision, rp), wider.motion.clearance * 1e3)
        wider = dataclasses.replace(wider, part=None if cell is None else cell.part)  # placed anew
        return timed_plan(original, robot_model, wider, conditioning, scan_speed, override, rate, rise + 1)
    if clearance.below and replan < 2 and original.mesh is not None and not _in_links(clearance, traj):
        from .plan import plan_mesh

        s = original.settings
        wider = dataclasses.replace(s, margin=s.margin + REPLAN_MARGIN)
        log.info("collision: %s; planning again with the housing %.0f mm farther from the part",
                 collision_message(clearance, traj, rp.cell.motion.collision, rp), (wider.margin - s.margin) * 1e3)
        again = plan_mesh(original.mesh, wider, original.timings)
        return timed_plan(again, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan + 1)
    if clearance.below:
        raise CheckError(collision_message(clearance, traj, rp.cell.motion.collision, rp), stage="collision")
    return TimedPlan(robot_plan=rp, toolpath=toolpath, trajectory=traj, timing=settings, clearance=clearance)


#: how much farther the planner keeps the housing each time the timed trajectory still came
#: too near while scanning, m
REPLAN_MARGIN = 0.005


def _in_links(clearance, traj) -> bool:
    """True where every sample that came too near is on a linking move."""
    return all(_move_at(traj, i).kind == "link" for i, _ in clearance.below)


def collision_scene(rp: RobotPlan | None, robot=None, tool=None, plan: Plan | None = None,
                    part_pose: np.ndarray | None = None):
    """The collision scene of a robot plan (:class:`~postproc.robot.collision.Scene`): the
    robot's links and the scanner (housing and mount) against the part where the plan put it,
    the table under it and the arm itself. Without a robot plan: of ``robot`` with ``tool``
    (flange → TCP), ``plan``'s part at ``part_pose``."""
    from ..robot.collision import cell_scene

    if rp is not None:
        robot, tool, plan, part_pose = rp.robot, rp.tool, rp.plan, rp.joints.part_pose
    solid = plan.solid if plan.solid is not None else plan.mesh
    up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
    return cell_scene(robot, tool, solid, up, part_pose, plan.settings.scanner)


def _move_at(traj, index: int):
    """The move of the trajectory at sample ``index``."""
    t = float(traj.t[index])
    for m in traj.moves:
        if m.start - 1e-9 <= t <= m.start + m.duration + 1e-9:
            return m
    return traj.moves[-1]


def collision_message(clearance, traj, wanted: float, rp: RobotPlan | None = None) -> str:
    """One line naming where a body comes nearest the part, the table or the arm: the time,
    the pass (and segment), the move, the TCP's point in the part frame (with ``rp``), the two
    bodies, the depth or distance."""
    index, c = min(clearance.below, key=lambda b: b[1].distance)
    point = ""
    if rp is not None:
        tcp = rp.robot.fk_fast(traj.q[index][None])[0] @ rp.tool
        p = np.linalg.solve(rp.joints.part_pose, np.r_[tcp[:3, 3], 1.0])[:3] * 1e3
        point = f", the TCP at ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm in the part frame"
    m = _move_at(traj, index)
    where = "on a linking move" if m.kind == "link" else "scanning"
    at = f"pass {m.pass_no}" + (f" segment {m.segment_no}" if m.segment_no > 1 else "") if m.pass_no else "home"
    what = (f"penetrates the {c.second} {-c.distance * 1e3:.1f} mm deep" if c.distance < 0
            else f"comes within {c.distance * 1e3:.1f} mm of the {c.second}")
    return (f"the {c.first} {what} at t = {traj.t[index]:.2f} s, {at}, {where}{point}; the cell wants "
            f"{wanted * 1e3:g} mm clear ([collision] clearance_mm); so near at {len(clearance.below)} of the "
            f"{clearance.evaluated} samples evaluated")


def collision_report(tp: TimedPlan) -> dict:
    """The smallest clearance of the trajectory, where it is, and what it was held to (mm)."""
    c = tp.clearance
    if c is None:
        return {}
    m = _move_at(tp.trajectory, c.smallest.index)
    return {"min_clearance_mm": round(c.smallest.distance * 1e3, 3),
            "min_clearance_at": {"t_s": round(float(tp.trajectory.t[c.smallest.index]), 4),
                                 "move": m.kind, "pass": m.pass_no, "segment": m.segment_no,
                                 "bodies": [c.smallest.first, c.smallest.second]},
            "clearance_mm": round(tp.robot_plan.cell.motion.collision * 1e3, 3),
            "collision_samples_evaluated": c.evaluated}


def timing_report(tp: TimedPlan) -> dict:
    """Cycle time, its lower bound, speeds and the peak joint loads as fractions of limits (the
    jerk: of the trajectory's jerk, the differences of its sampled acceleration)."""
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
        "peak_jerk_fraction": peak(traj.jerk, lim.jerk * k),
        "peak_jerk_deg_s3": [round(float(v), 3) for v in np.degrees(np.abs(traj.jerk).max(axis=0))],
        "peak_jerk_fraction_linking_moves": [round(float(v), 4) for v in jerk_link / (lim.jerk * k)],
        "smoothing_deviation_mm": round(tp.toolpath.deviation_position * 1e3, 4),
        "smoothing_deviation_deg": round(math.degrees(tp.toolpath.deviation_angle), 4),
        "slow_scanning": [{"pass": p, "segment": s, "from_mm": a, "to_mm": b} for p, s, a, b in traj.slow],
        "scanner_events": [{"t_s": round(t, 4), "on": on, "pass": p, "segment": s}
                           for t, on, p, s in traj.events],
    }
