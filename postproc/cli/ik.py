"""``scanpost ik``: plan the path, place the part, solve the IK over the path: joints out."""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from ..errors import CheckError, InputError
from ..export import report_json
from ..fileio import check_targets, write_all
from ..pipeline import plan_file, plan_report, robot_figures, solve_oriented
from ..pipeline.report import cad_figures
from ..pipeline.timed import from_above
from ..report.text import cad_lines
from ..robot.cell import load_cell
from ._common import add_planning, add_robot, add_verbosity, input_files, settings_from_args

COLUMNS = ("pass", "segment", "q1", "q2", "q3", "q4", "q5", "q6", "branch", "laser_flipped")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ik", help="joint values of the scan path on a robot",
                       description="Plan the scan path, place the part in the cell and solve the "
                                   "inverse kinematics with one arm configuration per pass. "
                                   "Joints (degrees) go to -o FILE.csv or to stdout.")
    add_planning(p)
    add_robot(p)
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="FILE.csv", help="joint values (default: stdout)")
    g.add_argument("--report", metavar="FILE.json", help="figures of the plan and the joint path")
    add_verbosity(p)
    p.set_defaults(run=run)


def joints_csv(joints) -> str:
    """CSV: pass and segment from 1, q1..q6 in degrees, the arm configuration, laser flip."""
    q = np.round(np.degrees(joints.q), 6) + 0.0
    lines = [",".join(COLUMNS)]
    for i in range(len(q)):
        lines.append(f"{joints.pass_index[i] + 1},{joints.segment_index[i] + 1},"
                     + ",".join(f"{v:.6f}" for v in q[i])
                     + f",{joints.config[i]},{int(joints.flipped[i])}")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    if args.output and os.path.splitext(args.output)[1].lower() != ".csv":
        raise InputError("the joints are written as CSV: give a .csv file name", file=args.output,
                         stage="settings")
    check_targets({"-o": args.output, "--report": args.report}, input_files(args))
    cell = load_cell(args.cell) if args.cell else None
    settings = settings_from_args(args, up=None if cell is None or cell.up is None else tuple(cell.up),
                                  **({} if cell is None else {"clearance": cell.motion.collision}))

    plan = plan_file(args.part, settings)
    model = args.robot_model or (cell.robot_model if cell and cell.robot_model else None) or args.robot
    try:
        plan, _, rp = solve_oriented(plan, model, cell)
    except CheckError as exc:  # every side out of this robot's reach: from above
        plan, _, rp = solve_oriented(from_above(plan, exc), model, cell)
    text = joints_csv(rp.joints)
    rep = robot_figures(rp).to_dict()
    files = {}
    if args.output:
        files[args.output] = text
    if args.report:
        files[args.report] = report_json({**plan_report(plan), **rep})
    write_all(files, stdout=None if args.output else text)
    if args.quiet == 0:
        print(summary(rp, rep), file=sys.stderr)
    return 0


def summary(rp, rep: dict) -> str:
    j = rp.joints
    margins = ", ".join(f"J{i + 1} {m:.1f}°" for i, m in enumerate(rep["joint_limit_margin_deg"]))
    flips = rep["laser_flipped_passes"]
    return "\n".join([
        f"scanpost ik: {os.path.basename(rp.plan.surface.source)} on {rp.robot.title} ({rp.robot.name})",
        *cad_lines({"cad": None if (cad := cad_figures(rp.plan)) is None else cad.to_dict()}),
        f"  part      {rp.placement}",
        f"  path      {j.pass_index.max() + 1} passes, {len(j.q)} points, configuration(s) "
        f"{rep['configurations']}, laser turned 180° on passes {flips if flips else 'none'}",
        f"  margins   to the joint limits: {margins}",
        f"            to the wrist singularity {rep['wrist_singularity_margin_deg']:.1f}°, largest joint "
        f"step inside a pass {rep['max_joint_step_in_pass_deg']:.2f}°",
    ])
