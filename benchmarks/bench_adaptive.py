"""Cost of the adaptive passes against plain ISOvScan, and how both grow with the mesh.

    python benchmarks/bench_adaptive.py [--sizes 41,81,161,321]

Plans a sphere cap (R 250 mm, ±34°, an n × n grid: 2(n−1)² faces) with ``isovscan`` and
``adaptive`` in one process (flattening shared: it is timed once, apart) and prints, per size,
the seconds of each strategy's passes and their pass-spacing CV. The reference is ISOvScan's
own pass planning, so the last line is ``ratio=<adaptive s / isovscan s> faces=<largest>``.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def sphere_cap(n: int, radius: float = 0.25, half_angle: float = 0.6):
    from postproc.model import Mesh

    u, v = np.meshgrid(np.linspace(-half_angle, half_angle, n), np.linspace(-half_angle, half_angle, n))
    d = np.stack([np.tan(u.ravel()), np.tan(v.ravel()), np.ones(n * n)], 1)
    vertices = radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    i = np.arange(n - 1)
    a = (i[:, None] * n + i[None, :]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return Mesh(vertices, faces, source="sphere cap")


def main(argv: list[str] | None = None) -> int:
    from postproc.geometry.flatten import flatten
    from postproc.geometry.mesh import select_surface
    from postproc.model import Scanner
    from postproc.planning.adaptive import adaptive
    from postproc.planning.metrics import pass_spacing
    from postproc.planning.passes import isovscan

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="41,81,161,321")
    args = ap.parse_args(argv)
    logging.getLogger("scanpost").setLevel(logging.ERROR)
    scanner, i3d = Scanner(), Scanner().laser_width * (1 - Scanner().overlap)
    print(f"{'faces':>8} {'flatten s':>10} {'isovscan s':>11} {'adaptive s':>11} {'ratio':>6} "
          f"{'CV iso':>7} {'CV adapt':>9}")
    ratio, faces = float("nan"), 0
    for n in (int(x) for x in args.sizes.split(",")):
        surface = select_surface(sphere_cap(n))
        t0 = time.perf_counter()
        flat = flatten(surface)
        t_flat = time.perf_counter() - t0
        times, cvs = {}, {}
        for name, fn in (("isovscan", isovscan), ("adaptive", adaptive)):
            t0 = time.perf_counter()
            path = fn(surface, flat, scanner, i3d)
            times[name] = time.perf_counter() - t0
            d = pass_spacing(path).distances
            cvs[name] = float(d.std() / d.mean())
        ratio, faces = times["adaptive"] / times["isovscan"], len(surface.faces)
        print(f"{faces:>8} {t_flat:>10.2f} {times['isovscan']:>11.3f} {times['adaptive']:>11.3f} "
              f"{ratio:>6.1f} {100 * cvs['isovscan']:>6.2f}% {100 * cvs['adaptive']:>8.2f}%")
        sys.stdout.flush()
    print(f"ratio={ratio:.2f} faces={faces}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
