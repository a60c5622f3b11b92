"""``scanpost plan``: part mesh in, scan path out (CSV or JSON)."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from ..errors import InputError
from ..export import path_csv, path_json, report_json, uv_obj
from ..fileio import check_targets, write_all
from ..pipeline import plan_file, plan_report
from ..report.text import cad_lines, copy_lines, patch_lines
from ._common import add_planning, add_verbosity, input_files, settings_from_args

log = logging.getLogger("scanpost")

FORMATS = (".csv", ".json")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan the scan path of a part (ISOvScan or zigzag)",
                       description="Plan the scan path of a part. The path goes to -o FILE "
                                   "(.csv or .json) or, without -o, as CSV to stdout.")
    add_planning(p)
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="FILE", help="scan path, .csv or .json (default: CSV on stdout)")
    g.add_argument("--uv-mesh", metavar="FILE.obj",
                   help="the selected surface as OBJ with the flattening as texture coordinates")
    g.add_argument("--report", metavar="FILE.json", help="figures of the plan as JSON")
    add_verbosity(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    fmt = ".csv"
    if args.output:
        fmt = os.path.splitext(args.output)[1].lower()
        if fmt not in FORMATS:
            raise InputError(f"unknown path format {fmt or '(none)'!r}; use .csv or .json",
                             file=args.output, stage="settings")
    if args.uv_mesh and not args.uv_mesh.lower().endswith(".obj"):
        raise InputError("--uv-mesh writes OBJ: give a .obj file name", file=args.uv_mesh,
                         stage="settings")
    check_targets({"-o": args.output, "--uv-mesh": args.uv_mesh, "--report": args.report},
                  input_files(args))
    settings = settings_from_args(args, flatten_always=bool(args.uv_mesh))
    if settings.interval > settings.scanner.laser_width:
        log.warning("the pass interval %.4g mm exceeds the laser width %.4g mm: the passes "
                    "leave gaps", settings.interval * 1e3, settings.scanner.laser_width * 1e3)
    plan = plan_file(args.part, settings)
    report = plan_report(plan)

    text = path_csv(plan.path) if fmt == ".csv" else path_json(plan.path, {"part": report["part"]})
    files: dict[str, str] = {}
    if args.output:
        files[args.output] = text
    if args.uv_mesh:
        files[args.uv_mesh] = uv_obj(plan.surface, plan.flattening, report["part"])
    if args.report:
        files[args.report] = report_json(report)
    lines = summary(report, plan.timings)  # before writing: a failure leaves nothing behind
    write_all(files, stdout=None if args.output else text)
    if args.quiet == 0:
        print(lines, file=sys.stderr)
    return 0


def summary(r: dict, timings: dict[str, float]) -> str:
    """A few lines for a human, on stderr."""
    t = {k: f"{v:6.2f} s" for k, v in timings.items()}
    lines = [f"scanpost plan: {r['part']} ({r['strategy']}, {r['scanner']})", *cad_lines(r), *copy_lines(r),
             f"  surface   {r['surface_faces']} faces, {r['surface_area_mm2']:.0f} mm², "
             f"{r['boundary_loops']} boundary loop(s), scanned from its side with mean normal "
             f"({', '.join('?' if x is None else f'{x:.3f}' for x in r['mean_normal'])})"]
    if r["e_lscm"] is not None:
        lines.append(f"  flatten   k = {r['k']:.5f}, e_LSCM = {100 * r['e_lscm']:.2f} %, "
                     f"{r['flipped_faces']} flipped faces   {t.get('flatten', '')}")
    i2d = f" (I2D = {r['pass_interval_2d_mm']:.3f} mm)" if r["pass_interval_2d_mm"] else ""
    lines += [f"  passes    {r['passes']} passes, {r['segments']} segments, {r['points']} points, "
              f"{r['path_length_mm']:.1f} mm scanned   {t.get('passes', '')}",
              f"  interval  I3D = {r['pass_interval_mm']:.3f} mm{i2d}, laser width "
              f"{r['laser_width_mm']:g} mm, standoff {r['standoff_mm']:g} mm"]
    if r["pass_spacing_mean_mm"] is not None:
        lines.append(f"  spacing   3D distance between adjacent passes: mean "
                     f"{r['pass_spacing_mean_mm']:.3f} mm, CV {100 * r['pass_spacing_cv']:.2f} %")
    return "\n".join(lines + patch_lines(r))
