"""Mitsubishi MELFA-BASIC V/VI (``.prg``): writer and reader.

Numbered lines (ascending, at most 127 characters), the code first and the position
variables after it, unnumbered. Positions ``P1=(X,Y,Z,A,B,C)(FL1,FL2)`` in mm and degrees
with R = Rz(C)·Ry(B)·Rx(A), in the robot base frame, the TCP being the scanner TCP set with
``Tool``. FL1 posture bits: 4 RIGHT (wrist centre in front of J1), 2 ABOVE (elbow above
J2→wrist), 1 NONFLIP (J5 > 0). FL2 multi-rotation: 4 bits per joint, J1 in the lowest
nibble, the number of turns beyond ±180° in two's complement (−1 = F). Both flag
definitions are from public material and marked "check" in FORMATS.md: verify them on the
controller before production use.

The program selects the scanner's payload with ``LoadSet`` (hand condition :data:`HAND`,
workpiece 0); the controller keeps the load itself in the parameter ``HNDDATn`` (mass, size,
centre of gravity on the flange), which a comment before it gives the values for. Program
names are capital letters A–Z and digits 0–9 only (the manuals' table of the characters that
can be used: no lower case, no '_'), at most :data:`NAME_LIMIT` characters.

Moves: ``Mov`` (joint) to approach poses and home (``JHome``), ``Mvs`` (linear) with ``Spd``
in mm/s, ``Cnt 1`` along a pass and ``Cnt 0`` outside, the scanner output switched with
``Wth M_Out(n)=1`` on the move that starts where the scanned region starts (and ``=0`` where
it ends). Beyond ``max_positions`` positions the passes go into sub-programs called with
``CallP``; each sets its own ``Accel`` (and ``Spd`` before its linear moves): the manual's
CallP rule is that the caller's tool and speed hold in a sub-program, its Accel and Spd not.
"""

from __future__ import annotations

import re
from string import Template

import numpy as np

from ...errors import InputError
from ...robot.arm import posture
from ..program import Payload, Program, Step, split_runs, zyx_angles, zyx_matrix
from . import (
    NUMBER,
    Instruction,
    ParsedProgram,
    ReadBack,
    Refused,
    foreign,
    in_range,
    left_over,
    lines_of,
    numbers,
    one_line,
    port,
    scalar,
    template,
)

MAX_LINE = 127
#: longest program name (check: the limit 12 is not confirmed against the current manual)
NAME_LIMIT = 12
#: the hand condition (parameter HNDDATn) that LoadSet selects for the scanner (check)
HAND = 1
#: Mvs keeps the arm's posture: a linear move must arrive with its target's FL1
LINEAR_KEEPS_CONFIG = True
MAX_STEP = 32767
SUFFIX = ".prg"
#: proximity distance of Cnt 1 (mm), as the KRL programs' C_DIS
BLEND_MM = 0.5


def _fmt(values) -> str:
    return "(" + ",".join(f"{v:.3f}" for v in np.round(np.asarray(values, float), 3) + 0.0) + ")"


def pose_text(pose: np.ndarray) -> str:
    """``(X,Y,Z,A,B,C)`` of a pose (4, 4) in metres."""
    return _fmt(np.r_[pose[:3, 3] * 1e3, zyx_angles(pose[:3, :3])])


def flags(robot, q: np.ndarray) -> tuple[int, int]:
    """(FL1, FL2) of one joint vector (rad)."""
    fl1, fl2 = config_of(robot, q[None])[0]
    return int(fl1), int(fl2)


def config_of(robot, q: np.ndarray) -> np.ndarray:
    """(n, 2) int: (FL1, FL2) of joint vectors q (n, 6) rad — the configuration, then the turns."""
    q = np.atleast_2d(q)
    front, up = posture(robot, q)
    fl1 = 4 * front.astype(int) + 2 * up.astype(int) + (q[:, 4] > 0).astype(int)
    turns = np.floor((np.degrees(q) + 180.0) / 360.0).astype(np.int64)
    fl2 = sum((turns[:, j] & 0xF) << (4 * j) for j in range(6))
    return np.stack([fl1, fl2], -1)


def _number(lines: list[str]) -> list[str]:
    if len(lines) > MAX_STEP:
        raise InputError(f"a MELFA program would have {len(lines)} lines, more than the step "
                         f"numbers allow ({MAX_STEP}); lower --max-positions", stage="program")
    out = []
    for i, line in enumerate(lines, 1):
        text = f"{i} {line}"
        if len(text) > MAX_LINE:
            raise InputError(f"a MELFA line would be {len(text)} characters (at most {MAX_LINE}): "
                             f"{text[:40]}...", stage="program")
        out.append(text)
    return out


def _comment(text: str) -> str:
    return "' " + one_line(text)[:MAX_LINE - 10]


def check_program_name(name: str, file: str | None = None) -> None:
    """Raise InputError (naming ``file``) unless ``name`` can name a MELFA program: the capital
    letters A–Z and the digits 0–9 only, 1 to :data:`NAME_LIMIT` characters (lower case,
    '_', '-' and the other symbols are not among the characters a program name can use)."""
    if not re.fullmatch(r"[A-Z0-9]{1,%d}" % NAME_LIMIT, name):
        fixed = re.sub(r"[^A-Z0-9]", "", name.upper())[:NAME_LIMIT]
        raise InputError(f"a MELFA program name is the capital letters A-Z and the digits 0-9 only, "
                         f"1 to {NAME_LIMIT} characters (no lower case, no '_' or '-'): {name!r} cannot "
                         "be one" + (f"; name the file {fixed}.prg, for instance" if fixed else ""),
                         file=file, stage="settings")


def load_lines(payload: Payload) -> list[str]:
    """The comments with the values of HNDDAT :data:`HAND` and the ``LoadSet`` that selects it."""
    x, y, z = np.round(payload.cog * 1e3, 2) + 0.0
    return [_comment(f"payload: {payload.name}, {payload.mass:.3f} kg, centre of gravity "
                     f"X {x:.2f}, Y {y:.2f}, Z {z:.2f} mm on the flange"),
            _comment(f"payload: set these in parameter HNDDAT{HAND} (weight kg, size X,Y,Z mm, "
                     "centre of gravity X,Y,Z mm); LoadSet selects it"),
            f"LoadSet {HAND},0"]


def _body(steps: list[Step], robot, positions: list[str]) -> list[str]:
    """Code lines for ``steps``; appends their position lines to ``positions``."""
    lines: list[str] = []
    speed = None
    cnt = False
    n = 1
    for step in steps:
        if step.kind == "home":
            if cnt:
                lines.append("Cnt 0")
                cnt = False
            lines.append("Mov JHome" + (" " + _comment(step.comment)[:MAX_LINE - 24] if step.comment else ""))
            continue
        if step.delay:
            raise InputError("MELFA: the trigger delay must be 0 (Wth switches the output when "
                             "the move starts)", stage="program")
        name = f"P{n}"
        n += 1
        fl1, fl2 = flags(robot, step.target.q)
        positions.append(f"{name}={pose_text(step.target.pose)}({fl1},{fl2})")
        if step.comment:
            lines.append(_comment(step.comment))
        if step.kind == "movej":
            if cnt:
                lines.append("Cnt 0")
                cnt = False
            lines.append(f"Mov {name}")
            continue
        if step.speed is not None and step.speed != speed:
            lines.append(f"Spd {step.speed * 1e3:.2f}")
            speed = step.speed
        if step.blend != cnt:
            lines.append(f"Cnt 1,{BLEND_MM:g},{BLEND_MM:g}" if step.blend else "Cnt 0")
            cnt = step.blend
        move = f"Mvs {name}"
        if step.output is not None:
            port, value = step.output
            move += f" Wth M_Out({port})={int(value)}"
        lines.append(move)
    if cnt:
        lines.append("Cnt 0")
    return lines


def program_name(name: str) -> str:
    """A MELFA program name from ``name`` (a part's file name): its letters and digits in
    capitals, at most :data:`NAME_LIMIT` (``plate_2`` → ``PLATE2``; ``P`` where none is left)."""
    return (re.sub(r"[^A-Z0-9]", "", name.upper()) or "P")[:NAME_LIMIT]


def write(program: Program, robot) -> dict[str, str]:
    """The program as ``{NAME.prg: text}`` (``NAME`` = :func:`program_name`), or a main program
    calling one sub-program per group of passes with ``CallP`` when there are more than
    ``max_positions`` positions."""
    s = program.settings
    main_name = program_name(program.name)
    port = s.output
    home = f"JHome={_fmt(np.degrees(program.home))}"
    header = "\n".join(_comment(h) for h in program.header)
    skeleton = Template(template("melfa.prg"))

    load = "" if program.payload is None else "\n".join(load_lines(program.payload))

    def render(body: list[str], positions: list[str], head: str, with_setup: bool = True) -> str:
        text = skeleton.substitute(header=head, tool=pose_text(program.tool), load=load,
                                   override=f"{100 * program.override:.0f}",
                                   accel=f"{100 * program.override:.0f}", port=port,
                                   body="\n".join(body))
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if not with_setup:  # Tool, Ovrd and the load hold in a sub-program; Accel (and Spd) do not
            lines = [ln for ln in lines if not ln.startswith(("Tool ", "Ovrd ", "JOvrd ", "LoadSet ",
                                                                "' Tool:", "' Ovrd", "' payload"))]
            at = next(i for i, ln in enumerate(lines) if ln.startswith("Accel "))
            lines.insert(at, _comment("Accel again: a sub-program called by CallP does not keep the caller's"))
        return "\n".join(_number(lines) + positions + [home]) + "\n"

    n_positions = sum(1 for st in program.steps if st.target is not None)
    if n_positions <= s.max_positions:
        positions: list[str] = []
        body = _body(program.steps, robot, positions)
        return {main_name + SUFFIX: render(body, positions, header)}
    # split: groups of whole runs, each a sub-program; the main one does home and calls them
    groups = split_runs(program)
    files: dict[str, str] = {}
    calls = []
    for g, steps in enumerate(groups, 1):
        name = sub_program_name(main_name, g, len(groups))
        positions = []
        files[name + SUFFIX] = render(_body(steps, robot, positions), positions,
                                      _comment(f"part {g} of {len(groups)} of {main_name}"),
                                      with_setup=False)
        calls.append(f'CallP "{name}"')
    main = ["Mov JHome ' home"] + calls + ["Mov JHome ' home"]
    return {main_name + SUFFIX: render(main, [], header), **files}


def is_part_of(text: str, main: str) -> bool:
    """Whether a program text is a sub-program of the program ``main`` (its first line)."""
    first = (text.splitlines() or [""])[0]
    return re.fullmatch(r"1 ' part \d+ of \d+ of " + re.escape(main), first.strip(), re.I) is not None


def sub_program_name(main: str, number: int, count: int = 99) -> str:
    """Name of sub-program ``number`` of ``count`` of the program ``main``: its letters and
    digits in capitals, then the number with as many digits as ``count`` needs (at least
    two), within :data:`NAME_LIMIT` characters (``TS`` → ``TS01``); never the main one's name."""
    digits = max(2, len(str(count)))
    stem = (re.sub(r"[^A-Z0-9]", "", main.upper()) or "P")[:NAME_LIMIT - digits]
    name = f"{stem}{number:0{digits}d}"
    if name == main.upper():  # a 12-character main name that ends in the number
        name = f"{stem[:-1]}{'Y' if stem[-1] == 'Z' else 'Z'}{number:0{digits}d}"
    return name


_POSITION = re.compile(r"^(P\w*)\s*=\s*\(([^)]*)\)\s*(?:\(([^)]*)\))?\s*$", re.I)
_JOINTS = re.compile(r"^(J\w*)\s*=\s*\(([^)]*)\)\s*$", re.I)
_MOVE = re.compile(r"^(MOV|MVS)\s+([A-Z]\w*)\s*(?:,\s*(" + NUMBER + r"))?\s*"
                   r"(?:TYPE\s+[\d,\s]+)?(?:WTH\s+M_OUT\s*\(\s*(\d+)\s*\)\s*=\s*([01]))?\s*$", re.I)
_OUT = re.compile(r"^M_OUT\s*\(\s*(\d+)\s*\)\s*=\s*([01])$", re.I)
#: instructions that change the flow: a straight-line reading cannot follow them
_FLOW = frozenset("""
    GOTO GOSUB IF THEN ELSE ELSEIF ENDIF FOR NEXT WHILE WEND SELECT CASE DEFAULT BREAK ON RETURN
    MVR MVR2 MVR3 MVC MVA MVSPL MXT
""".split())
#: the command words of MELFA-BASIC V/VI (the instruction lists of the CR750/CR800 manuals)
#: that a statement can start with; other words are refused as the controller refuses them
WORDS = frozenset("""
    MOV MVS MVR MVR2 MVR3 MVC MVA MVSPL MVTUNE MXT OVRD JOVRD SPD ACCEL CNT FINE FINEJ PREC TORQ
    JRC SERVO CMP CMPG OADL LOADSET BASE TOOL COLCHK COLLVL DEF DIM ACT DLY WAIT HLT END ERROR
    RESET CLR SKIP HOPEN HCLOSE OPEN CLOSE PRINT INPUT ON COM GOTO GOSUB RETURN IF THEN ELSE
    ELSEIF ENDIF FOR NEXT WHILE WEND SELECT CASE DEFAULT BREAK CALLP FPRM REM XLOAD XRUN XSTP
    XRST XCLR PRIORITY GETM RELM CHRSRCH FSC FSCTRG
""".split())
#: FL1 has three posture bits (FORMATS.md), FL2 four bits per axis for up to eight axes
FL1_MAX, FL2_MAX = 7, 0xFFFFFFFF


def _flag(text: str) -> int:
    """A flag as written: decimal, &H hexadecimal or &B binary."""
    text = text.strip()
    if re.fullmatch(r"&H[0-9A-F]+", text, re.I):
        return int(text[2:], 16)
    if re.fullmatch(r"&B[01]+", text, re.I):
        return int(text[2:], 2)
    if re.fullmatch(r"[-+]?\d+", text):
        return int(text)
    raise Refused(f"cannot read the flag {text[:20]!r}")


def _flags(text: str) -> tuple[int, int]:
    """(FL1, FL2) of ``(FL1,FL2)``; Refused where a flag is outside its bits."""
    parts = text.split(",")
    if len(parts) > 2:
        raise Refused("a position has two flags, (FL1,FL2)")
    fl1 = _flag(parts[0])
    fl2 = _flag(parts[1]) if len(parts) > 1 else 0
    if not 0 <= fl1 <= FL1_MAX:
        raise Refused(f"FL1 {fl1} is outside its bits: FL1 is 0..7 (RIGHT/LEFT, ABOVE/BELOW, "
                      "NONFLIP/FLIP)")
    if not 0 <= fl2 <= FL2_MAX:
        raise Refused(f"FL2 {fl2} is outside its bits: FL2 is 0..&HFFFFFFFF (four turn bits per axis)")
    return fl1, fl2


def _pose_of(v: list[float]) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = zyx_matrix(v[3], v[4], v[5])
    t[:3, 3] = np.array(v[:3]) * 1e-3
    return t


def references(text: str) -> list[str]:
    """The programs a MELFA program calls (``CallP "NAME"``), as file names ``NAME.prg``."""
    code = "\n".join(line.split("'")[0] for line in text.splitlines())
    return [m.group(1) + SUFFIX for m in re.finditer(r'CALLP\s+"(\w+)"', code, re.I)]


def parse(files: dict[str, str]) -> ParsedProgram:
    """Read a MELFA program and the programs it calls (``{file name: text}``, main first).

    Understood: numbered or unnumbered lines in any letter case, ``'`` and ``Rem`` comments,
    ``Tool``, ``Ovrd``, ``JOvrd``, ``Spd``, ``Cnt``, ``Accel``, ``Dly``, ``M_Out(n)=v``,
    ``Mov``/``Mvs`` to a position (with an approach distance ``, d`` along the tool's Z and
    ``Wth M_Out(n)=v``), ``CallP``, ``End``/``Hlt``; position variables ``P..=(X,Y,Z,A,B,C)
    (FL1,FL2)`` (FL2 decimal, ``&H`` or ``&B``) and joint variables ``J..=(J1,...,J6)`` in
    degrees. Other MELFA-BASIC instructions that do not move the robot (:data:`WORDS`) and
    assignments to other variables are skipped with a note.

    Raises InputError naming ``file:line`` for what the controller refuses — a word that is
    no MELFA-BASIC instruction (``Msv P1``), a control character, a line over 127 characters,
    a move without a position, Spd or Dly of zero or below (Dly: below zero), Accel outside
    0..100 (above 0), Ovrd or JOvrd outside 1..100, an output outside 1..4096, Cnt other than 0
    or 1, FL1 or FL2 beyond their bits, a number that is none (``nan``) or beyond a REAL, step
    numbers out of order or outside 1..32767, a called program that moves nothing — and for
    what a straight-line reading cannot follow (branches, loops, Mvr, Mvc). A program without
    ``Tool``, and a program or sub-program without ``End``, are read, with a fault each
    (``ParsedProgram.faults``: the check fails them).
    """
    names = list(files)
    if not names:
        raise InputError("no program to read", stage="read")
    reader = _Reader(files)
    reader.run(names[0])
    return reader.result()


class _Reader:
    """The state of a MELFA program as it is read, statement by statement (:func:`parse`): the
    moves so far, the settings in force (tool, Ovrd, JOvrd, Spd, Cnt, the wait and the output
    pending for the next move), and the programs being read (a CallP reads its callee)."""

    def __init__(self, files: dict[str, str]) -> None:
        self.files = files
        self.by_name = {k.upper(): k for k in files}
        self.moves: list[Instruction] = []
        self.notes: list[str] = []
        self.faults: list[tuple[str, str]] = []
        self.tool, self.tool_set = np.eye(4), False
        self.ovrd = self.jovrd = 1.0
        self.spd = float("nan")
        self.cnt = False
        self.wait = 0.0
        self.out: tuple[int, bool] | None = None
        self.stack: list[str] = []

    def result(self) -> ParsedProgram:
        main = next(iter(self.files))
        if not self.moves:
            raise InputError("the program has no Mov or Mvs move", file=main, stage="read")
        if not self.tool_set:
            self.faults.insert(0, (f"{main}:1", "the program sets no Tool: the controller would move the TCP "
                                   "of whatever tool it holds to the positions (give Tool (X,Y,Z,A,B,C) before "
                                   "the first move)"))
        self.notes += left_over(self.out)
        return ParsedProgram(moves=self.moves, tool=self.tool, files=list(self.files), wait_end=self.wait,
                             notes=self.notes, faults=self.faults)

    def run(self, fname: str) -> None:
        """Read the program ``fname``: its variables, then its statements in order."""
        if fname in self.stack:
            raise InputError(f"the program calls itself ({' → '.join(self.stack + [fname])})",
                             file=fname, stage="read")
        self.stack.append(fname)
        code, positions, joints = _lines(fname, self.files[fname])
        ended = False
        for no, step, line in code:
            try:
                ended = self.statement(fname, no, step, line, positions, joints)
            except Refused as exc:
                raise _bad(fname, no, line, str(exc)) from None
            except (ValueError, IndexError):
                raise _bad(fname, no, line, "cannot read the value") from None
            if ended:
                break
        if not ended:
            last = code[-1][0] if code else 1
            self.faults.append((f"{fname}:{last}", "the program has no End after its last statement (the "
                                "writer ends every program, and every sub-program, with End)"))
        self.stack.pop()

    def statement(self, fname: str, no: int, step: str, line: str, positions: dict, joints: dict) -> bool:
        """Carry out one statement; True at End or Hlt. InputError for what the controller
        refuses or the check cannot follow; Refused for a value out of its range."""
        where = f"{fname}:{no}" + (f" step {step}" if step else "")
        up = line.upper()
        word = (re.match(r"[A-Z][A-Z0-9_]*", up) or re.match("", up)).group()
        args = line[len(word):]
        if word in ("END", "HLT") and up.strip() in ("END", "HLT"):
            return True
        handler = self._WORDS.get(word)
        if handler is not None:
            handler(self, fname, no, where, line, args)
        elif word == "CALLP":
            self.callp(fname, no, line)
        elif _OUT.match(line):
            m = _OUT.match(line)
            self.out = (port(m.group(1)), m.group(2) == "1")
        elif word in ("MOV", "MVS"):
            self.move(fname, no, where, line, word, args, positions, joints)
        elif re.match(r"^[PJ]\w*(\.\w+)?\s*=", up):
            raise _bad(fname, no, line, "positions and variables computed in the program cannot be checked")
        elif word in _FLOW:
            raise _bad(fname, no, line, "scanpost check reads straight-line programs of Mov and Mvs moves; "
                                        "this instruction is not supported")
        elif re.match(r"^[A-Z]\w*[$%!#&]?(\([^)]*\))?(\.\w+)?\s*=", up) or word in WORDS \
                or re.fullmatch(r"\*[A-Z]\w*", up):
            self.notes.append(f"{where}: {line[:40]} not used by the check")
        else:
            raise _bad(fname, no, line, f"{(line.split() or [''])[0][:20]!r} is not a MELFA-BASIC instruction")
        return False

    # -- one method per statement that sets something ---------------------------------------
    def tool_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        if self.moves:
            raise _bad(fname, no, line, "a tool change after the first move is not supported")
        m = re.match(r"^TOOL\s*\(([^)]*)\)$", line.upper())
        if not m:
            raise _bad(fname, no, line, "the tool must be given as (X,Y,Z,A,B,C)")
        v = numbers(m.group(1))
        if len(v) != 6:
            raise Refused("the tool is six numbers (X,Y,Z,A,B,C)")
        self.tool, self.tool_set = _pose_of(v), True

    def ovrd_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        self.ovrd = in_range("Ovrd", scalar(args), 1.0, 100.0, low_open=False) / 100.0

    def jovrd_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        self.jovrd = in_range("JOvrd", scalar(args), 1.0, 100.0, low_open=False) / 100.0

    def spd_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        self.spd = in_range("Spd", scalar(args), 0.0) * 1e-3

    def cnt_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        v = numbers(args)
        if v[0] not in (0, 1) or len(v) > 3:
            raise Refused("Cnt is Cnt 0, or Cnt 1 with up to two proximity distances")
        for d in v[1:]:
            in_range("a Cnt proximity distance", d, 0.0, low_open=False)
        self.cnt = v[0] == 1

    def dly_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        self.wait += in_range("Dly", scalar(args), 0.0, low_open=False)

    def accel_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        for k, part in enumerate(args.split(",") if args.strip() else []):
            if part.strip():
                in_range("Accel " + ("deceleration" if k else "acceleration"), scalar(part), 0.0, 100.0)
        self.notes.append(f"{where}: Accel not used by the check")

    def base_statement(self, fname: str, no: int, where: str, line: str, args: str) -> None:
        if any(float(x) for x in re.findall(NUMBER, line.upper())):
            raise _bad(fname, no, line, "a base other than the robot's own is not supported")

    _WORDS = {"TOOL": tool_statement, "OVRD": ovrd_statement, "JOVRD": jovrd_statement, "SPD": spd_statement,
              "CNT": cnt_statement, "DLY": dly_statement, "ACCEL": accel_statement, "BASE": base_statement}

    # -- calls and moves ------------------------------------------------------------------------
    def callp(self, fname: str, no: int, line: str) -> None:
        callee = self.by_name.get((line.split(None, 1)[1].strip().strip('"') + SUFFIX).upper())
        if callee is None:
            raise _bad(fname, no, line, "the called program is not among the files read")
        before = len(self.moves)
        self.run(callee)
        if len(self.moves) == before:
            raise _bad(fname, no, line, f"the called program {callee} has no Mov or Mvs move (an empty "
                                        "sub-program)")

    def move(self, fname: str, no: int, where: str, line: str, word: str, args: str, positions: dict,
             joints: dict) -> None:
        if not args.strip():
            raise _bad(fname, no, line, f"{line.split()[0]} without a position")
        m = _MOVE.match(line)
        if not m:
            raise _bad(fname, no, line, "cannot read this move (scanpost check reads Mov/Mvs to a "
                                        "position, with an optional approach distance and Wth M_Out)")
        target = m.group(2).upper()
        kind = "joint" if word == "MOV" else "linear"
        pose = q = flags = None
        if target in positions:
            v, flags = positions[target]
            pose = _pose_of(v)
            if m.group(3) is not None:  # approach distance along the tool's Z
                back = np.eye(4)
                back[2, 3] = scalar(m.group(3)) * 1e-3
                pose = pose @ back
        elif target in joints:
            if kind == "linear":
                raise _bad(fname, no, line, "a linear move to a joint position")
            q = joints[target]
        else:
            raise _bad(fname, no, line, f"{target} is not defined")
        if kind == "linear" and not np.isfinite(self.spd):
            raise _bad(fname, no, line, "no Spd is set before this linear move")
        output = self.out if m.group(4) is None else (port(m.group(4)), m.group(5) == "1")
        self.moves.append(Instruction(kind, target, where, pose=pose, joints=q, flags=flags,
                                      speed=self.spd * self.ovrd if kind == "linear" else float("nan"),
                                      blend=bool(self.cnt), output=output, override=self.ovrd * self.jovrd,
                                      wait=self.wait))
        self.out, self.wait = None, 0.0


def _bad(fname: str, no: int, line: str, what: str) -> InputError:
    return InputError(f"{what}: {line[:60]!r}", file=f"{fname}:{no}", stage="read")


def _lines(fname: str, text: str) -> tuple[list[tuple[int, str, str]], dict, dict]:
    """The code lines of a program text ((line number, step number or "", the statement), in
    order) and its variables: positions ``{NAME: (values, flags or None)}`` and joint
    positions ``{NAME: (6,) rad}``. InputError at a line the controller refuses (too long,
    steps out of order, a character code cannot hold, a variable defined twice or unreadable)."""
    code: list[tuple[int, str, str]] = []
    positions: dict[str, tuple[list[float], tuple[int, int] | None]] = {}
    joints: dict[str, np.ndarray] = {}
    defined: dict[str, int] = {}  # the variable list's names → their lines
    last_step = 0
    for no, raw in enumerate(lines_of(text, fname), 1):
        line = raw.strip()
        if len(line) > MAX_LINE:
            raise InputError(f"the line is {len(line)} characters long; the controller takes at most "
                             f"{MAX_LINE}: {line[:40]!r}...", file=f"{fname}:{no}", stage="read")
        m = re.match(r"^(\d+)(?=\s|'|$)\s*(.*)$", line)
        step = ""
        if m:
            step, line = m.group(1), m.group(2)
            if not 1 <= int(step) <= MAX_STEP or int(step) <= last_step:
                raise InputError(f"step {int(step)} " + (f"after step {last_step}: the controller keeps "
                                 "the steps in the order of their numbers" if int(step) <= last_step
                                 else f"is outside 1..{MAX_STEP}"), file=f"{fname}:{no}", stage="read")
            last_step = int(step)
        line = line.split("'")[0].strip()
        if not line or re.match(r"REM\b", line, re.I):
            continue
        if (c := foreign(line)) is not None:
            raise InputError(f"a character MELFA-BASIC code cannot hold ({c!r}, U+{ord(c):04X}): "
                             f"{line[:60]!r}", file=f"{fname}:{no}", stage="read")
        pm, jm = _POSITION.match(line), _JOINTS.match(line)
        try:
            if (pm or jm) and not step:
                name = (pm or jm).group(1).upper()
                if name in defined:
                    raise Refused(f"{(pm or jm).group(1)} is defined twice (also at {fname}:{defined[name]})")
                defined[name] = no
            if pm:
                v = numbers(pm.group(2))
                if not 6 <= len(v) <= 8:
                    raise Refused("a position has six to eight numbers (X,Y,Z,A,B,C and L1,L2)")
                positions[pm.group(1).upper()] = (v, None if pm.group(3) is None else _flags(pm.group(3)))
                continue
            if jm:
                v = numbers(jm.group(2))
                if not 6 <= len(v) <= 8:
                    raise Refused("a joint position has six to eight numbers (J1..J6 and J7,J8)")
                joints[jm.group(1).upper()] = np.radians(v[:6])
                continue
        except Refused as exc:
            raise InputError(f"cannot read the position ({exc}): {line[:60]!r}", file=f"{fname}:{no}",
                             stage="read") from None
        code.append((no, step, line))
    return code, positions, joints


def read(files: dict[str, str]) -> ReadBack:
    """Read back a program (see :func:`parse`)."""
    return parse(files).readback()
