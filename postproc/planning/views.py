"""View planning: which way the scanner looks at each part of a whole part.

A *view* is a direction from the part towards the scanner (the beam axis reversed). A point of
the surface is

- *accessible* when some direction within ``ACCESS_ANGLE`` (60°, the scanner's view angle) of
  its normal leaves the part free of it for ``ACCESS_LENGTH`` (100 mm) and stays above the
  table (the plane the part rests on); no plan can digitize what is not accessible;
- *seen* by a view when the view is within ``PLAN_ANGLE`` (50°: the view angle less the laser
  fan's spread) of its normal, the ray along the view is free for ``ACCESS_LENGTH``, and the scanner's housing, at the standoff along the
  view, stays above the table (its laser line in the vertical plane of the view, as on a wall
  scanned with passes along it: the housing's lowest).

The candidates are directions spread over the sphere above the table (a Fibonacci lattice),
the part's dominant normals (the flat faces of a CAD part) and those normals leaned towards
up by ``LEANS`` (a wall's foot seen over the table, a pocket's wall seen over its rim). The
views are chosen greedily (set cover, weighted by area and by :func:`quality`, which prefers
a view within 40° of the normal, and by up to 5 % towards up): each round takes the candidate that gains the most, while
that is at least ``VIEW_GAIN`` of the accessible area; the first round always takes up where
it sees anything (the tops). Each face then goes to the chosen view that sees the most of it,
nearest its normal among those; a piece of faces of one view smaller than half a laser
footprint goes to a neighbouring piece's view where that view sees all of it; the patches are
the connected pieces of the faces of one view.

Within a patch the beam follows the surface normal (the paper's orientation) where the
normals are open — their rays free, the housing above the table — and is held along the view
(``Views.hold``) where they are not: a pocket's wall, a wall's foot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry.mesh import face_components
from ..geometry.rays import first_hits
from ..geometry.segment import Segmentation, heights, unit_up
from ..model import Mesh, Part, Scanner, bounds, edge_topology, face_pairs, used_vertices

# scipy and trimesh are imported where used: heavy to load, and `import postproc` stays fast

#: accessible: a direction within this of the normal ...
ACCESS_ANGLE = math.radians(60.0)
#: a view sees (and plans) the faces within this of it: the view angle less the laser fan's
#: spread about its axis
PLAN_ANGLE = math.radians(50.0)
#: ... free of the part this far, m
ACCESS_LENGTH = 0.100
#: faces whose normal has n·up at or below this face the table (a side, not a bottom, above)
TABLE_FACING = -0.2
#: candidate directions spread over the sphere (those above the table kept)
SPHERE = 240
#: dominant normals are leaned towards up by these angles for more candidates, rad
LEANS = tuple(math.radians(a) for a in (10.0, 20.0, 30.0, 40.0, 50.0))
#: a normal is dominant where at least this share of the area faces within ~5° of it
DOMINANT = 0.01
#: a view is added while it gains at least this share of the accessible area (weighted by
#: ``quality``)
VIEW_GAIN = 0.01
MAX_VIEWS = 16
#: the quality of a view at the edge of the view angle (1 within QUALITY_ANGLE of the normal)
QUALITY_FLOOR = 0.2
QUALITY_ANGLE = math.radians(40.0)
#: among views of equal gain, those nearer up are preferred by up to this share (the arm
#: reaches a view leaning over the part more easily than one looking back at it)
UP_PREFERENCE = 0.3
#: the views are chosen on at most this many faces (area-weighted draw, fixed seed)
MAX_POINTS = 8000
#: a patch keeps the paper's beam (along its normals) where this share of its area is open
OPEN_SHARE = 0.9


@dataclass(frozen=True)
class Views:
    """The views of a whole part and what they see, per face of the part (F,).

    up: (3,) unit. directions: (K, 3) unit chosen views, part → scanner, in the order chosen.
    gains: (K,) the area each view added when chosen (on the faces it was chosen on), m².
    label: (F,) int64, the view each face is scanned from (−1: none). sides: (F,) bool, not
    facing the table (n·up > ``TABLE_FACING``). accessible: (F,) bool (module docstring).
    normal_open: (F,) bool, the ray along the face's normal is free and the housing there is
    above the table. candidates: how many directions were scored.
    """

    up: np.ndarray
    directions: np.ndarray
    gains: np.ndarray
    label: np.ndarray
    sides: np.ndarray
    accessible: np.ndarray
    normal_open: np.ndarray
    candidates: int

    def hold(self, faces: np.ndarray, areas: np.ndarray) -> bool:
        """True where the beam of a patch of ``faces`` (with their ``areas``) is held along
        its view: less than ``OPEN_SHARE`` of its area is open along its normals."""
        return float(areas[faces][self.normal_open[faces]].sum()) < OPEN_SHARE * float(areas[faces].sum())


def fibonacci(n: int) -> np.ndarray:
    """(n, 3) unit directions spread evenly over the sphere (the Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _lean(v: np.ndarray, up: np.ndarray, angle: float) -> np.ndarray:
    """v turned towards up by ``angle`` (not past up), rad."""
    between = math.acos(float(np.clip(v @ up, -1.0, 1.0)))
    if between < 1e-9:
        return v
    axis = _unit(np.cross(v, up))
    a = min(angle, between)
    return _unit(math.cos(a) * v + math.sin(a) * np.cross(axis, v) + (1 - math.cos(a)) * (axis @ v) * axis)


def candidates(part: Part, up: np.ndarray) -> np.ndarray:
    """(K, 3) candidate views (module docstring): up first, then the dominant normals and
    their leans, then the lattice; none facing the table."""
    from scipy.spatial import cKDTree

    fine = fibonacci(4000)  # bins about 3.2° apart
    _, b = cKDTree(fine).query(part.normals)
    area = np.bincount(b, weights=part.areas, minlength=len(fine))
    sums = np.stack([np.bincount(b, weights=part.areas * part.normals[:, j], minlength=len(fine))
                     for j in range(3)], 1)
    total = float(part.areas.sum())
    # a dominant bin and its neighbours (within ~5°) pooled: a flat face whose normal lies on a border
    tree = cKDTree(fine)
    pooled = np.array([area[tree.query_ball_point(fine[k], 0.09)].sum() for k in np.flatnonzero(area > 0)])
    keys = np.flatnonzero(area > 0)
    order = keys[np.argsort(-area[keys], kind="stable")]
    big = set(keys[pooled >= DOMINANT * total].tolist())
    out = [up]
    for k in order:
        if k not in big:
            continue
        n = _unit(sums[k])
        if n @ up <= TABLE_FACING:
            continue
        out += [n] + [_lean(n, up, a) for a in LEANS]
    out += list(fibonacci(SPHERE))
    dirs = np.array(out)
    dirs = dirs[dirs @ up > TABLE_FACING]
    # one of each set of near-equal directions (the first: up, then by area)
    keep: list[int] = []
    for i, d in enumerate(dirs):
        if not keep or float(np.max(dirs[keep] @ d)) < math.cos(math.radians(2.0)):
            keep.append(i)
    return dirs[keep]


def housing_low(scanner: Scanner, views: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(K,) the lowest point along up of the scanner's housing for a driven point at the
    origin scanned along each view (K, 3), its laser line in the vertical plane of the view
    (the other way round where the view is up), m."""
    z = -views  # the beam
    x = up[None, :] - (views @ up)[:, None] * views
    flat = np.linalg.norm(x, axis=1) < 1e-6
    x[flat] = np.cross(views[flat], np.array([1.0, 0, 0]) if abs(up[0]) < 0.9 else np.array([0, 1.0, 0]))
    x = _unit(x)
    y = np.cross(z, x)
    origin = -scanner.standoff * z
    low = np.full(len(views), np.inf)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    for centre, size in scanner.body:
        corners = np.asarray(centre) + signs * 0.5 * np.asarray(size)  # (8, 3) scanner frame
        world = (origin[:, None, :] + corners[None, :, 0:1] * x[:, None, :] + corners[None, :, 1:2] * y[:, None, :]
                 + corners[None, :, 2:3] * z[:, None, :])
        low = np.minimum(low, (world @ up).min(axis=1))
    return low


def _free(mesh: Mesh, points: np.ndarray, normals: np.ndarray, dirs: np.ndarray, scale: float) -> np.ndarray:
    """(n,) True where the ray from each point (just off its face) along ``dirs`` meets no
    face within ``ACCESS_LENGTH``."""
    start = points + 1e-6 * scale * normals + 1e-6 * scale * dirs
    return first_hits(mesh, start, dirs) > ACCESS_LENGTH


def accessible(mesh: Mesh, points: np.ndarray, normals: np.ndarray, up: np.ndarray, rest: float,
               scale: float, lattice: int = 120) -> np.ndarray:
    """(n,) True where some direction within ``ACCESS_ANGLE`` of the normal is free of the part
    for ``ACCESS_LENGTH`` and ends above the table (height ``rest`` along up): the normal
    first, then the lattice's directions within the cone, nearest the normal first, each cast
    only for the points not yet found."""
    ok = np.zeros(len(points), dtype=bool)
    sel = points @ up + ACCESS_LENGTH * (normals @ up) >= rest - 1e-9
    ok[sel] = _free(mesh, points[sel], normals[sel], normals[sel], scale)
    return _exhaustive(mesh, points, normals, up, rest, scale, fibonacci(lattice), ok)


def _exhaustive(mesh: Mesh, points: np.ndarray, normals: np.ndarray, up: np.ndarray, rest: float,
                scale: float, lat: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """:func:`accessible` for the points not yet ``ok``: the ``lat`` directions within the
    cone, nearest the normal first, until one is free."""
    ok = ok.copy()
    todo = np.flatnonzero(~ok)
    if not len(todo):
        return ok
    c = normals[todo] @ lat.T
    order = np.argsort(-c, axis=1, kind="stable")
    cosang = math.cos(ACCESS_ANGLE)
    height = points @ up
    for j in range(lat.shape[0]):
        k = order[:, j]
        live = ~ok[todo] & (c[np.arange(len(todo)), k] >= cosang)
        if not live.any():
            break
        rows, d = todo[live], lat[k[live]]
        high = height[rows] + ACCESS_LENGTH * (d @ up) >= rest - 1e-9
        rows, d = rows[high], d[high]
        ok[rows] = _free(mesh, points[rows], normals[rows], d, scale)
    return ok


def choose_views(part: Part, mesh: Mesh, up: np.ndarray, scanner: Scanner, keep: float,
                 merge: float = 0.0, skip: np.ndarray | None = None) -> Views:
    """The views of a whole part (module docstring). mesh: the part wound outwards; keep: how
    far the housing keeps above the table, m; merge: a connected piece of the faces of one view
    smaller than this (m²) goes to a neighbouring piece's view where that view sees all its
    faces (fewer, larger patches); skip: (F,) bool, faces no view is chosen for or planned on
    (digitized in an earlier set-up)."""
    up = _unit(np.asarray(up, float))
    verts = part.vertices[used_vertices(part.faces, len(part.vertices))]
    lo, hi = bounds(verts)
    scale = float(np.linalg.norm(hi - lo))
    rest = float((verts @ up).min())
    centre = part.vertices[part.faces].mean(axis=1)
    n, area = part.normals, part.areas
    sides = n @ up > TABLE_FACING
    acc = np.zeros(len(n), dtype=bool)
    acc[sides] = accessible(mesh, centre[sides], n[sides], up, rest, scale)
    todo = sides if skip is None else sides & ~skip
    # the choice, on an area-weighted draw of the accessible faces
    pool, weight = _draw(np.flatnonzero(acc & todo), area)
    cands = candidates(part, up)
    room = housing_low(scanner, cands, up)
    sees = _sees(mesh, centre[pool], n[pool], cands, room, (centre[pool] @ up), rest + keep, scale)
    value = np.where(sees, quality(n[pool] @ cands.T), 0.0)  # (P, K)
    total = float(weight.sum())
    best = np.zeros(len(pool))  # the quality each point is seen at so far
    chosen: list[int] = []
    gains: list[float] = []
    while len(chosen) < MAX_VIEWS and total > 0:
        gain = np.maximum(value - best[:, None], 0.0).T @ weight
        gain[chosen] = -1.0
        score = gain * (1.0 + UP_PREFERENCE * (cands @ up))
        k = 0 if not chosen and gain[0] > 0 else int(np.argmax(score))
        if gain[k] < VIEW_GAIN * total and not (not chosen and gain[k] > 0):
            break
        chosen.append(k)
        gains.append(float(gain[k]))
        best = np.maximum(best, value[:, k])
    dirs = cands[chosen] if chosen else np.zeros((0, 3))
    label = _labels(part, mesh, dirs, room[chosen], todo, up, rest + keep, scale, merge)
    # the normal itself: open (ray free) with the housing above the table
    open_ = np.zeros(len(n), dtype=bool)
    rows = np.flatnonzero(acc)
    if len(rows):
        low = housing_low(scanner, n[rows], up) + centre[rows] @ up
        open_[rows] = _free(mesh, centre[rows], n[rows], n[rows], scale) & (low >= rest + keep)
    return Views(up=up, directions=dirs, gains=np.array(gains), label=label, sides=sides, accessible=acc,
                 normal_open=open_, candidates=len(cands))


def _draw(pool: np.ndarray, area: np.ndarray, most: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(faces, weights m²): the faces ``pool`` (indices), or at most ``most`` of them drawn by
    area (a fixed seed), each then standing for an equal share of their area."""
    weight = area[pool]
    if len(pool) > most:
        rng = np.random.default_rng(0)
        pick = np.unique(rng.choice(len(pool), size=most, replace=True, p=weight / weight.sum()))
        weight = np.full(len(pick), weight.sum() / len(pick))
        pool = pool[pick]
    return pool, weight


#: the resting pose: at most this many of the part's stable poses (trimesh), most probable
#: first, are tried beside the file's own
REST_POSES = 6
#: a pose is scored by its accessible area, the part of it within the view angle of up in
#: full and the rest (walls, flanks) by this weight (what the scanner reaches from above is
#: reached at less tilt, with less risk from the arm); the file's own pose is kept unless
#: another scores this share of the part's area more; stable poses less probable than
#: REST_STABLE (on a needle's point) are not tried
REST_SIDE = 0.6
#: the poses are scored on at most this many faces (area-weighted draw, fixed seed): a share
#: to about a point, against the REST_GAIN asked of another pose
REST_POINTS = 2000
REST_GAIN = 0.05
REST_STABLE = 0.05


def choose_rest(part: Part, mesh: Mesh) -> tuple[np.ndarray, str, list[dict]]:
    """(up (3,) unit in the part frame, why, the poses scored) of the resting pose: of the
    file's own (+z up) and the part's most probable stable poses on a table
    (``trimesh.poses.compute_stable_poses``, on its convex hull; ``REST_STABLE`` probable at
    least), the one whose accessible area (:func:`accessible`, on an area-weighted draw of the
    faces) scores the most, the area within the view angle of up in full and the rest by
    ``REST_SIDE``; the file's own unless another scores ``REST_GAIN`` of the area more — where
    the file's own is a stable pose itself (``REST_STABLE`` probable): a part its file stands
    on an edge or an end would not rest so on a table, and is laid on its best stable pose."""
    import trimesh

    z = np.array([0.0, 0.0, 1.0])
    ups, probs = [z], [None]
    try:
        with np.errstate(all="ignore"):  # a flat part's hull has no volume: trimesh divides by it
            mesh_tm = trimesh.Trimesh(part.vertices, part.faces, process=False)
            hull = mesh_tm.convex_hull
            # the centre of mass strictly inside the hull (trimesh draws it again until it is, for
            # ever where it is not): the part's own where it is a closed solid, else the hull's
            com = mesh_tm.center_mass if mesh_tm.is_watertight else hull.center_mass
            if not _inside_hull(com, hull):
                com = hull.center_mass
            poses, prob = trimesh.poses.compute_stable_poses(mesh_tm, center_mass=com) \
                if _inside_hull(com, hull) else ([], [])
    except Exception:  # a degenerate hull (a flat sheet): as the file has it
        poses, prob = [], []
    near = math.cos(math.radians(5.0))
    own = sum(float(p) for pose, p in zip(poses, prob) if float(_unit(np.asarray(pose)[:3, :3].T @ z) @ z) >= near)
    for pose, p in zip(poses[:REST_POSES], prob[:REST_POSES]):
        if p < REST_STABLE:
            continue
        u = _unit(np.asarray(pose)[:3, :3].T @ z)
        if all(float(u @ w) < near for w in ups):
            ups.append(u)
            probs.append(float(p))
    if len(ups) == 1:
        return z, "as the file has it (+z up)", []
    stands = own >= REST_STABLE or not len(poses)  # the file's own pose rests on a table
    verts = part.vertices[used_vertices(part.faces, len(part.vertices))]
    lo, hi = bounds(verts)
    scale = float(np.linalg.norm(hi - lo))
    centre = part.vertices[part.faces].mean(axis=1)
    rows, weight = _draw(np.arange(len(part.faces)), part.areas, REST_POINTS)
    total = float(part.areas.sum())
    scored = []
    for u, p in zip(ups, probs):
        n = part.normals[rows]
        sides = n @ u > TABLE_FACING
        ok = np.zeros(len(rows), dtype=bool)
        ok[sides] = accessible(mesh, centre[rows][sides], n[sides], u, float((verts @ u).min()), scale)
        top = ok & (n @ u >= math.cos(ACCESS_ANGLE))
        scored.append({"up": [round(float(x), 6) for x in u], "stable_probability": None if p is None else round(p, 6),
                       "accessible_share": round(float(weight[ok].sum()) / total, 6),
                       "score": round(float(weight[top].sum() + REST_SIDE * weight[ok & ~top].sum()) / total, 6)})
    scored[0]["stable_probability"] = round(own, 6)
    score = [d["score"] for d in scored]
    best = int(np.argmax(score)) if stands else 1 + int(np.argmax(score[1:]))
    if stands and score[best] < score[0] + REST_GAIN:
        return z, (f"as the file has it (+z up; {100 * scored[0]['accessible_share']:.1f} % of the area "
                   "accessible; no stable pose scores better)"), scored
    u = ups[best]
    why = (f"against {100 * scored[0]['accessible_share']:.1f} % and {100 * score[0]:.1f} % as the file has it"
           if stands else f"as the file has it (+z up) it would not rest on a table (stable with probability "
           f"{own:.3f})")
    return u, (f"laid on its stable pose with up ({', '.join(f'{x:.3g}' for x in u)}) in the part frame "
               f"(--up to choose another): {100 * scored[best]['accessible_share']:.1f} % of the area accessible, "
               f"{100 * score[best]:.1f} % scored; {why}"), scored


def _inside_hull(point: np.ndarray, hull) -> bool:
    """True where ``point`` (3,) is strictly inside the convex ``hull`` (a trimesh)."""
    return bool(np.all(np.einsum("ij,ij->i", point - hull.triangles_center, hull.face_normals) < 0))


def _labels(part: Part, mesh: Mesh, dirs: np.ndarray, room: np.ndarray, sides: np.ndarray, up: np.ndarray,
            floor: float, scale: float, merge: float) -> np.ndarray:
    """(F,) the view of each face: among the views that see any of its four test points (its
    centroid and three points towards its corners), the one that sees the most of them, the
    nearest its normal among those; −1 where none sees any. Then pieces smaller than
    ``merge`` (m²) are relabelled as in :func:`choose_views`."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    label = np.full(len(part.faces), -1, dtype=np.int64)
    rows = np.flatnonzero(sides)
    if not len(dirs) or not len(rows):
        return label
    tri = part.vertices[part.faces[rows]]  # (m, 3, 3)
    bary = np.array([[1 / 3, 1 / 3, 1 / 3], [2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])
    pts = np.einsum("pk,mkj->mpj", bary, tri)  # (m, 4, 3)
    n = part.normals[rows]
    count = np.zeros((len(rows), len(dirs)))
    for p in range(len(bary)):
        count += _sees(mesh, pts[:, p], n, dirs, room, pts[:, p] @ up, floor, scale)
    cosang = n @ dirs.T
    score = np.where(count > 0, count + 0.5 * cosang, -np.inf)
    best = np.argmax(score, axis=1)
    has = np.isfinite(score[np.arange(len(rows)), best])
    label[rows[has]] = best[has]
    if merge <= 0:
        return label
    sees = np.zeros((len(part.faces), len(dirs)), dtype=bool)
    sees[rows] = count > 0
    good = np.zeros((len(part.faces), len(dirs)))
    good[rows] = part.areas[rows, None] * cosang
    u, v = face_pairs(edge_topology(part.faces))
    for _ in range(3):
        same = (label[u] == label[v]) & (label[u] >= 0)
        graph = coo_matrix((np.ones(int(same.sum())), (u[same], v[same])), shape=(len(label),) * 2)
        _, comp = connected_components(graph, directed=False)
        comp = np.where(label >= 0, comp, -1)
        area = np.bincount(comp[comp >= 0], weights=part.areas[comp >= 0], minlength=comp.max() + 1)
        changed = False
        for c in np.flatnonzero((area > 0) & (area < merge)):
            faces = np.flatnonzero(comp == c)
            inside = np.isin(u, faces)
            across = np.r_[label[v[inside & ~np.isin(v, faces)]], label[u[np.isin(v, faces) & ~inside]]]
            options = [k for k in np.unique(across[across >= 0]) if k != label[faces[0]] and sees[faces, k].all()]
            if options:
                label[faces] = max(options, key=lambda k: (good[faces, k].sum(), -k))
                changed = True
        if not changed:
            break
    return label


def quality(cos_angle: np.ndarray) -> np.ndarray:
    """How well a view sees a face at the angle whose cosine is given: 1 within
    ``QUALITY_ANGLE`` of its normal, falling linearly in the cosine to ``QUALITY_FLOOR`` at
    ``PLAN_ANGLE`` (the noise grows with the angle, and the laser line's footprint
    stretches)."""
    lo, hi = math.cos(PLAN_ANGLE), math.cos(QUALITY_ANGLE)
    return np.clip((cos_angle - lo) / (hi - lo), QUALITY_FLOOR, 1.0)


def _sees(mesh: Mesh, points: np.ndarray, normals: np.ndarray, views: np.ndarray, room: np.ndarray,
          height: np.ndarray, floor: float, scale: float) -> np.ndarray:
    """(n, K) True where view k sees point i (module docstring): within ``PLAN_ANGLE``, the
    ray free, the housing (``room``: its lowest point for a point at height 0, (K,)) above
    ``floor``."""
    inside = (normals @ views.T >= math.cos(PLAN_ANGLE)) & (height[:, None] + room[None, :] >= floor)
    out = np.zeros(inside.shape, dtype=bool)
    i, k = np.nonzero(inside)
    if len(i):
        out[i, k] = _free(mesh, points[i], normals[i], views[k], scale)
    return out


def segment_views(part: Part, mesh, up, scanner, keep: float, merge: float = 0.0,
                  skip: np.ndarray | None = None) -> Segmentation:
    """Every side of ``part`` that a scanner can reach, in patches with a view each
    (:func:`choose_views`). The surface the plan is judged on
    (``scannable``) is every face not facing the table; ``occluded``: those of them that are
    not accessible; the patches: the connected pieces of the faces given one view, largest
    first. mesh: the part wound outwards; keep: how far the housing keeps above the table, m;
    merge: pieces smaller than this (m²) join a neighbour's view where it sees them; skip: (F,)
    bool, faces not to plan (digitized in an earlier set-up)."""
    up = unit_up(up)
    height, rest, top = heights(part, up)
    views = choose_views(part, mesh, up, scanner, keep, merge, skip)
    if not views.sides.any():
        raise InputError(f"every face of the part faces the table (up = ({', '.join(f'{x:g}' for x in up)})); "
                         "is --up right?", file=part.source, stage="select")
    found: list[tuple[np.ndarray, int]] = []
    for k in range(len(views.directions)):
        sel = np.flatnonzero(views.label == k)
        if len(sel):
            labels = face_components(part.faces[sel])
            found += [(sel[labels == c], k) for c in range(int(labels.max()) + 1)]
    order = sorted(range(len(found)), key=lambda i: (-float(part.areas[found[i][0]].sum()), i))
    return Segmentation(up=up, scannable=views.sides.copy(), occluded=views.sides & ~views.accessible,
                        patches=[found[i][0] for i in order], rest=rest, top=top, face_ids=part.face_ids,
                        views=views, patch_view=tuple(found[i][1] for i in order))
