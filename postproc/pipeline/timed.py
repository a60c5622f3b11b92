"""The plan solved on the robot, smoothed, timed (TOPP-RA + ruckig) and checked for
collisions, with the remedies for a collision; the report's figures of the timing and the
clearance."""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CheckError
from ..model import Scanner, ScanPath, runs_of
from ..motion.conditioning import Conditioning, condition
from ..motion.timing import TimingSettings, sampled, time_path
from ..report.robot import ClearanceFigures, TimingFigures
from ..robot.cell import Cell
from ..robot.collision import check_samples
from .plan import plan_mesh
from .remedies import _drop_passes, _lost_patches, _numbers, paper_plan, solve_oriented, solve_reachable
from .solve import RobotPlan, arm_clear, collision_scene, plan_robot
from .stages import Plan, PlanSettings, digitized, mean_beam, stage

if TYPE_CHECKING:  # for the annotations only: these modules import scipy, toppra, coal
    from ..motion.conditioning import ToolPath
    from ..motion.timing import TimingSettings, Trajectory
    from ..robot.collision import Clearance

log = logging.getLogger("scanpost")


@dataclasses.dataclass(frozen=True)
class TimedPlan:
    """The plan smoothed (``toolpath``), solved on the robot (``robot_plan``), timed, and
    checked for collisions (``clearance``)."""

    robot_plan: RobotPlan
    toolpath: ToolPath
    trajectory: Trajectory
    timing: TimingSettings
    clearance: Clearance | None = None  # of the trajectory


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

    log.warning("%s: the plan of every side fails on the robot (%s); only the faces within %.0f° of up are "
                "scanned (as --views up)", os.path.basename(plan.surface.source), exc.problem,
                math.degrees(plan.settings.max_angle))
    return plan_mesh(plan.mesh, dataclasses.replace(plan.settings, views="up"), plan.timings)


def _plan_timed(plan: Plan, robot_model: str, cell=None, conditioning=None,
                scan_speed: float | None = None, override: float = 1.0,
                rate: float = 250.0, rise: int = 0, replan: int = 0) -> TimedPlan:
    """:func:`plan_timed` without the fallback to ``views="up"``. Passes are left out to a
    collision (``LEAVE_ROUNDS``) only after the whole-line orientation's plan failed whole:
    in the paper's orientation's plan, which may clear every pass (the machined block: the
    arm near itself on one pass of the whole-line plan, none of the paper's), and then, where
    the paper's digitizes ``LEAVE_GAIN`` of the surface less than the whole-line plan would,
    in the whole-line plan too, the one digitizing more kept (a rocker-arm scan: the paper's
    orientation loses a sixth of it to the view angle and the depth of field)."""
    s = plan.settings
    if s.orientation != "visibility" or s.strategy == "zigzag" or plan.mesh is None:
        return timed_plan(plan, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)
    try:
        return timed_plan(plan, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan,
                          defer=True)
    except CheckError as exc:
        # the plan with passes left out goes on from where it failed (else from the start)
        resume = getattr(exc, "resume", None) or (lambda: timed_plan(plan, robot_model, cell, conditioning,
                                                                     scan_speed, override, rate, rise, replan))
        paper = None if getattr(exc, "nothing", False) else paper_plan(plan)
        if paper is None:
            if exc.stage != "collision":
                raise
            return resume()
        log.warning("%s: the whole-line orientation's plan fails on the robot (%s); the paper's orientation "
                    "is used", os.path.basename(plan.surface.source), exc.problem)
        got = timed_plan(paper, robot_model, cell, conditioning, scan_speed, override, rate, rise, replan)
        if exc.stage != "collision":
            return got
        # where the paper's plan digitizes clearly less than the whole-line plan would, that
        # plan with the passes too near left out may digitize more: the one that does is kept
        solid = plan.solid or plan.mesh
        area = digitized(solid, plan.surface, [got.robot_plan.plan.path, plan.path], s.scanner)[0]
        if area[1] < area[0] + LEAVE_GAIN * plan.surface.area:
            return got
        try:
            other = resume()
        except CheckError:
            return got
        more = digitized(solid, plan.surface, [other.robot_plan.plan.path], s.scanner)[0][0]
        if more < area[0] + LEAVE_GAIN * plan.surface.area:
            return got
        log.warning("%s: the whole-line orientation's plan with those passes left out digitizes %.1f %% of the "
                    "surface, the paper's %.1f %%: it is used", os.path.basename(plan.surface.source),
                    100 * more / plan.surface.area, 100 * area[0] / plan.surface.area)
        return other


def timed_plan(plan: Plan, robot_model: str, cell=None, conditioning=None,
               scan_speed: float | None = None, override: float = 1.0,
               rate: float = 250.0, rise: int = 0, replan: int = 0, leave: int = 0,
               defer: bool = False) -> TimedPlan:
    """Condition the path, solve the IK on it (:func:`solve_reachable`), time it (TOPP-RA +
    ruckig) and check it for collisions. Where only linking moves come too near the part or
    the table, every crossing rises to the clearance height, then twice that (``rise``: how many times so
    far); where the scanner (or the wrist) comes too near while scanning (the smoothing turned
    it), the part is planned again with the housing ``REPLAN_MARGIN`` farther, twice at most
    (``replan``); where a plan of every side still comes too near, the passes whose moves do
    are left out (reported as lost to a collision), ``LEAVE_ROUNDS`` times at most
    (``leave``); any other collision is a CheckError naming where. With ``defer`` no pass is
    left out yet: the CheckError then carries ``resume()``, which goes on from there as
    without ``defer`` (the rounds before are not solved again). The plan as solved is
    ``TimedPlan.robot_plan.plan``."""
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
        # and, placed automatically, the moves through the via poses (which start and end at
        # the run-ins) still keep the arm's links clear; else the search places it again, from
        # there (the scanner too near is left to the remedies below)
        fixed = dataclasses.replace(rp.cell, part=rp.cell.base @ rp.joints.part_pose)
        _, toolpath = conditioned(plan)
        try:
            solved = plan_robot(plan, robot_model, fixed, timings, path=toolpath.path)
            hit = None
            if (cell is None or cell.part is None) and rp.placed is not None:
                with stage("collision", timings, plan.surface.source):
                    hit = arm_clear(solved)
            if hit is None:
                rp = dataclasses.replace(solved, placement=placement, placed=rp.placed)
            else:
                log.info("with a run-in of %.0f mm, %s; placing the part again", cond.run_in * 1e3, hit.problem)
                rp = plan_robot(plan, robot_model, dataclasses.replace(cell if cell is not None else Cell(),
                                                                       start=rp.placed), timings, path=toolpath.path)
                placement = rp.placement
        except CheckError:
            if cell is not None and cell.part is not None:
                raise
            plan, toolpath, rp = solve_reachable(plan, robot_model, cell, conditioned, timings)
            placement = rp.placement
    with stage("collision", timings, plan.surface.source):
        clearance = check_samples(collision_scene(rp), traj.q, rp.cell.motion.collision)
    for _ in range(PARK_ROUNDS):  # a crossing that comes too near goes through home, if that clears it
        parked = _parked(clearance, traj, rp.joints)
        if parked == rp.joints.parked:
            break
        log.info("collision: %s; the crossings before runs %s go through home",
                 collision_message(clearance, traj, rp.cell.motion.collision, rp),
                 ", ".join(str(k + 1) for k in parked))
        trial = dataclasses.replace(rp, joints=dataclasses.replace(rp.joints, parked=parked))
        with stage("timing", timings, plan.surface.source):
            again = sampled(time_path(trial.robot, trial.joints, toolpath.arc, toolpath.scanning, settings,
                                      trial.cell.motion.approach, plan.settings.scanner.standoff, sample=False),
                            trial.robot, trial.joints.tool, settings.rate)
        with stage("collision", timings, plan.surface.source):
            near = check_samples(collision_scene(trial), again.q, trial.cell.motion.collision)
        if _worse(near, again, clearance, traj):
            break  # no better through home: the remedies below
        rp, traj, clearance = trial, again, near
    if clearance.below and _in_links(clearance, traj) and _near_obstacles(clearance) and rise < 2:
        # a linking move too near the part or the table: every crossing rises, higher each
        # time, and the plan as solved is solved again (the arm near itself would not rise
        # clear of itself); the passes it left out stay out (a higher via is no nearer)
        m = rp.cell.motion
        wider = dataclasses.replace(rp.cell, motion=dataclasses.replace(
            m, rise_always=True, clearance=m.clearance * (2.0 if m.rise_always else 1.0)))
        log.info("collision: %s; the linking moves rise higher (%.0f mm above the part)",
                 collision_message(clearance, traj, m.collision, rp), wider.motion.clearance * 1e3)
        wider = dataclasses.replace(wider, part=None if cell is None else cell.part,  # placed anew,
                                    start=rp.placed)  # where it was first
        return timed_plan(plan, robot_model, wider, conditioning, scan_speed, override, rate, rise + 1,
                          replan, leave, defer)
    if clearance.below and replan < 2 and original.mesh is not None and not _in_links(clearance, traj) \
            and _scanner_near(clearance):
        s = dataclasses.replace(original.settings, orientation=plan.settings.orientation)  # the one solved
        wider, what = _wider(s, plan, clearance, traj)
        log.info("collision: %s; planning again with the housing %.0f mm farther from %s",
                 collision_message(clearance, traj, rp.cell.motion.collision, rp), REPLAN_MARGIN * 1e3, what)
        again = plan_mesh(original.mesh, wider, original.timings)
        start = dataclasses.replace(cell if cell is not None else Cell(), start=rp.placed)  # placed where it was first
        return timed_plan(again, robot_model, start, conditioning, scan_speed, override, rate, rise, replan + 1,
                          leave, defer)
    if clearance.below:
        problem = collision_message(clearance, traj, rp.cell.motion.collision, rp)

        def left_out() -> TimedPlan:
            kept = _without_collisions(plan, clearance, traj, problem) if leave < LEAVE_ROUNDS else None
            if kept is None:
                raise CheckError(problem, stage="collision")
            start = dataclasses.replace(cell if cell is not None else Cell(), start=rp.placed)  # placed where it was
            return timed_plan(kept, robot_model, start, conditioning, scan_speed, override, rate, rise, replan,
                              leave + 1)

        if defer:
            err = CheckError(problem, stage="collision")
            err.resume = left_out
            raise err
        return left_out()
    return TimedPlan(robot_plan=rp, toolpath=toolpath, trajectory=traj, timing=settings, clearance=clearance)


#: how many times a plan of every side leaves out the passes that still come too near
LEAVE_ROUNDS = 2
#: rounds of crossings sent through home where they came too near (each only re-timed)
PARK_ROUNDS = 2


def _worse(near, again, clearance, traj) -> bool:
    """Whether the collisions ``near`` of trajectory ``again`` are no fewer moves than those of
    ``clearance`` on ``traj``, and come no less near."""
    if not near.below:
        return False
    moves = len({id(_move_at(again, i)) for i, _ in near.below})
    before = len({id(_move_at(traj, i)) for i, _ in clearance.below})
    return moves > before or (moves == before and min(c.distance for _, c in near.below)
                              <= min(c.distance for _, c in clearance.below))


def _parked(clearance, traj, joints) -> tuple[int, ...]:
    """The runs (from 0) parked so far and those whose crossing, or the moves down to the run
    after it, came too near (``clearance.below``); the first run's (from home) is never."""
    runs = runs_of(joints.pass_index, joints.segment_index)
    index = {(int(joints.pass_index[r[0]]) + 1, int(joints.segment_index[r[0]]) + 1): k for k, r in enumerate(runs)}
    hit = set(joints.parked)
    for i, _ in clearance.below:
        m = _move_at(traj, i)
        k = index.get((m.pass_no, m.segment_no))
        if m.kind == "link" and k:
            hit.add(k)
    return tuple(sorted(hit))
#: the whole-line plan with passes left out to a collision is tried after the paper's plan
#: where, whole, it would digitize this share of the surface more than the paper's did
LEAVE_GAIN = 0.05


def _without_collisions(plan: Plan, clearance, traj, problem: str) -> Plan | None:
    """The plan of every side without the passes whose moves (their scanning, or the linking
    moves to and from them) came too near (``clearance.below``), with a warning naming them
    and the patches that lose them; None for any other plan, where a move to or from home
    came too near, or where no pass would be left."""
    viewed = plan.segmentation is not None and getattr(plan.segmentation, "views", None) is not None
    moves = [_move_at(traj, i) for i, _ in clearance.below]
    if not viewed or any(m.pass_no == 0 for m in moves):
        return None
    passes = sorted({m.pass_no - 1 for m in moves})
    if len(passes) >= plan.path.n_passes:
        return None
    kept = _drop_passes(plan, passes, collided=True)
    lost = _lost_patches(plan, kept)
    log.warning("%s: collision: %s; leaving pass%s %s of %d out (their area is reported as lost to a "
                "collision)%s", os.path.basename(plan.surface.source), problem, "es" if len(passes) > 1 else "",
                _numbers(passes), plan.path.n_passes, "; " + "; ".join(lost) if lost else "")
    return kept


#: how much farther the planner keeps the housing each time the timed trajectory still came
#: too near while scanning, m
REPLAN_MARGIN = 0.005


def _wider(s: PlanSettings, plan: Plan, clearance, traj) -> tuple[PlanSettings, str]:
    """(settings, in words what they keep the housing farther from) to plan again with where
    the scanner came too near while scanning: ``REPLAN_MARGIN`` farther from the table where
    it came too near the table; from the part, in the patches whose scanning came too near it
    (their own margins: the others keep their plans; a run-in or run-out is its pass's),
    everywhere where it came too near on a fill pass, a move to or from home or the arm
    itself, or where the table is farther too (its margin may change the views, and with them
    which patch is which)."""
    near = [(i, c) for i, c in clearance.below if c.first.startswith(_SCANNER_END)]
    table = any(c.second == "table" for _, c in near)
    segments: set[int] = set()
    named: set[int] = set()  # those patches, numbered as the report numbers them
    everywhere = False
    path = plan.path
    for i, c in near:
        if c.second == "table":
            continue
        move = _move_at(traj, i)  # scanning, or its run-in or run-out: the pass's patch
        rows = path.pass_index == move.pass_no - 1
        ks = np.unique(path.patch_index[rows]) if path.patch_index is not None else np.zeros(0, np.int64)
        found = {plan.patches[k].segment for k in ks} if len(ks) else {None}
        log.debug("the %s %.1f mm from the %s on pass %d (%s): patches %s", c.first, 1e3 * c.distance, c.second,
                  move.pass_no, move.kind, sorted(found, key=str))
        everywhere |= c.second != "part" or None in found
        segments |= found - {None}
        named |= {int(k) for k in ks}
    what = []
    if table and segments:  # a wider table margin may change the views, and so the patches' numbers
        everywhere = True
    if everywhere:
        s = dataclasses.replace(s, margin=s.margin + REPLAN_MARGIN,
                                patch_margins=tuple((k, m + REPLAN_MARGIN) for k, m in s.patch_margins))
        what.append("the part")
    elif segments:
        own = dict(s.patch_margins)
        own.update({k: own.get(k, s.margin) + REPLAN_MARGIN for k in segments})
        s = dataclasses.replace(s, patch_margins=tuple(sorted(own.items())))
        what.append(f"the part in patch{'es' if len(named) > 1 else ''} "
                    f"{', '.join(str(k + 1) for k in sorted(named))}")
    if table:
        s = dataclasses.replace(s, table_margin=s.table_margin + REPLAN_MARGIN)
        what.append("the table")
    return s, " and ".join(what)


def _in_links(clearance, traj) -> bool:
    """True where every sample that came too near is on a linking move."""
    return all(_move_at(traj, i).kind == "link" for i, _ in clearance.below)


#: the bodies that a wider housing margin moves away from the part: the scanner's and the wrist's
_SCANNER_END = ("scanner housing", "link_5", "link_6", "flange")


def _scanner_near(clearance) -> bool:
    """True where the scanner's housing or the wrist next to it is among the bodies too near
    (the upper arm or forearm too near would not be kept off by a wider housing margin)."""
    return any(c.first.startswith(_SCANNER_END) for _, c in clearance.below)


def _near_obstacles(clearance) -> bool:
    """True where every contact too near is with the part or the table, not the arm itself."""
    return all(c.second in ("part", "table") for _, c in clearance.below)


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


def clearance_figures(tp: TimedPlan) -> ClearanceFigures | None:
    """The smallest clearance of the trajectory, where it is, and what it was held to (None
    where the trajectory was not checked)."""
    c = tp.clearance
    if c is None:
        return None
    m = _move_at(tp.trajectory, c.smallest.index)
    return ClearanceFigures(distance=c.smallest.distance, t=float(tp.trajectory.t[c.smallest.index]), move=m.kind,
                            pass_no=m.pass_no, segment_no=m.segment_no, bodies=(c.smallest.first, c.smallest.second),
                            wanted=tp.robot_plan.cell.motion.collision, evaluated=c.evaluated)


def timing_figures(tp: TimedPlan) -> TimingFigures:
    """Cycle time, its lower bound, speeds and the peak joint loads as fractions of limits (the
    jerk: of the trajectory's jerk, the differences of its sampled acceleration)."""
    traj, rp = tp.trajectory, tp.robot_plan
    lim = rp.robot.limits
    k = tp.timing.override
    link = [m for m in traj.moves if m.kind == "link"]
    jerk_link = np.zeros(6)
    if link:
        sel = np.zeros(len(traj.t), dtype=bool)
        for m in link:
            sel |= (traj.t > m.start + 2 / tp.timing.rate) & (traj.t < m.start + m.duration - 2 / tp.timing.rate)
        if sel.any():
            jerk_link = np.abs(traj.jerk[sel]).max(axis=0)
    return TimingFigures(
        cycle_time=float(traj.cycle_time), lower_bound=float(traj.lower_bound), run_in=tp.toolpath.run_in,
        scan_speed=tp.timing.scan_speed, override=k, rate=tp.timing.rate,
        velocity_limits=lim.velocity * k, acc_limits=lim.acceleration * k, jerk_limits=lim.jerk * k,
        peak_velocity=np.abs(traj.qd).max(axis=0) / (lim.velocity * k),
        peak_acceleration=np.abs(traj.qdd).max(axis=0) / (lim.acceleration * k),
        peak_jerk=np.abs(traj.jerk).max(axis=0) / (lim.jerk * k), peak_jerk_abs=np.abs(traj.jerk).max(axis=0),
        peak_jerk_linking=jerk_link / (lim.jerk * k), smoothing_deviation=tp.toolpath.deviation_position,
        smoothing_angle=tp.toolpath.deviation_angle, slow=tuple(traj.slow), events=tuple(traj.events))
