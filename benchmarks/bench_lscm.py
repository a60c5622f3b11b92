"""LSCM flattening: scanpost's solver against libigl's ``igl.lscm``, side by side.

Both solve the same problem (the same generated wavy surface, the same two pinned vertices at
the same positions); the energies are compared, then the times. Run from the repository root::

    pip install ".[bench]" && python benchmarks/bench_lscm.py [--faces 100000,1000000]

The last line is ``ratio=<scanpost time / libigl time>`` at the largest size.
"""

from __future__ import annotations

import argparse
import math
import resource
import time

import numpy as np


def wavy_grid(n_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A 0.3 × 0.2 m wavy sheet triangulated on a grid with about ``n_faces`` faces."""
    m = max(2, int(round(math.sqrt(n_faces / 3.0)))) + 1
    n = max(2, int(round(n_faces / (2 * (m - 1))))) + 1
    x, y = np.meshgrid(np.linspace(0, 0.3, n), np.linspace(0, 0.2, m), indexing="ij")
    z = 0.02 * np.sin(10 * x) * np.cos(12 * y) + 0.01 * np.sin(25 * x + 7 * y)
    vertices = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    idx = np.arange(n * m).reshape(n, m)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)
    return vertices, faces


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main(argv: list[str] | None = None) -> int:
    import igl

    from postproc.geometry.flatten import conformal_energy, far_boundary_pair, lscm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", default="100000,1000000", help="comma-separated mesh sizes")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.faces.split(",")]

    ratio = float("nan")
    print(f"{'faces':>9} {'scanpost s':>11} {'libigl s':>9} {'ratio':>6} {'energy diff':>12} {'peak RSS MB':>12}")
    for size in sizes:
        vertices, faces = wavy_grid(size)
        pins = far_boundary_pair(vertices, faces)
        pin_uv = np.array([[0.0, 0.0], [np.linalg.norm(vertices[pins[1]] - vertices[pins[0]]), 0.0]])

        t0 = time.perf_counter()
        uv = lscm(vertices, faces, pins, pin_uv)
        t_ours = time.perf_counter() - t0
        rss = peak_rss_mb()  # the process peak so far: scanpost's solve is the largest yet

        t0 = time.perf_counter()
        result = igl.lscm(vertices, faces, pins, pin_uv)
        t_igl = time.perf_counter() - t0
        uv_igl = np.asarray(result[0] if isinstance(result, tuple) else result)

        e_ours = conformal_energy(vertices, faces, uv)
        e_igl = conformal_energy(vertices, faces, uv_igl)
        diff = (e_ours - e_igl) / e_igl
        if abs(diff) > 0.01:
            raise SystemExit(f"energies differ by {100 * diff:.3f} % at {len(faces)} faces")
        ratio = t_ours / t_igl
        print(f"{len(faces):>9} {t_ours:>11.2f} {t_igl:>9.2f} {ratio:>6.2f} {diff:>12.2e} {rss:>12.0f}",
              flush=True)
    print(f"ratio={ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
