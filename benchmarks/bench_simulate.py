"""The digitizing simulator on the same sheet meshed with 100k and with 1M faces.

    pip install ".[bench]" && python benchmarks/bench_simulate.py [--faces 100000,1000000]

The path is planned once (on the coarsest mesh) and simulated over each mesh of the same
wavy 300 × 200 mm sheet: the seconds, the laser lines (frames), the samples, the coverage
and the overlap. The reference is the simulator itself on the coarsest mesh; the last line
is ``ratio=<seconds per frame on the finest mesh / on the coarsest>`` (the issue asks for at
most 2: the simulator grows with the frames and the samples, not with the faces).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv: list[str] | None = None) -> int:
    from bench_lscm import wavy_grid

    from postproc.geometry.mesh import prepare, select_surface
    from postproc.model import Mesh, Scanner
    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.scanner.simulate import coverage_metrics, simulate

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", default="100000,1000000", help="comma-separated mesh sizes")
    args = ap.parse_args(argv)
    sizes = sorted(int(s) for s in args.faces.split(","))
    rows = []
    path = None
    for size in sizes:
        vertices, faces = wavy_grid(size)
        mesh = Mesh(vertices, faces, f"sheet{size}")
        if path is None:
            path = plan_mesh(mesh, PlanSettings(plan_faces=0)).path
        part = prepare(mesh)
        surface = select_surface(part)
        solid = Mesh(part.vertices, part.faces, mesh.source)
        simulate(solid, surface, path, Scanner())  # warm: the ray caster's BVH is built here
        t0 = time.perf_counter()
        cov = simulate(solid, surface, path, Scanner())
        seconds = time.perf_counter() - t0
        m = coverage_metrics(surface, path, cov)
        rows.append((len(faces), seconds, cov.frames, len(cov.samples.points), m["coverage"], m["overlap_fraction"]))
        print(f"{len(faces):>8} faces: {seconds:6.2f} s, {cov.frames} frames, {len(cov.samples.points)} samples, "
              f"{1e6 * seconds / cov.frames:7.1f} µs a frame; coverage {100 * m['coverage']:.3f} %, "
              f"overlap {100 * m['overlap_fraction']:.2f} %", flush=True)
    per_frame = [s / f for _, s, f, *_ in rows]
    print(f"ratio={per_frame[-1] / per_frame[0]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
