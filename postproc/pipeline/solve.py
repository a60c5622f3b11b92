"""The plan solved on the robot: placement and IK, the collision scene, the report's
figures of the joint path (the remedies when no placement reaches a path: ``remedies``; the
smoothing, timing and checks: ``timed``)."""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CheckError, InputError
from ..model import JointPath, ScanPath, runs_of, used_vertices
from ..motion.linking import run_vias
from ..report.robot import RobotFigures
from ..robot.arm import load_robot
from ..robot.bodies import robot_bodies, tool_bodies
from ..robot.branches import solve_path
from ..robot.cell import Cell, default_mount, translation
from ..robot.collision import cell_scene, check_samples
from ..robot.links import backoffs
from ..robot.obstacles import TABLE_MARGIN
from ..robot.placement import Keepout, PlacementError, place_part
from .stages import PLAN_MARGIN, Plan, mean_beam, stage

# pinocchio and scipy are imported where used: heavy to load, and `import postproc` stays fast

if TYPE_CHECKING:  # for the annotations only: the robot's module imports Pinocchio
    from ..robot.arm import Robot
    from ..robot.cell import Cell

log = logging.getLogger("scanpost")


@dataclasses.dataclass(frozen=True)
class RobotPlan:
    """A plan carried into joint space: the robot, the cell, the tool and the joint path.

    tool: (4, 4) flange → TCP, m. placement: how the part was placed, in words. placed: the
    automatic placement's (3,) numbers (:class:`~postproc.robot.placement.Placement`), or None.
    """

    plan: Plan
    robot: Robot
    cell: Cell | None
    tool: np.ndarray
    joints: JointPath
    placement: str
    placed: np.ndarray | None = None


def plan_robot(plan: Plan, robot_model: str, cell=None,
               timings: dict[str, float] | None = None, path: ScanPath | None = None) -> RobotPlan:
    """Solve the IK of a plan on a robot in a cell (default cell: automatic placement).

    path: the path to solve, by default the plan's own (the conditioned path for timing).
    """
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
    # the faces' top, not stray vertices
    top = float((solid.vertices[used_vertices(solid.faces, len(solid.vertices))] @ up).max())
    keep_side = plan.settings.scanner.camera_side != "both"  # one camera: run each pass as planned
    links = backoffs(path, up, top, cell.motion.approach, cell.motion.clearance, mesh=solid,
                     keep=cell.motion.collision + PLAN_MARGIN, rise_always=cell.motion.rise_always,
                     body=plan.settings.scanner.body)
    with stage("ik", timings, plan.surface.source):
        if part is None:
            placement, joints = place_part(robot, path, tool, cell.motion, home, links, up,
                                           collides=_path_collides(robot, tool, plan, cell.motion.collision,
                                                                   cell.motion.approach),
                                           keepout=_keepout(robot, tool, plan, solid, up, cell.motion.collision),
                                           keep_side=keep_side, start=cell.start)
            where = f"placed automatically ({placement.feasible} of {placement.tried} scored " \
                    f"placements reach every pass): {placement.description}"
        else:
            placement = None
            joints = solve_path(robot, path, part, tool, cell.motion, home, links, keep_side)
            where = "placed as the cell file says"
    return RobotPlan(plan=plan, robot=robot, cell=cell, tool=tool, joints=joints, placement=where,
                     placed=None if placement is None else placement.u)


def _keepout(robot, tool: np.ndarray, plan: Plan, solid, up: np.ndarray, clearance: float):
    """The placement search's collision proxies (:class:`~postproc.robot.placement.Keepout`):
    the flange out of the base's box and the cylinder the first link sweeps (their bodies at
    zero joints), the scanner's corners and the arm above the table. Proxies, not bounds: the
    exact check follows on the placements they let through."""
    import pinocchio as pin

    frames = robot.model.createData()
    pin.framesForwardKinematics(robot.model, frames, np.zeros(6))
    margin = 0.0
    base_pts, link1 = [], []
    for b in robot_bodies(robot):
        if b.link <= 1:
            frame = frames.oMf[robot.model.getFrameId("base" if b.link == 0 else "link_1")].homogeneous
            (base_pts if b.link == 0 else link1).append(_body_corners(b) @ frame[:3, :3].T + frame[:3, 3])
    base_pts = np.vstack(base_pts) if base_pts else np.zeros((1, 3))
    box = np.eye(4)
    box[:3, 3] = 0.5 * (base_pts.min(axis=0) + base_pts.max(axis=0))
    half = 0.5 * (base_pts.max(axis=0) - base_pts.min(axis=0)) + margin
    link1 = np.vstack(link1) if link1 else np.zeros((1, 3))
    to_scanner = tool @ translation(0.0, 0.0, -plan.settings.scanner.standoff)
    tool_pts = np.vstack([_body_corners(b) for b in tool_bodies(to_scanner, plan.settings.scanner)])
    used = solid.vertices[used_vertices(solid.faces, len(solid.vertices))]
    rest = float((used @ up).min())
    arm = max(((b.dims[0] if b.kind == "capsule" else 0.5 * float(min(b.dims)))
               for b in robot_bodies(robot) if 2 <= b.link <= 4), default=0.0)
    return Keepout(base=(box, half), radius=float(np.hypot(link1[:, 0], link1[:, 1]).max()) + margin,
                   bottom=float(link1[:, 2].min()) - margin, top=float(link1[:, 2].max()) + margin,
                   corners=tool_pts, rest=rest, margin=clearance, outline=_outline(used, up),
                   reach=TABLE_MARGIN, arm=arm, arm_corners=_arm_corners(robot))


def _body_corners(b) -> np.ndarray:
    """(8, 3) the corners of a collision body's box (a capsule's bounding box) in its link's
    frame, m."""
    if b.kind == "box":
        half = 0.5 * np.asarray(b.dims)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    else:
        r, length = b.dims
        local = np.array([[sx * r, sy * r, sz * (0.5 * length + r)] for sx in (-1, 1) for sy in (-1, 1)
                          for sz in (-1, 1)])
    return local @ b.pose[:3, :3].T + b.pose[:3, 3]


def _arm_corners(robot) -> tuple[np.ndarray, np.ndarray]:
    """The corners of the bounding boxes of the upper arm's and the forearm's bodies (links 2
    and 3) in the arm's frame, (8, 3) each: (across the arm in its plane, along it from joint 2
    and joint 3, sideways from the arm's plane), m, taken at the OPW zero (the arm upright),
    where joint 2 turns the first and joints 2 + 3 the second rigidly in that plane. Empty for
    a robot without OPW parameters or bodies."""
    import pinocchio as pin

    opw = robot.opw
    if opw is None:
        return np.zeros((0, 3)), np.zeros((0, 3))
    q0 = -opw.offset / opw.sign  # the OPW zero: the arm upright along +z, in the x–z plane (y = b)
    frames = robot.model.createData()
    pin.framesForwardKinematics(robot.model, frames, q0)
    joints = {2: np.array([opw.a1, opw.c1, opw.b]), 3: np.array([opw.a1, opw.c1 + opw.c2, opw.b])}
    out = {2: [np.zeros((0, 3))], 3: [np.zeros((0, 3))]}
    for b in robot_bodies(robot):
        if b.link in out:
            frame = frames.oMf[robot.model.getFrameId(f"link_{b.link}")].homogeneous
            pts = _body_corners(b) @ frame[:3, :3].T + frame[:3, 3]
            out[b.link].append(pts[:, [0, 2, 1]] - joints[b.link])
    boxes = []
    for link in (2, 3):
        pts = np.vstack(out[link])
        if not len(pts):
            boxes.append(np.zeros((0, 3)))
            continue
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        boxes.append(np.array([[a, s, w] for a in (lo[0], hi[0]) for s in (lo[1], hi[1]) for w in (lo[2], hi[2])]))
    return boxes[0], boxes[1]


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


def _path_collides(robot, tool: np.ndarray, plan: Plan, clearance: float, approach: float):
    """For the placement search: (part pose, joint path) → None, or a CheckError naming what
    comes nearer than ``clearance`` to what at the path's points (every fifth) and on the moves
    through each run's via poses (approach, retract, the rise and the descent: in the run's arm
    configuration, which no later remedy changes; ``approach`` m). The crossings between runs
    are checked on the timed trajectory, where a crossing may go through home instead (checking
    them here too, as straight joint moves, passed over placements the timing clears that way:
    the UR5e then scanned 94.7 % of the shared plate instead of 97.9 %, its ik stage 37 s instead of 10 s).
    Each check asks only whether anything comes too near (no smallest distance).
    ``clear_rows(part pose, joint path, passes)``: (N,) bool over the path's points, False
    at those of ``passes`` (from 0) that come too near (every point of them checked): the
    pieces of a pass that collides only in part (:mod:`~postproc.robot.reach`)."""
    def scene_at(part_pose: np.ndarray):
        return collision_scene(None, robot=robot, tool=tool, plan=plan, part_pose=part_pose)

    def collides(part_pose: np.ndarray, jp: JointPath):
        scene = scene_at(part_pose)
        hit = _too_near(scene, jp.q[::5], jp.pass_index[::5], clearance)  # the path first
        if hit is None:  # then, where the path is clear, the moves through the via poses
            hit = _too_near(scene, *_via_moves(robot, jp, approach), clearance)
        return hit

    def clear_rows(part_pose: np.ndarray, jp: JointPath, passes) -> np.ndarray:
        scene = scene_at(part_pose)
        out = np.ones(len(jp.q), dtype=bool)
        for p in passes:  # each pass's points one after the other (a joint move between them)
            rows = np.flatnonzero(jp.pass_index == p)
            if len(rows):
                out[rows[[i for i, _ in check_samples(scene, jp.q[rows], clearance, smallest=False).below]]] = False
        return out
    collides.clear_rows = clear_rows
    return collides


def _too_near(scene, q: np.ndarray, pass_of: np.ndarray, clearance: float,
              counts=None) -> PlacementError | None:
    """None where the joint samples q (N, 6) keep ``clearance`` (m) in ``scene`` (the contacts
    that ``counts``: contact → bool; None: every one), else a PlacementError naming the nearest
    bodies and the passes (``pass_of`` (N,), from 0)."""
    # a pass found too near is named after its first sample too near, unless some contacts do
    # not count (a later one of that pass might)
    found = check_samples(scene, q, clearance, smallest=False, groups=pass_of if counts is None else None)
    below = [(i, c) for i, c in found.below if counts is None or counts(c)]
    if not below:
        return None
    i, c = min(below, key=lambda b: b[1].distance)
    distance = scene.exact(q[i], c.first, c.second)  # the bound made exact, for the message
    passes = sorted({int(pass_of[i]) for i, _ in below})
    return PlacementError(f"the {c.first} would come within {max(distance, 0.0) * 1e3:.1f} mm of the "
                          f"{c.second} (pass{'es' if len(passes) > 1 else ''} "
                          f"{', '.join(str(p + 1) for p in passes[:8])}{' …' if len(passes) > 8 else ''})",
                          unreachable=tuple(passes), stage="placement")


#: the bodies a wider housing margin keeps off (the remedies of the timed check)
_SCANNER_BODIES = ("scanner", "link_5", "link_6", "flange")


def arm_clear(rp: RobotPlan) -> CheckError | None:
    """None where the moves through the runs' via poses of a solved plan keep the arm's links
    (not the scanner or the wrist by it) the cell's clearance from everything (:func:`_via_moves`),
    else a CheckError saying what comes too near: for a plan solved again where the placement
    was kept (a longer run-in moves the approach poses). The scanner coming too near is left
    to the timed check's remedies (a wider housing margin); an arm link too near is not."""
    m = rp.cell.motion
    return _too_near(collision_scene(rp), *_via_moves(rp.robot, rp.joints, m.approach), m.collision,
                     counts=lambda c: not c.first.startswith(_SCANNER_BODIES)
                     and not c.second.startswith(_SCANNER_BODIES))


#: samples along each joint move through a run's via poses, its ends included
VIA_SAMPLES = 6


def _via_moves(robot, jp: JointPath, approach: float) -> tuple[np.ndarray, np.ndarray]:
    """(N, 6) joint samples along the straight joint moves from each run's first via pose to
    its first point and from its last point to its last via pose, and (N,) the pass of each
    (from 0). A run whose via poses are out of reach has none here (the timing says so)."""
    runs = runs_of(jp.pass_index, jp.segment_index)
    links = jp.links or [None] * len(runs)
    s = np.linspace(0.0, 1.0, VIA_SAMPLES)[:, None, None]
    out, passes = [np.zeros((0, 6))], [np.zeros(0, dtype=np.int64)]
    for rows, lk in zip(runs, links):
        try:
            before, after = run_vias(robot, jp, rows, lk, approach)
        except CheckError:
            continue
        chain = np.array([v.q for v in before] + [jp.q[rows[0]], jp.q[rows[-1]]] + [v.q for v in after])
        a = np.r_[np.arange(len(before)), len(before) + 1 + np.arange(len(after))]  # the moves' starts
        moves = (chain[a][None] + s * (chain[a + 1] - chain[a])[None]).transpose(1, 0, 2).reshape(-1, 6)
        out.append(moves)
        passes.append(np.full(len(moves), int(jp.pass_index[rows[0]])))
    return np.vstack(out), np.concatenate(passes)


def robot_figures(rp: RobotPlan) -> RobotFigures:
    """The figures of the joint path (:class:`~postproc.report.robot.RobotFigures`)."""
    j = rp.joints
    lim = rp.robot.limits
    steps = np.abs(np.diff(j.q, axis=0))
    same_pass = (np.diff(j.pass_index) == 0) & (np.diff(j.segment_index) == 0)  # within a run
    return RobotFigures(
        robot_model=rp.robot.name, placement=rp.placement, part_pose=j.part_pose, tool_pose=rp.tool,
        configurations=tuple(sorted({int(c) for c in j.config})),
        laser_flipped_passes=tuple(sorted({int(p) + 1 for p in np.unique(j.pass_index[j.flipped])})),
        joint_limit_margin=np.minimum(j.q - lim.lower, lim.upper - j.q).min(axis=0),
        wrist_margin=float(j.wrist.min()),
        max_joint_step=float(steps[same_pass].max()) if same_pass.any() else 0.0)


def collision_scene(rp: RobotPlan | None, robot=None, tool=None, plan: Plan | None = None,
                    part_pose: np.ndarray | None = None):
    """The collision scene of a robot plan (:class:`~postproc.robot.collision.Scene`): the
    robot's links and the scanner (housing and mount) against the part where the plan put it,
    the table under it and the arm itself. Without a robot plan: of ``robot`` with ``tool``
    (flange → TCP), ``plan``'s part at ``part_pose``."""
    if rp is not None:
        robot, tool, plan, part_pose = rp.robot, rp.tool, rp.plan, rp.joints.part_pose
    solid = plan.solid if plan.solid is not None else plan.mesh
    up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
    return cell_scene(robot, tool, solid, up, part_pose, plan.settings.scanner)
