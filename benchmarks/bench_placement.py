"""The placement search (the ``ik`` stage: placement, then the IK of every point) as the path
grows: test_surface planned with the laser line 1, 1/4 and 1/16 as wide, about 1×, 4× and
16× the points. The reference is the same search scoring every placement on the full sample
(10 mm apart) instead of a thinned one (``SEARCH_POINTS``) and its best few on the full.

    python benchmarks/bench_placement.py [--robot rv-7frl] [--scales 1,4,16]

Prints per scale the points, the seconds of both and their ratio; the last line is
``ratio=<project seconds ÷ reference seconds at the largest scale> growth=<project seconds at
the largest scale ÷ at the smallest>``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    import postproc.robot.placement as placement
    from postproc.geometry.mesh import load_mesh
    from postproc.pipeline import PlanSettings, plan_mesh, plan_robot

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="rv-7frl")
    ap.add_argument("--scales", default="1,4,16")
    ap.add_argument("--part", default=str(REPO / "examples" / "parts" / "test_surface.stl"))
    args = ap.parse_args(argv)
    mesh = load_mesh(args.part)
    base = PlanSettings()
    search = placement.SEARCH_POINTS
    rows = []
    print(f"{'scale':>5} {'passes':>6} {'points':>7} {'project s':>9} {'reference s':>11} {'ratio':>6}")
    for k in (int(s) for s in args.scales.split(",")):
        scanner = dataclasses.replace(base.scanner, laser_width=base.scanner.laser_width / k)
        plan = plan_mesh(mesh, dataclasses.replace(base, scanner=scanner))
        times = []
        for points in (search, 10 ** 9):  # the project's, then every placement on the full sample
            placement.SEARCH_POINTS = points
            t0 = time.perf_counter()
            try:
                rp = plan_robot(plan, args.robot, timings={})
            finally:
                placement.SEARCH_POINTS = search
            times.append(time.perf_counter() - t0)
            assert rp.joints.q.shape[0] == len(plan.path.position)
        rows.append(times)
        print(f"{k:>5} {plan.path.n_passes:>6} {len(plan.path.position):>7} {times[0]:>9.2f} {times[1]:>11.2f} "
              f"{times[0] / times[1]:>6.2f}", flush=True)
    print(f"ratio={rows[-1][0] / rows[-1][1]:.3f} growth={rows[-1][0] / rows[0][0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
