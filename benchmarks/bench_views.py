"""View planning's cost: the views stage (candidate views scored, the set cover, the labels and
patches: :func:`postproc.planning.views.segment_views`) against the up-facing segmentation it
replaces (:func:`postproc.geometry.segment.segment`), side by side on the same parts, with
the views chosen and the patches.

    python benchmarks/bench_views.py

Parts: the machined block of the tests, an open tube wrapping 200°, and the shared featuretype
and bunny where ../shared is there. The last line is the ratio of the views stage to the
up-facing segmentation, summed over the parts (best of 3 each).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))


def parts():
    from postproc.geometry.mesh import load_mesh
    from postproc.model import Mesh

    from conftest import grid_faces, machined_block

    tm, _ = machined_block()
    yield "machined block", Mesh(np.asarray(tm.vertices, float) * 1e-3, np.asarray(tm.faces, np.int64), "block")
    half = math.radians(100.0)
    a, y = np.meshgrid(np.linspace(-half, half, 91), np.linspace(-0.1, 0.1, 101))
    v = np.stack([0.04 * np.sin(a).ravel(), y.ravel(), 0.04 * (np.cos(a).ravel() - math.cos(half))], 1)
    yield "tube 200°", Mesh(v, grid_faces(101, 91), "tube")
    shared = REPO.parent / "shared" / "parts"
    for name, units in (("featuretype.STL", "in"), ("bunny.ply", "m")):
        if (shared / name).exists():
            yield name, load_mesh(shared / name, units, None, {})


def best(fn, n: int = 3) -> tuple[float, object]:
    out, t = None, math.inf
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def main() -> int:
    from postproc.geometry.mesh import prepare
    from postproc.geometry.segment import facing_up, segment
    from postproc.model import Mesh, Scanner
    from postproc.planning.views import segment_views

    up = np.array([0.0, 0.0, 1.0])
    scanner = Scanner()
    total_views = total_up = 0.0
    print(f"{'part':16s} {'faces':>7s} {'views s':>8s} {'up s':>7s} {'views':>5s} {'patches':>7s} "
          f"{'accessible':>10s}  views chosen (part → scanner)")
    for name, mesh in parts():
        part = facing_up(prepare(mesh), up)
        solid = Mesh(part.vertices, part.faces, mesh.source)
        merge = 0.5 * scanner.laser_width * scanner.laser_width * (1 - scanner.overlap)
        t_views, seg = best(lambda part=part, solid=solid: segment_views(part, solid, up, scanner, 0.008, merge))
        t_up, _ = best(lambda part=part: segment(part, up))
        total_views += t_views
        total_up += t_up
        v = seg.views
        acc = float(part.areas[v.accessible].sum() / part.areas[v.sides].sum())
        dirs = "; ".join("(" + ", ".join(f"{x:.2f}" for x in d) + ")" for d in v.directions)
        print(f"{name:16s} {len(part.faces):7d} {t_views:8.3f} {t_up:7.3f} {len(v.directions):5d} "
              f"{len(seg.patches):7d} {100 * acc:9.1f}%  {dirs}")
    print(f"ratio={total_views / total_up:.2f} (views stage {total_views:.2f} s against the up-facing "
          f"segmentation {total_up:.2f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
