"""URScript reader: a ``.script`` as :mod:`.urscript` writes it or edited by hand
(:func:`parse`), for the round trips and ``scanpost check``."""

from __future__ import annotations

import re

import numpy as np

from ...errors import InputError
from . import (
    Instruction,
    ParsedProgram,
    ReadBack,
    Refused,
    foreign,
    in_range,
    left_over,
    lines_of,
    scalar,
)
from .urscript_names import OUTPUTS, RESERVED

# scipy is imported where used: heavy to load, and `import postproc` stays fast

_DEF = re.compile(r"^def\s+([A-Za-z_]\w*)\s*\(\s*\)\s*:$")
_CALL = re.compile(r"^([A-Za-z_]\w*)\s*\((.*)\)$")
#: statements that change the flow or move as a straight reading cannot follow
_FLOW = frozenset("if elif else while for thread run kill return movec movep servoj speedl speedj "
                  "force_mode position_deviation_warning".split())
#: statements that neither move nor switch the scanner: read with a note
_QUIET = frozenset("textmsg popup set_gravity set_tool_voltage set_target_payload set_payload_cog "
                   "set_payload_mass sync".split())
#: the arguments of a move after its target, in their positional order
_MOVE_ARGS = ("a", "v", "t", "r")


def references(text: str) -> list[str]:
    """[]: a URScript program calls no other file."""
    return []


def parse(files: dict[str, str]) -> ParsedProgram:
    """Read a URScript program (``{file name: text}``; one file).

    Understood: ``def name():`` … ``end`` (one function, statements indented within it, and
    optionally a call of it after its ``end``), ``#`` comments, ``set_tcp(p[…])``,
    ``set_payload(m[, [cx, cy, cz]])``, ``set_standard_digital_out(n, True|False)``,
    ``sleep(t)``, ``movej([q1, …, q6] | p[…], a=…, v=…[, r=…])`` and ``movel(p[…], a=…, v=…[,
    r=…])``, their arguments given by name or in order (a, v, t, r).

    Raises InputError naming ``file:line`` for what the controller refuses (an acceleration
    or speed of 0 or below, a negative blend radius, an output outside 0..7, a pose or joint
    list not of six numbers) and what a straight reading cannot follow (branches, loops,
    threads, circular and process moves, moves timed by ``t``, variables)."""
    names = list(files)
    if not names:
        raise InputError("no program to read", stage="read")
    fname = names[0]
    reader = _Reader()
    lines = lines_of(files[fname], fname)
    for no, line in enumerate(lines, 1):
        where = f"{fname}:{no}"
        code = line.split("#", 1)[0].strip()
        if not code:
            continue
        try:
            bad = foreign(code)
            if bad is not None:
                raise Refused(f"the character {bad!r} outside a string")
            reader.statement(where, code)
        except Refused as exc:
            raise InputError(f"{exc}: {line.strip()[:60]!r}", file=where, stage="read") from None
    return reader.result(fname)


def read(files: dict[str, str]) -> ReadBack:
    """Read back a program (see :func:`parse`)."""
    return parse(files).readback()


def _split(text: str) -> list[str]:
    """The comma-separated arguments of ``text`` at the top level (not inside [ ] or ( ))."""
    out, depth, start = [], 0, 0
    for i, c in enumerate(text):
        depth += c in "[(" 
        depth -= c in "])"
        if depth < 0:
            raise Refused("unbalanced brackets")
        if c == "," and depth == 0:
            out.append(text[start:i].strip())
            start = i + 1
    if depth:
        raise Refused("unbalanced brackets")
    last = text[start:].strip()
    return out + [last] if last or out else out


def _six(text: str, what: str) -> np.ndarray:
    inner = text.strip()[1:-1] if text.strip().endswith("]") else ""
    values = [scalar(v) for v in inner.split(",")] if inner.strip() else []
    if len(values) != 6:
        raise Refused(f"{what} is not six numbers")
    return np.array(values)


def pose_of(text: str) -> np.ndarray:
    """(4, 4) of ``p[x, y, z, rx, ry, rz]`` (m, rotation vector in rad)."""
    from scipy.spatial.transform import Rotation

    text = text.strip()
    if not text.startswith("p["):
        raise Refused("a pose is written p[x, y, z, rx, ry, rz]")
    v = _six(text[1:], "the pose")
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(v[3:]).as_matrix()
    out[:3, 3] = v[:3]
    return out


class _Reader:
    """The state of a URScript program as it is read: the moves so far, the tool, the output
    and the wait pending for the next move, where in the function it is."""

    def __init__(self) -> None:
        self.moves: list[Instruction] = []
        self.notes: list[str] = []
        self.faults: list[tuple[str, str]] = []
        self.tool: np.ndarray | None = None
        self.out: tuple[int, bool] | None = None
        self.wait = 0.0
        self.name: str | None = None
        self.state = "before"  # before the def, inside it, after its end

    def result(self, fname: str) -> ParsedProgram:
        if self.state == "before":
            raise InputError("no 'def name():' in the program", file=fname, stage="read")
        if self.state == "inside":
            raise InputError(f"the function {self.name} has no 'end'", file=fname, stage="read")
        if not self.moves:
            raise InputError("the program has no movej or movel", file=fname, stage="read")
        if self.tool is None:
            self.faults.insert(0, (f"{fname}:1", "the program sets no TCP (set_tcp): its poses are for the TCP "
                                   "the controller holds, which the check cannot know"))
        self.notes += left_over(self.out)
        return ParsedProgram(moves=self.moves, tool=np.eye(4) if self.tool is None else self.tool,
                             files=[fname], wait_end=self.wait, notes=self.notes, faults=self.faults)

    def statement(self, where: str, code: str) -> None:
        if self.state == "before":
            m = _DEF.match(code)
            if not m:
                raise Refused("a URScript program starts with 'def name():'")
            if m.group(1) in RESERVED:
                raise Refused(f"{m.group(1)!r} is a reserved word")
            self.name, self.state = m.group(1), "inside"
            return
        if self.state == "after":
            if code.replace(" ", "") != f"{self.name}()":
                raise Refused(f"after the function's end only a call of it, {self.name}(), is read")
            return
        if code == "end":
            self.state = "after"
            return
        if code.startswith("def "):
            raise Refused("a function inside the program's function is not read")
        m = _CALL.match(code)
        word = m.group(1) if m else (re.match(r"[A-Za-z_]\w*", code) or re.match("", code)).group()
        if word in _FLOW:
            raise Refused("scanpost check reads straight-line programs of movej and movel; this statement is "
                          "not supported")
        if m is None:
            raise Refused("not a statement scanpost check reads (a variable or an expression)")
        args = _split(m.group(2))
        if word == "set_tcp":
            if len(args) != 1:
                raise Refused("set_tcp takes one pose")
            if self.moves and self.tool is not None:
                raise Refused("a TCP change after the first move is not supported")
            self.tool = pose_of(args[0])
        elif word == "set_payload":
            if not args or len(args) > 2:
                raise Refused("set_payload takes a mass and a centre of gravity")
            in_range("the payload", scalar(args[0]), 0.0, 1e3, low_open=False)
            self.notes.append(f"{where}: {code[:40]} not used by the check")
        elif word == "set_standard_digital_out":
            if len(args) != 2 or args[1] not in ("True", "False"):
                raise Refused("set_standard_digital_out takes an output number and True or False")
            n = scalar(args[0])
            if n != int(n) or not OUTPUTS[0] <= n <= OUTPUTS[1]:
                raise Refused(f"output {args[0]} is not a standard digital output ({OUTPUTS[0]}..{OUTPUTS[1]})")
            self.out = (int(n), args[1] == "True")
        elif word == "sleep":
            if len(args) != 1:
                raise Refused("sleep takes one time")
            self.wait += in_range("sleep", scalar(args[0]), 0.0, 3.6e38, low_open=False)
        elif word in ("movej", "movel"):
            self.move(where, word, args)
        elif word in _QUIET:
            self.notes.append(f"{where}: {code[:40]} not used by the check")
        else:
            raise Refused(f"{word[:20]!r} is not a statement scanpost check reads")

    def move(self, where: str, word: str, args: list[str]) -> None:
        if not args:
            raise Refused(f"{word} needs a target")
        given: dict[str, float] = {}
        for k, arg in enumerate(args[1:]):
            key, _, value = arg.partition("=")
            if not value:  # positional
                if k >= len(_MOVE_ARGS):
                    raise Refused(f"{word} takes a target and a, v, t, r")
                key, value = _MOVE_ARGS[k], arg
            key = key.strip()
            if key not in _MOVE_ARGS or key in given:
                raise Refused(f"{word} takes the arguments a, v, t and r, each once")
            given[key] = scalar(value)
        a = in_range("the acceleration a", given.get("a", 1.4 if word == "movej" else 1.2), 0.0)
        v = in_range("the speed v", given.get("v", 1.05 if word == "movej" else 0.25), 0.0)
        if given.get("t", 0.0) != 0.0:
            raise Refused("a move timed by t is not read (give a and v)")
        r = in_range("the blend radius r", given.get("r", 0.0), 0.0, 2.0, low_open=False)
        target = args[0].strip()
        pose = q = None
        if target.startswith("p["):
            pose = pose_of(target)  # finite: scalar() refuses nan, inf and numbers beyond a REAL
        elif target.startswith("["):
            if word == "movel":
                raise Refused("movel to a joint position")
            q = _six(target, "the joint position")
        else:
            raise Refused("the target is a pose p[…] or a joint list […] written out (no variables)")
        if word == "movej":
            kind, speed = "joint", float("nan")
        else:
            kind, speed = "linear", v
        self.moves.append(Instruction(kind, f"line {where.rsplit(':', 1)[1]}", where, pose=pose, joints=q,
                                      speed=speed, blend=r > 0, output=self.out, wait=self.wait,
                                      leading=(v, a) if kind == "joint" else None))
        self.out, self.wait = None, 0.0
