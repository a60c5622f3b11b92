"""The main job, ``scanpost PART --robot melfa|kuka|abb|fanuc|ur|robodk``: part in, robot program out.

plan → conditioning → IK → timing → program. The program goes to stdout, or with ``-o`` to
files written all at once (temporary files, then renames). ``--trajectory`` and ``--report``
write the timed joint trajectory and the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import logging
import math
import os
import sys

import numpy as np

from ..config import SCAN_SPEED_RANGE
from ..emit.dialects import OUTPUT_PORTS, dialect
from ..emit.dialects.urscript_names import OUTPUTS
from ..emit.program import ProgramSettings, build_program
from ..errors import InputError
from ..export import report_json
from ..fileio import check_targets, write_all
from ..geometry.segment import unit_up
from ..motion.conditioning import Conditioning
from ..offline.fmu import TrajectorySamples, build_trajectory_fmu, find_compiler
from ..pipeline import (
    clearance_figures,
    compare_orientations,
    executed_path,
    plan_file,
    plan_report,
    plan_timed,
    progress,
    robot_figures,
    scan_speed_of,
    simulate_plan,
    stage,
    timing_figures,
)
from ..pipeline.page import scan_page
from ..pipeline.plan import plan_mesh
from ..pipeline.setups import (
    choose_second_up,
    describe_up,
    digitized_samples,
    merged_report,
    second_settings,
    setup_name,
    whole_surface,
)
from ..pipeline.stages import mean_beam
from ..report import robot_sections, with_coverage
from ..report.text import (
    cad_lines,
    copy_lines,
    denominator_line,
    orientation_lines,
    overlap_line,
    patch_lines,
    uncovered_line,
)
from ..result import Job
from ..robot.arm import load_robot
from ..robot.cell import Cell, cell_toml, load_cell, translation
from ._common import (
    _number,
    _vector,
    add_planning,
    add_robot,
    add_verbosity,
    check_ranges,
    input_files,
    settings_from_args,
)

# tqdm is imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

TRAJECTORY_COLUMNS = (["t", "q1", "q2", "q3", "q4", "q5", "q6", "scan"]
                      + [f"qd{i}" for i in range(1, 7)] + [f"qdd{i}" for i in range(1, 7)]
                      + [f"jerk{i}" for i in range(1, 7)] + ["tcp_speed"])


#: option -> (least, largest, unit): every number the main job takes, checked before any work
MAIN_RANGES = {
    "scan_speed": (SCAN_SPEED_RANGE[0] * 1e3, SCAN_SPEED_RANGE[1] * 1e3, "mm/s"),
    "override": (1.0, 100.0, "%"),
    "rate": (1.0, 2000.0, "Hz"),
    "position_tolerance": (0.001, 10.0, "mm"),
    "angle_tolerance": (0.01, 10.0, "°"),
    "output_port": (*OUTPUT_PORTS, ""),
    "trigger_delay": (-1000.0, 1000.0, "ms"),
    "max_positions": (10, 100000, ""),
    "program_tolerance": (0.001, 10.0, "mm"),
    "setups": (1, 2, ""),
}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="scanpost", usage="scanpost PART --robot {melfa,kuka,abb,fanuc,ur,robodk} [options]",
        description="Plan the scan path of PART, smooth it, solve it on the robot, time it and "
                    "write the robot program (stdout, or -o FILE).")
    add_planning(p)
    add_robot(p)
    g = p.add_argument_group("smoothing and timing")
    g.add_argument("--scan-speed", type=_number, metavar="MM_S",
                   help="TCP speed while scanning (default: frame rate × line pitch of the scanner)")
    g.add_argument("--override", type=_number, default=100.0, metavar="PCT",
                   help="percentage of the joint velocity, acceleration and jerk limits to use, a whole "
                        "number 1 to 100, as the programs set it (default 100)")
    g.add_argument("--rate", type=_number, default=250.0, metavar="HZ",
                   help="sample rate of --trajectory and --fmu (default 250)")
    g.add_argument("--position-tolerance", type=_number, default=0.05, metavar="MM",
                   help="B-spline smoothing: largest distance from the driven points (default 0.05)")
    g.add_argument("--angle-tolerance", type=_number, default=0.5, metavar="DEG",
                   help="B-spline smoothing: largest orientation change (default 0.5)")
    g = p.add_argument_group("program")
    g.add_argument("--output-port", type=int, default=1, metavar="N",
                   help="controller output that switches the scanner on (default 1)")
    g.add_argument("--trigger-delay", type=_number, default=0.0, metavar="MS",
                   help="delay of the scanner output's switching, ms; negative: a lead, the output "
                        "switched that long before scanning starts and ends (the scanner's latency). "
                        "KRL: TRIGGER DELAY; RAPID: TriggEquip; MELFA, TP, URScript and RoboDK: the switching moved "
                        "along the path to a position of its own, by the scan speed × the delay (default 0)")
    g.add_argument("--setups", type=int, default=1, metavar="N",
                   help="1 (default) or 2: a second set-up with the part turned (over, or on a side: "
                        "the one under which the scanner reaches the most of what the first left), "
                        "planned on what the first left; its program and trajectory beside the first's")
    g.add_argument("--second-up", type=_vector, metavar="X,Y,Z",
                   help="the part's up in the second set-up (part frame; default: chosen)")
    g.add_argument("--max-positions", type=int, default=5000, metavar="N",
                   help="more positions than this: sub-programs (MELFA CallP, KRL modules)")
    g.add_argument("--program-tolerance", type=_number, default=0.01, metavar="MM",
                   help="scan points are thinned where straight moves stay this close (default 0.01)")
    g = p.add_argument_group("output")
    g.add_argument("-o", "--output", metavar="FILE",
                   help="program file: .prg (melfa), .src (kuka; writes the .dat beside it), "
                        ".mod (abb), .ls (fanuc), .py (robodk); default: stdout")
    g.add_argument("--trajectory", metavar="FILE.csv",
                   help="timed trajectory: " + ",".join(TRAJECTORY_COLUMNS[:8]) + ",... "
                        "(s, rad, 0/1; then velocities, accelerations, jerks, TCP speed in m/s)")
    g.add_argument("--report", metavar="FILE.json", help="figures of the plan, the IK and the timing")
    g.add_argument("--html", metavar="FILE.html",
                   help="the scan report page: the part coloured by coverage, the passes, the robot "
                        "replaying the trajectory, joint plots, the figures (one self-contained file)")
    g.add_argument("--save-cell", metavar="FILE.toml",
                   help="the work cell used, with the part fixed where the placement put it "
                        "([part] place = \"fixed\"), for check, simulate and later runs")
    g.add_argument("--compare-orientations", action="store_true",
                   help="also plan the part with the other orientation (the paper's, or the whole-line "
                        "one) and simulate both as planned: the summary's `oriented` line and the "
                        "report's `orientations` (about one more plan's time)")
    g.add_argument("--fmu", metavar="FILE.fmu",
                   help="the timed trajectory as an FMI 2.0 Co-Simulation FMU (outputs q1..q6 rad, "
                        "scan, tcp_x/y/z m in the robot base frame); needs a C compiler")
    add_verbosity(p)
    p.set_defaults(run=run, command="main")
    return p


def trajectory_csv(traj) -> str:
    """The sampled trajectory as CSV (columns ``TRAJECTORY_COLUMNS``)."""
    cols = np.hstack([traj.t[:, None], traj.q, traj.scan[:, None].astype(float), traj.qd,
                      traj.qdd, traj.jerk, traj.tcp_speed[:, None]])
    cols = np.round(cols, 9) + 0.0
    lines = [",".join(TRAJECTORY_COLUMNS)]
    for row in cols:
        head = f"{row[0]:.6f}," + ",".join(f"{v:.9f}" for v in row[1:7]) + f",{int(row[7])},"
        lines.append(head + ",".join(f"{v:.6f}" for v in row[8:]))
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """The main job of the command line: checked, run, its files written and its summary
    printed (stdout: the program where no -o is given)."""
    settings, cell, model = prepare(args)
    oriented = args.orientation == "visibility" and args.strategy != "zigzag"
    with _progress_bar(args.quiet > 0, len(STAGES) - (not oriented) - (not args.compare_orientations)
                       + bool(args.fmu) + bool(args.html)):
        job = run_args(args, settings, cell, model)
    write_all({k: v for k, v in job.files.items() if k not in job.printed}, stdout=job.stdout)
    if args.quiet == 0:
        print(job.summary, file=sys.stderr)
    return 0


def prepare(args: argparse.Namespace):
    """Every check of the options and the files before any work (InputError): the settings
    of the plan, the cell (or None) and the robot model to use."""
    outputs = {"-o": args.output, "--trajectory": args.trajectory, "--report": args.report,
               "--save-cell": args.save_cell, "--fmu": args.fmu, "--html": args.html}
    if args.output and args.robot == "kuka":
        outputs["-o (its .dat)"] = os.path.splitext(args.output)[0] + ".dat"
    check_targets(outputs, input_files(args))

    suffix = dialect(args.robot).SUFFIX
    if args.output and os.path.splitext(args.output)[1].lower() != suffix:
        raise InputError(f"--robot {args.robot} writes {suffix} programs: give a {suffix} file name",
                         file=args.output, stage="settings")
    check_ranges(args, MAIN_RANGES)
    if args.override != round(args.override):  # the programs write it as a whole percentage
        raise InputError(f"--override {args.override:g} is not a whole percentage: the programs set it as "
                         "one (MELFA JOvrd and Accel, KRL BAS(#VEL_PTP)), 1 to 100", stage="settings")
    if args.setups == 2 and not args.output:
        raise InputError("--setups 2 writes a program per set-up: give -o FILE", stage="settings")
    if args.second_up is not None and args.setups != 2:
        raise InputError("--second-up is the second set-up's up: give --setups 2 with it", stage="settings")
    if args.trajectory and os.path.splitext(args.trajectory)[1].lower() != ".csv":
        raise InputError("the trajectory is written as CSV: give a .csv file name",
                         file=args.trajectory, stage="settings")
    if args.html and os.path.splitext(args.html)[1].lower() not in (".html", ".htm"):
        raise InputError("the page is written as HTML: give a .html file name", file=args.html,
                         stage="settings")
    if args.save_cell and os.path.splitext(args.save_cell)[1].lower() != ".toml":
        raise InputError("the cell is written as TOML: give a .toml file name", file=args.save_cell,
                         stage="settings")
    if args.fmu:  # the FMU's binary is compiled at export time: find a compiler before any work
        if os.path.splitext(args.fmu)[1].lower() != ".fmu":
            raise InputError("give a .fmu file name", file=args.fmu, stage="settings")
        find_compiler()
    if args.output and args.robot in ("kuka", "melfa", "abb", "fanuc", "ur"):  # names the controller takes
        dialect(args.robot).check_program_name(os.path.splitext(os.path.basename(args.output))[0], args.output)
    if args.robot == "ur":
        if not OUTPUTS[0] <= args.output_port <= OUTPUTS[1]:
            raise InputError(f"--robot ur switches a standard digital output, {OUTPUTS[0]}..{OUTPUTS[1]}: "
                             f"--output-port {args.output_port} is none", stage="settings")
    cell = load_cell(args.cell) if args.cell else None
    settings = settings_from_args(args, up=None if cell is None or cell.up is None else tuple(cell.up),
                                  **({} if cell is None else {"clearance": cell.motion.collision}))
    if args.scan_speed is None:  # derived from the scanner: the same range as --scan-speed
        v, (lo, hi) = scan_speed_of(settings.scanner), SCAN_SPEED_RANGE
        if not lo <= v <= hi:
            raise InputError(f"the scan speed, frame rate × line pitch = {v * 1e3:g} mm/s, is outside "
                             f"the --scan-speed range {lo * 1e3:g}–{hi * 1e3:g} mm/s: give --scan-speed",
                             file=args.scanner, stage="settings")
    model = args.robot_model or (cell.robot_model if cell and cell.robot_model else None) or args.robot
    _check_robot(args.robot, model)
    return settings, cell, model


def _check_robot(controller: str, model: str) -> None:
    """Before any work: the model suits the controller language and its program rules."""
    robot = load_robot(model)
    wanted = {"melfa": "melfa", "kuka": "krl", "abb": "rapid", "fanuc": "tp", "ur": "urscript"}.get(controller)
    if wanted and robot.dialect != wanted:
        raise InputError(f"--robot {controller} writes {wanted.upper()} programs, but the model "
                         f"{robot.name!r} is {robot.kind}", stage="settings")
    if controller in ("melfa", "kuka", "abb", "fanuc") and robot.opw is None:
        raise InputError(f"the {controller} configuration flags need a closed-form (OPW) robot "
                         f"model; {robot.name!r} is not one", stage="settings")
    if controller == "ur" and robot.closed is None:
        raise InputError(f"--robot ur needs a closed-form (UR or OPW) robot model; {robot.name!r} is not one",
                         stage="settings")


STAGES = ("read", "select", "views", "flatten", "passes", "orient", "conditioning", "robot", "ik", "timing",
          "collision", "simulate", "compare", "program")


@contextlib.contextmanager
def _progress_bar(quiet: bool, total: int = len(STAGES)):
    """A progress bar over the stages on stderr (tqdm; shown on a terminal only)."""
    from tqdm import tqdm

    bar = tqdm(total=total, file=sys.stderr, disable=True if quiet else None,
               unit="stage", leave=False, bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} {desc}")
    seen: set[str] = set()

    def hook(name: str) -> None:
        if name not in seen:
            seen.add(name)
            bar.set_description_str(name)
            bar.update(1)

    token = progress.set(hook)
    try:
        yield
    finally:
        progress.reset(token)
        bar.close()


def run_args(args: argparse.Namespace, settings, cell, model: str):
    """The main job for options already checked (:func:`prepare`): a
    :class:`~postproc.result.Job`, nothing written."""
    one = _one_setup(args, settings, cell, model, plan_file(args.part, settings), args.output)
    report, files, texts = one["report"], one["files"], one["texts"]
    plan = one["plan"]
    if args.setups == 2:
        report, more = _second_setup(args, cell, model, one)
        files.update(more)
    if args.report:
        files[args.report] = report_json(report)
    if args.html:
        tp, cov = one["tp"], one["cov"]
        with stage("page", plan.timings, args.html):
            files[args.html] = scan_page(plan, cov, report, tp.toolpath.path, tp.toolpath.scanning, tp)
    printed = ()
    if not args.output:  # the program goes to stdout; the job holds it under its own name
        files = {**texts, **files}
        printed = tuple(texts)
    return Job(files=files, report=report, plan=plan, timed=one["tp"], coverage=one["cov"],
               summary=summary(report, plan.timings), printed=printed,
               stdout=None if args.output else next(iter(texts.values())))


def _one_setup(args: argparse.Namespace, settings, cell, model: str, plan, output: str | None,
               trajectory: str | None = None, first: bool = True, compare: bool = True) -> dict:
    """One set-up of the main job: the plan timed on the robot, simulated, its program and its
    report; {"plan", "tp", "cov", "report", "files" (path → text, the report and page not
    yet), "texts" (the program's files), "output", "trajectory"}. first: the first set-up
    (it alone writes --save-cell and --fmu); compare: plan the other orientation too."""
    trajectory = args.trajectory if first else trajectory
    cond = dataclasses.replace(Conditioning(), run_in=None,
                               position_tolerance=args.position_tolerance * 1e-3,
                               angle_tolerance=math.radians(args.angle_tolerance))
    tp = plan_timed(plan, model, cell, cond,
                    scan_speed=None if args.scan_speed is None else args.scan_speed * 1e-3,
                    override=args.override / 100.0, rate=args.rate)
    plan = tp.robot_plan.plan  # as solved: beam axes turned or passes left out to reach them
    pitch = tp.timing.scan_speed / plan.settings.scanner.frame_rate  # laser lines this far apart
    with stage("simulate", plan.timings, args.part):
        cov, coverage = simulate_plan(plan, executed_path(tp), tp.toolpath.scanning,
                                      frame_spacing=pitch if pitch > plan.settings.scanner.line_pitch else None)
    orientations = None
    if compare and args.compare_orientations:
        with stage("compare", plan.timings, args.part):  # the other orientation, planned and simulated
            orientations = compare_orientations(plan)
    report = with_coverage({**plan_report(plan), **robot_sections(robot_figures(tp.robot_plan), timing_figures(tp),
                                                                  clearance_figures(tp))}, coverage)
    if orientations is not None:
        report["orientations"] = {k: f.to_dict() for k, f in orientations.items()}
    psettings = ProgramSettings(output=args.output_port, native_delay=args.robot in ("kuka", "abb"),
                                delay_on=args.trigger_delay * 1e-3,
                                delay_off=args.trigger_delay * 1e-3,
                                tolerance=args.program_tolerance * 1e-3,
                                max_positions=args.max_positions)
    with stage("program", plan.timings, args.part):
        program = build_program(tp, args.part, psettings, name=output)
        module = dialect(args.robot)
        robot = tp.robot_plan.robot
        if args.robot == "kuka" and not output:
            if len(program.targets) > psettings.max_positions:
                raise InputError(f"the program has {len(program.targets)} positions, more than "
                                 f"--max-positions {psettings.max_positions}: give -o FILE.src to "
                                 "write it as modules", stage="program")
            texts = module.write(program, robot, inline=True)
        else:
            texts = module.write(program, robot)
    report["program_positions"] = len(program.targets)
    report["program_files"] = list(texts) if output else ["<stdout>"]  # no file of that name
    if tp.toolpath.deviation_angle > cond.angle_tolerance or tp.toolpath.deviation_position > cond.position_tolerance:
        log.warning("the smoothed path deviates up to %.3f mm and %.2f° from the driven points "
                    "(tolerances %.3f mm, %.2f°), mostly where passes meet the outline and the view "
                    "turns fast; the coverage, overlap and clearance figures are simulated along the "
                    "smoothed path, so they include it (-v names the passes)", tp.toolpath.deviation_position * 1e3,
                    math.degrees(tp.toolpath.deviation_angle), args.position_tolerance,
                    args.angle_tolerance)
    files = {}
    if output:
        folder = os.path.dirname(output)
        for i, (name, text) in enumerate(texts.items()):
            if i == 0:  # the main program: exactly the file asked for
                name = os.path.basename(output)
            elif name.lower().endswith((".prg", ".src", ".ls")):
                _keep_others(os.path.join(folder, name), module, program.name)
            files[os.path.join(folder, name)] = text
    elif len(texts) > 1:
        raise InputError(f"the program needs {len(texts)} files ({', '.join(texts)}); give -o FILE "
                         "to write them", stage="program")
    if trajectory:
        files[trajectory] = trajectory_csv(tp.trajectory)
    if args.save_cell and first:
        rp = tp.robot_plan
        table_up = plan.up if plan.up is not None else -mean_beam(plan.path, plan.surface)
        files[args.save_cell] = cell_toml(rp.cell if rp.cell is not None else Cell(), rp.robot.name,
                                          rp.joints.part_pose,
                                          rp.tool @ translation(0.0, 0.0, -plan.settings.scanner.standoff),
                                          plan.up, table_up)
    if args.fmu and first:
        with stage("fmu", plan.timings):
            files[args.fmu] = build_trajectory_fmu(TrajectorySamples.from_trajectory(
                tp.trajectory, tp.robot_plan.robot, tp.robot_plan.joints.tool, args.rate))
    return {"plan": plan, "tp": tp, "cov": cov, "report": report, "files": files, "texts": texts,
            "output": output, "trajectory": trajectory}


def _keep_others(path: str, module, main: str) -> None:
    """Refuse to write a sub-program over a file of that name that is not a sub-program of the
    same main program (another program PLATE01 beside the sub-programs of PLATE)."""
    if not os.path.exists(path):
        return
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096).decode("utf-8", errors="replace")
    except OSError:
        head = ""
    if not module.is_part_of(head, main):
        raise InputError(f"{main}'s sub-program would replace {os.path.basename(path)}, which is another "
                         f"program (not a part of {main}); write to another folder or give another -o name",
                         file=path, stage="settings")


def _second_setup(args: argparse.Namespace, cell, model: str, one: dict) -> tuple[dict, dict]:
    """The second set-up (``--setups 2``): the part turned (``--second-up``, or chosen), planned
    on what the first left, timed, its program beside the first's; the report with the
    ``setups`` list and the coverage merged on the whole part. Returns (report, its files)."""
    plan1, tp1 = one["plan"], one["tp"]
    if plan1.segmentation is None:
        raise InputError("--setups 2 turns a whole part over; this part is planned as one surface "
                         "(give --up to plan it whole)", file=args.part, stage="setups")
    with stage("setups", plan1.timings, args.part):
        whole = whole_surface(plan1)
        done1, samples = digitized_samples(plan1, whole, tp1.toolpath.path, tp1.toolpath.scanning)
        if args.second_up is not None:
            up2, chosen = unit_up(args.second_up), "given (--second-up)"
        else:
            up2, gain = choose_second_up(plan1, whole, done1, samples)
            chosen = f"chosen: {gain * 1e6:.0f} mm² the first left is accessible so"
        settings2 = second_settings(plan1, up2, whole, done1, samples)
    stem, ext = os.path.splitext(os.path.basename(args.output))
    output2 = os.path.join(os.path.dirname(args.output), setup_name(args.robot, stem, 2) + ext)
    traj2 = None
    if args.trajectory:
        t_stem, t_ext = os.path.splitext(args.trajectory)
        traj2 = f"{t_stem}_setup2{t_ext}"
    two = _one_setup(args, settings2, cell, model, plan_mesh(plan1.mesh, settings2, plan1.timings), output2,
                     traj2, first=False, compare=False)
    with stage("setups", plan1.timings, args.part):
        done2, _ = digitized_samples(plan1, whole, two["tp"].toolpath.path, two["tp"].toolpath.scanning)
    report = dict(one["report"])
    entries = []
    for k, (run, up, why) in enumerate(((one, plan1.up, "as the part rests"), (two, up2, chosen)), start=1):
        r = run["report"]
        entries.append({"setup": k, "up": [round(float(x), 6) for x in up], "up_chosen": why,
                        "robot_model": r["robot_model"], "part_pose": r["part_pose"], "tool_pose": r["tool_pose"],
                        "trajectory": run["trajectory"],
                        "program_files": sorted(p for p in run["files"] if p != run["trajectory"]),
                        "passes": r["passes"], "cycle_time_s": r["cycle_time_s"], "coverage": r["coverage"],
                        "coverage_of": r["coverage_of"], "min_clearance_mm": r.get("min_clearance_mm"),
                        "uncovered_area_mm2": r.get("uncovered_area_mm2")})
    report["setups"] = entries
    report.update(merged_report(whole, samples, [done1, done2]))
    log.info("second set-up: up %s (%s)", describe_up(up2), chosen)
    return report, two["files"]


def setup_lines(r: dict) -> list[str]:
    """The set-ups and their merged coverage (``--setups 2``)."""
    if not r.get("setups"):
        return []
    lines = [f"  setups    {len(r['setups'])}: {100 * r['coverage_whole']:.1f} % of the whole part "
             f"({r['whole_area_mm2']:.0f} mm²) digitized in either, "
             + ", ".join(f"{100 * c:.1f} %" for c in r["coverage_whole_by_setup"]) + " alone"]
    for e in r["setups"]:
        up = ", ".join(f"{x:.3g}" for x in e["up"])
        lines.append(f"    {e['setup']}  up ({up}) {e['up_chosen']}; {e['passes']} passes, cycle "
                     f"{e['cycle_time_s']:.2f} s, {', '.join(os.path.basename(f) for f in e['program_files'])}")
    return lines


def summary(r: dict, timings: dict[str, float]) -> str:
    slow = r["slow_scanning"]
    stages = ", ".join(f"{k} {v:.2f} s" for k, v in timings.items())
    return "\n".join([
        f"scanpost: {r['part']} on {r['robot_model']} ({r['strategy']}, {r['scanner']})",
        *cad_lines(r), *copy_lines(r),
        f"  path      {r['passes']} passes, {r['points']} driven points, {r['path_length_mm']:.0f} mm "
        f"scanned; smoothed within {r['smoothing_deviation_mm']:.3f} mm and "
        f"{r['smoothing_deviation_deg']:.2f}°",
        f"  part      {r['placement']}",
        f"  timing    cycle {r['cycle_time_s']:.2f} s (lower bound {r['cycle_time_lower_bound_s']:.2f} s) "
        f"at {r['scan_speed_mm_s']:g} mm/s, override {100 * r['override']:g} %",
        f"  peaks     velocity {max(r['peak_velocity_fraction']):.0%}, acceleration "
        f"{max(r['peak_acceleration_fraction']):.0%}, jerk {max(r['peak_jerk_fraction']):.0%} of the limits",
        f"  scanning  {'at scan speed throughout' if not slow else f'{len(slow)} stretch(es) slower than the scan speed (see the report)'}",
        f"  coverage  {100 * r['coverage']:.2f} % of {r['coverage_of']} digitized (simulated), "
        f"{100 * r['overlap_fraction']:.1f} % twice or more, "
        f"{100 * r['quality_coverage']:.2f} % within the noise threshold",
        *denominator_line(r),
        *overlap_line(r),
        *orientation_lines(r),
        *uncovered_line(r),
        *patch_lines(r),
        f"  clearance {r['min_clearance_mm']:.1f} mm at the closest ({' and '.join(r['min_clearance_at']['bodies'])}, "
        f"t = {r['min_clearance_at']['t_s']:.2f} s); held to {r['clearance_mm']:g} mm",
        f"  program   {r['program_positions']} positions "
        + ("to standard output" if r["program_files"] == ["<stdout>"] else f"in {', '.join(r['program_files'])}"),
        *setup_lines(r),
        f"  stages    {stages}",
    ])
