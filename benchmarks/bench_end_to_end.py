"""The main job against ``scanpost plan``, as a user runs them: each a fresh process, on the
same part, one after the other.

    python benchmarks/bench_end_to_end.py [--robot melfa] [--part examples/parts/test_surface.stl]
        [--options "--units in"] [--repeat 3]

Runs both ``--repeat`` times, one after the other, and keeps the fastest of each (on a shared
machine one run can take half as long again). Prints the wall seconds of both (imports and
writing included), then each stage of the fastest main job with its share of its wall time;
the last line is ``ratio=<main command s ÷ plan s> main_s=<s> plan_s=<s>``.
"""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _timed(args: list[str]) -> tuple[float, str]:
    """(wall seconds, stderr) of ``python -m postproc.cli ARGS``; exits on a failure."""
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "postproc.cli", *args], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        raise SystemExit(run.returncode)
    return wall, run.stderr


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="melfa")
    ap.add_argument("--part", default=str(REPO / "examples" / "parts" / "test_surface.stl"))
    ap.add_argument("--options", default="", help="more options for both commands, e.g. '--units in'")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, the fastest kept (1..20)")
    args = ap.parse_args(argv)
    if not 1 <= args.repeat <= 20:
        ap.error("--repeat must be 1..20")
    more = shlex.split(args.options)
    from postproc.emit.dialects import dialect

    suffix = dialect(args.robot).SUFFIX
    plans, mains = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            plans.append(_timed(["plan", args.part, "-o", str(Path(tmp) / "plan.json"), *more]))
            mains.append(_timed([args.part, "--robot", args.robot, "-o", str(Path(tmp) / f"PROG{suffix}"), *more]))
    plan_s, _ = min(plans)
    main_s, err = min(mains)
    print(f"{'plan command':<16} {plan_s:7.2f} s")
    print(f"{'main command':<16} {main_s:7.2f} s")
    stages = re.search(r"stages\s+(.*)", err).group(1)
    for item in stages.split(", "):
        name, seconds, _ = item.rsplit(" ", 2)
        print(f"  {name:<14} {float(seconds):7.2f} s {100 * float(seconds) / main_s:5.1f} %")
    print(f"ratio={main_s / plan_s:.3f} main_s={main_s:.2f} plan_s={plan_s:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
