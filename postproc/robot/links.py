"""The via poses of the linking moves around each run.

Every run is entered from its approach pose and left to its retract pose: the TCP backed off
along the beam axis by the approach distance. Where the robot goes from one patch to another
— and before the first run and after the last — it then goes to the pose straight above (the
part's up, orientation kept) where the scanner origin C0 is ``clearance`` above the part's
top, crosses at that height and comes down the same way onto the next run (joint moves
between these poses: :mod:`postproc.motion.linking` keeps the crossings from sagging). A via pose is therefore a run
end's TCP pose backed off along its beam axis and raised along up, in the run's arm
configuration; this module gives the two distances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.rays import first_hits
from ..model import ScanPath, runs_of
from .housing import housing_clear, table_under


@dataclass(frozen=True)
class RunLinks:
    """The via poses of one run as (back off along the beam axis, rise along up) pairs, m:
    ``before`` from its first point (moved through in order, the last being the approach
    pose), ``after`` from its last point (the first being the retract pose). up: (3,) the
    rise's direction in the part frame."""

    before: tuple[tuple[float, float], ...]
    after: tuple[tuple[float, float], ...]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)


def backoffs(path: ScanPath, up: np.ndarray, top: float, approach: float, clearance: float,
             patch_index: np.ndarray | None = None, mesh=None, body: tuple = (), keep: float = 0.008,
             rise_always: bool = False) -> list[RunLinks]:
    """The back-offs of every run of ``path`` (part frame).

    up: (3,) unit, the part's up (part frame). top: the part's highest point along up, m.
    approach: the approach/retract distance, m. clearance: the scanner origin's height above
    the top while crossing between patches, m. patch_index: (N,) patch of each point (default
    the path's own; None there: one patch). mesh: the part (:class:`~postproc.model.Mesh`,
    part frame); when given, a crossing inside a patch rises too where the straight line
    between the scanner's approach and retract poses passes nearer than ``clearance`` above
    the part (a boss between two segments of a pass).
    """
    runs = runs_of(path.pass_index, path.segment_index)
    patch = path.patch_index if patch_index is None else patch_index
    patch = np.zeros(len(path.position), dtype=np.int64) if patch is None else patch
    height = top + clearance

    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)

    def backed(i: int) -> np.ndarray:  # the scanner's lowest point at the approach or retract pose
        z = path.beam_axis[i]
        c0 = path.position[i] - (path.standoff + approach) * z
        if not body:
            return c0
        x = path.laser_dir[i] - (path.laser_dir[i] @ z) * z
        x /= np.linalg.norm(x)
        frame = np.stack([x, np.cross(z, x), z], 1)
        pts = np.vstack([(corners * 0.5 * np.asarray(size) + centre) @ frame.T for centre, size in body])
        return c0 + pts[int(np.argmin(pts @ up))]

    def rise(i: int) -> float:
        need = height - float(backed(i) @ up)
        return need if need > 1e-4 else 0.0

    # lift[k]: the crossing into run k (k = 0 from home, k = len(runs) back home) goes up
    lift = [True] + [rise_always or patch[runs[k - 1][-1]] != patch[runs[k][0]] for k in range(1, len(runs))] + [True]
    if mesh is not None:
        housing = None
        if body:
            housing = housing_clear(mesh.vertices, mesh.faces, body, path.standoff, keep + mesh.deviation,
                                    table=table_under(mesh.vertices, mesh.faces, up))
        for k in range(1, len(runs)):
            if not lift[k]:
                i, j = int(runs[k - 1][-1]), int(runs[k][0])
                lift[k] = _low_crossing(mesh, backed(i), backed(j), up, clearance) or \
                    (housing is not None and not _clear_crossing(path, i, j, approach, housing))
    out = []
    u = tuple(float(x) for x in up)
    for k, r in enumerate(runs):
        rb, ra = rise(int(r[0])) if lift[k] else 0.0, rise(int(r[-1])) if lift[k + 1] else 0.0
        out.append(RunLinks(before=((approach, rb), (approach, 0.0)) if rb else ((approach, 0.0),),
                            after=((approach, 0.0), (approach, ra)) if ra else ((approach, 0.0),), up=u))
    return out


def _low_crossing(mesh, a: np.ndarray, b: np.ndarray, up: np.ndarray, clearance: float, step: float = 0.01) -> bool:
    """True where the straight line from a to b (scanner origins, m) passes nearer than
    ``clearance`` above the part: rays cast straight down from above each point of it."""
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    high = float((mesh.vertices @ up).max()) + 1.0
    starts = pts + (high - pts @ up)[:, None] * up
    hit = first_hits(mesh, starts, np.tile(-up, (n, 1)))
    surface = high - hit  # the part's height under each point (−inf where there is none)
    return bool(((pts @ up) - surface < clearance).any())


def _clear_crossing(path: ScanPath, i: int, j: int, approach: float, housing, step: float = 0.01) -> bool:
    """True where the housing stays clear (``housing``: :func:`~postproc.robot.housing.housing_clear`)
    moving from the retract pose of point i to the approach pose of point j in a straight
    line, beam axis and laser line blended, at most ``step`` (m) apart."""
    a = path.position[i] - approach * path.beam_axis[i]
    b = path.position[j] - approach * path.beam_axis[j]
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    w = np.linspace(0.0, 1.0, n)[:, None]
    beam = (1 - w) * path.beam_axis[i] + w * path.beam_axis[j]
    beam /= np.linalg.norm(beam, axis=1, keepdims=True)
    turn = 1.0 if path.laser_dir[i] @ path.laser_dir[j] >= 0 else -1.0  # a half turn: blended as none
    laser = (1 - w) * path.laser_dir[i] + w * turn * path.laser_dir[j]
    laser -= (laser * beam).sum(axis=1, keepdims=True) * beam
    laser /= np.maximum(np.linalg.norm(laser, axis=1, keepdims=True), 1e-12)
    return bool(housing(a + w * (b - a), beam, laser).all())
