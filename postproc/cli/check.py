"""``scanpost check PROGRAM --robot melfa|kuka``: is a (hand-edited) program still feasible?"""

from __future__ import annotations

import argparse
import math
import os
import sys

from ..errors import InputError
from ._common import add_verbosity

#: --robot choice -> program suffix
PROGRAMS = {"melfa": ".prg", "kuka": ".src"}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="check a MELFA or KRL program: reach, flags, limits, cycle time",
                       description="Read a MELFA .prg or KRL .src/.dat program (as scanpost writes it, "
                                   "or edited by hand), solve every position with its configuration "
                                   "flags, check reach, joint limits, the wrist singularity and "
                                   "continuity along the linear moves, and estimate the cycle time "
                                   "at the programmed speeds. Exit 0: every check holds; 1: one "
                                   "failed (each is named on stderr); 2: the file cannot be read.")
    p.add_argument("program", metavar="PROGRAM", help="MELFA .prg or KRL .src (the .dat and the "
                                                      "called programs are read from beside it)")
    p.add_argument("--robot", choices=list(PROGRAMS), required=True, help="controller language")
    p.add_argument("--robot-model", metavar="MODEL",
                   help="robot model (default: rv-7frl for melfa, kr6-r900-sixx for kuka); "
                        "'scanpost robots' lists them")
    p.add_argument("--report", metavar="FILE.json", help="the findings and figures as JSON")
    add_verbosity(p)
    p.set_defaults(run=run)


def read_program(path: str, robot: str) -> dict[str, str]:
    """The program file and the files it needs beside it, ``{file name: text}``, main first."""
    from ..emit.dialects import dialect

    suffix = PROGRAMS[robot]
    if os.path.splitext(path)[1].lower() != suffix:
        raise InputError(f"a {robot} program is a {suffix} file", file=path, stage="read")
    folder = os.path.dirname(path)
    try:
        available = sorted(os.listdir(folder or "."))
    except OSError as exc:
        raise InputError(f"cannot read the folder ({exc.strerror or exc})", file=path, stage="read") from exc
    lower = {n.lower(): n for n in available}

    def load(name: str) -> str:
        full = os.path.join(folder, name)
        try:
            with open(full, "rb") as fh:
                data = fh.read()
        except OSError as exc:
            raise InputError(f"cannot read the file ({exc.strerror or exc})", file=full, stage="read") from exc
        if b"\0" in data:
            raise InputError("this is not a program text (binary data)", file=full, stage="read")
        return data.decode("utf-8", errors="replace")

    def need(name: str, why: str) -> str:
        found = lower.get(name.lower())
        if found is None:
            raise InputError(f"{why}, but {name} is not beside it", file=path, stage="read")
        return found

    module = dialect(robot)
    main = os.path.basename(path)
    files = {main: load(main)}
    todo = [main]
    while todo:
        text = files[todo.pop()]
        if robot == "kuka":
            stem = os.path.splitext(main)[0]
            dat = lower.get((stem + ".dat").lower())
            if dat and dat not in files:
                files[dat] = load(dat)
            for callee in module.references(text):
                src = need(callee + ".src", f"the program calls {callee}")
                if src not in files:
                    files[src] = load(src)
                    todo.append(src)
                    dat = lower.get((callee + ".dat").lower())
                    if dat:
                        files[dat] = load(dat)
        else:
            for name in module.references(text):
                found = need(name, f"the program calls {name[:-4]}")
                if found not in files:
                    files[found] = load(found)
                    todo.append(found)
    return files


def run(args: argparse.Namespace) -> int:
    import logging

    from ..emit.dialects import dialect
    from ..export import report_json
    from ..fileio import write_all
    from ..offline.check import check_program
    from ..robot.arm import load_robot

    if args.report and os.path.splitext(args.report)[1].lower() != ".json":
        raise InputError("give a .json file name", file=args.report, stage="settings")
    robot = load_robot(args.robot_model or args.robot)
    module = dialect(args.robot)
    wanted = module.__name__.rsplit(".", 1)[1]
    if robot.dialect != wanted:
        raise InputError(f"--robot {args.robot} reads {wanted.upper()} programs, but the model "
                         f"{robot.name!r} is a {robot.dialect or 'unknown'} robot", stage="settings")
    files = read_program(args.program, args.robot)
    program = module.parse(files)
    result = check_program(program, robot, module)
    log = logging.getLogger("scanpost")
    for note in result.notes:
        log.info("%s", note)
    report = {
        "program": os.path.basename(args.program),
        "files": list(files),
        "robot_model": robot.name,
        "moves": len(program.moves),
        "positions": result.positions,
        "ok": not result.findings,
        "findings": [{"position": f.position, "where": f.where, "problem": f.problem}
                     for f in result.findings],
        "cycle_time_s": None if result.cycle_time is None else round(result.cycle_time, 3),
        "linear_length_mm": round(result.linear_length * 1e3, 1),
        "joint_limit_margin_deg": [round(math.degrees(v), 3) if math.isfinite(v) else None
                                   for v in result.limit_margin],
        "wrist_min_deg": round(math.degrees(result.wrist), 3),
        "notes": result.notes,
    }
    if args.report:
        write_all({args.report: report_json(report)})
    shown = result.findings[:20]
    if args.quiet == 0 or result.findings:
        lines = [f"scanpost check: {report['program']} on {robot.name}: {len(program.moves)} moves, "
                 f"{result.positions} positions in {len(files)} file(s)"]
        lines += [f"  FAILED  {f}" for f in shown]
        if len(result.findings) > len(shown):
            lines.append(f"  ... and {len(result.findings) - len(shown)} more (see --report)")
        if not result.findings:
            margins = [v for v in report["joint_limit_margin_deg"] if v is not None]
            margin = f"{min(margins):.1f}°" if margins else "no Cartesian position"
            lines += [f"  ok      reach, flags, joint limits (closest {margin}), wrist "
                      f"(closest {report['wrist_min_deg']:.1f}°), continuity",
                      f"  cycle   {result.cycle_time:.2f} s estimated at the programmed speeds"]
        print("\n".join(lines), file=sys.stderr)
    return 1 if result.findings else 0
