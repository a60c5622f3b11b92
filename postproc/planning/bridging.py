"""Gaps and ends of passes: a pass scanned straight across a gap up to the bridge length
(:func:`bridge_gaps`: a hole, a notch), and run on past its end beyond the outline
(:func:`overscan`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model import ScanPath, Surface
from .lines import _normalize, refine

# scipy is imported where used: heavy to load, and `import postproc` stays fast


def overscan(path: ScanPath, surface: Surface, clear=None) -> ScanPath:
    """Prolong each run past its ends along its end tangent, keeping the end's orientation,
    as far as the surface beside the end (within half the laser width of the pass line)
    reaches forward: where a pass meets the outline at a slant, the corner beside its end is
    then swept too. At most the laser width. The end tangent is taken over the last 5 % of a
    laser width of the run (half the run if shorter). Only the surface nearer to this end than
    to any other point of the path counts, so no run overscans across a gap onto surface that
    another run scans. Apply it after :func:`bridge_gaps`, so that only the ends left are
    prolonged. The points added have ``on_part`` False. clear: as for :func:`bridge_gaps`; a
    prolongation stops before the first point that is not clear (it would run into a boss)."""
    from scipy.spatial import cKDTree

    if not len(path.position):  # nothing left to prolong (every point kept out)
        return path
    lopt3d = path.laser_width
    # the surface sampled finely enough to find the corners beside the run ends
    v = refine(surface, np.zeros((len(surface.vertices), 2)), 0.25 * lopt3d)[0].vertices
    _, nearest = cKDTree(path.position).query(v, workers=-1)  # the path point each vertex is nearest
    pos, index, on_part = [], [], []
    for r in path.runs():
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path.position[r], axis=0), axis=1))]
        back = min(0.05 * lopt3d, 0.5 * float(arc[-1]))  # the end tangent over this length
        first_back = r[int(np.searchsorted(arc, back))]
        last_back = r[int(np.searchsorted(arc, arc[-1] - back, side="right")) - 1]
        step = float(np.clip(np.median(np.diff(arc)), 0.5e-3, 2e-3)) if len(r) > 1 else 1e-3
        ext = []
        for end, nb in ((r[0], first_back), (r[-1], last_back)):
            t = path.position[end] - path.position[nb]
            t /= max(float(np.linalg.norm(t)), 1e-12)
            rel = v - path.position[end]
            ahead = rel @ t
            near = ((ahead > 0) & (np.abs(rel @ path.laser_dir[end]) < 0.5 * lopt3d)
                    & (np.abs(rel @ path.beam_axis[end]) < 0.5 * lopt3d)
                    & (nearest == end))  # not surface that another run (across a gap) is nearer
            reach = min(float(ahead[near].max(initial=0.0)), lopt3d)
            n = int(math.ceil(reach / max(step, 1e-6))) if reach > 1e-3 * lopt3d else 0
            more = path.position[end] + np.outer(reach * np.arange(1, n + 1) / max(n, 1), t)
            if clear is not None and n:
                ok = clear(more, np.tile(path.beam_axis[end], (n, 1)))
                more = more[:int(np.argmin(ok)) if not ok.all() else n]
            ext.append(more)
        pos.append(np.vstack([ext[0][::-1], path.position[r], ext[1]]))
        index.append(np.r_[np.full(len(ext[0]), r[0]), r, np.full(len(ext[1]), r[-1])])
        on = np.ones(len(pos[-1]), dtype=bool) if path.on_part is None else path.on_part[index[-1]].copy()
        on[:len(ext[0])] = False
        on[len(on) - len(ext[1]):] = False
        on_part.append(on)
    idx = np.concatenate(index)
    return dataclasses.replace(path, position=np.vstack(pos), beam_axis=path.beam_axis[idx],
                               laser_dir=path.laser_dir[idx], pass_index=path.pass_index[idx],
                               segment_index=path.segment_index[idx],
                               on_part=np.concatenate(on_part))


def bridge_gaps(path: ScanPath, max_gap: float, step: float = 2e-3,
                max_turn: float = math.radians(30.0), clear=None) -> ScanPath:
    """Scan straight across the gaps of a pass (holes, notches of the outline) instead of
    splitting it, where the gap between a segment's end and the next segment's start is at
    most ``max_gap`` (m) and the beam axis turns by at most ``max_turn`` (rad) across it.

    A laser line wider than the hole then digitizes the surface beside it, and the robot does
    not leave and approach the part again. The points across a gap are ``step`` (m) apart on
    the straight line, their beam axis and laser line interpolated between the two ends,
    ``on_part`` False. clear: a function (points (n, 3), beam axes (n, 3)) → (n,) bool, True
    where the scanner may be (the planner's: the part no nearer to the scanner than the near
    end of its field of view); a gap whose chord is not clear throughout (a tall boss over it)
    is not bridged.
    """
    runs = path.runs()
    if max_gap <= 0 or len(runs) < 2:
        return path
    merged: list[list[np.ndarray]] = [[runs[0]]]
    chords: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for r in runs[1:]:
        prev = merged[-1][-1]
        a, b = prev[-1], r[0]
        gap = float(np.linalg.norm(path.position[b] - path.position[a]))
        turn = math.acos(float(np.clip(path.beam_axis[a] @ path.beam_axis[b], -1.0, 1.0)))
        ok = path.pass_index[a] == path.pass_index[b] and gap <= max_gap and turn <= max_turn
        if ok:
            chord = _chord(path, int(a), int(b), step)
            ok = clear is None or bool(np.all(clear(chord[0], chord[1])))
            chords[(int(a), int(b))] = chord
        if ok:
            merged[-1].append(r)
        else:
            merged.append([r])
    if all(len(m) == 1 for m in merged):
        return path
    pos, beam, laser, pas, seg, on = [], [], [], [], [], []
    seg_no: dict[int, int] = {}
    for group in merged:
        p_no = int(path.pass_index[group[0][0]])
        s_no = seg_no.get(p_no, 0)
        seg_no[p_no] = s_no + 1
        for i, r in enumerate(group):
            if i:
                cp, vc, vl = chords[(int(group[i - 1][-1]), int(r[0]))]
                pos.append(cp)
                beam.append(vc)
                laser.append(vl)
                pas.append(np.full(len(cp), p_no))
                seg.append(np.full(len(cp), s_no))
                on.append(np.zeros(len(cp), dtype=bool))
            pos.append(path.position[r])
            on.append(np.ones(len(r), dtype=bool) if path.on_part is None else path.on_part[r])
            beam.append(path.beam_axis[r])
            laser.append(path.laser_dir[r])
            pas.append(np.full(len(r), p_no))
            seg.append(np.full(len(r), s_no))
    return dataclasses.replace(path, position=np.vstack(pos), beam_axis=np.vstack(beam),
                               laser_dir=np.vstack(laser), pass_index=np.concatenate(pas),
                               segment_index=np.concatenate(seg), on_part=np.concatenate(on))


def _chord(path: ScanPath, a: int, b: int, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (n, 3) at most ``step`` apart strictly between path points a and b, with their
    beam axes and laser lines interpolated between the two."""
    gap = float(np.linalg.norm(path.position[b] - path.position[a]))
    n = max(2, math.ceil(gap / step))
    f = np.arange(1, n)[:, None] / n
    pos = path.position[a] + f * (path.position[b] - path.position[a])
    vc = _normalize(path.beam_axis[a] + f * (path.beam_axis[b] - path.beam_axis[a]))
    vl = path.laser_dir[a] + f * (path.laser_dir[b] - path.laser_dir[a])
    vl = _normalize(vl - np.einsum("ij,ij->i", vl, vc)[:, None] * vc)
    return pos, vc, vl
