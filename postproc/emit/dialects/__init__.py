"""Controller languages: one module per dialect with its writer and its reader.

Each module has ``write(program: Program) -> dict[str, str]`` (file name → text; the first
entry is the main program, the one that goes to stdout) and ``read(files) -> ReadBack``.
MELFA, KRL, RAPID, TP and URScript also have ``parse(files) -> ParsedProgram``, the reader that ``read`` and
``scanpost check`` share: it takes what ``write`` produces and the usual hand edits of it
(other speeds, moved, added or removed points and lines, any letter case) and refuses, with the
file and line, what it does not understand. Writers and readers return data and do no I/O.
"""

from __future__ import annotations

import importlib
import math
import re
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ...errors import InputError
from ...resources import data_dir

#: --robot choice -> dialect module
BY_ROBOT = {"melfa": "melfa", "kuka": "krl", "abb": "rapid", "fanuc": "tp", "ur": "urscript", "robodk": "robodk"}


@runtime_checkable
class Dialect(Protocol):
    """A controller language: a module of this package. SUFFIX: its main file's suffix.
    write: the program's files (name → text, the main one first); read: what they hold."""

    SUFFIX: str

    def write(self, program, robot) -> dict[str, str]: ...

    def read(self, files: dict[str, str]) -> ReadBack: ...


@runtime_checkable
class CheckedDialect(Dialect, Protocol):
    """A dialect ``scanpost check`` reads: its reader (``parse``, the programs a program calls),
    the configuration flags of joint vectors, its name rules and the marks of its sub-programs;
    LINEAR_KEEPS_CONFIG: a linear move must arrive with its target's configuration flag."""

    LINEAR_KEEPS_CONFIG: bool

    def parse(self, files: dict[str, str]) -> ParsedProgram: ...

    def references(self, text: str) -> list[str]: ...

    def config_of(self, robot, q: np.ndarray) -> np.ndarray: ...

    def check_program_name(self, name: str, file: str | None = None) -> None: ...

    def is_part_of(self, text: str, main: str) -> bool: ...


def dialect(name: str) -> Dialect:
    """The dialect module for a --robot choice (melfa, kuka, abb, fanuc, ur, robodk) or a dialect name."""
    return importlib.import_module(f".{BY_ROBOT.get(name, name)}", __name__)


@dataclass(frozen=True)
class ReadBack:
    """What a reader finds in a program: the Cartesian targets in order (N, 4, 4; mm → m),
    their configuration flags (N, 2) as the dialect writes them, the linear speeds of the
    moves to them (N,; m/s, NaN for joint moves), the tool (4, 4; m), the outputs switched
    (target index, port, value), and the home joints (6,; rad)."""

    poses: np.ndarray
    flags: np.ndarray
    speeds: np.ndarray
    tool: np.ndarray
    outputs: list
    home: np.ndarray


@dataclass(frozen=True)
class Instruction:
    """One motion of a program as read, in program order.

    kind: "joint" or "linear". name: the position variable (``P12``, ``XP12``, ``JHome``) or
    ``line N`` for a target written in the motion line. where: ``file:line``. pose: (4, 4) TCP
    in the robot base frame, m, or None for a joint-space target. joints: (6,) rad for a
    joint-space target, else None. flags: the configuration as written (MELFA (FL1, FL2), KRL
    (S, T)) or None where the program gives none. speed: linear TCP speed, m/s (NaN where none
    is set), with the program override (MELFA Ovrd, KRL $OV_PRO) applied. blend: the move runs
    on through its end point (MELFA Cnt 1, KRL C_DIS). output: (port, value) switched when the
    move starts. override: fraction of the joint limits in effect (MELFA Ovrd × JOvrd, KRL
    $OV_PRO × BAS(#VEL_PTP)) — the main command's timing applies it to every move.
    wait: seconds the program waits before the move (MELFA Dly, KRL WAIT SEC).
    leading: a joint move's speed and acceleration of its leading joint, rad/s and rad/s²,
    where the program gives those instead of an override (URScript movej's v and a).
    """

    kind: str
    name: str
    where: str
    pose: np.ndarray | None = None
    joints: np.ndarray | None = None
    flags: tuple[int, int] | None = None
    speed: float = float("nan")
    blend: bool = False
    output: tuple[int, bool] | None = None
    override: float = 1.0
    wait: float = 0.0
    leading: tuple[float, float] | None = None


@dataclass(frozen=True)
class ParsedProgram:
    """A program as read: its motions in order, the tool (4, 4; flange → TCP, m) and the
    seconds waited after the last motion. files: the files read, main program first."""

    moves: list[Instruction]
    tool: np.ndarray
    files: list[str]
    wait_end: float = 0.0
    notes: list[str] = field(default_factory=list)
    #: what the controller takes but a scan program must not do: (``file:line``, problem)
    faults: list[tuple[str, str]] = field(default_factory=list)

    def readback(self) -> ReadBack:
        """The Cartesian targets, their flags and speeds, the outputs switched (index of the
        target whose move switches it, port, value) and the home joints."""
        cart = [m for m in self.moves if m.pose is not None]
        outputs, k = [], 0
        state: dict[int, bool] = {}  # outputs start off; setting a value again switches nothing
        for m in self.moves:
            if m.output is not None and state.get(m.output[0], False) != m.output[1]:
                state[m.output[0]] = m.output[1]
                if m.pose is not None:
                    outputs.append((k, *m.output))
            k += m.pose is not None
        home = next((m.joints for m in self.moves if m.joints is not None), np.full(6, np.nan))
        return ReadBack(poses=np.array([m.pose for m in cart]),
                        flags=np.array([m.flags for m in cart]),
                        speeds=np.array([m.speed if m.kind == "linear" else float("nan") for m in cart]),
                        tool=self.tool, outputs=outputs, home=home)


class Refused(ValueError):
    """A value the reader can name and the controller refuses; its message says why."""


#: a number as controllers write it: 12, -0.5, .5, 1.5E+02
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
#: the outputs a program may switch (MELFA M_Out(n), KRL $OUT[n]): the main command's
#: --output-port range, KRL's $OUT[1..4096]
OUTPUT_PORTS = (1, 4096)
#: the largest magnitude a controller's REAL holds (IEEE single precision, as KRL REAL)
REAL_LIMIT = 3.4e38


def scalar(text: str) -> float:
    """The number ``text`` (see NUMBER: no ``nan``, ``inf`` or ``1e999``); :class:`Refused`
    naming it otherwise."""
    text = text.strip()
    if not re.fullmatch(NUMBER, text):
        raise Refused(f"{text[:30]!r} is not a number")
    value = float(text)
    if not abs(value) <= REAL_LIMIT:
        raise Refused(f"{text[:30]} is beyond the range of a controller's REAL (±3.4E+38)")
    return value


def port(text: str) -> int:
    """The output number ``text`` within :data:`OUTPUT_PORTS`; :class:`Refused` otherwise."""
    n = int(text)
    lo, hi = OUTPUT_PORTS
    if not lo <= n <= hi:
        raise Refused(f"output {text.strip()[:12]} is outside {lo}..{hi}, the outputs scanpost writes "
                      "and checks")
    return n


def numbers(text: str) -> list[float]:
    """The comma-separated numbers of ``text``; :class:`Refused` if one is not a number."""
    return [scalar(p) for p in text.split(",")]


def in_range(name: str, value: float, low: float, high: float = math.inf,
             low_open: bool = True) -> float:
    """``value`` if ``low < value ≤ high`` (``low ≤ value`` with ``low_open=False``); a
    :class:`Refused` saying that the controller refuses it otherwise."""
    if (value <= low if low_open else value < low) or value > high:
        bound = (f"{'above' if low_open else 'at least'} {low:g}"
                 + ("" if high == math.inf else f" and at most {high:g}"))
        raise Refused(f"{name} {value:g} is refused by the controller: it must be {bound}")
    return value


#: control characters (Unicode Cc) other than tab, CR and LF
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")


def lines_of(text: str, fname: str) -> list[str]:
    """The lines of a program text (LF, CR LF or CR ends). Raises InputError naming
    ``fname:line`` at a control character (other than tab; DEL and C1 controls included),
    which the controllers refuse."""
    lines = re.split(r"\r\n|\n|\r", text)
    if lines and lines[-1] == "":
        lines.pop()
    for no, line in enumerate(lines, 1):
        found = _CONTROL.search(line)
        if found:
            raise InputError(f"a control character (0x{ord(found.group()):02X}) in the line, which the "
                             f"controller refuses: {line[:60]!r}", file=f"{fname}:{no}", stage="read")
    return lines


def left_over(out: tuple[int, bool] | None) -> list[str]:
    """The reader's note on an output set after the last move (none where nothing is left)."""
    return [] if out is None else [f"output {out[0]} set to {int(out[1])} after the last move: not part of any move"]


def pack_turns(a, b, c):
    """Three signed turn or quarter-turn counts (ints or int arrays) as one flag, four bits each
    in two's complement, ``a`` lowest: the turn flags of RAPID's confdata and TP's CONFIG, as the
    check compares them (bit by bit, :func:`postproc.offline.check._flags_match`)."""
    return (a & 0xF) | ((b & 0xF) << 4) | ((c & 0xF) << 8)


def unpack_turns(flag: int) -> tuple[int, int, int]:
    """The three signed counts of a :func:`pack_turns` flag."""
    return tuple(((int(flag) >> s) & 0xF) - (16 if (int(flag) >> s) & 0x8 else 0) for s in (0, 4, 8))


def one_line(text: str, ascii_only: bool = True) -> str:
    """``text`` as one line of a comment: every character that is not printable (controls, line
    breaks of any kind: CR, VT, FF, NEL, U+2028 …) and, with ``ascii_only``, every one beyond
    ASCII becomes '?'. What the input gives a program text cannot start a statement."""
    return "".join(c if c.isprintable() and (c < "\x7f" or not ascii_only) else "?" for c in text)


def foreign(code: str) -> str | None:
    """The first character of ``code`` (a line without its comment) outside "…" strings that
    is not ASCII, which neither controller reads in code (an undecodable byte reads as U+FFFD),
    or None."""
    found = re.search(r"[^\x00-\x7f]", re.sub(r'"[^"]*"', '""', code))
    return None if found is None else found.group()


def template(name: str) -> str:
    """Text of a program skeleton in the shipped templates/ folder."""
    return (data_dir("templates") / name).read_text()
