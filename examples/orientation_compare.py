"""The paper's orientation against the whole-line orientation, on the example parts.

    python examples/orientation_compare.py [OUT_DIR]

Each example part is planned twice (``--orientation normal``, the paper's beam along the
surface normal at the driven point, and ``--orientation visibility``, the default) and each
plan's path simulated with the scanner model (fan, camera, noise): coverage, quality coverage
(predicted noise at most 0.015 mm), passes, the pass interval and the overlap obtained (asked
for: 15 % of the strips' effective width), planning and simulation time. Prints a Markdown
table and writes OUT_DIR/corrugated_orientation.png (default examples/figures): the
corrugated sheet's coverage maps, paper's orientation above, whole-line below.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
PARTS = HERE / "parts"
NAMES = ("test_surface", "low_curvature", "high_curvature", "ski_mask", "closed_part", "corrugated_sheet", "half_tube")


def main(argv: list[str] | None = None) -> int:
    from reproduce_paper import stack

    from postproc.pipeline import PlanSettings, plan_figure, plan_file, simulate_plan

    argv = sys.argv[1:] if argv is None else argv
    out_dir = Path(argv[0]) if argv else HERE / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    print("| part | orientation | passes | interval mm | coverage | quality coverage | overlap obtained | "
          "plan s | simulate s |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    images = []
    for name in NAMES:
        for orientation in ("normal", "visibility"):
            settings = dataclasses.replace(PlanSettings(), orientation=orientation)
            t0 = time.perf_counter()
            plan = plan_file(PARTS / f"{name}.stl", settings)
            t1 = time.perf_counter()
            cov, m = simulate_plan(plan)
            t2 = time.perf_counter()
            got = "–" if m.overlap_obtained is None else f"{100 * m.overlap_obtained:.1f} %"
            print(f"| {name} | {orientation} | {plan.path.n_passes} | {1e3 * plan.path.pass_interval:.2f} | "
                  f"{100 * m.coverage:.2f} % | {100 * m.quality_coverage:.2f} % | {got} | {t1 - t0:.1f} | "
                  f"{t2 - t1:.1f} |")
            if name == "corrugated_sheet":
                label = "paper's orientation" if orientation == "normal" else "whole-line orientation"
                images.append(plan_figure(plan, cov, f"corrugated sheet, {label}"))
    target = out_dir / "corrugated_orientation.png"
    stack(images, target)
    print(f"\nfigure: {target}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
