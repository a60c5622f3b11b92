"""Collision model and clearance checks (coal, which ships with Pinocchio).

Bodies: the robot's links as capsules or boxes (``robots/<model>/collision.yaml``, fitted to
the published collision meshes by ``robots/make_collision.py``), the scanner's housing as boxes in
the scanner frame (:attr:`postproc.model.Scanner.body`) and the mount between the flange and
the housing as a capsule, both carried by the flange. Obstacles: the part (a BVH of its whole
mesh), the table it rests on (a slab under the part's footprint, 100 mm wider on each side;
the robot's base and first link stand beside it or under it) and the arm itself (pairs of
bodies three or more links apart; the scanner against the base and the first three links).

Along a trajectory the distances are evaluated where they can have changed: from a sample,
the next is the farthest whose joint motion cannot have moved any body by more than half its
distance above the clearance wanted, nor by more than max(1 mm, 10 %) of its distance (each
joint's turn times the body's reach from that joint's axis: conservative advancement), so no
contact is stepped over and the smallest distance is found within that much (and where it is
made exact, the samples next to it are searched for a nearer one); a bound below the
clearance is made exact at once, so that the steps near a near miss follow the exact
distance (only a body nearer than the clearance, a collision found, steps on by ``FINE``). The distance of
a body near the part is a lower bound within max(1 mm, 10 %) of it: the distance to the
nearest of the points spread over the part less how far the part can be from them, where
that is within the tolerance (a BVH distance query of a box over a finely meshed face visits
thousands of triangles); else the distance to the nearest point of the part found so far,
confirmed by a collision query with a margin (cheap where the margin is not close to the
distance), an exact distance query where it is not confirmed. A body farther has the bound of
the coarsest of those clouds that keeps it within that tolerance. A part planned on its simplified copy
(:mod:`postproc.geometry.simplify`) has every distance to it less the copy's deviation.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..model import bounds, used_vertices
from .bodies import Body, _translation, robot_bodies, tool_bodies
from .obstacles import coarser_clouds, surface_cloud, table_box

# scipy, coal and pinocchio are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

#: the distance evaluations near the smallest found step at most this much motion, m
FINE = 5e-4
#: how many of the smallest lower bounds found are made exact at the end
REFINE = 8
#: bodies whose bounding sphere is farther than this from an obstacle's box are not queried, m
FAR = 0.15


def tolerance(distance: float):
    """How far below a distance its lower bound may be (and the steps between evaluations):
    max(1 mm, 10 %), m."""
    return np.maximum(1e-3, 0.1 * distance)


#: a distance from the cloud looks at no more points than this
CLOUD_MOST = 30_000
#: the bodies' cheap bounds query a cloud of at most this many points at once, and a larger
#: one coarse to fine
CLOUD_DIRECT = 20_000


def _coal_shape(body: Body):
    import coal

    if body.kind == "capsule":
        return coal.Capsule(body.dims[0], body.dims[1])
    return coal.Box(*body.dims)


def _transform(pose: np.ndarray):
    import coal

    t = coal.Transform3s()
    t.setRotation(np.ascontiguousarray(pose[:3, :3]))
    t.setTranslation(np.ascontiguousarray(pose[:3, 3]))
    return t


@dataclass(frozen=True)
class Contact:
    """The smallest distance found: m (negative: penetration), the time (s) or sample, and the
    two bodies ("part" and "table" for the obstacles)."""

    distance: float
    index: int
    first: str
    second: str


class Scene:
    """The bodies and obstacles of one cell, to query at joint values (see the module docstring).

    robot: a :class:`~postproc.robot.arm.Robot`. bodies: its links' and the tool's bodies.
    part: (vertices (V, 3), faces (F, 3)) in the robot base frame, m. rest: the part's lowest
    height along ``up`` (base frame), where the table's top is; up: (3,) base frame. slack:
    how far the part as read may lie from ``part`` (the planning copy's deviation,
    :mod:`~postproc.geometry.simplify`), m: every distance to the part is that much less.
    """

    def __init__(self, robot, bodies: list[Body], part: tuple[np.ndarray, np.ndarray], up: np.ndarray,
                 rest: float, slack: float = 0.0):
        import coal
        import pinocchio as pin

        self.robot, self.bodies, self.slack = robot, bodies, float(slack)
        self.model = robot.model
        self.data = self.model.createData()
        names = ["base"] + [f"link_{i}" for i in range(1, 7)] + ["flange"]
        self.frame_ids = [self.model.getFrameId(n) for n in names]
        self._frame_of = [7 if b.on_flange else b.link for b in bodies]  # index into frame_ids
        self.joint_ids = list(range(1, 7))
        self.shapes = [_coal_shape(b) for b in bodies]
        self._radii = np.array([b.radius for b in bodies])
        self._moves = np.arange(6)[None, :] < np.array([b.link for b in bodies])[:, None]  # joint j moves body k
        # each body's half extents along its axes (a capsule: its segment's) and its rounding
        self._half = np.array([0.5 * np.asarray(b.dims) if b.kind == "box" else (0.0, 0.0, 0.5 * b.dims[1])
                               for b in bodies], dtype=float).reshape(len(bodies), 3)
        self._round = np.array([0.0 if b.kind == "box" else b.dims[0] for b in bodies])
        self._on_table = np.array([b.link >= 2 for b in bodies])  # the base and link 1 stand beside it
        v, f = part
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(f), len(v))
        bvh.addVertices(np.ascontiguousarray(v, dtype=float))
        bvh.addTriangles(np.ascontiguousarray(f, dtype=np.int64))
        bvh.endModel()
        self.part = bvh
        self.part_box = bounds(v)
        # a cheap lower bound: the nearest of points spread over the part (at most ``spread``
        # from any point of its surface) less that spread
        self.cloud, self.spread = surface_cloud(v, f)
        self.levels = coarser_clouds(self.cloud, self.spread)
        frame, centre, size = table_box(v, up, rest)
        self.table_pose = np.eye(4)
        self.table_pose[:3, :3], self.table_pose[:3, 3] = frame, centre
        self.table = coal.Box(*size)
        self.table_half = 0.5 * size
        self.request = coal.DistanceRequest()
        self.result = coal.DistanceResult()
        self.crequest = coal.CollisionRequest()
        self.cresult = coal.CollisionResult()
        self.witness: list[np.ndarray | None] = [None] * len(bodies)
        self.identity = coal.Transform3s()
        self.table_tf = _transform(self.table_pose)
        # the pairs of bodies checked against each other: three links apart or more (the
        # scanner against the base and the first three links), but not a pair that already
        # touches at zero joints or at home (capsules round the links overlap at the joints)
        self._pin = pin
        pairs = []
        for i, a in enumerate(bodies):
            for j, b in enumerate(bodies[:i]):
                if a.link == b.link:
                    continue
                tool = a.name.startswith("scanner") or b.name.startswith("scanner")
                if (tool and min(a.link, b.link) <= 3) or (not tool and abs(a.link - b.link) >= 3):
                    pairs.append((i, j))
        self.pairs = []
        rest_poses = [self.poses(np.zeros(6)), self.poses(robot.home)]
        for i, j in pairs:
            gaps = []
            for poses in rest_poses:
                self.result.clear()
                gaps.append(coal.distance(self.shapes[i], _transform(poses[i]), self.shapes[j], _transform(poses[j]),
                                          self.request, self.result))
            if min(gaps) > 0.0:
                self.pairs.append((i, j))
        self._pair_index = np.array(self.pairs, dtype=np.int64).reshape(-1, 2).T  # (2, pairs)

    def poses(self, q: np.ndarray) -> list[np.ndarray]:
        """World poses (4, 4) of the bodies at joint values q."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        pin.updateFramePlacements(self.model, self.data)
        frames = [self.data.oMf[i].homogeneous for i in self.frame_ids]
        return [frames[f] @ b.pose for f, b in zip(self._frame_of, self.bodies)]

    def reach(self, q: np.ndarray, poses: list[np.ndarray]) -> np.ndarray:
        """(B, 6) each body's bounding-sphere reach from each joint's axis origin (0 for the
        joints that do not move it), m."""
        origins = np.stack([self.data.oMi[j].translation for j in self.joint_ids])
        centres = np.stack([pose[:3, 3] for pose in poses])  # a body's pose origin: its centre
        out = np.linalg.norm(centres[:, None] - origins[None], axis=2) + self._radii[:, None]
        return np.where(self._moves, out, 0.0)

    def _point_distances(self, k: int, pose: np.ndarray, p: np.ndarray) -> np.ndarray:
        """(n,) signed distances from body k (at ``pose``) to the points p (n, 3): each an
        upper bound on its distance to anything containing that point."""
        b = self.bodies[k]
        rel = (p - pose[:3, 3]) @ pose[:3, :3]  # the points in the body's frame
        if b.kind == "box":
            out = np.abs(rel) - 0.5 * np.asarray(b.dims)
            return np.linalg.norm(np.maximum(out, 0.0), axis=1) + np.minimum(out.max(axis=1), 0.0)
        r, length = b.dims
        rel[:, 2] -= np.clip(rel[:, 2], -0.5 * length, 0.5 * length)
        return np.linalg.norm(rel, axis=1) - r

    def _pair(self, q: np.ndarray, first: str, second: str):
        """(shape, transform) of two named bodies ("part" and "table" for the obstacles) at
        joint values q."""
        names = [b.name for b in self.bodies]
        poses = self.poses(q)
        k = names.index(first)
        other = {"part": (self.part, self.identity), "table": (self.table, self.table_tf)}.get(second)
        if other is None:
            j = names.index(second)
            other = (self.shapes[j], _transform(poses[j]))
        return (self.shapes[k], _transform(poses[k])), other

    def exact(self, q: np.ndarray, first: str, second: str) -> float:
        """The distance between two named bodies ("part" and "table" for the obstacles) at
        joint values q, queried exactly."""
        import coal

        (a, ta), (b, tb) = self._pair(q, first, second)
        self.result.clear()
        slack = self.slack if second == "part" else 0.0
        return float(coal.distance(a, ta, b, tb, self.request, self.result)) - slack

    def nearest_points(self, q: np.ndarray, first: str, second: str) -> tuple[float, np.ndarray, np.ndarray]:
        """:meth:`exact`'s distance and the nearest point of each body, (3,) each, base frame, m."""
        d = self.exact(q, first, second)
        return d, np.array(self.result.getNearestPoint1(), float), np.array(self.result.getNearestPoint2(), float)

    def nearer(self, q: np.ndarray, first: str, second: str, than: float) -> bool:
        """True where two named bodies come nearer than ``than`` (m) at joint values q (a
        collision query with that margin)."""
        import coal

        (a, ta), (b, tb) = self._pair(q, first, second)
        self.crequest.security_margin = max(than + (self.slack if second == "part" else 0.0), 0.0)
        self.cresult.clear()
        return bool(coal.collide(a, ta, b, tb, self.crequest, self.cresult))

    def _to_table(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B,) a lower bound on each body's distance to the table — its largest separation
        along the table's six face normals — and (B,) whether the body is over the table's top
        (its centre inside the top's outline), where the bound is exact; ``poses`` (B, 4, 4)."""
        axes = self.table_pose[:3, :3]  # the table's axes as columns
        rel = (poses[:, :3, 3] - self.table_pose[:3, 3]) @ axes  # (B, 3) body centres in the table frame
        local = np.abs(np.einsum("ia,bij->baj", axes, poses[:, :3, :3]))  # (B, 3, 3) |body axes|, table frame
        support = np.einsum("baj,bj->ba", local, self._half) + self._round[:, None]  # (B, 3) half extents
        over = (np.abs(rel[:, :2]) <= self.table_half[:2]).all(axis=1) & (rel[:, 2] > 0.0)
        return (np.abs(rel) - self.table_half - support).max(axis=1), over

    def _cloud_distance(self, k: int, pose: np.ndarray, within: float, level: int = 0
                        ) -> tuple[float, np.ndarray | None]:
        """(the distance from body k at ``pose`` to the nearest point of the cloud (its
        coarser ``level``: :attr:`levels`), that point), looking at the points within
        ``within`` (m) of the body's bounding sphere; (inf, None) where there is none or more
        than ``CLOUD_MOST`` (a BVH query is then the cheaper)."""
        b = self.bodies[k]
        tree, points, _ = self.levels[level]
        idx = tree.query_ball_point(pose[:3, 3], b.radius + within, return_sorted=False)
        if not len(idx) or len(idx) > CLOUD_MOST:
            return math.inf, None
        p = points[np.asarray(idx, dtype=np.intp)]
        d = self._point_distances(k, pose, p)
        i = int(np.argmin(d))
        return float(d[i]), p[i]

    def _to_part(self, k: int, pose: np.ndarray, tf) -> float:
        """A lower bound on body k's distance to the part, within ``tolerance`` of it: the
        distance to the nearest point of the coarsest cloud whose spread is within the
        tolerance, less that spread; else the distance to the nearest point of the part found
        (by the clouds, or by a query before: an upper bound) less the tolerance, confirmed by
        a collision query with that margin (cheap where the margin is not close to the
        distance); else an exact distance query. Less ``slack``."""
        import coal

        witness = self.witness[k]
        # an upper bound on the distance: to the point found last, or to the cloud's nearest
        # point to the body's centre (inside the body)
        upper = float(self._point_distances(k, pose, witness[None])[0]) if witness is not None else \
            float(self.cloud.query(pose[:3, 3])[0])
        # no BVH traversal (slow along a large finely meshed face): the coarsest cloud the
        # tolerance allows, a finer one where the distance found is smaller than thought
        for level in range(len(self.levels) - 1, -1, -1):
            spread = self.levels[level][2]
            if level and spread > tolerance(upper):
                continue
            d, point = self._cloud_distance(k, pose, upper, level)
            if point is None:
                break
            if spread <= tolerance(max(d - spread, 0.0)):
                self.witness[k] = point
                return d - spread - self.slack
            if d < upper:  # a nearer point of the part: the next query's start
                self.witness[k], upper = point, d
        if self.witness[k] is not None and self._confirmed(k, tf, upper - tolerance(upper)):
            return upper - tolerance(upper) - self.slack
        self.result.clear()
        d = float(coal.distance(self.shapes[k], tf, self.part, self.identity, self.request, self.result))
        self.witness[k] = np.array(self.result.getNearestPoint2(), float)
        return d - self.slack

    def _confirmed(self, k: int, tf, margin: float) -> bool:
        """True where body k (at transform ``tf``) is no nearer the part than ``margin`` (m,
        above 0): a collision query with that margin."""
        import coal

        if margin <= 0:
            return False
        self.crequest.security_margin = margin
        self.cresult.clear()
        return not coal.collide(self.shapes[k], tf, self.part, self.identity, self.crequest, self.cresult)

    def _centre_bounds(self, centres: np.ndarray) -> np.ndarray:
        """(B,) a lower bound on the distance from each body's centre (B, 3) to the part:
        the nearest point of the coarsest cloud (:attr:`levels`) that keeps the bound within
        max(1 mm, 10 %) of the body's distance (its radius off), less that cloud's spread (a
        cloud of at most ``CLOUD_DIRECT`` points: itself, in one query)."""
        out = np.empty(len(centres))
        todo = np.arange(len(centres))
        for level in range(len(self.levels) - 1 if self.cloud.n > CLOUD_DIRECT else 0, -1, -1):
            tree, _, spread = self.levels[level]
            d = tree.query(centres[todo])[0] - spread
            ok = spread <= tolerance(np.maximum(d - self._radii[todo], 0.0)) if level else np.ones(len(todo), bool)
            out[todo[ok]] = d[ok]
            todo = todo[~ok]
            if not len(todo):
                break
        return out

    def distances(self, q: np.ndarray, best: float = math.inf, clearance: float = 0.0, index: int = -1
                  ) -> tuple[np.ndarray, list[Contact], list[np.ndarray]]:
        """(B,) a lower bound on each body's distance to the part, the table and the other
        bodies it is checked against (within max(1 mm, 10 %) of the distance where it is below
        ``FAR`` and could be below ``best`` — a distance found before —; for the others a cheaper
        bound from points spread over the part), the closest pair of each body and checked self
        pair (at sample ``index``), and the poses."""
        import coal

        poses = self.poses(q)
        stacked = np.stack(poses)
        centres = stacked[:, :3, 3]
        lo, hi = self.part_box
        # a cheap bound is enough where it is above both the smallest found (and its tolerance)
        # and the clearance (a bound below the clearance must be made tight: it may be a miss)
        need = min(FAR, max(best + float(tolerance(best)), clearance + float(tolerance(clearance))))
        outside = np.linalg.norm(np.maximum(0.0, np.maximum(lo - centres, centres - hi)), axis=1)
        dist = np.maximum(outside, self._centre_bounds(centres)) - self._radii - self.slack
        tables, over = self._to_table(stacked)
        tfs = [_transform(pose) for pose in poses]
        found: list[Contact] = []
        for k, b in enumerate(self.bodies):
            if dist[k] < need:
                dist[k] = self._to_part(k, poses[k], tfs[k])
            found.append(Contact(float(dist[k]), index, b.name, "part"))
        for k in np.flatnonzero(self._on_table):
            tgap = float(tables[k])
            if tgap < FAR and not over[k]:  # beside the table: its edge may be nearest
                self.result.clear()
                tgap = float(coal.distance(self.shapes[k], tfs[k], self.table, self.table_tf, self.request,
                                           self.result))
            dist[k] = min(dist[k], tgap)
            found.append(Contact(tgap, index, self.bodies[k].name, "table"))
        if self.pairs:
            i, j = self._pair_index
            gaps = np.linalg.norm(centres[i] - centres[j], axis=1) - self._radii[i] - self._radii[j]
            for (i, j), gap in zip(self.pairs, gaps.tolist()):
                if gap < FAR:
                    self.result.clear()
                    gap = float(coal.distance(self.shapes[i], tfs[i], self.shapes[j], tfs[j], self.request,
                                              self.result))
                found.append(Contact(gap, index, self.bodies[i].name, self.bodies[j].name))
                dist[i] = min(dist[i], gap)
                dist[j] = min(dist[j], gap)
        return dist, found, poses


@dataclass(frozen=True)
class Clearance:
    """The result of a check along a joint path: ``smallest`` the closest contact found
    (distance m, sample index, bodies), ``below`` the samples where some body came nearer than
    the clearance wanted (index, the contact there), ``evaluated`` how many samples were
    queried."""

    smallest: Contact
    below: list[tuple[int, Contact]]
    evaluated: int


def _tool_points(body: Body) -> tuple[np.ndarray, float]:
    """Points of a flange-carried body (flange frame) whose displacement, plus the radius
    times the turn, bounds that of every point of it: a box's corners, a capsule's ends."""
    if body.kind == "box":
        half = 0.5 * np.asarray(body.dims)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        return corners @ body.pose[:3, :3].T + body.pose[:3, 3], 0.0
    r, length = body.dims
    ends = np.array([[0.0, 0.0, -0.5 * length], [0.0, 0.0, 0.5 * length]])
    return ends @ body.pose[:3, :3].T + body.pose[:3, 3], r


def check_samples(scene: Scene, q: np.ndarray, clearance: float, smallest: bool = True,
                  groups: np.ndarray | None = None) -> Clearance:
    """Conservative advancement along the joint samples q (K, 6) (module docstring): the
    closest contact (a lower bound within max(1 mm, 10 %) of it) and every evaluated sample
    nearer than ``clearance`` (m) to the part, the table or the arm itself. The bodies the
    flange carries move as the flange does (exactly, from its poses); the others by a bound
    from the joints' motion. ``smallest`` False: only whether anything comes nearer than the
    clearance, and where (the steps then ask no more than that, and are longer; the closest
    contact is then only the nearest evaluated, and each contact below the clearance is its
    lower bound, confirmed by a collision query). groups: (K,), asking yes or no, a group of
    each sample (its pass): once a sample is found too near, the samples after it of the same
    group are passed over (the group is named: a placement whose arm folds onto the scanner
    along a whole pass is refused after one sample of it, not hundreds)."""
    n = len(q)
    best = Contact(math.inf, -1, "", "")
    below: list[int] = []
    evaluated = 0
    bounds: list[Contact] = []  # per evaluated sample, its smallest contact
    contacts: dict[int, list[Contact]] = {}  # per evaluated sample, every pair's bound
    flange = scene.robot.fk_fast(q)  # (K, 4, 4)
    tool = [k for k, b in enumerate(scene.bodies) if b.on_flange]
    local = [_tool_points(scene.bodies[k]) for k in tool]
    tool_pts = np.vstack([p for p, _ in local]) if local else np.zeros((0, 3))
    ends = np.cumsum([0] + [len(p) for p, _ in local])
    slices = [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]
    radii = [r for _, r in local]
    index = {b.name: k for k, b in enumerate(scene.bodies)}
    i, last_step = 0, 16
    while i < n:
        dist, found, poses = scene.distances(q[i], best.distance if smallest else 0.0, clearance, i)
        evaluated += 1
        contacts[i] = found
        if any(c.distance < clearance for c in contacts[i]):
            # bounds below the clearance made exact (one above it is a lower bound: half of what
            # is above holds as the step), so that a near miss is not stepped over; asking only
            # yes or no, a collision query with the clearance as margin decides instead (a
            # distance into a finely meshed part is costly), and a pair it clears counts as at
            # the clearance (its body then steps to the next sample)
            for m, c in enumerate(contacts[i]):
                if c.distance < clearance:
                    if smallest:
                        contacts[i][m] = Contact(scene.exact(q[i], c.first, c.second), i, c.first, c.second)
                    elif not scene.nearer(q[i], c.first, c.second, clearance):
                        contacts[i][m] = Contact(clearance, i, c.first, c.second)
            for c in contacts[i]:
                for name in (c.first, c.second):
                    k = index.get(name)
                    if k is not None:
                        dist[k] = max(dist[k], min(d.distance for d in contacts[i] if name in (d.first, d.second)))
        near = min(contacts[i], key=lambda c: c.distance) if found else Contact(math.inf, i, "", "")
        bounds.append(near)
        if near.distance < best.distance:
            best = near
        if near.distance < clearance:
            below.append(i)
            if not smallest and groups is not None:
                rest = np.flatnonzero(groups[i + 1:] != groups[i])
                i = i + 1 + int(rest[0]) if len(rest) else n
                continue
        reach = scene.reach(q[i], poses)  # (B, 6)
        # how far each body may move before the next evaluation: half its distance above the
        # clearance, and where it could come below the smallest distance found so far, no more
        # than max(1 mm, 10 %) of its distance (the smallest is then found within that much);
        # a body nearer than the clearance (a collision, found) steps on by FINE
        room = 0.5 * (dist - clearance)
        if smallest:
            room = np.minimum(room, np.maximum(tolerance(dist), dist - best.distance))
        room = np.where(dist < clearance, FINE, room)
        j = i + 1
        window = max(8, int(1.5 * last_step))  # about the last step: few samples looked at twice
        while j < n:
            stop = min(n, i + 1 + window)
            window *= 2
            moved = np.abs(q[i + 1:stop] - q[i])  # (w, 6)
            shift = 1.1 * np.maximum.accumulate(moved, axis=0) @ reach.T  # (w, B) bound on each body's displacement
            rot = np.einsum("ab,wac->wbc", flange[i, :3, :3], flange[i + 1:stop, :3, :3])  # R_i^T R_m
            turn = np.arccos(np.clip((np.trace(rot, axis1=1, axis2=2) - 1) / 2, -1, 1))
            if tool:  # every tool point at once: (w, P) displacements, then the max over each body's
                at_i = tool_pts @ flange[i, :3, :3].T + flange[i, :3, 3]
                at_m = np.einsum("pa,wba->wpb", tool_pts, flange[i + 1:stop, :3, :3]) + flange[i + 1:stop, None, :3, 3]
                moved_pts = np.linalg.norm(at_m - at_i[None], axis=2)
                arc = 2 * np.sin(0.5 * turn)
                for k, sl, r in zip(tool, slices, radii):
                    shift[:, k] = np.maximum.accumulate(moved_pts[:, sl].max(axis=1) + r * arc)
            over = np.flatnonzero((shift > room[None, :]).any(axis=1))
            if len(over):
                j = i + 1 + int(over[0])
                break
            j = stop
        last_step = j - i
        i = j
    # the smallest lower bounds made exact (a few), until the smallest is exact
    exact: dict[int, Contact] = {}

    def tighten(i: int, under: float = math.inf) -> Contact:
        """Sample i's nearest pair, exact: every pair whose bound is below the nearest exact
        distance found (and below ``under``) made exact."""
        if i in exact:
            return exact[i]
        nearest = Contact(math.inf, i, "", "")
        for c in sorted(contacts[i], key=lambda c: c.distance):
            if c.distance >= min(nearest.distance, under):
                break
            e = scene.exact(q[i], c.first, c.second)
            if e < nearest.distance:
                nearest = Contact(e, i, c.first, c.second)
        if under == math.inf:
            exact[i] = nearest
        return nearest

    for _ in range(REFINE if smallest else 0):
        low = min(bounds, key=lambda c: c.distance) if bounds else None
        if low is None or low.index in exact:
            break
        e = tighten(low.index)
        bounds = [e if c.index == low.index else c for c in bounds]
    if bounds:
        best = min(bounds, key=lambda c: c.distance)
    if smallest and best.index in exact:  # the samples between its evaluated neighbours: any nearer there?
        at = [c.index for c in bounds]
        k = at.index(best.index)
        lo, hi = (at[k - 1] if k else best.index), (at[k + 1] if k + 1 < len(at) else n)
        for m in range(lo + 1, hi):
            if m != best.index and scene.nearer(q[m], best.first, best.second, best.distance - 1e-4):
                e = scene.exact(q[m], best.first, best.second)
                if e < best.distance:
                    best = Contact(e, m, best.first, best.second)
    # the samples below the clearance on a lower bound: kept where an exact distance is too
    # (asking yes or no, the collision queries have confirmed them: their bounds are kept)
    confirmed = []
    bounds_at = {c.index: c for c in bounds}
    for i in below:
        c = (tighten(i, clearance) if i not in exact else exact[i]) if smallest else bounds_at[i]
        if c.distance < clearance:
            confirmed.append((i, c))
    return Clearance(smallest=best, below=confirmed, evaluated=evaluated)


def cell_scene(robot, tool: np.ndarray, mesh, up: np.ndarray, part_pose: np.ndarray, scanner) -> Scene:
    """The :class:`Scene` of a cell: ``robot`` (an :class:`~postproc.robot.arm.Robot`) with the
    scanner (``tool``: flange → TCP (4, 4), m; ``scanner``: its standoff and housing) against
    ``mesh`` (:class:`~postproc.model.Mesh`, part frame, m) placed at ``part_pose`` (part →
    base), on a table at its lowest point along ``up`` (part frame). The last few scenes are
    kept (``_SCENES``): the placement's check and the timed check ask for the same one."""
    key = (np.asarray(tool, float).tobytes(), np.asarray(up, float).tobytes(), np.asarray(part_pose, float).tobytes())
    for held, scene in _SCENES:
        if all(a is b for a, b in zip(held[:3], (robot, mesh, scanner))) and held[3:] == key:
            scene.witness = [None] * len(scene.bodies)  # as built: no point found before
            return scene
    scene = _cell_scene(robot, tool, mesh, up, part_pose, scanner)
    _SCENES.insert(0, ((robot, mesh, scanner, *key), scene))
    del _SCENES[_SCENES_KEPT:]
    return scene


#: the scenes built last, most recent first: ((robot, mesh, scanner, tool, up, pose bytes), scene)
_SCENES: list = []
_SCENES_KEPT = 2


def _cell_scene(robot, tool: np.ndarray, mesh, up: np.ndarray, part_pose: np.ndarray, scanner) -> Scene:
    pose = np.asarray(part_pose, float)
    v = mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
    up_base = pose[:3, :3] @ (np.asarray(up, float) / np.linalg.norm(up))
    rest = float((v[used_vertices(mesh.faces, len(v))] @ up_base).min())
    to_scanner = tool @ _translation((0.0, 0.0, -scanner.standoff))  # flange → C0
    bodies = robot_bodies(robot) + tool_bodies(to_scanner, scanner)
    return Scene(robot, bodies, (v, mesh.faces), up_base, rest, slack=getattr(mesh, "deviation", 0.0))
