"""FANUC TP reader: an ASCII ``.ls`` as :mod:`.tp` writes it or edited by hand (:func:`parse`),
and the programs it calls, for the round trips and ``scanpost check``."""

from __future__ import annotations

import re

import numpy as np

from ...errors import InputError
from ..program import zyx_matrix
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
    port,
    scalar,
)
from .tp_names import SUFFIX, check_program_name, flags

#: the TB (time before) of a path output the check reads without a fault, s
TIME_BEFORE = 1.0
_LINE = re.compile(r"^\s*(\d+):\s*(.*?)\s*;\s*$")
_MOVE = re.compile(r"^(J|L)\s+P\[(\d+)(?::[^\]]*)?\]\s+(" + NUMBER + r")\s*(%|mm/sec|cm/min)\s+(FINE|CNT\s*\d+)"
                   r"(?:\s+(.*))?$", re.I)
_OPTION = re.compile(r"^(TB|DB)\s+(" + NUMBER + r")\s*(sec|mm)\s*,\s*DO\[(\d+)\]\s*=\s*(ON|OFF)$", re.I)
_DO = re.compile(r"^DO\[(\d+)(?::[^\]]*)?\]\s*=\s*(ON|OFF)$", re.I)
_TOOL = re.compile(r"^!UTOOL\s+(\d+)\s+([XYZWPR])\s+(" + NUMBER + r")\s*(mm|deg)$", re.I)
#: instructions that change the flow or move as a straight reading cannot follow
_FLOW = frozenset("IF SELECT JMP LBL FOR ENDFOR WAIT_DI RUN SKIP C A ELSE ENDIF".split())
#: instructions that neither move nor switch the scanner: read with a note
_QUIET = frozenset("MESSAGE UALM TIMER RSR R PR AR COL CALL_MACRO LOCK UNLOCK PAUSE ABORT".split())


def references(text: str) -> list[str]:
    """The programs a TP program calls (``CALL NAME``), as file names ``NAME.ls``."""
    return [m.group(1).upper() + SUFFIX for m in re.finditer(r"^\s*\d+:\s*CALL\s+(\w+)\s*;", text, re.M | re.I)]


def parse(files: dict[str, str]) -> ParsedProgram:
    """Read a TP program and the programs it calls (``{file name: text}``, main first).

    Understood: the sections ``/PROG``, ``/ATTR`` (``LINE_COUNT`` checked), ``/MN`` (numbered
    lines ending in ``;``), ``/POS`` (Cartesian positions with ``UF``, ``UT``, ``CONFIG``, X…R,
    or joint positions J1…J6) and ``/END``; in ``/MN``: remarks (``!``; the tool frame from
    ``!UTOOL n X … mm`` remarks as the writer gives them), ``//`` lines, ``UFRAME_NUM=0``,
    ``UTOOL_NUM=n``, ``PAYLOAD[n]``, ``OVERRIDE=n%``, ``DO[n]=ON|OFF``, ``WAIT t(sec)``,
    ``CALL NAME``, ``END``, and ``J``/``L P[n]`` moves in ``%``, ``mm/sec`` or ``cm/min`` with
    ``FINE``/``CNTn`` and a ``TB t sec,DO[n]=…`` or ``DB 0mm,DO[n]=…`` option.

    Raises InputError naming ``file:line`` for what the controller refuses (lines numbered
    out of order, a LINE_COUNT other than the lines', a position used but not defined or
    defined twice, a CONFIG that is none, a speed of 0 or below, % above 100, CNT above 100, an
    output outside 1..4096, a user frame other than 0) and what a straight reading cannot
    follow (branches, jumps, circular moves, offsets). A program that says no tool frame, and a
    TB beyond 1 s, are read with a fault."""
    names = list(files)
    if not names:
        raise InputError("no program to read", stage="read")
    reader = _Reader(files)
    reader.run(names[0])
    return reader.result()


def read(files: dict[str, str]) -> ReadBack:
    """Read back a program (see :func:`parse`)."""
    return parse(files).readback()


def _sections(fname: str, text: str) -> tuple[str, list[tuple[int, str]], dict]:
    """(the program's name, its /MN instructions (file line, text) in order, its positions
    {n: (pose (4, 4) or None, joints (6,) rad or None, flags or None, ut)})."""
    lines = lines_of(text, fname)
    if not lines or not re.match(r"^/PROG\s+\w+", lines[0].strip(), re.I):
        raise InputError("a TP program starts with /PROG name", file=f"{fname}:1", stage="read")
    name = lines[0].split()[1]
    check_program_name(name.upper(), file=f"{fname}:1", stage="read")
    marks = {ln.strip().split()[0].upper(): no for no, ln in enumerate(lines) if ln.strip().startswith("/")}
    for need in ("/MN", "/POS", "/END"):
        if need not in marks:
            raise InputError(f"the program has no {need} section (the file is cut short?)",
                             file=f"{fname}:{len(lines)}", stage="read")
    if not marks["/MN"] < marks["/POS"] < marks["/END"]:
        raise InputError("the sections are out of order (/MN, /POS, /END)", file=f"{fname}:{marks['/POS'] + 1}",
                         stage="read")
    count = None
    for no in range(1, marks["/MN"]):
        m = re.match(r"^\s*LINE_COUNT\s*=\s*(\d+)\s*;", lines[no], re.I)
        if m:
            count = int(m.group(1))
    code: list[tuple[int, str]] = []
    for no in range(marks["/MN"] + 1, marks["/POS"]):
        raw = lines[no]
        if not raw.strip():
            continue
        m = _LINE.match(raw)
        if not m:
            raise InputError(f"a /MN line is 'n:  instruction ;': {raw.strip()[:60]!r}", file=f"{fname}:{no + 1}",
                             stage="read")
        if int(m.group(1)) != len(code) + 1:
            raise InputError(f"line number {m.group(1)} after {len(code)}: the lines are numbered 1, 2, 3, …",
                             file=f"{fname}:{no + 1}", stage="read")
        if (c := foreign(m.group(2))) is not None:
            raise InputError(f"a character TP cannot hold ({c!r}, U+{ord(c):04X}): {raw.strip()[:60]!r}",
                             file=f"{fname}:{no + 1}", stage="read")
        code.append((no + 1, m.group(2)))
    if count is not None and count != len(code):
        raise InputError(f"LINE_COUNT = {count}, but /MN has {len(code)} lines", file=f"{fname}:1", stage="read")
    text_pos = "\n".join(lines[marks["/POS"] + 1:marks["/END"]])
    positions: dict = {}
    for m in re.finditer(r"P\[(\d+)(?::[^\]]*)?\]\s*\{(.*?)\}\s*;", text_pos, re.S):
        where = f"{fname}:{marks['/POS'] + 2 + text_pos[:m.start()].count(chr(10))}"
        n = int(m.group(1))
        if n in positions:
            raise InputError(f"P[{n}] is defined twice", file=where, stage="read")
        try:
            positions[n] = _position(m.group(2))
        except Refused as exc:  # named at the line of the field it is about, if it says which
            keys = ("CONFIG", "UF", "UT", "X", "Y", "Z", "W", "P", "R") + tuple(f"J{j}" for j in range(1, 7))
            key = next((k for k in keys if re.search(rf"\b{k}\b", str(exc))), None)
            at = re.search(rf"\b{key}\s*[:=]", m.group(2)) if key else None
            if at:
                start = marks["/POS"] + 2 + text_pos[:m.start(2) + at.start()].count(chr(10))
                where = f"{fname}:{start}"
            raise InputError(f"cannot read P[{n}] ({exc})", file=where, stage="read") from None
    return name, code, positions


def _position(body: str):
    """(pose or None, joints or None, flags or None, ut) of a /POS entry's body."""
    head = re.match(r"^\s*GP1\s*:", body, re.I)
    if not head or re.search(r"\bGP[2-9]\s*:", body, re.I):
        raise Refused("a position of group 1 (GP1) only is read")
    fields = dict((k.upper(), v.strip()) for k, v in re.findall(r"(\w+)\s*[:=][ \t]*('[^']*'|[^,\n]+)",
                                                                 body[head.end():]))
    uf, ut = fields.get("UF"), fields.get("UT")
    if uf is None or ut is None:
        raise Refused("a position gives UF and UT")
    if scalar(uf) != 0:
        raise Refused(f"user frame {uf}: only the World frame (UF : 0) is read")
    if "J1" in fields:
        if any(f"J{j}" not in fields for j in range(1, 7)):
            raise Refused("a joint position gives J1 to J6")
        q = [scalar(re.sub(r"\s*deg$", "", fields[f"J{j}"], flags=re.I)) for j in range(1, 7)]
        return None, np.radians(q), None, int(scalar(ut))
    values = []
    for k, unit in zip("XYZWPR", ("mm",) * 3 + ("deg",) * 3):
        text = fields.get(k)
        if text is None or not re.fullmatch(NUMBER + r"\s*" + unit, text, re.I):
            raise Refused(f"{k} is given in {unit}")
        values.append(scalar(re.sub(r"\s*" + unit + "$", "", text, flags=re.I)))
    t = np.eye(4)
    t[:3, :3] = zyx_matrix(values[3], values[4], values[5])
    t[:3, 3] = np.array(values[:3]) * 1e-3
    return t, None, _config(fields.get("CONFIG")), int(scalar(ut))


def _config(text: str | None):
    """The flags of ``'N U T, 0, 0, 0'``; Refused where it is none."""
    if text is None:
        raise Refused("a Cartesian position gives its CONFIG")
    m = re.fullmatch(r"'\s*([NF])\s*([UD])\s*([TB])\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*'", text, re.I)
    if not m:
        raise Refused(f"the CONFIG {text[:30]} is not 'N|F U|D T|B, t1, t4, t6'")
    turns = tuple(int(v) for v in m.groups()[3:])
    if any(not -8 <= t <= 7 for t in turns):
        raise Refused(f"the turn numbers {turns} are beyond what a joint turns")
    n, u, t = (g.upper() for g in m.groups()[:3])
    return flags(n == "N", u == "U", t == "T", turns)


class _Reader:
    """The state of a TP program as it is read (:func:`parse`): the moves so far, the tool
    frame in force, the overrides, the output and the wait pending for the next move."""

    def __init__(self, files: dict[str, str]) -> None:
        self.files = files
        self.by_name = {k.upper(): k for k in files}
        self.moves: list[Instruction] = []
        self.notes: list[str] = []
        self.faults: list[tuple[str, str]] = []
        self.tool_values: dict[tuple[int, str], float] = {}
        self.utool: int | None = None
        self.override = 1.0
        self.out: tuple[int, bool] | None = None
        self.wait = 0.0
        self.stack: list[str] = []

    def result(self) -> ParsedProgram:
        main = next(iter(self.files))
        if not self.moves:
            raise InputError("the program has no J or L move", file=main, stage="read")
        tool = self._tool()
        if tool is None:
            self.faults.insert(0, (f"{main}:1", f"the program says no tool frame: its positions are for UTOOL "
                                   f"{self.utool}, whose values the controller holds (give them in remarks "
                                   f"'!UTOOL n X … mm' … '!UTOOL n R … deg', as scanpost writes them)"))
        self.notes += left_over(self.out)
        return ParsedProgram(moves=self.moves, tool=np.eye(4) if tool is None else tool, files=list(self.files),
                             wait_end=self.wait, notes=self.notes, faults=self.faults)

    def _tool(self) -> np.ndarray | None:
        v = [self.tool_values.get((self.utool, k)) for k in "XYZWPR"]
        if self.utool is None or any(x is None for x in v):
            return None
        t = np.eye(4)
        t[:3, :3] = zyx_matrix(v[3], v[4], v[5])
        t[:3, 3] = np.array(v[:3]) * 1e-3
        return t

    def run(self, fname: str) -> None:
        if fname in self.stack:
            raise InputError(f"the program calls itself ({' → '.join(self.stack + [fname])})", file=fname,
                             stage="read")
        self.stack.append(fname)
        _, code, positions = _sections(fname, self.files[fname])
        for no, text in code:
            where = f"{fname}:{no}"
            try:
                if self.statement(fname, where, text, positions):
                    break
            except Refused as exc:
                raise InputError(f"{exc}: {text[:60]!r}", file=where, stage="read") from None
        self.stack.pop()

    def statement(self, fname: str, where: str, text: str, positions: dict) -> bool:
        """Carry out one instruction; True at END."""
        up = text.upper().strip()
        word = (re.match(r"[A-Z_]+", up) or re.match("", up)).group()
        if not up or up.startswith("//"):
            return False
        if up.startswith("!"):
            m = _TOOL.match(text.strip())
            if m:
                self.tool_values[(int(m.group(1)), m.group(2).upper())] = scalar(m.group(3))
            return False
        if up == "END":
            return True
        if m := re.fullmatch(r"UFRAME_NUM\s*=\s*(\d+)", up):
            if int(m.group(1)) != 0:
                raise Refused("user frame other than 0 (the World frame) is not supported")
        elif m := re.fullmatch(r"UTOOL_NUM\s*=\s*(\d+)", up):
            if self.moves and int(m.group(1)) != self.utool:
                raise Refused("a tool change after the first move is not supported")
            self.utool = int(in_range("UTOOL_NUM", float(m.group(1)), 1.0, 10.0, low_open=False))
        elif re.fullmatch(r"PAYLOAD\[\d+\]", up):
            self.notes.append(f"{where}: {text.strip()} not used by the check")
        elif m := re.fullmatch(r"OVERRIDE\s*=\s*(" + NUMBER + r")\s*%", up):
            self.override = in_range("OVERRIDE", scalar(m.group(1)), 0.0, 100.0) / 100.0
        elif m := _DO.match(up):
            self.out = (port(m.group(1)), m.group(2) == "ON")
        elif m := re.fullmatch(r"WAIT\s+(" + NUMBER + r")\s*\(SEC\)", up):
            self.wait += in_range("WAIT", scalar(m.group(1)), 0.0, 3.6e38, low_open=False)
        elif m := re.fullmatch(r"CALL\s+(\w+)", up):
            self.call(where, m.group(1))
        elif up[:2] in ("J ", "L "):
            self.move(where, text.strip(), positions)
        elif word in _FLOW or up.startswith(("C ", "A ")):
            raise Refused("scanpost check reads straight-line programs of J and L moves; this instruction is "
                          "not supported")
        elif word in _QUIET:
            self.notes.append(f"{where}: {text.strip()[:40]} not used by the check")
        else:
            raise Refused(f"{(text.split() or [''])[0][:20]!r} is not a TP instruction that scanpost check reads")
        return False

    def call(self, where: str, name: str) -> None:
        callee = self.by_name.get(name.upper() + SUFFIX.upper())
        if callee is None:
            raise Refused("the called program is not among the files read")
        before = len(self.moves)
        self.run(callee)
        if len(self.moves) == before:
            raise Refused(f"the called program {callee} has no J or L move (an empty sub-program)")

    def move(self, where: str, text: str, positions: dict) -> None:
        m = _MOVE.match(text)
        if not m:
            raise Refused("cannot read this move (scanpost check reads J/L P[n] speed FINE|CNTn, with a TB or "
                          "DB output option)")
        kind = "joint" if m.group(1).upper() == "J" else "linear"
        n = int(m.group(2))
        if n not in positions:
            raise Refused(f"P[{n}] is not defined")
        pose, q, flag, ut = positions[n]
        if self.utool is None:
            raise Refused("no UTOOL_NUM is set before the first move")
        if ut != self.utool:
            raise Refused(f"P[{n}] is taught with UT {ut}, the program runs UTOOL {self.utool}")
        speed, unit = scalar(m.group(3)), m.group(4).lower()
        term = m.group(5).upper().replace(" ", "")
        if term.startswith("CNT"):
            in_range("CNT", float(term[3:]), 0.0, 100.0, low_open=False)
        if kind == "joint":
            if unit != "%":
                raise Refused("a joint move's speed is given in %")
            pct = in_range("the joint speed", speed, 0.0, 100.0) / 100.0
            v, override = float("nan"), pct * self.override
        else:
            if unit == "%":
                raise Refused("a linear move's speed is given in mm/sec or cm/min")
            v = in_range("the linear speed", speed, 0.0) * (1e-3 if unit == "mm/sec" else 1e-2 / 60.0) * self.override
            override = self.override
            if q is not None:
                raise Refused(f"a linear move to the joint position P[{n}]")
        self.moves.append(Instruction(kind, f"P[{n}]", where, pose=pose, joints=q, flags=flag, speed=v,
                                      blend=term != "FINE" and term != "CNT0", output=self.out, override=override,
                                      wait=self.wait))
        self.out, self.wait = None, 0.0
        option = (m.group(6) or "").strip()
        if option:
            o = _OPTION.match(option)
            if not o:
                raise Refused(f"the motion option {option[:30]!r} is not read (scanpost check reads TB t sec,DO[n]=… "
                              "and DB 0mm,DO[n]=…)")
            amount = scalar(o.group(2))
            if o.group(1).upper() == "DB" and amount != 0:
                raise Refused("a DB output option is read at 0 mm (at the end point)")
            if o.group(1).upper() == "TB" and not 0 <= amount <= TIME_BEFORE:
                self.faults.append((where, f"the TB {amount:g} sec shifts the switching {amount:g} s before its "
                                           f"point (scanpost writes and checks 0 to {TIME_BEFORE:g} s)"))
            self.out = (port(o.group(4)), o.group(5).upper() == "ON")  # at the end point: where the next starts

