"""The scan report page against plotly's own offline HTML of the same figures.

    pip install ".[bench]" && python benchmarks/bench_page.py [PART]

Plans, solves, times and simulates PART (default ``examples/parts/test_surface.stl``) on the
MELFA robot as the main command does, then writes its page (:func:`postproc.pipeline.page.scan_page`):
first in the process (packing plotly.js included), then again. The reference writes the same
three figures with ``plotly.io.to_html`` (``include_plotlyjs=True`` for the first), which
validates each trace and embeds the library uncompressed. Prints both sizes and times; the
last line is ``ratio=<scan_page s (first) / plotly to_html s>``.
"""

from __future__ import annotations

import base64
import gzip
import json
import re
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    import plotly.graph_objects as go
    import plotly.io as pio

    import postproc
    from postproc.pipeline import clearance_figures, plan_report, robot_figures, simulate_plan, timing_figures
    from postproc.pipeline.page import scan_page
    from postproc.report import robot_sections, with_coverage

    argv = sys.argv[1:] if argv is None else argv
    part = Path(argv[0]) if argv else REPO / "examples" / "parts" / "test_surface.stl"
    plan = postproc.plan_file(part)
    tp = postproc.plan_timed(plan, "rv-7frl")
    plan = tp.robot_plan.plan
    cov, figures = simulate_plan(plan, tp.toolpath.path, tp.toolpath.scanning)
    report = with_coverage({**plan_report(plan), **robot_sections(robot_figures(tp.robot_plan), timing_figures(tp),
                                                                  clearance_figures(tp))}, figures)

    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        page = scan_page(plan, cov, report, tp.toolpath.path, tp.toolpath.scanning, tp)
        times.append(time.perf_counter() - t0)
    figures = json.loads(gzip.decompress(base64.b64decode(re.search(r'id="figures-gz">([^<]*)<', page).group(1))))
    t0 = time.perf_counter()
    parts = [pio.to_html(go.Figure(fig), include_plotlyjs=i == 0, full_html=False)
             for i, fig in enumerate(figures.values())]
    reference = "<html><body>" + "".join(parts) + "</body></html>"
    t_ref = time.perf_counter() - t0
    mb = len(page.encode()) / 1e6
    print(f"{part.name}: {len(plan.mesh.faces)} faces, {len(tp.trajectory.t)} trajectory samples")
    print(f"scan_page: {mb:.2f} MB in {times[0]:.2f} s (first in the process), {times[1]:.2f} s (again)")
    print(f"plotly to_html of the same figures: {len(reference.encode()) / 1e6:.2f} MB in {t_ref:.2f} s")
    print(f"ratio={times[0] / t_ref:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
