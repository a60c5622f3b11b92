"""FANUC TP (R-30iB, ASCII ``NAME.ls``, converted to ``.tp`` on loading): writer.

The sections ``/PROG NAME``, ``/ATTR`` (``LINE_COUNT`` the number of ``/MN`` lines),
``/MN`` (lines numbered from 1), ``/POS`` and ``/END``. Positions ``P[n]`` in the World
frame (``UF : 0``) with the scanner TCP as tool frame 1 (``UT : 1``): X, Y, Z in mm and W, P,
R in degrees, R = Rz(R)·Ry(P)·Rx(W), and ``CONFIG : 'N U T, t1, t4, t6'`` from the IK branch
— N/F the wrist not flipped (J5 ≤ 0) or flipped, U/D the elbow above or below the line J2 →
wrist centre, T/B the wrist centre in front of J1 or behind, and the turn numbers of J1, J4,
J6 (0 within ±180°, 1 up to 540°, −1 down to −540°). Home ``P[1]`` is a joint position (J1..J6
in degrees, the robot description's joints: its J3 is measured from J2). These definitions
follow public summaries of FANUC's manuals and are marked "check" in docs/programs.md: verify
them on the controller before production use.

The controller keeps the tool frame and the payload: the program selects ``UTOOL_NUM=1``,
``UFRAME_NUM=0`` and ``PAYLOAD[1]``, and its remarks give the values to set (the tool frame
mm and degrees, the payload kg and centre of gravity; the reader takes the tool from them).
Moves: ``J P[n] k% FINE`` (k the timing's override) to home, approaches and links, ``L P[n]
v mm/sec CNT100`` along a pass and ``FINE`` at its run-out end; the scanner output switched by
the motion option ``TB 0.00sec,DO[n]=ON`` (``=OFF``) on the move that ends where scanning
starts (ends). Remarks are at most 32 characters (check). Beyond ``max_positions`` the
passes go to sub-programs ``NAME_01`` … called with ``CALL``.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ...errors import InputError
from ...robot.arm import posture
from ..program import Program, Step, split_runs, zyx_angles
from . import one_line, unpack_turns
from .tp_names import NAME_LIMIT, SUFFIX, check_program_name, flags, program_name  # noqa: F401
from .tp_read import parse, read, references  # noqa: F401 - the dialect's reader, as ``dialect("fanuc")``

#: L ignores the configuration of its target: the arm keeps its own
LINEAR_KEEPS_CONFIG = False
#: the longest remark (check)
REMARK = 32
#: the tool frame and the payload schedule the program selects
TOOL, PAYLOAD = 1, 1
#: the creation and modification date written (a fixed one: the same inputs give the same file)
DATE = "DATE 26-01-01  TIME 00:00:00"


def config_of(robot, q: np.ndarray) -> np.ndarray:
    """(n, 2) int of joint vectors q (n, 6) rad: the flags of their CONFIG (:func:`.tp_names.flags`)."""
    q = np.atleast_2d(q)
    front, up = posture(robot, q)
    turns = np.floor((np.degrees(q[:, [0, 3, 5]]) + 180.0) / 360.0).astype(np.int64)
    return np.array([flags(bool(q5 <= 0), bool(u), bool(f), tuple(int(t) for t in tt))
                     for q5, u, f, tt in zip(q[:, 4], up, front, turns)], dtype=np.int64).reshape(-1, 2)


def turns_text(flag: int) -> str:
    """A turn flag of :func:`config_of` in the words of a position's CONFIG."""
    return "the turn numbers {}, {}, {}".format(*unpack_turns(flag))


def config_text(robot, q: np.ndarray) -> str:
    """``'N U T, 0, 0, 0'`` of one joint vector (rad)."""
    front, up = posture(robot, q[None])
    t1, t4, t6 = (int(math.floor((math.degrees(q[j]) + 180.0) / 360.0)) for j in (0, 3, 5))
    return f"'{'N' if q[4] <= 0 else 'F'} {'U' if up[0] else 'D'} {'T' if front[0] else 'B'}, {t1}, {t4}, {t6}'"


def _speed(v: float) -> str:
    """A linear speed (m/s) as the move writes it in mm/sec: a whole number where it is one,
    else to 0.1 mm/s (whether the controller takes decimals there is unconfirmed: check)."""
    mm = round(v * 1e3, 1)
    return f"{mm:.0f}" if mm == round(mm) else f"{mm:.1f}"


def _num(x: float) -> str:
    return f"{round(float(x), 3) + 0.0:.3f}"


def cartesian(pose: np.ndarray, config: str) -> list[str]:
    """The ``GP1`` lines of a Cartesian position (TCP pose (4, 4) in metres)."""
    x, y, z = (_num(v) for v in pose[:3, 3] * 1e3)
    w, p, r = (_num(v) for v in zyx_angles(pose[:3, :3]))
    return [f"\tUF : 0, UT : {TOOL},\t\tCONFIG : {config},",
            f"\tX = {x:>10}  mm,\tY = {y:>10}  mm,\tZ = {z:>10}  mm,",
            f"\tW = {w:>10} deg,\tP = {p:>10} deg,\tR = {r:>10} deg"]


def joints(q: np.ndarray) -> list[str]:
    """The ``GP1`` lines of a joint position (rad)."""
    j = [_num(v) for v in np.degrees(q)]
    return [f"\tUF : 0, UT : {TOOL},",
            f"\tJ1= {j[0]:>10} deg,\tJ2= {j[1]:>10} deg,\tJ3= {j[2]:>10} deg,",
            f"\tJ4= {j[3]:>10} deg,\tJ5= {j[4]:>10} deg,\tJ6= {j[5]:>10} deg"]


def remarks(text: str) -> list[str]:
    """``!…`` instructions of at most :data:`REMARK` characters holding ``text`` (split at words)."""
    words, out, line = one_line(text).replace(";", ",").split(), [], ""
    for w in words:
        while len(w) > REMARK:
            out, w = out + ([line] if line else []) + [w[:REMARK]], w[REMARK:]
            line = ""
        if line and len(line) + 1 + len(w) > REMARK:
            out.append(line)
            line = w
        else:
            line = f"{line} {w}" if line else w
    return [f"!{t}" for t in out + ([line] if line else [])]


def _body(steps: list[Step], robot, positions: list[list[str]], override: str) -> list[str]:
    """The /MN instructions of ``steps``; appends their positions (the lines of each) to ``positions``."""
    lines: list[str] = []
    for i, step in enumerate(steps):
        after = steps[i + 1] if i + 1 < len(steps) else None
        if step.comment:
            lines += remarks(step.comment)
        n = len(positions) + 1
        if step.kind == "home":
            positions.append(joints(step.q))
            lines.append(f"J P[{n}] {override}% FINE")
            continue
        positions.append(cartesian(step.target.pose, config_text(robot, step.target.q)))
        if step.kind == "movej":
            lines.append(f"J P[{n}] {override}% FINE")
            continue
        move = f"L P[{n}] {_speed(step.speed)}mm/sec {'CNT100' if step.blend else 'FINE'}"
        if after is not None and after.output is not None:  # at this move's end: the next one's start
            if after.delay:
                raise InputError("TP: the trigger delay must be 0 here (the switching is moved along the path "
                                 "to a position of its own)", stage="program")
            p, value = after.output
            move += f" TB 0.00sec,DO[{p}]={'ON' if value else 'OFF'}"
        lines.append(move)
    return lines


def _render(name: str, head: list[str], code: list[str], positions: list[list[str]]) -> str:
    mn = [f"{k:4d}:{'' if c.startswith(('J ', 'L ')) else '  '}{c} ;" for k, c in enumerate(head + code, 1)]
    pos = []
    for k, lines in enumerate(positions, 1):
        pos += [f"P[{k}]{{", "   GP1:", *lines, "};"]
    attr = ["/ATTR", "OWNER\t\t= MNEDITOR;", 'COMMENT\t\t= "scanpost";', "PROG_SIZE\t= 0;", f"CREATE\t\t= {DATE};",
            f"MODIFIED\t= {DATE};", "FILE_NAME\t= ;", "VERSION\t\t= 0;", f"LINE_COUNT\t= {len(mn)};",
            "MEMORY_SIZE\t= 0;", "PROTECT\t\t= READ_WRITE;",
            "TCD:  STACK_SIZE\t= 0,", "      TASK_PRIORITY\t= 50,", "      TIME_SLICE\t= 0,",
            "      BUSY_LAMP_OFF\t= 0,", "      ABORT_REQUEST\t= 0,", "      PAUSE_REQUEST\t= 0;",
            "DEFAULT_GROUP\t= 1,*,*,*,*;", "CONTROL_CODE\t= 00000000 00000000;"]
    return "\n".join([f"/PROG  {name}", *attr, "/MN", *mn, "/POS", *pos, "/END"]) + "\n"


def write(program: Program, robot) -> dict[str, str]:
    """``{NAME.ls: text}`` (``NAME`` = :func:`program_name`), or a main program calling one
    sub-program per group of passes with ``CALL`` beyond ``max_positions`` positions."""
    name = program_name(program.name)
    s = program.settings
    override = f"{100 * program.override:.0f}"
    x, y, z = (_num(v) for v in program.tool[:3, 3] * 1e3)
    w, p, r = (_num(v) for v in zyx_angles(program.tool[:3, :3]))
    head = [h for text in program.header for h in remarks(text)]
    head += [f"!UTOOL {TOOL} X {x} mm", f"!UTOOL {TOOL} Y {y} mm", f"!UTOOL {TOOL} Z {z} mm",
             f"!UTOOL {TOOL} W {w} deg", f"!UTOOL {TOOL} P {p} deg", f"!UTOOL {TOOL} R {r} deg"]
    if program.payload is not None:
        cx, cy, cz = (_num(v) for v in program.payload.cog * 1e3)
        head += remarks(f"PAYLOAD {PAYLOAD}: {program.payload.mass:.3f} kg, centre of gravity X {cx} Y {cy} "
                        f"Z {cz} mm on the flange ({program.payload.name})")
    head += ["UFRAME_NUM=0", f"UTOOL_NUM={TOOL}"] + ([f"PAYLOAD[{PAYLOAD}]"] if program.payload is not None else [])
    head += [f"DO[{s.output}]=OFF"]
    n_positions = sum(1 for st in program.steps if st.target is not None)
    if n_positions <= s.max_positions:
        positions: list[list[str]] = []
        code = _body(program.steps, robot, positions, override) + [f"DO[{s.output}]=OFF"]
        return {name + SUFFIX: _render(name, head, code, positions)}
    groups = split_runs(program)
    files: dict[str, str] = {}
    calls = []
    for g, steps in enumerate(groups, 1):
        sub = sub_program_name(name, g, len(groups))
        positions = []
        files[sub + SUFFIX] = _render(sub, remarks(f"part {g} of {len(groups)} of {name}"),
                                      _body(steps, robot, positions, override), positions)
        calls.append(f"CALL {sub}")
    positions = []
    code = _body(program.steps[:1], robot, positions, override) + calls
    code += _body(program.steps[-1:], robot, positions, override) + [f"DO[{s.output}]=OFF"]
    return {name + SUFFIX: _render(name, head, code, positions), **files}


def sub_program_name(main: str, number: int, count: int = 99) -> str:
    """Name of sub-program ``number`` of ``count`` of ``main``: ``MAIN_01`` (as many digits as
    ``count`` needs, at least two), within :data:`NAME_LIMIT`."""
    digits = max(2, len(str(count)))
    return f"{main[:NAME_LIMIT - digits - 1]}_{number:0{digits}d}"


def is_part_of(text: str, main: str) -> bool:
    """Whether a program text is a sub-program of ``main`` (its first remarks say so)."""
    said = []
    for m in re.finditer(r"^\s*\d+:\s*(.*?)\s*;\s*$", text.split("/POS")[0].split("/MN", 1)[-1], re.M):
        if not m.group(1).startswith("!"):
            break
        said.append(m.group(1)[1:])
    return re.match(r"part \d+ of \d+ of " + re.escape(main) + r"(?: |$)", " ".join(said), re.I) is not None
