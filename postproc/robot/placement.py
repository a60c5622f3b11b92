"""Automatic placement of the part in front of the robot.

The part rests upright — its ``up`` (whole-part plans; otherwise its path's mean beam axis
reversed) along the base's +z — and is placed by three numbers: how far its path's centre is
from axis 1 (in front of the robot, along the base's x), the height of its path's top, and its
turn about the vertical. A placement is scored on a sample of the path (the run ends, points
about every 15 mm, and the via poses of the linking moves) in closed form: for each pass the
best arm configuration and laser flip, the smallest of its distance to the joint limits (after
the best whole turns of each joint, less the margin) and to the wrist singularity (less the
threshold); unreachable points score below every reachable placement, by their share. The
placement's score is its worst pass's. The search is global then local — scipy's Sobol
sequence over the three numbers (each point screened first on the runs' ends and via poses
alone: most are out of reach there), then a shrinking pattern search from the best few (every
candidate of a round scored in one vectorised batch), a second and denser
round where no placement reaches every pass (a small arm and a large part) — on a thinned
sample of the path (about ``SEARCH_POINTS`` points, so that its cost does not grow with the
path's); its best distinct placements are scored again on the full sample, and the best of
those are then solved in full (:func:`~postproc.robot.branches.solve_path`: continuity,
the checks that name pass and point) until one passes. Deterministic.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..errors import CheckError
from ..model import JointPath, ScanPath
from .arm import Robot
from .branches import solve_path, tcp_poses, via_poses, via_rows
from .cell import Motion, pose
from .keepout import Keepout, mark
from .reach import reached_pieces
from .sobol import sobol3

log = logging.getLogger("scanpost")

#: samples along the runs for scoring: at least this far apart (m) unless the tool turns by
#: this much (rad) before, so that a branch change shows as a jump between samples
SAMPLE_STEP = 0.010
SAMPLE_TURN = math.radians(3.0)
#: the best placements solved in full (and checked for collisions) before the search gives up
SOLVED = 12
#: Sobol points of the global search, and local searches from the best of them: rounds of a
#: pattern of points about each (a Sobol cube of ±LOCAL_STEP of the range, shrinking by
#: LOCAL_SHRINK a round), scored together
GLOBAL_POINTS = 512
#: ... drawn in chunks of GLOBAL_CHUNK, the round's global part ending once FEASIBLE_ENOUGH of
#: them reach every pass (the local searches then start from the best of those)
GLOBAL_CHUNK = 128
FEASIBLE_ENOUGH = 32
LOCAL_STARTS = 4
LOCAL_POINTS = 16
LOCAL_ROUNDS = 5
LOCAL_STEP = 0.08
LOCAL_SHRINK = 0.6
LOCAL_CAP = math.radians(45.0)
#: the second, denser round runs only where a placement of the first reaches all passes but
#: this share at most (a part far larger than the arm's reach: each failed search took 3,200
#: scored placements, and the remedies search again several times)
DENSER_LEFT = 0.25
#: where no placement reaches every pass and the best by its worst pass leaves more than this
#: share out, the failure names those of the placement that reaches the most of the path
#: (below it, naming those gave the bunny scan 81.6 % of its sides instead of 85.9 %)
NAME_REACHED_LEFT = 0.5
#: the search scores placements on about this many samples of the path (its runs' ends and
#: points evenly spread), and then its best ``FINE_CANDIDATES`` on every sample: its cost does
#: not grow with the number of points
SEARCH_POINTS = 160
FINE_CANDIDATES = 32
FINE_CHUNKS = 8


class PlacementError(CheckError):
    """No placement lets the robot scan every pass; ``unreachable``: the passes (0-based)
    that the best placement found leaves out of reach; ``placed``: that placement's (3,)
    numbers (:attr:`Placement.u`) where it reaches the others, or None (the passes named are
    those no placement reaches); ``at_start``: named by the placement tried first, without a
    search."""

    def __init__(self, problem: str, *, unreachable: tuple[int, ...] = (), nothing: bool = False,
                 placed: np.ndarray | None = None, at_start: bool = False, reached: np.ndarray | None = None,
                 **where) -> None:
        self.unreachable = tuple(unreachable)
        self.at_start = at_start  # named by the placement tried first, without a search
        self.nothing = nothing  # no placement reaches any pass: no remedy of the path will help
        self.placed = None if placed is None else np.asarray(placed, float)
        self.reached = reached  # (N,) bool: the path's rows reached at ``placed`` (pieces of those named)
        super().__init__(problem, **where)

    def located(self, **where):
        new = super().located(**where)
        new.unreachable, new.nothing, new.placed, new.reached = self.unreachable, self.nothing, self.placed, \
            self.reached
        new.at_start = self.at_start
        return new


@dataclass(frozen=True)
class Placement:
    """Where the part went and why: pose (4, 4) in the base frame, placements scored, and
    how many of them reached every pass (on the search's thinned sample)."""

    part_pose: np.ndarray
    description: str
    tried: int
    feasible: int
    u: np.ndarray | None = None  # (3,) distance from axis 1 (m), height of the path's top (m), turn (rad)


def align(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(4, 4) the smallest rotation taking unit vector a to unit vector b."""
    v = np.cross(a, b)
    c = float(a @ b)
    out = np.eye(4)
    if np.linalg.norm(v) < 1e-12:
        if c < 0:  # opposite: half a turn about any perpendicular axis
            axis = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
            axis /= np.linalg.norm(axis)
            out[:3, :3] = 2 * np.outer(axis, axis) - np.eye(3)
        return out
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    out[:3, :3] = np.eye(3) + vx + vx @ vx / (1 + c)
    return out


class _Scorer:
    """Scores placements u = (distance from axis 1, height of the path's top, turn) of a path
    on a robot, vectorised over placements and passes (module docstring), on the samples
    :func:`_samples` keeps ``step`` (m) apart (turns scaled alike; joint steps between
    neighbouring samples allowed in proportion); ``keep_side``: a pass scored turned 180°
    about the beam only where it is not reached as planned; ``centre``: the path's point that
    u places (rest frame; default the top centre of its bounds); ``rows``: the path's rows to
    score instead of those samples; ``vias``: (rows, back-offs, rises) of the via poses
    instead of those of ``links`` (:func:`~postproc.robot.branches.via_rows`)."""

    def __init__(self, robot: Robot, path: ScanPath, tool: np.ndarray, motion: Motion, links, up,
                 keepout: Keepout | None = None, step: float = SAMPLE_STEP, keep_side: bool = False,
                 centre: np.ndarray | None = None, ends: bool = False, rows: np.ndarray | None = None,
                 vias: tuple | None = None):
        self.robot, self.motion, self.keepout, self.keep_side = robot, motion, keepout, keep_side
        self.args = path, tool, up, links  # for reached_rows
        scale = max(1.0, step / SAMPLE_STEP)
        if rows is None:
            rows = np.concatenate([np.unique(r[[0, -1]]) if ends else _samples(path, r, step, SAMPLE_TURN * scale)
                                   for r in path.runs()])
        rows = rows[np.argsort(path.pass_index[rows], kind="stable")]  # each pass's samples together
        self.rows = rows
        v_rows, v_off, v_rise = vias if vias is not None else via_rows(path, links) if links is not None else \
            (np.zeros(0, int), np.zeros(0), np.zeros((0, 3)))
        v_order = np.argsort(path.pass_index[v_rows], kind="stable")
        v_rows, v_off, v_rise = v_rows[v_order], v_off[v_order], v_rise[v_order]
        self.rest = align(up, np.array([0.0, 0.0, 1.0]))
        pts = path.position @ self.rest[:3, :3].T
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        self.centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), hi[2]]) if centre is None \
            else np.asarray(centre, float)
        if keepout is not None:  # (H, 2) the part's outline about the path's centre, placement frame
            self.footprint = (keepout.outline @ self.rest[:3, :3].T)[:, :2] - self.centre[:2]
        tool_inv = np.linalg.inv(tool)
        self.local = []  # per flip: flange poses (n, 4, 4) relative to the placement
        origin = pose(-self.centre, (0, 0, 0)) @ self.rest
        for f in ((False, True) if motion.flip_laser else (False,)):
            t = tcp_poses(path, origin, f)
            self.local.append(np.concatenate([t[rows], via_poses(t[v_rows], origin, v_off, v_rise)]) @ tool_inv)
        self.n_points = len(rows)
        self.passes = path.n_passes
        pas, seg = path.pass_index[rows], path.segment_index[rows]
        self.present = np.unique(pas)  # the pass numbers with samples (the others: points dropped)
        self.starts = np.searchsorted(pas, self.present)  # each pass's first sample
        self.counts = np.diff(np.r_[self.starts, len(rows)])
        # sample pairs (i, i + 1) of one run: a jump between them is a branch change or a singularity
        self.pair = np.r_[(np.diff(pas) == 0) & (np.diff(seg) == 0) & (not ends), False]
        self.max_step = motion.max_joint_step * scale
        v_pas = path.pass_index[v_rows]
        self.via_passes = np.searchsorted(self.present, np.unique(v_pas))  # positions in present
        self.via_starts = np.searchsorted(v_pas, np.unique(v_pas))
        self.via_pass = np.searchsorted(self.present, v_pas)  # each via's position in present
        where = np.full(len(path.position), -1, dtype=np.int64)
        where[rows] = np.arange(len(rows))
        self.attach = where[v_rows]  # the sample each via starts from
        self.lo = robot.limits.lower + motion.joint_margin
        self.hi = robot.limits.upper - motion.joint_margin

    def placed(self, u: np.ndarray) -> np.ndarray:
        """(4, 4) the part frame in the base frame for placement u."""
        return pose((u[0], 0.0, u[1]), (0.0, 0.0, u[2])) @ pose(-self.centre, (0, 0, 0)) @ self.rest

    def scores(self, us: np.ndarray) -> np.ndarray:
        """(B, P) the score of every pass at each placement (rad; below −1: out of reach)."""
        us = np.atleast_2d(us)
        out = np.empty((len(us), self.passes))
        for a in range(0, len(us), 16):
            out[a:a + 16] = self._pass_scores(self.branches(us[a:a + 16]))
        return out

    def branches(self, batch: np.ndarray) -> np.ndarray:
        """(b, F, n + m, 8, 6) the IK solutions of the samples and then the via poses at
        placements ``batch`` (b, 3), per laser flip and branch; NaN where there is none or it
        breaks the :class:`~postproc.robot.keepout.Keepout` proxies."""
        lift = np.stack([pose((u[0], 0.0, u[1]), (0.0, 0.0, u[2])) for u in batch])
        flanges = [lift[:, None] @ local[None] for local in self.local]  # per flip (b, n, 4, 4)
        q = np.stack([self.robot.closed.ik(f.reshape(-1, 4, 4)).reshape(len(batch), len(f[0]), 8, 6)
                      for f in flanges], axis=1)
        if self.keepout is not None:
            mark(self.keepout, self.robot.closed, self.footprint, self.centre, batch, flanges, q)
        return q

    def reached_rows(self, u: np.ndarray, passes) -> np.ndarray:
        """(N,) bool over the path's rows: False on the rows of ``passes`` (0-based) that are
        not in the pieces the robot reaches at placement u (:func:`~postproc.robot.reach.reached_pieces`,
        on every row of those passes)."""
        path, tool, up, links = self.args
        rows = np.flatnonzero(np.isin(path.pass_index, passes))
        vias = ([], [], [])  # at every row, its run's via poses: each row may end a piece
        for r, lk in zip(path.runs(), links if links is not None else ()):
            if np.isin(path.pass_index[r[0]], passes):
                for b, h in lk.before + lk.after:
                    vias[0].append(r)
                    vias[1].append(np.full(len(r), b))
                    vias[2].append(np.tile(h * np.asarray(lk.up, float), (len(r), 1)))
        vias = tuple(np.concatenate(v) if v else np.zeros((0,) + (3,) * (i == 2), int if i == 0 else float)
                     for i, v in enumerate(vias))
        every = _Scorer(self.robot, path, tool, self.motion, None, up, self.keepout, keep_side=self.keep_side,
                        centre=self.centre, rows=rows, vias=vias)
        q = every.branches(np.asarray(u, float)[None])[0]
        pair = np.r_[(np.diff(path.pass_index[rows]) == 0) & (np.diff(path.segment_index[rows]) == 0)
                     & (np.diff(rows) == 1), False]
        keep = reached_pieces(q[:, :len(rows)], self.robot.closed.wrist_margin(q[:, :len(rows)]), self.lo, self.hi,
                              self.motion.singularity, self.motion.max_joint_step, path.position[rows],
                              path.pass_index[rows], pair, passes, q[:, len(rows):], np.searchsorted(rows, vias[0]))
        out = ~np.isin(path.pass_index, passes)
        out[rows[keep]] = True
        return out

    def _pass_scores(self, q: np.ndarray) -> np.ndarray:
        """q: (B, F, n, 8, 6) → (B, P): per pass (samples ``starts``…), per flip and branch, the
        smaller of the joint-limit margin (after the best whole turns) and the wrist's; the
        best branch's. Out of reach (a point without IK, a jump, a via): −1 − the share left."""
        two_pi = 2 * math.pi
        lo, hi, starts = self.lo, self.hi, self.starts
        n = self.n_points
        qs = q[:, :, :n]
        nan = np.isnan(qs)
        bad = nan.any(-1)  # (B, F, n, 8)
        share = np.add.reduceat(bad, starts, axis=2) / self.counts[:, None]  # (B, F, P', 8)
        qu = _unwrap(np.where(nan, 0.0, qs))  # a pass's unwrapping, up to whole turns
        jump = np.zeros(bad.shape, dtype=bool)
        jump[:, :, :-1] = (np.abs(np.diff(qu, axis=2)) > self.max_step).any(-1) & self.pair[:-1, None]
        broken = np.logical_or.reduceat(bad | jump, starts, axis=2)  # (B, F, P', 8)
        qmin, qmax = np.minimum.reduceat(qu, starts, axis=2), np.maximum.reduceat(qu, starts, axis=2)
        k = np.round((lo + hi - qmin - qmax) / (2 * two_pi))  # (B, F, P', 8, 6)
        margin = np.minimum(qmin + two_pi * k - lo, hi - qmax - two_pi * k).min(axis=-1)
        wrist = np.minimum.reduceat(self.robot.closed.wrist_margin(qu), starts, axis=2)
        score = np.minimum(margin, wrist - self.motion.singularity)
        if len(self.attach):
            qv = q[:, :, n:]  # (B, F, m, 8, 6)
            bad_v = np.isnan(qv).any(-1)
            ref = qu[:, :, self.attach] + two_pi * k[:, :, self.via_pass]
            qv = np.where(np.isnan(qv), 0.0, qv)
            qv = qv + two_pi * np.round((ref - qv) / two_pi)
            mv = np.minimum.reduceat(np.minimum(qv - lo, hi - qv).min(axis=-1), self.via_starts, axis=2)
            bad_v = np.logical_or.reduceat(bad_v, self.via_starts, axis=2)
            at = self.via_passes
            score[:, :, at] = np.where(bad_v, -1.0, np.minimum(score[:, :, at], mv))
            share[:, :, at] = np.maximum(share[:, :, at], bad_v * 0.5)
        score = np.where(broken, -1.0 - share, score)
        res = np.full((q.shape[0], self.passes), np.inf)  # a pass number with no point left: no bound
        best = score.max(axis=3)  # (B, F, P')
        if self.keep_side and best.shape[1] > 1:  # turned only where the pass cannot run as planned
            res[:, self.present] = np.where(best[:, 0] > 0, best[:, 0], best.max(axis=1))
        else:
            res[:, self.present] = best.max(axis=1)
        return res


def _unwrap(q: np.ndarray) -> np.ndarray:
    """``np.unwrap(q, axis=2)`` for angles in (−π, π] (steps below 2π): a step past π is a
    whole turn the other way."""
    d = np.diff(q, axis=2)
    turns = (d < -math.pi).astype(np.int8) - (d > math.pi)
    out = q.copy()
    out[:, :, 1:] += (2 * math.pi) * np.cumsum(turns, axis=2, dtype=np.int32)
    return out


def _samples(path: ScanPath, run: np.ndarray, step: float = SAMPLE_STEP, turn: float = SAMPLE_TURN) -> np.ndarray:
    """Rows of one run to score: its ends and points ``step`` apart, or nearer where the beam
    axis or the laser line turns by ``turn`` before."""
    pos, vc, vl = path.position[run], path.beam_axis[run], path.laser_dir[run]
    keep = [0]
    cos_turn = math.cos(turn)
    last = 0
    for i in range(1, len(run)):
        if (np.linalg.norm(pos[i] - pos[last]) >= step or vc[i] @ vc[last] < cos_turn
                or abs(vl[i] @ vl[last]) < cos_turn):
            keep.append(i)
            last = i
    if keep[-1] != len(run) - 1:
        keep.append(len(run) - 1)
    return run[np.array(keep)]


def place_part(robot: Robot, path: ScanPath, tool: np.ndarray, motion: Motion = Motion(),
               home: np.ndarray | None = None, links=None, up: np.ndarray | None = None,
               collides=None, keepout: Keepout | None = None, keep_side: bool = False,
               start: np.ndarray | None = None) -> tuple[Placement, JointPath]:
    """Find the placement of the part that keeps its path farthest from the joint limits and
    the wrist singularity (module docstring) and solve the path there.

    up: (3,) the part's up in its own frame (None: the path's mean beam axis reversed).
    links: the back-offs of the runs (their via poses must be reachable too).
    collides: (part pose (4, 4), joint path) → None, or a CheckError saying what would hit
    what along the path there; a placement where something does is passed over. Where it has
    ``clear_rows`` ((part pose, joint path, passes) → (N,) bool, the points of those passes
    clear), a failure from collisions carries them (``PlacementError.reached``). keepout: the
    cheap proxies of collisions the scoring holds to (:class:`Keepout`). keep_side: as
    :func:`~postproc.robot.branches.solve_path` (a pass is scored turned only where it
    cannot be run as planned). start: (3,) a placement u to try first, e.g. the one found
    before the job planned again (:func:`_from_start`: taken where it reaches and clears
    every pass; where it leaves a few out of reach, those are named at once).
    Raises PlacementError naming the passes that no placement reaches.
    """
    if robot.closed is None:
        from .grid import place_on_grid

        return place_on_grid(robot, path, tool, motion, home, links, up)
    failure: CheckError | None = None
    if up is None:
        beam = path.beam_axis.mean(axis=0)
        up = -beam / np.linalg.norm(beam)
    up = np.asarray(up, float)
    fine = _Scorer(robot, path, tool, motion, links, up, keepout, keep_side=keep_side)
    step = coarse_step(path)  # the search on a thinned sample, its best few on every sample

    def attempt(placed: np.ndarray):
        """(joint path or None, None or the CheckError saying what fails) at a placement."""
        try:
            jp = solve_path(robot, path, placed, tool, motion, home, links, keep_side)
            return jp, collides(placed, jp) if collides is not None else None
        except CheckError as exc:
            return None, exc

    if start is not None:
        got = _from_start(start, fine, attempt)
        if got is not None:
            return got
    scorer = fine if step <= SAMPLE_STEP else _Scorer(robot, path, tool, motion, links, up, keepout, step, keep_side)
    ends = _Scorer(robot, path, tool, motion, links, up, keepout, keep_side=keep_side, ends=True)

    def screened(us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, P) the scores of placements us: on the runs' ends and via poses first, then on
        the search's sample only where those reach every pass (a pass out of reach at its ends
        is out of reach); and (B,) which are the ends' scores only (at least as high)."""
        out = ends.scores(us)
        ok = out.min(axis=1) > 0
        if ok.any():
            out[ok] = scorer.scores(us[ok])
        return out, ~ok
    reach = robot.reach
    shoulder = robot.closed.shoulder
    lower = np.array([0.1 * reach, shoulder - 1.0 * reach, -math.pi])
    upper = np.array([1.1 * reach, shoulder + 0.5 * reach, math.pi])
    drawn = 0  # Sobol points drawn so far
    seen_u: list[np.ndarray] = []
    seen_s: list[np.ndarray] = []

    pattern = 2.0 * sobol3(0, LOCAL_POINTS) - 1.0  # (L, 3) in the unit cube
    for count in (GLOBAL_POINTS, 4 * GLOBAL_POINTS):  # the second round only where none is feasible
        # the Sobol points in chunks, until FEASIBLE_ENOUGH of them reach every pass
        us, table, partial = np.zeros((0, 3)), np.zeros((0, scorer.passes)), np.zeros(0, dtype=bool)
        for a in range(0, count, GLOBAL_CHUNK):
            more = lower + sobol3(drawn, min(GLOBAL_CHUNK, count - a)) * (upper - lower)
            drawn += len(more)
            reached = int((table.min(axis=1) > 0).sum())  # placements so far that reach every pass
            if a == 0 or reached >= LOCAL_STARTS:
                got, ends_only = screened(more)
            else:  # few reach every pass: every placement is scored in full below anyway
                got, ends_only = scorer.scores(more), np.zeros(len(more), dtype=bool)
            us, table, partial = np.vstack([us, more]), np.vstack([table, got]), np.r_[partial, ends_only]
            if int((table.min(axis=1) > 0).sum()) >= FEASIBLE_ENOUGH:
                break
        if int((table.min(axis=1) > 0).sum()) < LOCAL_STARTS and partial.any():
            # the local searches start from placements that do not reach every pass, and the
            # failure names passes: those are ranked on the search's sample, as unscreened
            table[partial] = scorer.scores(us[partial])
        seen_u.append(us)
        seen_s.append(table)
        worst = table.min(axis=1)
        # local searches from the best few, all at once: a pattern about each, moved to its best
        # point where that is better, shrinking (a margin past 45° counts as 45°). Every round
        # runs: its points are candidates too (stopping a search at 30° or 45° left the UR5e
        # fewer placements that clear the arm, and it scanned less of the closed part)
        top = np.argsort(-worst, kind="stable")[:LOCAL_STARTS]
        at, value = us[top].copy(), np.minimum(worst[top], LOCAL_CAP)
        step = LOCAL_STEP * (upper - lower)
        for _ in range(LOCAL_ROUNDS):
            cand = np.clip(at[:, None, :] + step * pattern[None], lower, upper).reshape(-1, 3)
            s = scorer.scores(cand)
            seen_u.append(cand)
            seen_s.append(s)
            v = np.minimum(s.min(axis=1), LOCAL_CAP).reshape(len(at), -1)
            k = v.argmax(axis=1)
            better = v[np.arange(len(at)), k] > value
            at[better] = cand.reshape(len(at), -1, 3)[np.arange(len(at)), k][better]
            value = np.maximum(value, v[np.arange(len(at)), k])
            step = LOCAL_SHRINK * step
        if max(float(t.min(axis=1).max()) for t in seen_s) > 0:
            break
        if (np.vstack(seen_s).max(axis=0) <= 0).all():  # no pass reached at all: fail fast
            break
        if max(int((t > 0).sum(axis=1).max()) for t in seen_s) < (1.0 - DENSER_LEFT) * scorer.passes:
            break  # none comes near: a denser round would not find a placement reaching them all
    all_u = np.clip(np.vstack(seen_u), lower, upper)
    all_s = np.vstack(seen_s)
    feasible = int((all_s.min(axis=1) > 0).sum())
    span = upper - lower
    tried: list[np.ndarray] = []
    fewest = None  # the failure naming the fewest passes: (it, its u, part pose, joint path)
    best: tuple[float, np.ndarray, np.ndarray] | None = None  # the best fine score seen: (worst, per pass, u)
    for u, s in _rescored(all_u, all_s, fine, scorer is fine, 0.05 * span):
        if best is None or s.min() > best[0]:
            best = (float(s.min()), s, u)
        if len(tried) >= SOLVED:
            break
        if s.min() <= 0 or any((np.abs(u - v) < 0.05 * span).all() for v in tried):
            continue  # next to a placement that failed: try a different one
        tried.append(u)
        placed = scorer.placed(u)
        jp, hit = attempt(placed)
        if hit is not None:
            log.debug("placement %s mm, %.0f°: %s", np.round(u[:2] * 1e3), math.degrees(u[2]), hit)
            failure = failure or hit
            named = getattr(hit, "unreachable", ())
            if named and (fewest is None or len(named) < len(fewest[0].unreachable)):
                fewest = hit, u, placed, jp
            continue
        return Placement(placed, _described(u, jp), len(all_u), feasible, u), jp
    never = np.flatnonzero(all_s.max(axis=0) <= 0)  # on the search's samples: out of reach on all
    if best is not None and best[0] <= 0 and len(never) < len(scorer.present) \
            and (best[1] <= 0).sum() > NAME_REACHED_LEFT * len(scorer.present):
        # none reaches every pass, and the best by the worst pass leaves many out: the passes
        # named, and the placement tried first once they are left out, are those of the
        # placement that reaches the most of the path (the best by the worst pass may reach
        # almost none: the remedies would leave out a few at a time, each round a search)
        weight = _pass_lengths(path)
        pick = _distinct(all_u, np.argsort(-_reached(all_s, weight), kind="stable"), 0.05 * span, FINE_CANDIDATES)
        s = all_s[pick] if scorer is fine else fine.scores(all_u[pick])
        i = int(np.argmax(_reached(s, weight)))
        if _reached(s[i:i + 1], weight)[0] > _reached(best[1][None], weight)[0]:
            best = (float(s[i].min()), s[i], all_u[pick[i]])
    left = np.flatnonzero(best[1] <= 0) if best is not None else never
    guard = (", with the flange clear of the robot's base and the scanner's housing above the table"
             if keepout is not None else "")
    nothing = len(never) == len(scorer.present)
    placed = None  # where the passes named fail and the others are reached, where that is known
    reached = None  # the path's rows reached there: those passes' pieces within reach
    if nothing:
        msg = (f"no placement lets the robot reach any of the {len(never)} passes within the joint limits and "
               f"clear of the wrist singularity{guard} ({len(all_u)} placements tried): the part is beyond "
               f"this robot's reach from any placement")
    elif len(never):
        msg = (f"no placement lets the robot reach pass{'es' if len(never) > 1 else ''} "
               f"{_passes(never)} (of {scorer.passes}) within the joint limits and clear of the wrist "
               f"singularity{guard}; {len(all_u)} placements tried")
    elif len(left):
        msg = (f"no placement reaches every pass at once: the best of {len(all_u)} tried leaves "
               f"pass{'es' if len(left) > 1 else ''} {_passes(left)} out of reach")
        placed = best[2]
        reached = fine.reached_rows(placed, left)
    else:
        if fewest is not None:  # collisions: the placement that has them on the fewest passes
            failure, placed, at, jp = fewest
            if hasattr(collides, "clear_rows"):  # the pieces of those passes clear there
                reached = collides.clear_rows(at, jp, failure.unreachable)
        msg = f"no placement lets the robot scan the whole path: the best fails at {failure}"
        left = np.asarray(getattr(failure, "unreachable", ()), dtype=np.int64)
    raise PlacementError(msg, unreachable=tuple(int(p) for p in (never if len(never) else left)),
                         nothing=nothing, placed=placed, stage="placement", reached=reached)


def _reached(scores: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """(B,) how much of the path placements reach, from their passes' scores (B, P): the
    length of the passes reached (``weight``: (P,) each pass's length), and a hundredth of
    what the others reach (a pass's score out of reach is −1 − the share out of reach)."""
    out = scores <= 0
    share = np.clip(-1.0 - scores, 0.0, 1.0)
    return np.where(out, 0.01 * (1.0 - share), 1.0) @ weight


def _pass_lengths(path: ScanPath) -> np.ndarray:
    """(P,) the length of each pass of ``path``, m (its runs' polylines)."""
    step = np.linalg.norm(np.diff(path.position, axis=0), axis=1)
    same = (np.diff(path.pass_index) == 0) & (np.diff(path.segment_index) == 0)
    return np.bincount(path.pass_index[1:][same], weights=step[same], minlength=path.n_passes)


def _described(u: np.ndarray, jp: JointPath) -> str:
    """Placement u and its joint path's margins, in words."""
    return (f"scanned side up, its path's centre {u[0] * 1e3:.0f} mm in front of axis 1 and its "
            f"top at z = {u[1] * 1e3:.0f} mm in the robot base frame, turned {math.degrees(u[2]):.0f}° "
            f"about z; the path keeps {math.degrees(float(jp.limit_margin.min())):.1f}° from the joint "
            f"limits and {math.degrees(float(jp.wrist.min())):.1f}° from the wrist singularity")


#: a start placement (:func:`place_part`) that leaves at most this share of the passes out of
#: reach is taken to name the passes to leave out; one that leaves more, searched past
START_LEFT = 0.1


def _from_start(start, fine: _Scorer, attempt):
    """(Placement, joint path) at the placement ``start`` where it reaches and clears every
    pass (``attempt``: part pose → (joint path, None or what fails)), else None;
    PlacementError naming the passes it leaves out of reach where those are few
    (``START_LEFT``)."""
    u = np.asarray(start, float)
    score = fine.scores(u[None])[0]
    reached = score > 0
    if reached.all():
        placed = fine.placed(u)
        jp, hit = attempt(placed)
        if hit is None:
            return Placement(placed, _described(u, jp), 1, 1, u), jp
        log.debug("the start placement fails: %s", hit)
        return None
    left = np.flatnonzero(~reached)
    if reached.any() and len(left) <= START_LEFT * len(fine.present):
        raise PlacementError(f"the placement found before leaves pass{'es' if len(left) > 1 else ''} "
                             f"{_passes(left)} (of {fine.passes}) out of reach",
                             unreachable=tuple(int(p) for p in left), placed=u, at_start=True, stage="placement",
                             reached=fine.reached_rows(u, left))
    return None


def _rescored(us: np.ndarray, coarse: np.ndarray, fine: _Scorer, same: bool, apart: np.ndarray):
    """(u, its scores on every sample) of the search's placements ``us`` that reach every pass
    on its sample, best first by their ``coarse`` scores (B, P), in chunks of
    ``FINE_CANDIDATES`` (``FINE_CHUNKS`` at most) scored again on the full sample (``same``:
    they already were) and sorted so. Where none does, one chunk of the best placements
    ``apart`` from each other, so that the failure names the best's passes."""
    order = np.argsort(-coarse.min(axis=1), kind="stable")
    if coarse[order[0]].min() <= 0:  # nothing reaches every pass: the best few, for the message
        order = _distinct(us, order, apart, FINE_CANDIDATES)
    else:
        order = order[coarse[order].min(axis=1) > 0][:FINE_CANDIDATES * FINE_CHUNKS]
    for a in range(0, len(order), FINE_CANDIDATES):
        chunk = order[a:a + FINE_CANDIDATES]
        s = coarse[chunk] if same else fine.scores(us[chunk])
        for i in np.argsort(-s.min(axis=1), kind="stable"):
            yield us[chunk[i]], s[i]


def coarse_step(path: ScanPath) -> float:
    """The sample spacing (m) of the placement search: ``SAMPLE_STEP``, or wider so that the
    path's runs give about ``SEARCH_POINTS`` samples (their ends are always kept)."""
    length = sum(float(np.linalg.norm(np.diff(path.position[r], axis=0), axis=1).sum()) for r in path.runs())
    return max(SAMPLE_STEP, length / SEARCH_POINTS)


def _distinct(us: np.ndarray, order: np.ndarray, apart: np.ndarray, count: int) -> np.ndarray:
    """Up to ``count`` indices of ``us`` taken in ``order``, each at least ``apart`` (per
    coordinate, in one of them) from those taken before."""
    taken: list[int] = []
    for i in order:
        if not any((np.abs(us[i] - us[j]) < apart).all() for j in taken):
            taken.append(int(i))
            if len(taken) == count:
                break
    return np.array(taken, dtype=np.int64)


def _passes(idx: np.ndarray) -> str:
    shown = ", ".join(str(int(p) + 1) for p in idx[:12])
    return shown + (f" and {len(idx) - 12} more" if len(idx) > 12 else "")
