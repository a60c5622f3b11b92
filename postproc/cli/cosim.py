"""``scanpost cosim``: run a trajectory FMU (``--fmu`` of the main job) against a plant FMU."""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import CheckError, InputError
from ..export import report_json
from ..fileio import check_targets, write_all
from ..offline.cosim import cosim_report, cosimulate
from ._common import _number, add_verbosity, check_ranges


def _pairs(text: str) -> dict[str, str]:
    pairs = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        src, sep, dst = item.partition("=")
        if not sep or not src.strip() or not dst.strip():
            raise argparse.ArgumentTypeError(f"expected OUTPUT=INPUT pairs like q1=u1,q2=u2, got {item!r}")
        if src.strip() in pairs:
            raise argparse.ArgumentTypeError(f"{src.strip()} is connected twice; one plant input per "
                                             "trajectory output")
        pairs[src.strip()] = dst.strip()
    if not pairs:
        raise argparse.ArgumentTypeError("expected OUTPUT=INPUT pairs like q1=u1,q2=u2")
    return pairs


def _names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cosim", help="co-simulate a trajectory FMU with a plant FMU: tracking and TCP deviation",
                       description="Step the trajectory FMU (written by 'scanpost PART --robot R --fmu "
                                   "FILE.fmu') and a plant FMU (FMI 2.0 Co-Simulation) with a fixed step, "
                                   "feeding the trajectory's outputs to the plant's inputs, and compare "
                                   "the plant's measured joints with the commanded ones.")
    p.add_argument("trajectory", metavar="TRAJ.fmu", help="the trajectory FMU")
    p.add_argument("--plant", metavar="PLANT.fmu", required=True, help="the plant FMU")
    p.add_argument("--connect", type=_pairs, metavar="OUT=IN,...",
                   help="trajectory output → plant input pairs, e.g. q1=u1,q2=u2 (default: equal names)")
    p.add_argument("--measured", type=_names, metavar="Y1,...,Y6",
                   help="the six plant outputs that are the measured joints, rad (default: q1..q6 or y1..y6)")
    p.add_argument("--step", type=_number, metavar="S",
                   help="communication step, s (default: the trajectory's sample period)")
    p.add_argument("--max-tcp-deviation", type=_number, metavar="MM",
                   help="exit 1 if the TCP deviates more than this from the commanded TCP at the same "
                        "instant while scanning (the lag included)")
    p.add_argument("--max-contour-deviation", type=_number, metavar="MM",
                   help="exit 1 if the TCP strays more than this from the commanded scanning path "
                        "(whatever the lag) while scanning")
    g = p.add_argument_group("output")
    g.add_argument("--report", metavar="FILE.json", help="tracking errors and TCP deviations as JSON")
    add_verbosity(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.report and os.path.splitext(args.report)[1].lower() != ".json":
        raise InputError("give a .json file name", file=args.report, stage="settings")
    check_targets({"--report": args.report}, [args.trajectory, args.plant])
    check_ranges(args, {"step": (1e-5, 1.0, "s"), "max_tcp_deviation": (1e-3, 1000.0, "mm"),
                        "max_contour_deviation": (1e-3, 1000.0, "mm")})
    limits = {"tcp_deviation_scanning_max_mm": ("--max-tcp-deviation", args.max_tcp_deviation,
                                                "deviates up to {:.3f} mm from the commanded TCP"),
              "tcp_contour_deviation_scanning_max_mm": ("--max-contour-deviation",
                                                        args.max_contour_deviation,
                                                        "strays up to {:.3f} mm from the commanded path")}
    result = cosimulate(args.trajectory, args.plant, connect=args.connect, measured=args.measured,
                        step=args.step)
    report = {"trajectory": os.path.basename(args.trajectory), "plant": os.path.basename(args.plant),
              **cosim_report(result)}
    failed = []
    for key, (option, limit, text) in limits.items():
        if limit is None:
            continue
        worst = report[key]
        if worst is None:
            raise InputError(f"the trajectory never scans: there is nothing to check {option} "
                             "against", file=args.trajectory, stage="cosim")
        report[option.strip("-").replace("-", "_") + "_mm"] = limit
        if worst > limit:
            failed.append(f"the TCP {text.format(worst)} while scanning, more than {option} {limit:g} mm")
    if any(limit is not None for _, limit, _ in limits.values()):
        report["passed"] = not failed
    if args.report:
        write_all({args.report: report_json(report)})
    if args.quiet == 0:
        print(summary(report), file=sys.stderr)
    if failed:
        raise CheckError("; ".join(failed), stage="cosim")
    return 0


def summary(r: dict) -> str:
    def mm(x):
        return "–" if x is None else f"{x:.3f} mm"

    joints = ", ".join(f"{j['max_error_deg']:.3f}" for j in r["joints"])
    return "\n".join([
        f"scanpost cosim: {r['trajectory']} on {r['plant']} ({r['robot_model']}), {r['steps']} steps "
        f"of {1e3 * r['step_s']:g} ms, {r['duration_s']:.2f} s",
        f"  joints    max tracking error {joints}°",
        f"  scanning  TCP deviation max {mm(r['tcp_deviation_scanning_max_mm'])}, RMS "
        f"{mm(r['tcp_deviation_scanning_rms_mm'])} ({r['scanning_samples']} samples)",
        f"  contour   measured TCP from the commanded scanning path: max "
        f"{mm(r['tcp_contour_deviation_scanning_max_mm'])}, RMS {mm(r['tcp_contour_deviation_scanning_rms_mm'])}",
        f"  whole run TCP deviation max {mm(r['tcp_deviation_max_mm'])}, RMS {mm(r['tcp_deviation_rms_mm'])}",
    ])
