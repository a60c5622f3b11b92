"""Reproduce the comparisons of the ISOvScan paper (Phan et al., IJAMT 2018) with scanpost.

    python examples/reproduce_paper.py [OUT_DIR]

§3.5, Fig. 10–11: the ski-mask mould scanned with Lopt = 18 mm and I3D = 14.5 mm (20 %
overlap), ISOvScan against the zigzag baseline (constant orientation, step I3D·cos θ̄), and
scanpost's adaptive strategy: coverage, overlap, the spread of the overlap width, path
length, and how much of the steep flanks (faces more than 45° from the mean normal) is
digitized. §4.4: e_LSCM of the low- and high-curvature surfaces (paper: 1.04 % and 3.14 %;
our parts' wave amplitudes were tuned to those values, so they agree by construction).

Prints a Markdown table and writes OUT_DIR/ski_mask_coverage.png (default examples/figures).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PARTS = HERE / "parts"


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")

    from postproc.export import coverage_figure
    from postproc.model import Scanner
    from postproc.pipeline import PlanSettings, plan_file, plan_report, simulate_plan
    from postproc.scanner.simulate import MISSED

    argv = sys.argv[1:] if argv is None else argv
    out_dir = Path(argv[0]) if argv else HERE / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    scanner = dataclasses.replace(Scanner(), laser_width=0.018)
    rows, images = [], []
    length = {}
    for strategy in ("isovscan", "zigzag", "adaptive"):
        plan = plan_file(PARTS / "ski_mask.stl", PlanSettings(scanner=scanner, strategy=strategy,
                                                              pass_interval=0.0145))
        cov, m = simulate_plan(plan)
        r = plan_report(plan)
        s = plan.surface
        flank = np.degrees(np.arccos(np.clip(s.normals @ s.mean_normal, -1, 1))) > 45
        flank_cov = s.areas[flank & (cov.klass != MISSED)].sum() / s.areas[flank].sum()
        length[strategy] = r["path_length_mm"]
        rows.append((strategy, r["passes"], r["path_length_mm"], 100 * m.coverage,
                     100 * flank_cov, 100 * m.overlap_fraction, m.overlap_width_mean_mm,
                     m.overlap_width_std_mm, 100 * r["pass_spacing_cv"]))
        images.append(coverage_figure(s, plan.path, cov.klass, f"ski mask, {strategy}"))
    print("| strategy | passes | path mm | coverage | flanks covered | overlap area | "
          "overlap width mm (mean ± std) | pass spacing CV |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, n, lmm, c, fc, ov, w, ws, cv in rows:
        print(f"| {name} | {n} | {lmm:.0f} | {c:.1f} % | {fc:.1f} % | {ov:.1f} % | "
              f"{w:.1f} ± {ws:.1f} | {cv:.2f} % |")
    ratio = length["zigzag"] / length["isovscan"]
    print(f"\nzigzag / ISOvScan path length: {ratio:.3f} (paper: about 1.06)")
    for part, paper in (("low_curvature", 1.04), ("high_curvature", 3.14)):
        r = plan_report(plan_file(PARTS / f"{part}.stl"))
        print(f"{part}: e_LSCM {100 * r['e_lscm']:.2f} % (paper {paper:.2f} %)")
    # one figure: the three coverage maps one above the other
    target = out_dir / "ski_mask_coverage.png"
    stack(images, target)
    print(f"\nfigure: {target}", file=sys.stderr)
    return 0


def stack(images: list[bytes], target: Path) -> None:
    """Write the PNG figures ``images`` one above the other into ``target`` (no timestamp:
    the same figures give the same bytes)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(images), 1, figsize=(12, 5.2 * len(images)), dpi=80)
    for ax, png in zip(axes, images):
        ax.imshow(plt.imread(io.BytesIO(png)))
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(target, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
