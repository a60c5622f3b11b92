"""The pieces of a pass that the robot reaches at one placement.

A pass out of reach is often out of reach only at one end or in its middle: a wall longer
than the arm's reach from one placement, or one that wants the wrist over the robot's base.
Rather than leave the whole pass out, the remedies (:mod:`postproc.pipeline.remedies`) keep
the pieces of it that one arm configuration (branch and laser flip) follows within the joint
limits, clear of the wrist singularity and without a jump, at the placement where the other
passes are reached. The pieces are then solved and checked like any other run.
"""

from __future__ import annotations

import math

import numpy as np

#: a piece kept is at least this long (m), after its ends are moved in by PIECE_PAD (m) (the
#: piece's ends are where the margins run out; the solved path must clear them too)
PIECE_MIN = 0.05
PIECE_PAD = 0.005
#: the configurations of a pass, longest first, whose pieces are fitted to the limits
TRIED = 3


def reached_pieces(q: np.ndarray, wrist: np.ndarray, lo: np.ndarray, hi: np.ndarray, singularity: float,
                   max_step: float, position: np.ndarray, pass_index: np.ndarray, pair: np.ndarray,
                   passes, qv: np.ndarray | None = None, attach: np.ndarray | None = None) -> np.ndarray:
    """(n,) bool: the rows of ``passes`` kept, the pieces of each that one configuration reaches.

    q: (F, n, 8, 6) joint solutions of n path rows (each pass's rows together, in travel
    order), per laser flip and IK branch, rad, NaN where there is none (or a proxy of a
    collision rules it out). wrist: (F, n, 8) their distance to the wrist singularity, rad.
    lo, hi: (6,) the joint limits less their margin, rad. A row is reached on a branch where
    its joints fit within the limits up to whole turns and its wrist is ``singularity`` (rad)
    clear; two rows follow each other on it where ``pair`` (n,) says they are neighbours on
    one run and no joint steps more than ``max_step`` (rad). position: (n, 3) the rows' points,
    m (for the pieces' lengths). Per pass, the configuration whose pieces of at least
    ``PIECE_MIN`` are longest in all is kept; rows of other passes are False. qv: (F, m, 8, 6)
    the joints of via poses (the back-offs a piece's end would have), ``attach`` (m,) the
    row of each: a row is reached only with its vias, on the same branch, within the limits.
    """
    two_pi = 2.0 * math.pi
    spread = np.zeros((2,) + q.shape)  # each row's vias' smallest and largest joints less the row's
    bad = np.isnan(q).any(-1)
    if qv is not None and len(qv[0]):
        d = qv - q[:, attach]
        d = (d + math.pi) % two_pi - math.pi
        far = np.zeros((q.shape[1],) + bad.shape[:1] + bad.shape[2:], bool)  # (n, F, 8)
        np.logical_or.at(far, attach, np.isnan(d).any(-1).transpose(1, 0, 2))
        bad |= far.transpose(1, 0, 2)
        d = np.nan_to_num(d).transpose(1, 0, 2, 3)
        low, high = np.zeros(far.shape + (6,)), np.zeros(far.shape + (6,))
        np.minimum.at(low, attach, d)
        np.maximum.at(high, attach, d)
        spread = np.stack([low.transpose(1, 0, 2, 3), high.transpose(1, 0, 2, 3)])
    k = np.round((lo + hi - 2.0 * np.nan_to_num(q)) / (2.0 * two_pi))
    shifted = q + two_pi * k
    ok = (~bad & ((shifted + spread[0] >= lo) & (shifted + spread[1] <= hi)).all(-1)
          & (wrist > singularity))  # (F, n, 8)
    step = np.diff(q, axis=1)
    step = np.abs((step + math.pi) % two_pi - math.pi)
    follows = np.zeros(ok.shape, dtype=bool)  # follows[:, i]: row i + 1 follows row i
    follows[:, :-1] = ok[:, :-1] & ok[:, 1:] & (np.nan_to_num(step, nan=np.inf) <= max_step).all(-1) & pair[:-1, None]
    length = np.r_[np.linalg.norm(np.diff(position, axis=0), axis=1), 0.0]  # row i to i + 1
    keep = np.zeros(len(pass_index), dtype=bool)
    for p in passes:
        rows = np.flatnonzero(pass_index == p)
        if not len(rows):
            continue
        first = sorted(((_pieces(ok[f, rows, b], follows[f, rows, b], length[rows])[1], f, b)
                        for f in range(q.shape[0]) for b in range(q.shape[2])), reverse=True)
        best, best_rows = 0.0, None
        for total, f, b in first[:TRIED]:  # the longest, with one whole turn per joint along each piece
            if total <= best:
                break
            both = spread[:, f, rows, b]
            fits = _one_turn(q[f, rows, b], follows[f, rows, b], lo, hi, both)
            got, total = _pieces(ok[f, rows, b], fits, length[rows])
            if got.any() and not _one_turn(q[f, rows[got], b], np.ones(int(got.sum()), bool), lo, hi,
                                           both[:, got]).all():
                # its pieces together, as the pass solves them, need more: the longest alone
                got, total = _longest(got, fits, length[rows])
            if total > best:
                best, best_rows = total, rows[got]
        if best_rows is not None:
            keep[best_rows] = True
    return keep


def _longest(got: np.ndarray, follows: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, float]:
    """(rows (m,) bool, length) of the longest of the pieces ``got``."""
    start = got & np.r_[True, ~(follows[:-1] & got[:-1])]
    label = np.where(got, np.cumsum(start) - 1, -1)
    size = np.bincount(label[got], weights=np.r_[length[:-1], 0.0][got] * np.r_[got[1:], False][got])
    best = int(np.argmax(size))
    return label == best, float(size[best])


def _one_turn(q: np.ndarray, follows: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              spread: np.ndarray) -> np.ndarray:
    """``follows`` (m,) broken where a piece's joints (m, 6), unwrapped along it, would no
    longer fit within the limits by one whole turn each (each point alone may: a joint that
    sweeps past its limit over the piece), taking the rows from the piece's start; spread:
    (2, m, 6) each row's vias' joints less its own, smallest and largest."""
    two_pi = 2.0 * math.pi
    d = np.nan_to_num(np.diff(q, axis=0))
    qu = np.nan_to_num(q[:1]) + np.r_[np.zeros((1, q.shape[1])), np.cumsum((d + math.pi) % two_pi - math.pi, axis=0)]
    low, high = np.ceil((lo - qu - spread[0]) / two_pi), np.floor((hi - qu - spread[1]) / two_pi)  # whole turns
    out = follows.copy()
    amax, bmin = low[0], high[0]
    for i in range(1, len(q)):
        if out[i - 1]:
            amax, bmin = np.maximum(amax, low[i]), np.minimum(bmin, high[i])
            if (amax <= bmin).all():
                continue
            out[i - 1] = False
        amax, bmin = low[i], high[i]
    return out


def pieces_on(path, solved, reached: np.ndarray, passes, margin: float) -> np.ndarray:
    """(N,) bool over the rows of ``path`` (a :class:`~postproc.model.ScanPath`): False on the
    rows of ``passes`` that are not ``margin`` (m) clear of every row of the same pass of
    ``solved`` (the path the placement was solved on, e.g. ``path`` conditioned: resampled,
    with run-ins) outside its ``reached`` (M,) rows, or that are left in pieces shorter than
    ``PIECE_MIN``. The margin keeps a piece's run-in and run-out within reach too."""
    from scipy.spatial import cKDTree

    out = ~np.isin(path.pass_index, passes)
    step = np.r_[np.linalg.norm(np.diff(path.position, axis=0), axis=1), 0.0]
    follows = np.r_[(np.diff(path.pass_index) == 0) & (np.diff(path.segment_index) == 0), False]
    for p in passes:
        rows = np.flatnonzero(path.pass_index == p)
        away = solved.position[(solved.pass_index == p) & ~reached]
        if not len(rows) or not len(away):
            out[rows] = len(away) == 0 and bool(reached[solved.pass_index == p].any())
            continue
        ok = cKDTree(away).query(path.position[rows])[0] > margin
        out[rows[_pieces(ok, follows[rows], step[rows], pad=0.0)[0]]] = True
    return out


def _pieces(ok: np.ndarray, follows: np.ndarray, length: np.ndarray,
            pad: float = PIECE_PAD) -> tuple[np.ndarray, float]:
    """(rows kept (m,) bool, their pieces' length) of one pass on one configuration: the runs
    of reached rows that follow each other, each shortened by ``pad`` (m) at both ends and
    kept where it is still ``PIECE_MIN`` long."""
    start = ok & np.r_[True, ~(follows[:-1] & ok[:-1])]
    label = np.where(ok, np.cumsum(start) - 1, -1)
    keep = np.zeros(len(ok), dtype=bool)
    total = 0.0
    for piece in range(int(start.sum())):
        idx = np.flatnonzero(label == piece)
        s = np.r_[0.0, np.cumsum(length[idx[:-1]])]  # arc length along the piece
        inner = (s >= pad) & (s <= s[-1] - pad)
        if s[-1] - 2.0 * pad >= PIECE_MIN and inner.sum() >= 2:
            keep[idx[inner]] = True
            total += s[-1] - 2.0 * pad
    return keep, total
