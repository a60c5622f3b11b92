"""``scanpost simulate``: plan the path and simulate its digitizing: coverage, overlap."""

from __future__ import annotations

import argparse
import math
import os
import sys

from ..errors import InputError
from ..export import coverage_ply, report_json
from ..fileio import check_targets, write_all
from ..pipeline import compare_orientations, plan_figure, plan_file, plan_report, simulate_plan, stage
from ..pipeline.page import scan_page
from ..report import with_coverage
from ..report.text import (
    cad_lines,
    copy_lines,
    denominator_line,
    orientation_lines,
    overlap_line,
    patch_lines,
    uncovered_line,
)
from ._common import _number, add_planning, add_verbosity, check_ranges, input_files, settings_from_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate the digitizing of the scan path: coverage and overlap",
                       description="Plan the scan path and sweep the laser line along it: which "
                                   "faces are digitized once, twice or more, or missed.")
    add_planning(p)
    p.add_argument("--max-view-angle", type=_number, default=60.0, metavar="DEG",
                   help="largest angle between the laser ray and the face normal, 0.1 to 90 (default 60)")
    g = p.add_argument_group("output")
    g.add_argument("--report", metavar="FILE.json", help="the metrics as JSON")
    g.add_argument("--coverage-mesh", metavar="FILE.ply", help="the part with a colour per face")
    g.add_argument("--figure", metavar="FILE.png", help="passes and coverage map")
    g.add_argument("--html", metavar="FILE.html",
                   help="the scan report page: the part coloured by coverage, the passes, the figures")
    add_verbosity(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    for name, suffix in ((args.report, ".json"), (args.coverage_mesh, ".ply"), (args.figure, ".png"),
                         (args.html, ".html")):
        if name and os.path.splitext(name)[1].lower() not in (suffix, ".htm" if suffix == ".html" else suffix):
            raise InputError(f"give a {suffix} file name", file=name, stage="settings")
    check_ranges(args, {"max_view_angle": (0.1, 90.0, "°")})
    check_targets({"--report": args.report, "--coverage-mesh": args.coverage_mesh, "--figure": args.figure,
                   "--html": args.html},
                  input_files(args))
    settings = settings_from_args(args)
    plan = plan_file(args.part, settings)
    with stage("simulate", plan.timings, args.part):
        cov, figures = simulate_plan(plan, max_view_angle=math.radians(args.max_view_angle))
    with stage("compare", plan.timings, args.part):  # the other orientation, planned and simulated
        orientations = compare_orientations(plan, max_view_angle=math.radians(args.max_view_angle))
    report = {**with_coverage(plan_report(plan), figures),
              "orientations": {k: f.to_dict() for k, f in orientations.items()}}
    files: dict[str, str | bytes] = {}
    if args.report:
        files[args.report] = report_json(report)
    if args.coverage_mesh:
        files[args.coverage_mesh] = coverage_ply(plan.mesh, plan.surface, cov.klass, cov.face_noise)
    if args.figure:
        files[args.figure] = plan_figure(plan, cov, f"{report['part']}: {report['strategy']}")
    if args.html:
        with stage("page", plan.timings, args.html):
            files[args.html] = scan_page(plan, cov, report)
    write_all(files)
    if args.quiet == 0:
        w = report["overlap_width_mean_mm"]
        print("\n".join([
            f"scanpost simulate: {report['part']} ({report['strategy']}, {report['scanner']})", *cad_lines(report), *copy_lines(report),
            f"  passes    {report['passes']}, {report['path_length_mm']:.0f} mm, spacing "
            f"{report['pass_spacing_mean_mm']} mm (CV {100 * (report['pass_spacing_cv'] or 0):.2f} %)",
            f"  coverage  {100 * report['coverage']:.2f} % of {report['coverage_of']} digitized, {100 * report['overlap_fraction']:.2f} % "
            f"twice or more, {100 * report['missed_fraction']:.2f} % missed; "
            f"{100 * report['quality_coverage']:.2f} % with the noise at most "
            f"{plan.settings.scanner.noise_threshold * 1e3:g} mm",
            *denominator_line(report),
            *orientation_lines(report),
            f"  overlap   width {w if w is None else round(w, 2)} mm mean, "
            f"{report['overlap_width_std_mm'] if w is None else round(report['overlap_width_std_mm'], 2)} mm std",
            *overlap_line(report),
            *uncovered_line(report), *patch_lines(report),
            f"  simulated {report['laser_frames']} laser frames, {report['coverage_samples']} area samples, "
            f"{report['rays']} rays in {plan.timings['simulate']:.2f} s"]), file=sys.stderr)
    return 0
