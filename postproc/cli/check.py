"""``scanpost check PROGRAM --robot melfa|kuka|abb|fanuc|ur``: is a (hand-edited) program still feasible?"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import sys

import numpy as np

from ..config import SCAN_SPEED_RANGE, load_scanner
from ..emit.dialects import OUTPUT_PORTS, dialect
from ..errors import InputError
from ..export import report_json
from ..fileio import check_readable, check_targets, write_all
from ..geometry.mesh import load_mesh
from ..model import Scanner
from ..offline.check import CheckSettings, Finding, check_program, collision_findings
from ..offline.replay import replay_coverage
from ..pipeline.timed import scan_speed_of
from ..robot.arm import load_robot
from ..robot.cell import load_cell
from ..robot.collision import cell_scene
from ._common import _number, add_part_file, add_verbosity, input_files

#: --robot choice -> program suffix
PROGRAMS = {"melfa": ".prg", "kuka": ".src", "abb": ".mod", "fanuc": ".ls", "ur": ".script"}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="check a MELFA, KRL, RAPID, TP or URScript program: reach, flags, limits, "
                                     "cycle time",
                       description="Read a MELFA .prg, KRL .src/.dat, RAPID .mod, FANUC TP .ls or URScript .script "
                                   "program (as scanpost writes it, or edited by hand), solve every position with its "
                                   "configuration flags, check reach, joint limits, the wrist singularity and "
                                   "continuity along the linear moves, and estimate the cycle time at the "
                                   "programmed speeds. Exit 0: every check holds; 1: one failed (each is named on "
                                   "stderr); 2: the file cannot be read.")
    p.add_argument("program", metavar="PROGRAM", help="MELFA .prg, KRL .src, RAPID .mod or TP .ls (the .dat and the "
                                                      "called programs are read from beside it)")
    p.add_argument("--robot", choices=list(PROGRAMS), required=True, help="controller language")
    p.add_argument("--robot-model", metavar="MODEL",
                   help="robot model (default: rv-7frl for melfa, kr6-r900-sixx for kuka, irb120 for abb, "
                        "lrmate200id for fanuc); 'scanpost robots' lists them")
    p.add_argument("--report", metavar="FILE.json", help="the findings and figures as JSON")
    p.add_argument("--output-port", type=int, default=1, metavar="N",
                   help="the output that switches the scanner, as the main command's (default 1): "
                        "it must be switched on, off before each joint move and at the end; 0: "
                        "a program that does not scan (the output is not checked)")
    p.add_argument("--scan-speed", type=_number, metavar="MM/S",
                   help="the fastest a move with the scanner on may run: the main command's "
                        "--scan-speed (default: the scanner's frame rate × line pitch)")
    g = p.add_argument_group("collisions and coverage", "with --part and --cell (the part placed as the cell "
                                                         "says, e.g. the main command's --save-cell): the robot's "
                                                         "links and the scanner against the part, its table and "
                                                         "the arm; and the digitizing the program achieves as "
                                                         "written, simulated on the part")
    g.add_argument("--part", metavar="PART", help="the part: STL, OBJ or PLY mesh, or STEP or IGES")
    add_part_file(g)
    g.add_argument("--cell", metavar="FILE", help="work cell (TOML) with the part's place fixed")
    g.add_argument("--plan-report", metavar="FILE.json",
                   help="the main command's --report of this program: fail where the program, as written, "
                        "digitizes more than 2 points less than it says")
    g.add_argument("--min-coverage", type=_number, metavar="PCT",
                   help="fail where the program digitizes less than PCT %% of the area")
    g.add_argument("--scanner", metavar="FILE", help="scanner description (TOML): its scan speed, "
                                                      "standoff and housing; default: the Kreon "
                                                      "Zephyr II")
    add_verbosity(p)
    p.set_defaults(run=run)


def read_program(path: str, robot: str) -> dict[str, str]:
    """The program file and the files it needs beside it, ``{file name: text}``, main first."""
    suffix = PROGRAMS[robot]
    if os.path.splitext(path)[1].lower() != suffix:
        raise InputError(f"--robot {robot} reads {suffix} programs: give a {suffix} file", file=path, stage="read")
    folder = os.path.dirname(path)
    try:
        available = sorted(os.listdir(folder or "."))
    except OSError as exc:
        raise InputError(f"cannot read the folder ({exc.strerror or exc})", file=path, stage="read") from exc
    lower = {n.lower(): n for n in available}

    def load(name: str) -> str:
        full = os.path.join(folder, name)
        check_readable(full, what="program file")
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


def _settings(args: argparse.Namespace, scanner):
    """The check's settings from --output-port and --scan-speed (or the scanner's)."""
    lo, hi = OUTPUT_PORTS
    if not (lo <= args.output_port <= hi or args.output_port == 0):
        raise InputError(f"--output-port {args.output_port} is outside {lo}..{hi} (or 0: not checked)",
                         stage="settings")
    speed = scan_speed_of(scanner) if args.scan_speed is None else args.scan_speed * 1e-3
    if not SCAN_SPEED_RANGE[0] <= speed <= SCAN_SPEED_RANGE[1]:
        raise InputError(f"the scan speed {speed * 1e3:g} mm/s is outside {SCAN_SPEED_RANGE[0] * 1e3:g}.."
                         f"{SCAN_SPEED_RANGE[1] * 1e3:g} mm/s", stage="settings")
    return CheckSettings(port=args.output_port or None, scan_speed=speed, min_speed=SCAN_SPEED_RANGE[0])


def _scanner(args: argparse.Namespace):
    return load_scanner(args.scanner) if args.scanner else Scanner()


def _scene(args: argparse.Namespace, robot, scanner):
    """(tool → collision scene, the clearance wanted in mm, the part's mesh, the cell) from
    --part and --cell."""
    if not (args.part and args.cell):
        raise InputError("the collision check and the coverage need the part and where it is: give --part "
                         "PART and --cell CELL (with [part] place = \"fixed\"; the main command's "
                         "--save-cell writes one)", stage="settings")
    cell = load_cell(args.cell)
    if cell.part is None:
        raise InputError("the cell places the part automatically; the collision check needs "
                         "[part] place = \"fixed\" with its pose (the main command's --save-cell "
                         "writes it)", file=args.cell, stage="cell")
    mesh = load_mesh(args.part, args.units, None if args.tessellation is None else args.tessellation * 1e-3,
                     scale=args.scale)
    up = next((u for u in (cell.table_up, cell.up) if u is not None), np.array([0.0, 0.0, 1.0]))

    def scene(tool: np.ndarray):
        return cell_scene(robot, tool, mesh, up, cell.part_in_base(), scanner)
    return scene, cell.motion.collision * 1e3, mesh, cell


@dataclasses.dataclass(frozen=True)
class _Replayed:
    replay: object  # offline.replay.Replay, or None where nothing was solved
    planned: float | None
    findings: list


def _planned(args: argparse.Namespace) -> float | None:
    """The coverage of --plan-report (0..1), or None; --min-coverage's range checked too."""
    planned = None
    if args.plan_report:
        check_readable(args.plan_report, what="report")
        try:
            with open(args.plan_report, encoding="utf-8") as fh:
                planned = json.load(fh).get("coverage")
        except (OSError, ValueError, AttributeError) as exc:
            raise InputError(f"cannot read the main command's report ({exc})", file=args.plan_report,
                             stage="read") from None
        if not isinstance(planned, (int, float)) or not 0 <= planned <= 1:
            raise InputError("the report has no coverage (0 to 1): give the main command's --report",
                             file=args.plan_report, stage="read")
    if args.min_coverage is not None and not 0 <= args.min_coverage <= 100:
        raise InputError(f"--min-coverage {args.min_coverage:g} is outside 0..100", stage="settings")
    return planned


def _replay(args: argparse.Namespace, result, program, robot, scanner, settings, mesh, cell,
            planned: float | None) -> _Replayed:
    """The coverage the program achieves as written, and the findings where it falls short of
    the plan report's (more than 2 points) or of --min-coverage."""
    if settings.port is None:
        return _Replayed(None, planned, [])
    up = next((u for u in (cell.up, cell.table_up) if u is not None), np.array([0.0, 0.0, 1.0]))
    try:
        r = replay_coverage(result, program, robot, mesh, cell.part_in_base(), up, scanner, settings.port)
    except InputError:
        return _Replayed(None, planned, [])  # nothing scans: the scan checks have said so
    found = []
    main = program.files[0]
    if planned is not None and r.coverage < planned - 0.02:
        found.append(Finding("", f"{main}:1", f"as written it digitizes {100 * r.coverage:.2f} % of {r.coverage_of}, "
                                              f"{100 * (planned - r.coverage):.1f} points below the "
                                              f"{100 * planned:.2f} % of the plan ({args.plan_report})"))
    if args.min_coverage is not None and r.coverage < args.min_coverage / 100:
        found.append(Finding("", f"{main}:1", f"as written it digitizes {100 * r.coverage:.2f} % of {r.coverage_of}, "
                                              f"below --min-coverage {args.min_coverage:g} %"))
    return _Replayed(r, planned, found)


def _order(program, finding) -> int:
    """A finding's place in the program: the index of its move."""
    for k, m in enumerate(program.moves):
        if m.name == finding.position and m.where == finding.where:
            return k
    return len(program.moves)


def run(args: argparse.Namespace) -> int:
    if args.report and os.path.splitext(args.report)[1].lower() != ".json":
        raise InputError("give a .json file name", file=args.report, stage="settings")
    check_targets({"--report": args.report}, input_files(args))
    model = args.robot_model
    if args.cell:  # the cell's robot, where it names one
        named = load_cell(args.cell).robot_model
        if model and named and named != model:
            raise InputError(f"the cell is for the robot {named!r}, not --robot-model {model}",
                             file=args.cell, stage="settings")
        model = model or named
    robot = load_robot(model or args.robot)
    module = dialect(args.robot)
    wanted = module.__name__.rsplit(".", 1)[1]
    if robot.dialect != wanted:
        raise InputError(f"--robot {args.robot} reads {wanted.upper()} programs, but the model "
                         f"{robot.name!r} is {robot.kind}", stage="settings")
    scanner = _scanner(args)
    settings = _settings(args, scanner)
    if (args.plan_report or args.min_coverage is not None) and not (args.part or args.cell):
        raise InputError("--plan-report and --min-coverage compare the coverage, which needs --part PART and "
                         "--cell CELL", stage="settings")
    planned = _planned(args)
    scene, wanted_mm, mesh, cell = _scene(args, robot, scanner) if (args.part or args.cell) else (None,) * 4
    files = read_program(args.program, args.robot)
    check_targets({"--report": args.report},  # nor the .dat or a called program
                  [os.path.join(os.path.dirname(args.program), n) for n in files])
    program = module.parse(files)
    result = check_program(program, robot, module, settings)
    closest = None
    if scene is not None:
        found, closest = collision_findings(result, program, scene(program.tool), wanted_mm * 1e-3)
        replay = _replay(args, result, program, robot, scanner, settings, mesh, cell, planned)
        found += replay.findings
        result = dataclasses.replace(result, findings=sorted(
            result.findings + found, key=lambda f: _order(program, f)),
            cycle_time=None if found else result.cycle_time)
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
        "scanner_output": settings.port,
        "scan_speed_mm_s": round(settings.scan_speed * 1e3, 6),
        "notes": result.notes,
    }
    if scene is not None and replay.replay is not None:
        r = replay.replay
        report.update({"coverage": round(r.coverage, 6), "coverage_of": r.coverage_of,
                       "coverage_area_mm2": round(r.area_mm2, 3), "scan_passes": r.passes,
                       "scanned_mm": round(r.scanned_mm, 1), "plan_coverage": replay.planned})
    if closest is not None:
        report["min_clearance_mm"] = round(closest.distance * 1e3, 3)
        report["min_clearance_at"] = {"position": program.moves[closest.index].name,
                                      "where": program.moves[closest.index].where,
                                      "bodies": [closest.first, closest.second]}
        report["clearance_mm"] = wanted_mm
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
            flagged = "" if args.robot == "ur" else "flags, "  # a URScript pose carries none
            lines += [f"  ok      reach, {flagged}joint limits (closest {margin}), wrist "
                      f"(closest {report['wrist_min_deg']:.1f}°), continuity, "
                      + (f"the scanner output {settings.port} and " if settings.port else "")
                      + f"scanning at most {report['scan_speed_mm_s']:g} mm/s" +
                      (f", collisions (closest {report['min_clearance_mm']:.1f} mm: "
                       f"{' and '.join(report['min_clearance_at']['bodies'])} at "
                       f"{report['min_clearance_at']['position']}; held to {wanted_mm:g} mm)"
                       if closest is not None else ""),
                      f"  cycle   {result.cycle_time:.2f} s estimated at the programmed speeds"]
        if scene is not None and replay.replay is not None:
            r = replay.replay
            lines.append(f"  coverage {100 * r.coverage:.2f} % of {r.coverage_of} ({r.area_mm2:,.0f} mm²), "
                         f"digitized as written: {r.passes} passes, {r.scanned_mm:,.0f} mm with the scanner on"
                         + (f"; the plan says {100 * replay.planned:.2f} %" if replay.planned is not None else ""))
        print("\n".join(lines), file=sys.stderr)
    return 1 if result.findings else 0
