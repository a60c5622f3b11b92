"""Pass stage: driven points and scanner orientations (ISOvScan and the zigzag baseline).

Both strategies cut a planar image of the surface with parallel, equidistant lines running
along the long side of its minimum-area bounding rectangle and take the driven points where
the lines cross the mesh edges (paper §3.2). They differ in the planar image and the
orientation:

* ``isovscan`` (paper §3.2–3.4): the image is the LSCM flattening; lines are I2D = I3D / k
  apart. At each driven point the laser segment across the pass (length lopt = Lopt / k in
  2D) gives VL from its mapped end points and VC from the area-weighted mean normal of the
  faces it crosses.
* ``zigzag`` (paper §3.5): the image is the orthogonal projection along one constant beam
  axis (the reversed area-weighted mean normal); lines are I3D·cos θ̄ apart, θ̄ the
  area-weighted mean angle between the face normals and that axis; orientation constant.

A driven point on edge (a, b) at fraction t maps to 3D as (1 − t)·P_a + t·P_b: the
barycentric coordinates of a point on an edge. Passes run boustrophedon.

The lines, driven points and laser frames are :mod:`.lines`; the adaptive strategy is
:mod:`.adaptive`; keeping the scanner clear of the part :mod:`.clearance`; bridging gaps and
running on past a pass's end :mod:`.bridging`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model import Flattening, Scanner, ScanPath, Surface
from .lines import _driven_points, _laser_frames, _normalize, _oriented_path, line_levels, long_axis_frame


def isovscan(surface: Surface, flat: Flattening, scanner: Scanner, i3d: float, across: bool = False,
             band: float | None = None) -> ScanPath:
    """ISOvScan passes (paper §3.2–3.4) on the LSCM flattening ``flat`` of ``surface``.

    i3d: the pass interval I3D, m. across: the passes across the long side of the flattened
    outline's minimum-area rectangle, not along it (the paper's). band: the width each pass
    digitizes, which sets how many passes cover the part, m (None: the laser width Lopt).
    """
    lopt3d = scanner.laser_width
    i2d, lopt = i3d / flat.k, lopt3d / flat.k
    rot = long_axis_frame(flat.uv)
    if across:
        rot = np.array([[0.0, 1.0], [-1.0, 0.0]]) @ rot
    xy = flat.uv @ rot.T
    levels = line_levels(xy[:, 1], i2d, (lopt3d if band is None else band) / flat.k)
    pts = _driven_points(surface, xy, levels)
    beam, laser = _laser_frames(surface, xy, pts.line, pts.x, levels[pts.line], lopt)
    return _oriented_path(pts, beam, laser, "isovscan", scanner, i3d)


def zigzag(surface: Surface, scanner: Scanner, i3d: float) -> ScanPath:
    """Zigzag baseline (paper §3.5): constant orientation, constant step I3D·cos θ̄.

    i3d: the pass interval I3D, m.
    """
    mean_n = surface.mean_normal
    cos_theta = np.clip(surface.normals @ mean_n, -1.0, 1.0)
    theta = float(np.average(np.arccos(cos_theta), weights=surface.areas))
    step = i3d * math.cos(theta)
    if step <= 1e-9:
        raise InputError("the surface faces every way (mean normal angle ≥ 90°); "
                         "a zigzag with one orientation cannot scan it", stage="passes")
    beam = -mean_n
    e1 = _normalize(np.cross(beam, [1.0, 0.0, 0.0] if abs(beam[0]) < 0.9 else [0.0, 1.0, 0.0]))
    e2 = np.cross(beam, e1)
    proj = surface.vertices @ np.stack([e1, e2]).T
    rot = long_axis_frame(proj)
    xy = proj @ rot.T
    across = rot[1, 0] * e1 + rot[1, 1] * e2
    pts = _driven_points(surface, xy, line_levels(xy[:, 1], step, scanner.laser_width))
    n = len(pts.position)
    return ScanPath(position=pts.position, laser_dir=np.tile(across, (n, 1)),
                    beam_axis=np.tile(beam, (n, 1)), pass_index=pts.pass_index,
                    segment_index=pts.segment_index, strategy="zigzag", pass_interval=i3d,
                    laser_width=scanner.laser_width, standoff=scanner.standoff)
