"""``scanpost robots``: the shipped robot models with reach and limits."""

from __future__ import annotations

import argparse
import json

from ..fileio import write_stdout
from ..robot.arm import ALIASES, list_robots, load_robot


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robots", help="list the robot models with reach and limits",
                       description="List the shipped robot models: reach, IK kind, joint ranges "
                                   "(deg) and velocity limits (deg/s).")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(run=run, quiet=0, verbose=0)


def run(args: argparse.Namespace) -> int:
    rows = [load_robot(name).describe() for name in list_robots()]
    if args.json:
        write_stdout(json.dumps(rows, indent=1) + "\n")
        return 0
    default = {}
    for alias, model in ALIASES.items():
        default.setdefault(model, []).append(alias)
    out = []
    for r in rows:
        aliases = f"  (default for --robot {', '.join(default[r['model']])})" if r["model"] in default else ""
        out.append(f"{r['model']:<15} {r['title']}, reach {r['reach_mm']:.1f} mm, {r['ik']} IK, "
                   f"{r['dialect']}{aliases}")
        ranges = "  ".join(f"J{i + 1} {lo:g}..{hi:g}" for i, (lo, hi) in
                           enumerate(zip(r["lower_deg"], r["upper_deg"])))
        out.append(f"{'':15} range deg: {ranges}")
        out.append(f"{'':15} speed deg/s: {'  '.join(f'J{i + 1} {v:g}' for i, v in enumerate(r['velocity_deg_s']))}")
    write_stdout("\n".join(out) + "\n")
    return 0
