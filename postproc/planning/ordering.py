"""Order of the patches of a whole-part plan, and the direction each is travelled in.

Each patch's path is a boustrophedon of passes. It can be travelled four ways — its passes in
the planned order or reversed, each pass forwards or backwards (its segments then in reversed
order, each from its end) — and every way is again a boustrophedon, entering at one corner and
leaving at another. The linking moves between
patches all rise to the same clearance height above the part, so their cost is the
horizontal distance from where one patch is left to where the next is entered (the part's
``up`` removed). The order is an open travelling-salesman tour over the patches with a
choice of way per patch: greedy nearest neighbour from every start, then 2-opt (reversing a
stretch of the tour, each patch in it travelled backwards) and a re-choice of each patch's
way until nothing improves. Deterministic.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from ..model import ScanPath

#: the four ways of travelling a patch: (passes in reversed order, each pass backwards)
WAYS = tuple(itertools.product((False, True), repeat=2))


def travel(path: ScanPath, reverse_order: bool, backwards: bool) -> ScanPath:
    """``path`` travelled another way: its passes in reversed order and/or each pass
    backwards (its segments in reversed order, each from its end); passes and segments
    renumbered in the new travel order."""
    passes: list[list[np.ndarray]] = []
    for r in path.runs():
        if passes and path.pass_index[passes[-1][0][0]] == path.pass_index[r[0]]:
            passes[-1].append(r)
        else:
            passes.append([r])
    if reverse_order:
        passes = passes[::-1]
    if backwards:
        passes = [[r[::-1] for r in p[::-1]] for p in passes]
    runs = [r for p in passes for r in p]
    rows = np.concatenate(runs) if runs else np.zeros(0, dtype=np.int64)
    pas = path.pass_index[rows]
    _, first = np.unique(pas, return_index=True)
    rank = np.empty(int(pas.max()) + 1 if len(pas) else 0, dtype=np.int64)
    rank[pas[np.sort(first)]] = np.arange(len(first))
    new_pass = rank[pas]
    seg = np.zeros(len(rows), dtype=np.int64)
    start = 0
    counter: dict[int, int] = {}
    for r in runs:
        p = int(path.pass_index[r[0]])
        seg[start:start + len(r)] = counter.get(p, 0)
        counter[p] = counter.get(p, 0) + 1
        start += len(r)
    return dataclasses.replace(
        path, position=path.position[rows], laser_dir=path.laser_dir[rows], beam_axis=path.beam_axis[rows],
        pass_index=new_pass, segment_index=seg,
        on_part=None if path.on_part is None else path.on_part[rows],
        patch_index=None if path.patch_index is None else path.patch_index[rows])


def concatenate(paths: list[ScanPath], patch_ids: list[int]) -> ScanPath:
    """One path of several, travelled one after the other, passes numbered on; each point
    carries the patch it belongs to."""
    offset = 0
    pas, pats = [], []
    for path, k in zip(paths, patch_ids):
        pas.append(path.pass_index + offset)
        pats.append(np.full(len(path.position), k, dtype=np.int64))
        offset += path.n_passes
    on = [np.ones(len(p.position), dtype=bool) if p.on_part is None else p.on_part for p in paths]
    first = paths[0]
    return ScanPath(position=np.vstack([p.position for p in paths]),
                    laser_dir=np.vstack([p.laser_dir for p in paths]),
                    beam_axis=np.vstack([p.beam_axis for p in paths]),
                    pass_index=np.concatenate(pas), segment_index=np.concatenate([p.segment_index for p in paths]),
                    strategy=first.strategy, pass_interval=first.pass_interval,
                    laser_width=first.laser_width, standoff=first.standoff,
                    on_part=np.concatenate(on), patch_index=np.concatenate(pats))


def order_patches(paths: list[ScanPath], up: np.ndarray) -> list[tuple[int, bool, bool]]:
    """The tour: (patch, passes reversed, passes backwards) in travel order (module docstring)."""
    n = len(paths)
    if n == 0:
        return []
    flat = np.eye(3) - np.outer(up, up)  # horizontal part of a vector

    def ends(path: ScanPath, way: tuple[bool, bool]) -> tuple[np.ndarray, np.ndarray]:
        moved = travel(path, *way)
        return moved.position[0] @ flat, moved.position[-1] @ flat

    entry = np.zeros((n, 4, 3))
    leave = np.zeros((n, 4, 3))
    for i, p in enumerate(paths):
        for w, way in enumerate(WAYS):
            entry[i, w], leave[i, w] = ends(p, way)
    # cost[i, a, j, b]: from leaving patch i (way a) to entering patch j (way b)
    cost = np.linalg.norm(leave[:, :, None, None, :] - entry[None, None, :, :, :], axis=-1)

    def total(tour: list[tuple[int, int]]) -> float:
        return float(sum(cost[i, a, j, b] for (i, a), (j, b) in zip(tour[:-1], tour[1:])))

    best: list[tuple[int, int]] | None = None
    for start in range(n):
        for w in range(4):
            tour = [(start, w)]
            used = np.zeros(n, dtype=bool)
            used[start] = True
            while not used.all():
                i, a = tour[-1]
                c = np.where(used[:, None], np.inf, cost[i, a])
                j, b = np.unravel_index(int(np.argmin(c)), c.shape)
                tour.append((int(j), int(b)))
                used[j] = True
            if best is None or total(tour) < total(best) - 1e-12:
                best = tour
    tour = best
    reverse = {w: WAYS.index((not WAYS[w][0], not WAYS[w][1])) for w in range(4)}
    improved = True
    while improved:
        improved = False
        for i, j in itertools.combinations(range(n), 2):  # 2-opt: tour[i..j] travelled backwards
            cand = tour[:i] + [(k, reverse[w]) for k, w in tour[i:j + 1][::-1]] + tour[j + 1:]
            if total(cand) < total(tour) - 1e-9:
                tour, improved = cand, True
        for i in range(n):  # the best way for each patch where it is
            for w in range(4):
                cand = tour[:i] + [(tour[i][0], w)] + tour[i + 1:]
                if total(cand) < total(tour) - 1e-9:
                    tour, improved = cand, True
    return [(k, WAYS[w][0], WAYS[w][1]) for k, w in tour]
