"""Options shared by the commands that plan a path (plan, and later simulate and the main job)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os

from ..config import load_scanner
from ..errors import InputError
from ..geometry.cad import TESSELLATION, TESSELLATION_RANGE
from ..geometry.simplify import PLAN_FACES, PLAN_FACES_RANGE
from ..geometry.units import UNITS
from ..model import Scanner
from ..pipeline import STRATEGIES, PlanSettings
from ..robot.arm import ALIASES


def _vector(text: str) -> tuple[float, float, float]:
    try:
        parts = [float(p) for p in text.replace(" ", "").split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(math.isfinite(p) for p in parts) or not any(parts):
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z not all zero, got {text!r}")
    big = max(abs(p) for p in parts)  # a direction: scaled so that 1e300 or 1e-300 stay usable
    return parts[0] / big, parts[1] / big, parts[2] / big


def _up(text: str):
    """--up: three numbers, or "auto" (the resting pose chosen among the stable ones)."""
    return "auto" if text.strip().lower() == "auto" else _vector(text)


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def input_files(args: argparse.Namespace) -> list[str]:
    """The files a command reads (part, scanner, cell, a robot model folder's files)."""
    files = [getattr(args, k, None) for k in ("part", "scanner", "cell", "program", "plan_report")]
    model = getattr(args, "robot_model", None)
    if model and os.path.isdir(model):
        files += [os.path.join(model, n) for n in sorted(os.listdir(model))]
    return [f for f in files if f]


def check_ranges(args: argparse.Namespace, ranges: dict[str, tuple[float, float, str]]) -> None:
    """Every option given (not None) lies in its (least, largest, unit) range, else InputError."""
    for name, (lo, hi, unit) in ranges.items():
        value = getattr(args, name, None)
        if value is not None and not lo <= value <= hi:
            raise InputError(f"--{name.replace('_', '-')} must be {lo:g} to {hi:g}{' ' + unit if unit else ''}, "
                             f"not {value:g}", stage="settings")


def add_verbosity(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-q", "--quiet", action="count", default=0, help="only errors on stderr")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more detail on stderr (-vv: the placement search and other debugging detail)")


def add_planning(parser: argparse.ArgumentParser) -> None:
    """PART and the options that decide the scan path."""
    parser.add_argument("part", metavar="PART", help="the part: a mesh (STL, binary or ASCII; OBJ; PLY) "
                                                     "or a CAD file (STEP .step/.stp, IGES .iges/.igs)")
    g = parser.add_argument_group("part")
    add_part_file(g)
    add_plan_faces(g)
    g.add_argument("--up", type=_up, metavar="X,Y,Z|auto",
                   help="the part's up as it rests (part frame, towards the scanner; default and "
                        "auto: the file's +z where the part rests so on a table and no stable pose "
                        "lets the scanner reach clearly more, else its best stable pose, or the "
                        "cell's [part] up; 0,0,1: as the file has it): closed parts, meshes of "
                        "several pieces and sheets that wrap round are scanned whole, in patches")
    g.add_argument("--view", type=_vector, metavar="X,Y,Z",
                   help="scan only the faces that look towards this direction (part frame, from "
                        "the part to the scanner): one patch")
    g.add_argument("--views", choices=("all", "up"), default="all",
                   help="a whole part's views: all (default: every side the scanner can reach, each "
                        "patch scanned from its own view, walls and flanks too) or up (only the faces "
                        "within --max-angle of up, from above)")
    g.add_argument("--max-angle", type=_number, default=60.0, metavar="DEG",
                   help="largest angle between a face normal and up (or --view) for a face to be "
                        "scanned (default 60)")
    g = parser.add_argument_group("scanner and passes")
    g.add_argument("--scanner", metavar="FILE",
                   help="scanner description (TOML); default: the Kreon Zephyr II of the paper")
    g.add_argument("--strategy", choices=STRATEGIES, default="isovscan",
                   help="isovscan (the paper's method, default), zigzag (constant orientation) or "
                        "adaptive (passes I3D apart in 3D on curved parts too)")
    g.add_argument("--orientation", choices=("visibility", "normal"), default="visibility",
                   help="visibility (default: the scanner turned to see the most of its whole laser "
                        "line, passes run twice with two tilts where one cannot see both flanks) or "
                        "normal (the paper's: the beam along the surface normal at the driven point); "
                        "the zigzag keeps its constant orientation")
    g.add_argument("--laser-width", type=_number, metavar="MM", help="laser-line width Lopt at the standoff")
    g.add_argument("--overlap", type=_number, metavar="FRACTION",
                   help="overlap between adjacent passes as a fraction of the laser width")
    g.add_argument("--pass-interval", type=_number, metavar="MM",
                   help="distance I3D between adjacent passes (wins over --overlap)")
    g.add_argument("--standoff", type=_number, metavar="MM", help="scanning distance d*")
    g.add_argument("--bridge", type=_number, metavar="MM",
                   help="largest gap in a pass (a hole, a notch) scanned straight across instead of "
                        "splitting the pass (default: twice the laser width; 0: never)")


def add_part_file(g: argparse._ActionsContainer) -> None:
    """--units and --tessellation: how the part file is read."""
    g.add_argument("--units", choices=list(UNITS),
                   help="length unit of a mesh file (default: mm); a STEP or IGES file declares its own")
    g.add_argument("--scale", type=_number, default=1.0, metavar="FACTOR",
                   help="multiply the part file's coordinates by FACTOR, after --units (a unit-normalised "
                        "scan 1.0 long: --scale 200 makes it 200 mm; default 1)")
    g.add_argument("--tessellation", type=_number, metavar="MM",
                   help=f"chordal tolerance of a STEP or IGES part's triangles ({TESSELLATION_RANGE[0] * 1e3:g} to "
                        f"{TESSELLATION_RANGE[1] * 1e3:g}; default {TESSELLATION * 1e3:g} mm)")


def add_plan_faces(g: argparse._ActionsContainer) -> None:
    """--plan-faces: the planning copy of a large mesh."""
    g.add_argument("--plan-faces", type=int, metavar="N", default=PLAN_FACES,
                   help=f"plan a mesh of more faces on a copy simplified to N faces, the checks allowing "
                        f"for how far it lies from the part ({PLAN_FACES_RANGE[0]} to {PLAN_FACES_RANGE[1]}, "
                        f"or 0: plan on the mesh as read; default {PLAN_FACES})")


def settings_from_args(args: argparse.Namespace, **extra: object) -> PlanSettings:
    """PlanSettings from the parsed planning options; raises InputError for bad values."""
    scanner = load_scanner(args.scanner) if args.scanner else Scanner()
    changes: dict[str, float] = {}
    if args.laser_width is not None:
        changes["laser_width"] = args.laser_width * 1e-3
    if args.overlap is not None:
        changes["overlap"] = args.overlap
    if args.standoff is not None:
        changes["standoff"] = args.standoff * 1e-3
    scanner = dataclasses.replace(scanner, **changes)
    settings = PlanSettings(
        scanner=scanner, strategy=args.strategy,
        pass_interval=None if args.pass_interval is None else args.pass_interval * 1e-3,
        view=args.view, max_angle=math.radians(args.max_angle), units=args.units, scale=args.scale,
        orientation=args.orientation, views=getattr(args, "views", "all"),
        bridge=None if args.bridge is None else args.bridge * 1e-3,
        tessellation=None if args.tessellation is None else args.tessellation * 1e-3,
        plan_faces=getattr(args, "plan_faces", PLAN_FACES),
        **{**extra, "up": args.up if args.up not in (None, "auto") else extra.get("up")})
    return settings.validate()


def add_robot(parser: argparse.ArgumentParser) -> None:
    """--robot, --robot-model and --cell."""
    g = parser.add_argument_group("robot and cell")
    g.add_argument("--robot", choices=sorted(ALIASES), required=True,
                   help="controller: melfa (default model rv-7frl), kuka or robodk (kr6-r900-sixx), abb "
                        "(irb120), fanuc (lrmate200id)")
    g.add_argument("--robot-model", metavar="M",
                   help="robot model (see 'scanpost robots'), or a folder with robot.urdf and limits.yaml")
    g.add_argument("--cell", metavar="FILE",
                   help="work cell (TOML): robot base, part placement, scanner mount, home, motion")
