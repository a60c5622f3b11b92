"""RoboDK: a Python program that builds the scan program in a RoboDK station through the
``robodk`` package's API (robolink): targets, a program with MoveJ/MoveL, setSpeed and
setDO for the trigger. Poses are mm with the TCP in the robot base frame; the tool is set
on the program. Every string from user input is written with ``repr`` (it is Python source).
The reader runs the script against a recording stand-in for robolink.

Exact stops are ``setRounding(-1)``, robolink's "best accuracy, point to point" value (a
rounding of 0 is blending to RoboDK's post-processors: ABB ``z0``, Fanuc ``CNT0``); home is a
joint target (``AddTarget`` + ``setAsJointTarget`` + ``setJoints``). robolink has no payload
instruction for programs (``Item.setParamRobotTool`` feeds the accuracy model of calibrated
robots only): the scanner's payload is a comment for the controller's tool data.
"""

from __future__ import annotations

import sys
import types
from string import Template

import numpy as np

from ..program import Payload, Program
from . import ReadBack, one_line, template

# robodk is optional (the test extra): imported where it is used

SUFFIX = ".py"
#: blending radius along the passes (mm), as MELFA Cnt and KRL C_DIS
BLEND_MM = 0.5
#: setRounding's value for an exact stop (robolink: -1, no rounding)
EXACT = -1


def _rows(pose: np.ndarray) -> list[list[float]]:
    t = np.array(pose, float)
    t[:3, 3] *= 1e3
    return (np.round(t, 9) + 0.0).tolist()


def write(program: Program, robot=None) -> dict[str, str]:
    """``{name.py: source}``."""
    targets, steps = [], []
    speed = None
    rounding = None
    for step in program.steps:
        blend = BLEND_MM if step.kind == "movel" and step.blend else EXACT
        if blend != rounding:  # joint moves and the run-out stop exactly
            steps.append(("rounding", blend))
            rounding = blend
        if step.kind == "home":
            steps.append(("home", None))
            continue
        targets.append((_rows(step.target.pose), np.round(np.degrees(step.target.q), 6).tolist()))
        if step.kind == "movel" and step.speed is not None and step.speed != speed:
            steps.append(("speed", round(step.speed * 1e3, 6)))
            speed = step.speed
        if step.output is not None:
            steps.append(("output", (step.output[0], int(step.output[1]))))
        steps.append((step.kind, len(targets) - 1))
    header = "\n".join(f"# {one_line(h, ascii_only=False)}" for h in program.header)
    payload = "" if program.payload is None else _payload_comment(program.payload)
    text = Template(template("robodk.py")).substitute(
        header=header, program_name=repr(program.name), payload=payload,
        part_file=repr(program.part),
        tool=repr(_rows(program.tool)), home=repr(np.round(np.degrees(program.home), 6).tolist()),
        targets=repr(targets), steps=repr(steps))
    compile(text, program.name + SUFFIX, "exec")  # it must be valid Python
    return {program.name + SUFFIX: text}


def _payload_comment(payload: Payload) -> str:
    """Comment lines with the scanner's payload (robolink has no instruction for it)."""
    x, y, z = np.round(payload.cog * 1e3, 2) + 0.0
    name = one_line(payload.name, ascii_only=False)
    return (f"# payload: {name}, {payload.mass:.3f} kg, centre of gravity X {x:.2f}, Y {y:.2f}, "
            f"Z {z:.2f} mm on the flange:\n# set it in the robot controller's tool data (robolink "
            "has no payload instruction for programs)")


class _Recorder:
    """A stand-in for robolink objects that records the calls made on them. Targets are
    numbered in the order they are created (``number``)."""

    def __init__(self, log: list, kind: str = "rdk", number: int = -1) -> None:
        self._log, self._kind, self.number = log, kind, number

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self._log.append((self._kind, self.number, name, args))
            if name == "AddTarget":
                count = sum(1 for k, _, n, _ in self._log if n == "AddTarget")
                return _Recorder(self._log, "target", count - 1)
            if name in ("Item", "AddProgram", "Parent"):
                return _Recorder(self._log, name)
            return True
        return call


def calls(files: dict[str, str]) -> list[tuple]:
    """Run the script with a recording robolink: the calls it makes, in order, as (object:
    "rdk", "target", "AddProgram", …; target number or -1; method; arguments). Needs the
    ``robodk`` package (a test dependency) for the script's ``Mat``."""
    import robodk.robomath  # noqa: F401 - the script's Mat comes from the real package

    log: list = []
    fake = types.ModuleType("robodk.robolink")
    fake.Robolink = lambda *a, **k: _Recorder(log)
    fake.ITEM_TYPE_ROBOT = 2
    saved = sys.modules.get("robodk.robolink")
    sys.modules["robodk.robolink"] = fake
    try:
        source = next(iter(files.values()))
        scope: dict = {"__name__": "__main__"}
        exec(compile(source, "robodk-program", "exec"), scope)
    finally:
        if saved is not None:
            sys.modules["robodk.robolink"] = saved
        else:
            del sys.modules["robodk.robolink"]
    return log


def read(files: dict[str, str]) -> ReadBack:
    """What the script asks RoboDK to do (see :func:`calls`): the Cartesian targets of the
    moves, the speeds, outputs, tool, and the home joints (the joint target's, or those of a
    MoveJ to a list of joints as older programs wrote it)."""
    log = calls(files)
    target_pose = {n: np.array(a[0].rows, float) for k, n, name, a in log
                   if k == "target" and name == "setPose"}
    joint_targets = {n for k, n, name, _ in log if k == "target" and name == "setAsJointTarget"}
    target_joints = {n: a[0] for k, n, name, a in log if k == "target" and name == "setJoints"}
    poses, speeds, outputs = [], [], []
    speed = float("nan")
    tool = np.eye(4)
    home = np.full(6, np.nan)
    for kind, _, name, args in log:
        if kind != "AddProgram":
            continue
        if name == "setPoseTool":
            tool = np.array(args[0].rows, float)
            tool[:3, 3] *= 1e-3
        elif name == "setSpeed":
            speed = float(args[0]) * 1e-3
        elif name == "setDO":
            outputs.append((len(poses), int(args[0]), bool(args[1])))
        elif name in ("MoveJ", "MoveL"):
            arg = args[0]
            if isinstance(arg, list) or arg.number in joint_targets:
                home = np.radians(arg if isinstance(arg, list) else target_joints[arg.number])
                continue
            t = target_pose[arg.number].copy()
            t[:3, 3] *= 1e-3
            poses.append(t)
            speeds.append(speed if name == "MoveL" else float("nan"))
    return ReadBack(poses=np.array(poses), flags=np.zeros((len(poses), 2)), speeds=np.array(speeds),
                    tool=tool, outputs=outputs, home=home)
