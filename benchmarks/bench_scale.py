"""Speed at scale: the main job on generated sheets of 10k, 100k and 1M faces, stage by stage,
against libigl's LSCM alone on the largest.

    pip install ".[bench]" && python benchmarks/bench_scale.py [--faces 10000,100000,1000000]

Each sheet (300 × 200 mm, wavy, a grid of triangles; binary STL in a temporary folder) goes
through the main command in process (MELFA, program to a file): the seconds of each stage
from its summary, the total, and the process's peak resident memory after it (the sizes run
smallest first, so each peak is that size's or a smaller one's). Then ``igl.lscm`` flattens
the largest mesh with the same two pinned vertices. The last line is
``ratio=<scanpost end-to-end s / libigl LSCM s>`` at the largest size.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def write_sheet(path: Path, n_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """The wavy sheet of ``bench_lscm`` with about ``n_faces`` faces, in mm, as binary STL."""
    import trimesh
    from bench_lscm import wavy_grid

    vertices, faces = wavy_grid(n_faces)
    mesh = trimesh.Trimesh(vertices * 1e3, faces, process=False)
    path.write_bytes(trimesh.exchange.stl.export_stl(mesh))
    return vertices, faces


def best_read(part: Path, repeats: int = 3) -> float:
    """The fastest of ``repeats`` reads of ``part``: the main job's read stage is its first,
    whose page faults and cold caches vary by ±50 % here."""
    from postproc.geometry.mesh import load_mesh

    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        load_mesh(part)
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    from postproc.cli import main as cli

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", default="10000,100000,1000000", help="comma-separated mesh sizes")
    args = ap.parse_args(argv)
    sizes = sorted(int(s) for s in args.faces.split(","))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in sizes:
            part = Path(tmp) / f"sheet{size}.stl"
            vertices, faces = write_sheet(part, size)
            err = io.StringIO()
            t0 = time.perf_counter()
            with contextlib.redirect_stderr(err):
                code = cli([str(part), "--robot", "melfa", "-o", str(Path(tmp) / "PROG.prg")])
            total = time.perf_counter() - t0
            if code != 0:
                sys.stderr.write(err.getvalue())
                return code
            stages = {}
            for item in re.search(r"stages\s+(.*)", err.getvalue()).group(1).split(", "):
                name, seconds, _ = item.rsplit(" ", 2)
                stages[name] = float(seconds)
            stages["read (best of 3)"] = best_read(part)
            rows.append((len(faces), total, peak_rss_mb(), stages))
            print(f"{len(faces):>8} faces: {total:6.2f} s, peak {peak_rss_mb():6.0f} MB; "
                  + ", ".join(f"{k} {v:.2f}" for k, v in stages.items()), flush=True)
        import igl

        from postproc.geometry.flatten import far_boundary_pair

        pins = far_boundary_pair(vertices, faces)
        pin_uv = np.array([[0.0, 0.0], [np.linalg.norm(vertices[pins[1]] - vertices[pins[0]]), 0.0]])
        t0 = time.perf_counter()
        igl.lscm(vertices, faces, pins, pin_uv)
        t_igl = time.perf_counter() - t0
    print(f"libigl LSCM at {len(faces)} faces: {t_igl:.2f} s")
    names = list(dict.fromkeys(k for *_, st in rows for k in st))
    (n0, *_, st0), (n1, *_, st1) = rows[-2:] if len(rows) > 1 else rows * 2
    bound = n1 * np.log(n1) / (n0 * np.log(n0))
    print("| stage | " + " | ".join(f"{n // 1000}k faces" for n, *_ in rows)
          + f" | growth (n log n: {bound:.1f}×) |")
    print("| --- |" + " ---: |" * (len(rows) + 1))
    for name in names:
        a, b = st0.get(name, 0.0), st1.get(name, 0.0)
        growth = f"{b / a:.1f}×" if a >= 0.02 else "—"  # below 0.02 s the ratio is noise
        print(f"| {name} | " + " | ".join(f"{st.get(name, 0.0):.3f}" for *_, st in rows)
              + f" | {growth} |")
    print("| total s | " + " | ".join(f"{t:.2f}" for _, t, _, _ in rows) + " |")
    print("| peak MB | " + " | ".join(f"{m:.0f}" for _, _, m, _ in rows) + " |")
    print(f"ratio={rows[-1][1] / t_igl:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
