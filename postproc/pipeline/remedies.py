"""The remedies when no placement reaches a plan's path: the beam leaned towards up, the
passes out of reach leaned over the part or left out (reported as unreachable), and the
paper's orientation's plan where the whole-line orientation's loses passes."""

from __future__ import annotations

import dataclasses
import logging
import math
import os

import numpy as np

from ..errors import CheckError
from ..model import ScanPath, used_vertices
from ..planning.clearance import tilt_towards
from ..planning.ordering import concatenate
from ..robot.cell import Cell
from ..robot.placement import PlacementError
from ..robot.reach import PIECE_PAD, pieces_on
from .plan import plan_mesh
from .solve import plan_robot
from .stages import Plan, best_of, digitized, mean_beam

log = logging.getLogger("scanpost")


#: leans of the beam axis from straight down tried, in turn, when no placement reaches the path
TILT_CAPS = (math.radians(60.0), math.radians(45.0), math.radians(30.0))


def solve_reachable(plan: Plan, robot_model: str | None, cell=None, to_path=None,
                    timings: dict[str, float] | None = None, warn: bool = True):
    """Place the part and solve the IK, remedying a path that no placement reaches: first the
    beam axes are turned to lean at most 60°, then 45°, then 30°, from straight down
    (:func:`~postproc.planning.clearance.tilt_towards`) — from the first of these that keeps the
    scanner's housing above the table all along the path (a steep flank's foot scanned from the
    side puts the housing under the table's top); then, for a whole-part plan, the passes that
    are still out of reach are left out (``Plan.dropped``, reported as unreachable).

    to_path: plan → (the path to solve, anything to return with it), e.g. the conditioning
    (default: the plan's own path). warn: log the passes left out as a warning (else at info
    level). Returns (plan as solved, to_path's second value, RobotPlan).
    """
    to_path = to_path or (lambda p: (p.path, None))
    up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
    failure = None
    viewed = plan.segmentation is not None and getattr(plan.segmentation, "views", None) is not None
    caps = (None,) if viewed else (None,) + TILT_CAPS  # a view's beam is not leaned back towards up
    margin = (cell.motion.collision if cell is not None else 0.005)
    clear = [k for k, cap in enumerate(caps) if _housing_above_table(
        plan, plan.path if cap is None else tilt_towards(plan.path, up, cap), up, margin)]
    searched = None  # the last path searched: a cap no beam leans past gives it again
    for cap in caps[clear[0] if clear else 0:]:
        leaned = plan.path if cap is None else tilt_towards(plan.path, up, cap)
        if leaned is searched:
            continue
        searched = leaned
        tried = plan if cap is None else dataclasses.replace(plan, path=leaned, tilt_cap=cap)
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
    fills = _fill_passes(tried)
    if viewed and set(exc.unreachable) & fills:  # fill passes out of reach: extras, left out at once
        kept = _drop_passes(tried, sorted(set(exc.unreachable) & fills))
        path, extra = to_path(kept)
        try:
            return kept, extra, plan_robot(kept, robot_model, _from(cell, exc), timings, path=path)
        except PlacementError as again:
            if again.nothing:
                raise failure from None
            tried, exc = kept, again
            fills = _fill_passes(tried)
    if viewed and set(exc.unreachable) - fills:  # the passes out of reach, leaned over the part (the rest kept)
        lean = sorted(set(exc.unreachable) - fills)  # (a fill pass leans as its planning leaned it)
        # each try starts where the last failure came nearest (searching again only where that
        # leaves many out), then adds the passes it names
        for _ in range(LEAN_ROUNDS):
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
                solved = again, extra, plan_robot(again, robot_model, _from(cell, exc), timings, path=path)
                log.info("%s: placement: passes %s leaned to %.0f° from straight down to be reached",
                         os.path.basename(plan.surface.source), _numbers(lean), math.degrees(TILT_CAPS[1]))
                return solved
            except PlacementError as other:
                log.debug("passes %s leaned to %.0f°: %s", _numbers(lean), math.degrees(TILT_CAPS[1]), other)
                if other.unreachable:  # what is left out next is left out of the leaned plan
                    tried, exc = again, other
                more = sorted(set(other.unreachable) - set(lean) - fills)
                if not more:
                    break
                lean = sorted(set(lean) | set(more))
    searched = 0  # the rounds whose placement was searched for (not named at once by the last one)
    cut = np.zeros(len(tried.path.position), dtype=bool)  # the rows of passes cut to their pieces
    spared = 0  # the rounds that kept pieces of passes, not counted in ``searched``
    while True:
        left = sorted(set(exc.unreachable))
        if plan.segmentation is None or not left or len(left) >= tried.path.n_passes:
            raise failure
        if viewed:  # fill passes go first, then those that look sideways: without them the tops may be reached
            path = tried.path
            facing = np.bincount(path.pass_index, weights=-(path.beam_axis @ up), minlength=path.n_passes) \
                / np.maximum(np.bincount(path.pass_index, minlength=path.n_passes), 1)
            sideways = [p for p in left if facing[p] < math.cos(TOP_VIEW)]
            left = [p for p in left if p in _fill_passes(tried)] or sideways or left
        out = np.isin(tried.path.pass_index, left)
        pieces = []  # the passes cut to the pieces the robot reaches (each once: named again, left out)
        if viewed and exc.reached is not None:
            solved, extra = to_path(tried)  # the path the placement was solved on
            if len(solved.position) == len(exc.reached):
                fresh = [p for p in left if not cut[tried.path.pass_index == p].any()]
                keep = pieces_on(tried.path, solved, exc.reached, fresh, getattr(extra, "run_in", 0.0) + PIECE_PAD)
                pieces = [p for p in fresh if keep[tried.path.pass_index == p].any()]
                out &= ~(keep & np.isin(tried.path.pass_index, pieces))
        kept = _drop_rows(tried, out)
        cut = cut[~out] | np.isin(tried.path.pass_index[~out], pieces)
        whole = [p for p in left if p not in pieces]
        log.log(logging.WARNING if warn else logging.INFO, "%s: placement: %s; %s (their area is reported as "
                "unreachable)%s", os.path.basename(plan.surface.source), exc.problem,
                "; ".join(([f"leaving {len(whole)} of {tried.path.n_passes} passes out"] if whole else [])
                          + ([f"keeping of pass{'es' if len(pieces) > 1 else ''} {_numbers(pieces)} the pieces "
                              f"reached and clear there"] if pieces else [])),
                "".join("; " + x for x in _lost_patches(tried, kept)) if viewed else "")
        path, extra = to_path(kept)
        try:
            return kept, extra, plan_robot(kept, robot_model, _from(cell, exc), timings, path=path)
        except PlacementError as again:
            if pieces and spared < DROP_ROUNDS:  # a round that kept pieces is not counted (named again:
                spared += 1  # those passes go whole in the next), up to DROP_ROUNDS of them
            else:
                searched += not again.at_start
            if searched >= DROP_ROUNDS:
                raise
            tried, exc = kept, again


def _fill_passes(plan: Plan) -> set[int]:
    """The passes (0-based) of the plan's fill passes (:mod:`postproc.planning.fill`)."""
    path = plan.path
    if path.patch_index is None or not plan.patches:
        return set()
    fill = np.array([p.fill for p in plan.patches] + [False])
    return set(np.unique(path.pass_index[fill[path.patch_index]]).tolist())


def _only_fills_dropped(plan: Plan) -> bool:
    """True where every pass the plan left out for the robot's reach was a fill pass: the plan
    of the patches themselves is whole."""
    d = plan.dropped
    if d is None or not len(d.position) or d.patch_index is None or not plan.patches:
        return False
    fill = np.array([p.fill for p in plan.patches] + [False])
    return bool(fill[d.patch_index].all())


def _from(cell, failed):
    """The cell with the automatic placement trying first where the failed search ``failed``
    (a PlacementError) came nearest: there the passes it named fail and the others are
    reached, so that with those passes left out it may be taken at once."""
    cell = cell if cell is not None else Cell()
    if cell.part is not None or getattr(failed, "placed", None) is None:
        return cell
    return dataclasses.replace(cell, start=failed.placed)


#: how many times the passes that no placement reaches are left out, and the placement
#: searched for again, before the job fails (a round where the placement tried first names
#: the passes it leaves out at once is not counted: each leaves one pass out at least; nor,
#: up to DROP_ROUNDS of them, is a round that kept pieces of passes: without that, NIST CTC-01's
#: plan of every side on the KR 16 ran out of rounds and scanned 63.1 % of its accessible
#: area, against 71.0 % leaving those passes out whole)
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
    s = plan.settings
    if s.orientation != "visibility" or s.strategy == "zigzag" or plan.mesh is None:
        return solve_reachable(plan, robot_model, cell, to_path, timings)
    failure = None
    try:
        got = solve_reachable(plan, robot_model, cell, to_path, timings, warn=False)
    except CheckError as exc:
        got, failure = None, exc

    def dropped(solved: Plan) -> bool:  # passes of the patches lost (fill passes are extras)
        return solved.dropped is not None and len(solved.dropped.position) > 0 and not _only_fills_dropped(solved)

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
    start = cell  # the paper's plan tried first where the whole-line plan was placed (same passes)
    if got is not None and got[2].placed is not None and (cell is None or cell.part is None):
        start = dataclasses.replace(cell if cell is not None else Cell(), start=got[2].placed)
    try:
        other = solve_reachable(paper, robot_model, start, to_path, timings, warn=False)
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


def _drop_passes(plan: Plan, passes: list[int], collided: bool = False) -> Plan:
    """The plan without ``passes`` (0-based), the others renumbered; they go to ``dropped``
    (out of reach), or to ``collided`` (kept clear of a collision), with those left out before."""
    return _drop_rows(plan, np.isin(plan.path.pass_index, passes), collided)


def _drop_rows(plan: Plan, out: np.ndarray, collided: bool = False) -> Plan:
    """The plan without the path's rows ``out`` (N,) bool: as :func:`_drop_passes`, where a
    pass may lose some of its rows (the pieces of a pass out of reach that the robot reaches,
    :mod:`~postproc.robot.reach`): its runs are split where rows are left out between."""
    path = plan.path

    def subset(rows: np.ndarray) -> ScanPath:
        pas = path.pass_index[rows]
        _, new = np.unique(pas, return_inverse=True)
        # a pass whose segment lost rows between: a new segment at every break, numbered anew
        old = path.segment_index[rows]
        cut = np.r_[True, (np.diff(pas) != 0) | (np.diff(old) != 0) | (np.diff(rows) != 1)]
        split = np.isin(pas, pas[1:][(np.diff(pas) == 0) & (np.diff(old) == 0) & (np.diff(rows) != 1)])
        count = np.cumsum(cut) - 1
        first = np.r_[True, np.diff(pas) != 0]
        seg = np.where(split, count - np.maximum.accumulate(np.where(first, count, 0)), old)
        return dataclasses.replace(
            path, position=path.position[rows], laser_dir=path.laser_dir[rows], beam_axis=path.beam_axis[rows],
            pass_index=new.astype(np.int64), segment_index=seg.astype(np.int64),
            on_part=None if path.on_part is None else path.on_part[rows],
            patch_index=None if path.patch_index is None else path.patch_index[rows])

    kept = subset(np.flatnonzero(~out))
    patches = []
    for i, p in enumerate(plan.patches):
        n = len(np.unique(kept.pass_index[kept.patch_index == i])) if kept.patch_index is not None else p.passes
        why = "kept clear of a collision" if collided else "out of reach"
        if n < p.passes:
            note = p.note or (f"{p.passes - n} of its {p.passes} passes {why}" if n else why)
        elif path.patch_index is not None and out[path.patch_index == i].any():  # pieces of passes lost
            note = p.note or f"parts of its passes {why}"
        else:
            note = p.note
        patches.append(dataclasses.replace(p, passes=n, note=note))
    left = subset(np.flatnonzero(out))
    before = plan.collided if collided else plan.dropped
    if before is not None and len(before.position):
        left = concatenate([before, left], [0, 0])
    return dataclasses.replace(plan, path=kept, patches=tuple(patches), **{"collided" if collided else "dropped": left})
