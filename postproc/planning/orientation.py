"""Whole-line orientation: the scanner turned at each driven point to digitize the most of
its laser line's footprint, not only to face the surface at the driven point.

The paper keeps the beam along the surface normal at the driven point (§3.4) and notes its
limit (§4.4): the rest of the laser line is not looked at, and where the wavelength of the
shape is shorter than the line the flanks are missed. Here, at stations every
``STATION_STEP`` along each run, the scanner frame of the paper's orientation is turned about
the driven point by a grid of tilts: ``IN_PLANE`` about the scanner's y (the laser plane
stays, the fan turns in it: one flank or the other) and ``PITCH`` about the laser line (the
plane leans along the pass). For each tilt the fan is cast (``RAYS`` rays from its apex) and a
ray counts where the laser reaches the part first, inside the distance range, within the view
angle, and a camera sees the lit point (the simulator's rules,
:mod:`postproc.scanner.simulate`). What counts is the footprint of the paper's line: the
section of the surface within ±Lopt/2 of the driven point along the paper's laser line, in
bins weighted by their surface length. Tilts that put the part nearer than the field of view
or the scanner inside the part are not tried.

Along a run the tilts are chosen together (Viterbi): each tilt moves at most one grid step
between stations, that is at most ``TILT_STEP`` per ``STATION_STEP`` (1.5°/mm), so that the
laser plane never sweeps backwards over the surface, with a cost per step and per step away
from the paper's orientation (a tilt is taken only where it sees more than a bin more). Where the best tilt still leaves a share ``SECOND_GAIN`` or more of a
pass's footprint that another tilt would see (two flanks of a short wave), the pass is run a
second time, back the other way, with the tilts that see what the first leaves.

Then, the tilts chosen, the standoff: at each station the scanner may come ``DEPTHS`` nearer
or go farther along the paper's beam (±10 mm in 2.5 mm steps, the driven point moved off the
surface by as much), where the fan at the chosen tilts (both runs' where a pass runs twice:
they drive the same points) sees more of the footprint — a step of a ridge or a trough
beyond the range at d*. Chosen along the run the same way, at most one step per station
(0.5 mm per mm), with a cost per step off d* (where the noise is least).

Where the scanner may be (``clear``, ``housing``) costs more to check than the fan, and a run
needs it only at the candidates it takes: it is checked there, the run chosen again until
every candidate it takes is checked (:func:`_pick`), which gives the same runs as checking
every candidate first.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry.rays import first_hit_faces
from ..model import Mesh, Scanner, ScanPath

TILT_STEP = math.radians(7.5)
IN_PLANE = TILT_STEP * np.arange(-4, 5)  # about the scanner's y: ±30°
PITCH = TILT_STEP * np.arange(-3, 4)  # about the laser line: ±22.5°
#: stations along the runs, m: one tilt step per station keeps the turn at 1.5°/mm
STATION_STEP = 0.005
RAYS = 49
BIN = 0.0025
#: the standoff: the scanner this much farther from the part (negative: nearer) along the
#: paper's beam, m, by one step at most per station (0.5 mm per mm along the pass)
DEPTH_STEP = 0.0025
DEPTHS = DEPTH_STEP * np.arange(-4, 5)
#: a second, tilted pass where another tilt sees at least this share of the footprint more
SECOND_GAIN = 0.05
#: costs, in the footprint's length (m): a grid step between stations, a step off the paper's
#: orientation
_TURN_COST, _TILT_COST = 0.2 * BIN, 0.4 * BIN
MODES = ("visibility", "normal")
#: where a run's choice at a station is not checked yet, this many best candidates there are
#: checked with it
ASK_BEST = 8


@dataclasses.dataclass(frozen=True)
class Oriented:
    """The oriented path and what the orientation did: tilted_passes (passes run twice),
    seen_normal / seen (share of the footprint seen, by length, at the stations, with the
    paper's orientation and with the chosen ones, the second passes included), tilt_mean
    (mean angle between the chosen and the paper's beam, rad), stations, depth_max (the
    largest move of the scanner off the standoff, m)."""

    path: ScanPath
    tilted_passes: int
    seen_normal: float
    seen: float
    tilt_mean: float
    stations: int
    depth_max: float = 0.0


def _rot(axis: np.ndarray, angle, v: np.ndarray) -> np.ndarray:
    """Rodrigues: (n, 3) vectors v turned by ``angle`` (rad, one or (n,)) about the unit axes
    (n, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    c, s = (np.asarray(c)[..., None], np.asarray(s)[..., None])
    return c * v + s * np.cross(axis, v) + (1 - c) * np.einsum("ij,ij->i", axis, v)[:, None] * axis


def _tilted(vc: np.ndarray, vl: np.ndarray, a, b) -> tuple[np.ndarray, np.ndarray]:
    """(beam, line), unit, of frames (vc, vl) turned by ``a`` about their y (= vc × vl), then
    ``b`` about the turned line (rad, one or (n,) each)."""
    y = np.cross(vc, vl)
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    vc1, vl1 = _rot(y, a, vc), _rot(y, a, vl)
    z = _rot(vl1, b, vc1)
    return z / np.linalg.norm(z, axis=1, keepdims=True), vl1 / np.linalg.norm(vl1, axis=1, keepdims=True)


def _stations(path: ScanPath, step: float):
    """Per run: (rows, arc length of the rows, station arc lengths (``step`` apart or more;
    one on a run shorter than that), CE, VC, VL there)."""
    out = []
    for rows in path.runs():
        pos = path.position[rows]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
        inset = min(1e-3, 0.25 * s[-1])  # the line just inside the run's ends, not on the outline
        n = int((s[-1] - 2 * inset) / step + 1e-9) + 1  # stations at least ``step`` apart
        si = np.linspace(inset, s[-1] - inset, n) if n > 1 else np.array([0.5 * s[-1]])

        def at(a: np.ndarray) -> np.ndarray:
            return np.stack([np.interp(si, s, a[:, k]) for k in range(3)], 1)

        vc = at(path.beam_axis[rows])
        vc /= np.linalg.norm(vc, axis=1, keepdims=True)
        vl = at(path.laser_dir[rows])
        vl -= np.einsum("ij,ij->i", vl, vc)[:, None] * vc
        vl /= np.linalg.norm(vl, axis=1, keepdims=True)
        out.append((rows, s, si, at(pos), vc, vl))
    return out


def _cast(mesh: Mesh, scanner: Scanner, ce: np.ndarray, vc: np.ndarray, vl: np.ndarray,
          tilts: list[tuple], max_view: float, clear=None, housing=None):
    """Cast the fan at E stations (CE, VC, VL: (E, 3), the paper's frames) for C candidates
    ``tilts``: (a, b, depth) each (rad, rad, m; floats or (E,) arrays): the frame turned by a
    about its y and b about the turned line, the scanner ``depth`` farther from the part along
    the paper's beam. Per bin of the paper's line: seen (E, C, B) the length digitized, m
    (where the scanner may be there or not), length (E, C, B) the surface length met and along
    (E, C, B) its length along the paper's line; and the :class:`_Room`, where the scanner may
    be (``clear``, ``housing``, and no part nearer than the field of view)."""
    e_n = len(ce)
    d, apex = scanner.standoff, scanner.fan_apex
    lat = np.linspace(-0.5, 0.5, RAYS) * scanner.laser_width
    n_bin = int(math.ceil(scanner.laser_width / BIN))
    v, f = mesh.vertices, mesh.faces
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    cos_view, cos_cam = math.cos(max_view), math.cos(scanner.camera_max_angle)
    seen = np.zeros((e_n, len(tilts), n_bin))
    length = np.zeros((e_n, len(tilts), n_bin))
    along = np.zeros((e_n, len(tilts), n_bin))
    fan_ok = np.ones((e_n, len(tilts)), dtype=bool)
    cap = 3.0 * scanner.line_width(scanner.distance_max) / (RAYS - 1)
    for c, (a, b, depth_off) in enumerate(tilts):
        z, x = _tilted(vc, vl, a, b)
        y = np.cross(z, x)
        at = ce - np.asarray(depth_off, float).reshape(-1, 1) * vc  # the driven point moved
        c0 = at - d * z
        src = c0 - apex * z
        dirs = (d + apex) * z[:, None, :] + lat[None, :, None] * x[:, None, :]  # (E, K, 3)
        dirs /= np.linalg.norm(dirs, axis=2, keepdims=True)
        o = np.repeat(src, RAYS, axis=0)
        dd = dirs.reshape(-1, 3)
        t, face = first_hit_faces(mesh, o, dd)
        hit = (face >= 0).reshape(e_n, RAYS)
        p = (o + np.where(np.isfinite(t), t, 0.0)[:, None] * dd).reshape(e_n, RAYS, 3)
        depth = np.einsum("ekx,ex->ek", p - c0[:, None, :], z)
        fan_ok[:, c] = ~(hit & (depth < scanner.distance_min)).any(axis=1)
        cos_v = -np.einsum("ex,ex->e", dd, fn[np.maximum(face, 0)]).reshape(e_n, RAYS)
        good = hit & (depth >= scanner.distance_min) & (depth <= scanner.distance_max) & (cos_v >= cos_view)
        # the camera
        idx = np.flatnonzero(good.ravel())
        ok = np.zeros(len(idx), dtype=bool)
        pe = idx // RAYS
        pts = p.reshape(-1, 3)[idx]
        normal = fn[face[idx]]
        for y_off, z_off in scanner.camera_offsets():
            cam = c0[pe] + y_off * y[pe] + z_off * z[pe]
            sight = pts - cam
            dist = np.linalg.norm(sight, axis=1)
            sight /= np.maximum(dist, 1e-12)[:, None]
            rest = np.flatnonzero(~ok & (-np.einsum("ij,ij->i", sight, normal) >= cos_cam))
            tc = first_hit_faces(mesh, cam[rest], sight[rest])[0]
            ok[rest[tc >= dist[rest] - (1e-4 + 1e-4 * dist[rest])]] = True
        good.ravel()[idx[~ok]] = False
        # the footprint of the paper's line: bins along its laser line, ±Lopt/2 about CE
        u = np.einsum("ekx,ex->ek", p - ce[:, None, :], vl)
        k_bin = np.floor((u + 0.5 * scanner.laser_width) / BIN).astype(np.int64)
        inside = hit & (k_bin >= 0) & (k_bin < n_bin)
        seg = np.linalg.norm(np.diff(p, axis=1), axis=2)  # (E, K-1)
        seg_ok = hit[:, 1:] & hit[:, :-1] & (seg <= cap)
        # each ray stands for half the surface to each neighbour: its length, and its length
        # along the paper's line, whose ratio gives each bin's surface length
        ell, du = (0.5 * (np.pad(q, ((0, 0), (1, 0))) + np.pad(q, ((0, 0), (0, 1))))
                   for q in (np.where(seg_ok, seg, 0.0), np.where(seg_ok, np.abs(np.diff(u, axis=1)), 0.0)))
        rows, ks = np.nonzero(inside)
        np.add.at(length[:, c], (rows, k_bin[rows, ks]), ell[rows, ks])
        np.add.at(along[:, c], (rows, k_bin[rows, ks]), du[rows, ks])
        rows, ks = np.nonzero(inside & good)
        np.add.at(seen[:, c], (rows, k_bin[rows, ks]), ell[rows, ks])
    return seen, length, along, _Room(ce, vc, vl, tilts, fan_ok, clear, housing)


class _Room:
    """Where the scanner may be, per station and candidate of :func:`_cast` (``clear``,
    ``housing``, and the fan's own test ``fan_ok`` (E, C)), checked only where asked: the
    checks cost more than the fan, and the runs need them only along the tilts they choose.
    ``state`` (E, C): −1 not checked yet, 0 no, 1 yes."""

    def __init__(self, ce, vc, vl, tilts: list[tuple], fan_ok: np.ndarray, clear, housing):
        self.ce, self.vc, self.vl, self.tilts = ce, vc, vl, tilts
        self.clear, self.housing = clear, housing
        unchecked = clear is not None or housing is not None
        self.state = np.where(fan_ok, -1 if unchecked else 1, 0).astype(np.int8)

    def ask(self, rows: np.ndarray, cols: np.ndarray) -> bool:
        """Check the pairs (rows, cols) not checked yet; whether there were any."""
        new = self.state[rows, cols] < 0
        if not new.any():
            return False
        rows, cols = rows[new], cols[new]
        key = np.unique(rows * len(self.tilts) + cols)  # each pair once, in order
        rows, cols = np.divmod(key, len(self.tilts))
        a, b, depth = np.zeros((3, len(rows)))
        for c in np.unique(cols):  # the candidates' tilts and depths, pair by pair
            k = np.flatnonzero(cols == c)
            for out, q in zip((a, b, depth), self.tilts[c], strict=True):
                q = np.asarray(q, float)
                out[k] = q[rows[k]] if q.ndim else q
        z, x = _tilted(self.vc[rows], self.vl[rows], a, b)
        at = self.ce[rows] - depth[:, None] * self.vc[rows]
        ok = np.ones(len(rows), dtype=bool) if self.clear is None else self.clear(at, z)
        if self.housing is not None:
            k = np.flatnonzero(ok)
            ok[k] = self.housing(at[k], z[k], x[k])
        self.state[rows, cols] = ok
        return True

    def state_of(self, rows: np.ndarray) -> np.ndarray:
        """(n, C) the state at the stations ``rows``."""
        return self.state[rows]

    def valid(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(n,) bool: the scanner may be at the pairs (rows, cols), checked now where not yet."""
        self.ask(rows, cols)
        return self.state[rows, cols] == 1


class _Both:
    """The rooms of both runs of the passes that run twice (``twice`` (E,) bool; ``second``
    checks their stations only, in order): the scanner may be at a candidate where it may be
    on both runs."""

    def __init__(self, first: _Room, second: _Room | None, twice: np.ndarray):
        self.first, self.second, self.twice = first, second, twice
        self.of = np.cumsum(twice) - 1  # station → its row in ``second``

    def state_of(self, rows: np.ndarray) -> np.ndarray:
        st = self.first.state[rows].copy()
        two = self.twice[rows]
        if self.second is not None and two.any():
            s1, s2 = st[two], self.second.state[self.of[rows[two]]]
            st[two] = np.where((s1 == 0) | (s2 == 0), 0, np.minimum(s1, s2))
        return st

    def ask(self, rows: np.ndarray, cols: np.ndarray) -> bool:
        new = self.first.ask(rows, cols)
        if self.second is not None:
            two = np.flatnonzero(self.twice[rows] & (self.first.state[rows, cols] != 0))
            new = self.second.ask(self.of[rows[two]], cols[two]) or new
        return new


def _pick(got: np.ndarray, cost, room: _Room | _Both, rows: np.ndarray, bad: float, step=None) -> np.ndarray:
    """:func:`_viterbi` along one run (stations ``rows``) of the score ``got`` (E, C) − cost,
    −bad where the scanner may not be. The room is checked only at the candidates chosen,
    and the run chosen again until all of them are checked: a candidate not checked counts
    as if the scanner may be there, which can only raise the score, so the run found then is
    the best one with every candidate checked."""
    at = np.arange(len(rows))
    while True:
        state = room.state_of(rows)
        score = np.where(state == 0, -bad, got) - cost
        pick = _viterbi(score, step)
        new = np.flatnonzero(state[at, pick] < 0)
        if not len(new):
            return pick
        # where a choice is not checked, the next best there too: a run that cannot take
        # one goes to another, so fewer rounds
        best = np.argsort(-score[new], axis=1, kind="stable")[:, :ASK_BEST]
        room.ask(np.repeat(rows[new], best.shape[1] + 1), np.c_[pick[new], best].ravel())


def _footprints(mesh: Mesh, scanner: Scanner, ce: np.ndarray, vc: np.ndarray, vl: np.ndarray,
                max_view: float, clear=None, housing=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For E stations (CE, VC, VL: (E, 3)) and the C tilts of the grid (at the standoff):
    seen (E, C, B) bool, half of bin b of the footprint or more digitized (where the scanner
    may be there or not); weight (E, B), each bin's surface length, m (0 where the surface ends
    in it); the :class:`_Room` (see :func:`_cast`)."""
    grid = [(a, b, 0.0) for a in IN_PLANE for b in PITCH]
    seen, length, along, room = _cast(mesh, scanner, ce, vc, vl, grid, max_view, clear, housing)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(along > 1e-9, length / along, 0.0)
    weight = BIN * np.minimum(ratio, 10.0).max(axis=1)
    # the bins where the surface ends (the outline, a hole) are partly surface: any tilt sees
    # a different part of them, so they do not count
    some = np.pad(weight > 0, ((0, 0), (1, 1)), constant_values=True)
    weight[~(some[:, :-2] & some[:, 2:])] = 0.0
    return _seen(seen, weight), weight, room


def _seen(seen: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """(E, C, B) bool: half of each bin's surface length (``weight`` (E, B)) or more seen."""
    return (seen >= 0.5 * weight[:, None, :]) & (weight[:, None, :] > 0)


def _viterbi(score: np.ndarray, step: np.ndarray | None = None) -> np.ndarray:
    """(E,) candidate index per station maximising Σ score (E, C) + step[from, to] (C, C;
    −inf where a move is not allowed; default: the tilt grid IN_PLANE × PITCH, row-major, at
    most one grid step between stations, ``_TURN_COST`` a step)."""
    if step is None:
        na, nb = len(IN_PLANE), len(PITCH)
        ia, ib = np.divmod(np.arange(na * nb), nb)
        da = np.abs(ia[:, None] - ia[None, :])
        db = np.abs(ib[:, None] - ib[None, :])
        step = np.where((da <= 1) & (db <= 1), -_TURN_COST * (da + db), -np.inf)  # (from, to)
    total = score[0].copy()
    back = np.zeros(score.shape, dtype=np.int64)
    for e in range(1, len(score)):
        cand = total[:, None] + step
        back[e] = np.argmax(cand, axis=0)
        total = cand[back[e], np.arange(len(total))] + score[e]
    out = np.empty(len(score), dtype=np.int64)
    out[-1] = int(np.argmax(total))
    for e in range(len(score) - 1, 0, -1):
        out[e - 1] = back[e, out[e]]
    return out


def orient(path: ScanPath, mesh: Mesh, scanner: Scanner, clear=None, housing=None,
           max_view: float = math.radians(60.0)) -> Oriented:
    """The whole-line orientation of ``path`` (see the module docstring) against ``mesh``
    (the part, faces wound outwards). clear: (points, beam axes) → bool, where the scanner may
    be (:func:`~postproc.pipeline.stages.fov_clear`); housing: (points, beam axes, laser lines)
    → bool, where its housing keeps clear of the part
    (:func:`~postproc.robot.housing.housing_clear`); a run goes through the tilts they refuse
    only where it cannot go round them (the later checks then lean the scanner or leave the
    points out)."""
    scanner = dataclasses.replace(scanner, standoff=path.standoff, laser_width=path.laser_width)
    runs = _stations(path, STATION_STEP)
    if not runs:
        return Oriented(path, 0, 1.0, 1.0, 0.0, 0)
    ce, vc, vl = (np.vstack([r[k] for r in runs]) for k in (3, 4, 5))
    seen, weight, room = _footprints(mesh, scanner, ce, vc, vl, max_view, clear, housing)
    grid = np.array([(a, b) for a in IN_PLANE for b in PITCH])
    off = np.abs(grid / TILT_STEP).sum(axis=1)
    zero = int(np.flatnonzero(off == 0)[0])
    got = np.einsum("ecb,eb->ec", seen, weight)
    # a tilt where the scanner may not be costs two footprints: the runs go round such tilts
    # where they can, and through them only where nothing else is there (then the later
    # checks lean the scanner or leave the points out)
    bad = 2.0 * scanner.laser_width
    cost = _TILT_COST * off[None, :]

    rows_of_pass: dict[int, list[np.ndarray]] = {}
    gain: dict[int, float] = {}  # per pass: what its second run would add, m·stations
    length: dict[int, float] = {}  # and its footprints' length
    chosen = np.zeros(len(ce), dtype=np.int64)
    chosen2 = np.zeros(len(ce), dtype=np.int64)
    station_pass = np.zeros(len(ce), dtype=np.int64)
    e0 = 0
    for rows, s, si, *_ in runs:
        at = np.arange(e0, e0 + len(si))
        e = slice(e0, e0 + len(si))
        e0 += len(si)
        chosen[e] = pick = _pick(got[e], cost, room, at, bad)
        p = int(path.pass_index[rows[0]])
        station_pass[e] = p
        rows_of_pass.setdefault(p, []).append(rows)
        # what another tilt would see that this one leaves
        sees = seen[e][np.arange(len(pick)), pick] & (room.state[at, pick] == 1)[:, None]
        extra = np.einsum("ecb,eb->ec", seen[e] & ~sees[:, None, :], weight[e])
        chosen2[e] = pick2 = _pick(extra, cost, room, at, bad)
        gain[p] = gain.get(p, 0.0) + float((extra[np.arange(len(pick2)), pick2] * (room.state[at, pick2] == 1)).sum())
        length[p] = length.get(p, 0.0) + float(weight[e].sum())
    twice = sorted(p for p in gain if gain[p] >= SECOND_GAIN * max(length[p], 1e-12))
    depth_pick, got_depth = _depths(mesh, scanner, ce, vc, vl, grid[chosen], grid[chosen2],
                                    np.isin(station_pass, twice), weight, max_view, clear, housing,
                                    [len(r[2]) for r in runs])

    beam, line, position = path.beam_axis.copy(), path.laser_dir.copy(), path.position.copy()
    second: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    e0 = 0
    for rows, s, si, *_ in runs:
        e = slice(e0, e0 + len(si))
        e0 += len(si)
        beam[rows], line[rows] = _apply(path, rows, s, si, grid[chosen[e]])
        depth = DEPTHS[depth_pick[e]]
        moved = np.interp(s, si, depth) if len(si) > 1 else np.full(len(rows), depth[0])
        position[rows] -= moved[:, None] * path.beam_axis[rows]
        p = int(path.pass_index[rows[0]])
        second.setdefault(p, []).append((rows, *_apply(path, rows, s, si, grid[chosen2[e]])))
    total = float(weight.sum()) or 1.0
    everywhere = np.arange(len(ce))
    sees = seen[:, zero] & room.valid(everywhere, np.full(len(ce), zero))[:, None]
    base = float(np.einsum("eb,eb->", sees, weight)) / total
    tilt = np.arccos(np.clip(np.einsum("ij,ij->i", beam, path.beam_axis), -1.0, 1.0))
    out = dataclasses.replace(path, beam_axis=beam, laser_dir=line, position=position)
    if twice:
        out = _with_second_passes(out, twice, rows_of_pass, second)
    return Oriented(out, len(twice), base, min(1.0, got_depth / total), float(tilt.mean()) if len(tilt) else 0.0,
                    len(ce), float(np.abs(DEPTHS[depth_pick]).max(initial=0.0)))


def _depths(mesh: Mesh, scanner: Scanner, ce: np.ndarray, vc: np.ndarray, vl: np.ndarray,
            tilts: np.ndarray, tilts2: np.ndarray, twice: np.ndarray, weight: np.ndarray,
            max_view: float, clear, housing, runs: list[int]) -> tuple[np.ndarray, float]:
    """The standoff at each station, given its chosen tilts (E, 2) and, where ``twice`` (E,),
    the second run's (E, 2): the scanner moved ``DEPTHS`` farther along the paper's beam where
    both runs together see the most of the footprint then (the same move for both runs: they
    drive the same points), by ``DEPTH_STEP`` at most per station along a run, ``_TILT_COST`` a
    step off the standoff d* (least noise), chosen run by run (``runs``: the stations of each,
    in order). Returns the depth chosen per station (E,) (an index of ``DEPTHS``) and the
    footprint length seen then, m."""
    cands = [(tilts[:, 0], tilts[:, 1], dz) for dz in DEPTHS]
    seen_len, _, _, room = _cast(mesh, scanner, ce, vc, vl, cands, max_view, clear, housing)
    seen = _seen(seen_len, weight)
    rows = np.flatnonzero(twice)
    room2 = None
    if len(rows):
        cands2 = [(tilts2[rows, 0], tilts2[rows, 1], dz) for dz in DEPTHS]
        seen2_len, _, _, room2 = _cast(mesh, scanner, ce[rows], vc[rows], vl[rows], cands2, max_view, clear, housing)
        seen2 = _seen(seen2_len, weight[rows])
    both = _Both(room, room2, twice)
    got = seen.copy()
    if len(rows):
        got[rows] |= seen2
    got = np.einsum("edb,eb->ed", got, weight)
    steps = np.abs(DEPTHS / DEPTH_STEP).round()
    k = np.arange(len(DEPTHS))
    move = np.abs(k[:, None] - k[None, :])
    move = np.where(move <= 1, -_TURN_COST * move, -np.inf)
    pick = np.zeros(len(ce), dtype=np.int64)
    e0 = 0
    for n in runs:
        at = np.arange(e0, e0 + n)
        pick[at] = _pick(got[at], _TILT_COST * steps[None, :], both, at, 2.0 * scanner.laser_width, move)
        e0 += n
    # what is seen at the depths chosen: each run's where the scanner may be there
    at = np.arange(len(ce))
    seen_at = seen[at, pick] & room.valid(at, pick)[:, None]
    if len(rows):
        seen_at[rows] |= seen2[np.arange(len(rows)), pick[rows]] & room2.valid(np.arange(len(rows)), pick[rows])[:, None]
    return pick, float(np.einsum("eb,eb->", seen_at, weight))


def _apply(path: ScanPath, rows: np.ndarray, s: np.ndarray, si: np.ndarray, tilts: np.ndarray):
    """(beam, line) of the run ``rows`` turned by the station tilts (E, 2), linear between."""
    if len(si) == 1:
        a = np.full(len(rows), tilts[0, 0])
        b = np.full(len(rows), tilts[0, 1])
    else:
        a, b = np.interp(s, si, tilts[:, 0]), np.interp(s, si, tilts[:, 1])
    return _tilted(path.beam_axis[rows], path.laser_dir[rows], a, b)


def _with_second_passes(path: ScanPath, twice: list[int], rows_of_pass: dict, second: dict) -> ScanPath:
    """The path with each pass in ``twice`` followed by its second run, back the other way."""
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]] = []  # rows, beam, line, seg, pass
    new_pass = 0
    for p in range(path.n_passes):
        if p not in rows_of_pass:
            continue
        rows = np.concatenate(rows_of_pass[p])
        parts.append((rows, path.beam_axis[rows], path.laser_dir[rows], path.segment_index[rows], new_pass))
        new_pass += 1
        if p in twice:
            back = second[p][::-1]
            rows2 = np.concatenate([r[::-1] for r, _, _ in back])
            beam2 = np.vstack([b[::-1] for _, b, _ in back])
            line2 = np.vstack([x[::-1] for _, _, x in back])
            seg = path.segment_index[rows2]
            parts.append((rows2, beam2, line2, seg.max() - seg, new_pass))
            new_pass += 1
    rows = np.concatenate([q[0] for q in parts])

    def take(a):
        return None if a is None else a[rows]
    return dataclasses.replace(
        path, position=path.position[rows], beam_axis=np.vstack([q[1] for q in parts]),
        laser_dir=np.vstack([q[2] for q in parts]), segment_index=np.concatenate([q[3] for q in parts]),
        pass_index=np.concatenate([np.full(len(q[0]), q[4], dtype=np.int64) for q in parts]),
        on_part=take(path.on_part), patch_index=take(path.patch_index))
