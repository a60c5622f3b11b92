"""Controller languages: one module per dialect with its writer and its reader.

Each module has ``write(program: Program) -> dict[str, str]`` (file name → text; the first
entry is the main program, the one that goes to stdout) and ``read(files) -> ReadBack``.
MELFA and KRL also have ``parse(files) -> ParsedProgram``, the reader that ``read`` and
``scanpost check`` share: it takes what ``write`` produces and the usual hand edits of it
(other speeds, moved, added or removed points and lines, any letter case) and refuses, with the
file and line, what it does not understand. Writers and readers return data and do no I/O.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass, field

import numpy as np

#: --robot choice -> dialect module
BY_ROBOT = {"melfa": "melfa", "kuka": "krl", "robodk": "robodk"}


def dialect(name: str):
    """The dialect module for a --robot choice (melfa, kuka, robodk) or a dialect name."""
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


@dataclass(frozen=True)
class ParsedProgram:
    """A program as read: its motions in order, the tool (4, 4; flange → TCP, m) and the
    seconds waited after the last motion. files: the files read, main program first."""

    moves: list[Instruction]
    tool: np.ndarray
    files: list[str]
    wait_end: float = 0.0
    notes: list[str] = field(default_factory=list)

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


#: a number as controllers write it: 12, -0.5, .5, 1.5E+02
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def numbers(text: str) -> list[float]:
    """The comma-separated numbers of ``text``; ValueError if one is not a number."""
    parts = [p.strip() for p in text.split(",")]
    if not all(re.fullmatch(NUMBER, p) for p in parts):
        raise ValueError(text)
    return [float(p) for p in parts]


def template(name: str) -> str:
    """Text of a program skeleton in the shipped templates/ folder."""
    from ...resources import data_dir

    return (data_dir("templates") / name).read_text()
