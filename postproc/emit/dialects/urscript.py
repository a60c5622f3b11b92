"""Universal Robots URScript (e-Series, PolyScope 5; ``name.script``): writer.

One function ``def name(): … end`` that the controller runs when the script is sent to it (a
PolyScope Script node that loads the file only defines it: call ``name()`` after it). ``set_tcp(p[x, y, z, rx, ry, rz])`` sets the scanner TCP on the tool
flange and ``set_payload(m, [cx, cy, cz])`` its load (kg, m). Positions are poses
``p[x, y, z, rx, ry, rz]`` of the TCP in the robot's base frame: metres, and the orientation as a
rotation vector (axis × angle, rad). Joint positions are lists of six angles, rad.

Moves: ``movej([q1, …, q6], a=…, v=…)`` to home and to every approach and link (the joints the IK
chose, so that the controller takes no branch of its own; a the acceleration and v the speed
of the leading joint, rad/s² and rad/s, the timing's override of the limits); ``movel(p[…],
a=…, v=…, r=…)`` along a pass, v the scan speed (m/s), a :data:`TOOL_ACCELERATION` (m/s²) and r
the blend radius (m): at most :data:`BLEND` and under half the distance to the targets either
side, so that no two blends overlap; 0 at the run-out end (an exact stop).

The scanner output: ``set_standard_digital_out(n, True)`` (``False``) written before the move
that starts where scanning starts (ends). Behind a blended move the controller runs it as the
TCP enters that move's blend radius, so the switching comes at most :data:`BLEND` before its
point (UR: I/O after a blended waypoint fires on the blend's entry: check on the controller).
Standard digital outputs are 0 to 7.

Unconfirmed (marked "check" in docs/programs.md): the longest function name the controller
takes (none is documented; :data:`NAME_LIMIT` is scanpost's), the blend entry as the I/O's
moment, and URScript's default tool acceleration as the one to write.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError
from ..program import Program, Step
from . import one_line
from .urscript_names import NAME_LIMIT, OUTPUTS, SUFFIX, check_program_name, program_name  # noqa: F401
from .urscript_read import parse, read, references  # noqa: F401 - the dialect's reader

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: movel keeps no configuration: the controller follows the line from where the arm is
LINEAR_KEEPS_CONFIG = False
#: the largest blend radius written, m
BLEND = 0.001
#: the tool acceleration of a linear move, m/s² (URScript's default for movel)
TOOL_ACCELERATION = 1.2


def config_of(robot, q: np.ndarray) -> np.ndarray:
    """(n, 2) zeros: a URScript pose carries no configuration flags."""
    return np.zeros((len(np.atleast_2d(q)), 2), dtype=np.int64)


def is_part_of(text: str, main: str) -> bool:
    """False: a URScript program is one file."""
    return False


def _num(x: float, digits: int = 6) -> str:
    return f"{round(float(x), digits) + 0.0:.{digits}f}"


def pose_text(pose: np.ndarray) -> str:
    """``p[x, y, z, rx, ry, rz]`` of a pose (4, 4; m): metres and a rotation vector, rad."""
    from scipy.spatial.transform import Rotation

    r = Rotation.from_matrix(pose[:3, :3]).as_rotvec()
    return "p[" + ", ".join(_num(v) for v in (*pose[:3, 3], *r)) + "]"


def joints_text(q: np.ndarray) -> str:
    return "[" + ", ".join(_num(v) for v in q) + "]"


def _blends(steps: list[Step]) -> list[float]:
    """The blend radius (m) of each step's move (0 where it is not blended)."""
    pts = [None if s.target is None else s.target.pose[:3, 3] for s in steps]
    out = []
    for i, s in enumerate(steps):
        if not s.blend or s.kind != "movel" or pts[i] is None:
            out.append(0.0)
            continue
        near = [float(np.linalg.norm(pts[i] - pts[j])) for j in (i - 1, i + 1)
                if 0 <= j < len(steps) and pts[j] is not None]
        r = min([BLEND] + [0.45 * d for d in near])
        out.append(math.floor(r * 1e5) / 1e5)  # to 0.01 mm, never above the bound
    return out


def _body(steps: list[Step], joint_speed: str) -> list[str]:
    lines: list[str] = []
    for step, r in zip(steps, _blends(steps)):
        if step.comment:
            lines.append(f"  # {one_line(step.comment)}")
        if step.output is not None:
            if step.delay:
                raise InputError("URScript: the trigger delay must be 0 here (the switching is moved along the "
                                 "path to a position of its own)", stage="program")
            p, value = step.output
            lines.append(f"  set_standard_digital_out({p}, {'True' if value else 'False'})")
        if step.kind == "home":
            lines.append(f"  movej({joints_text(step.q)}, {joint_speed})")
        elif step.kind == "movej":
            lines.append(f"  movej({joints_text(step.target.q)}, {joint_speed})")
        else:
            lines.append(f"  movel({pose_text(step.target.pose)}, a={TOOL_ACCELERATION:g}, "
                         f"v={_num(step.speed, 5)}, r={_num(r, 5)})")
    return lines


def write(program: Program, robot) -> dict[str, str]:
    """``{name.script: text}`` (``name`` = :func:`program_name`)."""
    name = program_name(program.name)
    s = program.settings
    if not OUTPUTS[0] <= s.output <= OUTPUTS[1]:
        raise InputError(f"URScript: the scanner output {s.output} is not a standard digital output "
                         f"({OUTPUTS[0]}..{OUTPUTS[1]}); give --output-port {OUTPUTS[0]}..{OUTPUTS[1]}",
                         stage="program")
    lim = robot.limits
    joint_speed = (f"a={_num(program.override * float(lim.acceleration.min()), 4)}, "
                   f"v={_num(program.override * float(lim.velocity.min()), 4)}")
    lines = [f"def {name}():"] + [f"  # {one_line(t)}" for t in program.header]
    lines.append(f"  set_tcp({pose_text(program.tool)})")
    if program.payload is not None:
        cog = ", ".join(_num(v) for v in program.payload.cog)
        lines.append(f"  # payload: {one_line(program.payload.name)}")
        lines.append(f"  set_payload({_num(program.payload.mass, 3)}, [{cog}])")
    lines.append(f"  set_standard_digital_out({s.output}, False)")
    lines += _body(program.steps, joint_speed)
    lines += [f"  set_standard_digital_out({s.output}, False)", "end"]
    return {name + SUFFIX: "\n".join(lines) + "\n"}
