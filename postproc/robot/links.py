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

from ..model import ScanPath, runs_of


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
             patch_index: np.ndarray | None = None, mesh=None) -> list[RunLinks]:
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

    def backed(i: int) -> np.ndarray:  # the scanner origin at the approach or retract pose
        return path.position[i] - (path.standoff + approach) * path.beam_axis[i]

    def rise(i: int) -> float:
        need = height - float(backed(i) @ up)
        return need if need > 1e-4 else 0.0

    # lift[k]: the crossing into run k (k = 0 from home, k = len(runs) back home) goes up
    lift = [True] + [patch[runs[k - 1][-1]] != patch[runs[k][0]] for k in range(1, len(runs))] + [True]
    if mesh is not None:
        for k in range(1, len(runs)):
            if not lift[k]:
                lift[k] = _low_crossing(mesh, backed(int(runs[k - 1][-1])), backed(int(runs[k][0])), up, clearance)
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
    from ..geometry.rays import first_hits

    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    high = float((mesh.vertices @ up).max()) + 1.0
    starts = pts + (high - pts @ up)[:, None] * up
    hit = first_hits(mesh, starts, np.tile(-up, (n, 1)))
    surface = high - hit  # the part's height under each point (−inf where there is none)
    return bool(((pts @ up) - surface < clearance).any())
