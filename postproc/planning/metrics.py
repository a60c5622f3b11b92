"""Geometric measures of a scan path: lengths and the 3D spacing between adjacent passes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import ScanPath

# scipy is imported where used: heavy to load, and `import postproc` stays fast


@dataclass(frozen=True)
class PassSpacing:
    """3D distance between adjacent passes.

    distances: (M,) m, from each driven point of pass p on the part (not the overscan past
    the outline) whose nearest point on pass p + 1 is not an end of a run there, to the
    polyline of pass p + 1.
    pair: (M,) the pass p each distance belongs to (its strip, :func:`pass_strips`: a pass run
    twice counts once).
    """

    distances: np.ndarray
    pair: np.ndarray

    @property
    def mean(self) -> float:
        return float(self.distances.mean()) if len(self.distances) else float("nan")

    @property
    def cv(self) -> float:
        """Coefficient of variation (std / mean), a fraction."""
        return float(self.distances.std() / self.distances.mean()) if len(self.distances) else float("nan")


def scan_length(path: ScanPath) -> float:
    """Length of the scanned runs (passes and their segments), m."""
    return float(sum(np.linalg.norm(np.diff(path.position[r], axis=0), axis=1).sum()
                     for r in path.runs()))


def link_length(path: ScanPath) -> float:
    """Length of the straight moves between consecutive runs, m."""
    runs = path.runs()
    return float(sum(np.linalg.norm(path.position[b[0]] - path.position[a[-1]])
                     for a, b in zip(runs[:-1], runs[1:])))


def densify(points: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (M, 3) along the polyline ``points`` (n, 3), at most ``step`` (m) apart, its
    vertices among them; and a mask (M,) of the two end samples."""
    seg = np.diff(points, axis=0)
    n = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) / step).astype(int), 1)
    first = np.repeat(np.cumsum(n) - n, n)
    t = (np.arange(int(n.sum())) - first) / np.repeat(n, n)  # 0, 1/k, ..., (k-1)/k per segment
    dense = np.vstack([np.repeat(points[:-1], n, axis=0) + t[:, None] * np.repeat(seg, n, axis=0),
                       points[-1:]])
    end = np.zeros(len(dense), dtype=bool)
    end[[0, -1]] = True
    return dense, end


def pass_strips(path: ScanPath) -> np.ndarray:
    """(P,) the strip of each pass, from 0: a pass run a second time over the same driven
    points, back the other way (the whole-line orientation's tilted second pass), shares the
    strip of the pass before it; every other pass has a strip of its own."""
    strip = np.zeros(path.n_passes, dtype=np.int64)
    prev = None
    for p in range(path.n_passes):
        pts = path.position[path.pass_index == p]
        twin = prev is not None and len(pts) == len(prev) and len(pts) > 0 and np.allclose(pts, prev[::-1])
        strip[p] = strip[p - 1] if twin else (strip[p - 1] + 1 if p else 0)
        prev = pts
    return strip


def pass_spacing(path: ScanPath, resolution: float | None = None) -> PassSpacing:
    """Distances from the points of each pass to the next pass (see :class:`PassSpacing`).

    resolution: sampling step of the next pass's polyline, m (default I3D / 100, which
    bounds the error of a nearest-sample distance d by resolution² / (8 d)).
    """
    from scipy.spatial import cKDTree

    step = resolution or path.pass_interval / 100.0
    runs = path.runs()
    strip = pass_strips(path)
    by_pass: dict[int, list[np.ndarray]] = {}  # by strip: a pass run twice counts once
    for r in runs:
        p = int(path.pass_index[r[0]])
        if p == 0 or strip[p] != strip[p - 1]:
            by_pass.setdefault(int(strip[p]), []).append(r)
    dists, pairs = [], []
    for p in sorted(by_pass):
        if p + 1 not in by_pass:
            continue
        dense, end = zip(*(densify(path.position[r], step) for r in by_pass[p + 1]))
        dense, end = np.vstack(dense), np.concatenate(end)
        idx = np.concatenate(by_pass[p])
        if path.on_part is not None:  # from the points on the part only (not the overscan)
            idx = idx[path.on_part[idx]]
        d, j = cKDTree(dense).query(path.position[idx])
        keep = ~end[j]
        dists.append(d[keep])
        pairs.append(np.full(int(keep.sum()), p))
    if not dists:
        return PassSpacing(np.zeros(0), np.zeros(0, dtype=np.int64))
    return PassSpacing(np.concatenate(dists), np.concatenate(pairs))
