"""ABB RAPID (IRC5 / OmniCore, ``NAME.mod``): writer and reader.

One module ``MODULE NAME … ENDMODULE`` with its data and ``PROC main()``. Positions are
``robtarget`` constants in the robot base frame (``wobj0``): X, Y, Z in mm, the orientation a
unit quaternion [q1, q2, q3, q4] with q1 the scalar part (its first component other than 0
written positive), the arm configuration ``confdata`` [cf1, cf4, cf6, cfx] and no external
axes (9E9). cf1, cf4, cf6 are
the quarter turns of axes 1, 4 and 6 (⌊θ / 90°⌋, negative below 0°); cfx is 4 × (wrist centre
behind axis 1) + 2 × (wrist centre behind the lower arm, i.e. the elbow below the line axis
2 → wrist centre) + (axis 5 negative), as the RAPID reference manual's confdata table orders
it (marked "check" in docs/programs.md: verify on the controller before production use).

The scanner is the ``PERS tooldata`` :data:`TOOL` (robhold TRUE; its TCP on ``tool0``; its
load: mass kg, centre of gravity mm and inertia axes on the flange, principal moments kg·m²).
Home is the program's own ``jointtarget`` :data:`HOME` (degrees), reached by ``MoveAbsJ``.
Approach and linking moves are ``MoveJ … vmax, fine`` (exact stops, as the timing times them),
the passes ``MoveL`` with a ``speeddata`` of the scan speed (TCP mm/s) and ``z0`` along a pass,
``fine`` at its run-out end. ``ConfJ \\On`` (joint moves go to the configuration written),
``ConfL \\Off`` (linear moves keep the arm's). ``AccSet`` and ``VelSet`` carry the timing's
override: ``VelSet`` scales every programmed speed, so the program sets it to the override
before the joint moves of a pass and back to 100 before its linear moves.

The scanner output is the digital output signal ``do<n>`` (:func:`signal`; n =
``--output-port``: a name the cell's I/O configuration must define — ASSUMPTION, RAPID
addresses signals by name, not number). It is switched on the path: ``TriggIO`` (or
``TriggEquip`` with the trigger delay as its equipment lag, a positive lag switching early)
at distance 0 from the end point of the ``TriggL`` that ends where scanning starts (and ends).

Program names are RAPID identifiers: a letter, then letters, digits or '_', at most 32
characters, no reserved word (:data:`RESERVED`). The whole program is one module: RAPID has
no position count limit beyond the program memory, so ``--max-positions`` does not split it.
"""

from __future__ import annotations

import math

import numpy as np

from ...robot.arm import posture
from ..program import Payload, Program
from . import one_line, pack_turns, unpack_turns
from .rapid_names import NAME_LIMIT, RESERVED, SUFFIX, check_program_name, program_name  # noqa: F401
from .rapid_read import parse, read  # noqa: F401 - the dialect's reader, as ``dialect("abb")``

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: ConfL \Off: a linear move keeps the arm's configuration, whatever its target's confdata says
LINEAR_KEEPS_CONFIG = False
#: the scanner tool, the home position, the scan speed's speeddata (a number after it where a
#: program has several), the trigger data
TOOL, HOME, SPEED, TRIGGERS = "tScan", "jScanHome", "vScan", ("tScanOn", "tScanOff")
#: the zone along a pass (predefined: 0.3 mm path zone) and the speed of joint moves
ZONE, JOINT_SPEED = "z0", "vmax"
#: the external axes of a target: none
NO_AXES = "[9E9,9E9,9E9,9E9,9E9,9E9]"


def signal(output: int) -> str:
    """The digital output signal of the scanner trigger: ``do<n>``."""
    return f"do{output}"


def is_part_of(text: str, main: str) -> bool:
    """A RAPID program is one module: no other file is part of it."""
    return False


def references(text: str) -> list[str]:
    """The files a RAPID program needs beside it: none (one module)."""
    return []


def quaternion(rot: np.ndarray) -> np.ndarray:
    """(4,) [q1, q2, q3, q4] (scalar first) of a rotation matrix (3, 3), of the two signs the
    one whose first component that is not 0 (beyond 1e-9) is positive."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rot).as_quat()
    q = np.array([w, x, y, z])
    lead = q[np.flatnonzero(np.abs(q) > 1e-9)[0]]
    return -q if lead < 0 else q


def config_of(robot, q: np.ndarray) -> np.ndarray:
    """(n, 2) int of joint vectors q (n, 6) rad: (cfx, the quarter turns cf1, cf4, cf6 four
    bits each, two's complement, cf1 lowest) — the configuration, then the turns."""
    q = np.atleast_2d(q)
    front, elbow_up = posture(robot, q)
    cfx = 4 * (~front).astype(int) + 2 * (~elbow_up).astype(int) + (q[:, 4] < 0).astype(int)
    quarter = np.floor(q / (math.pi / 2)).astype(np.int64)
    turns = pack_turns(quarter[:, 0], quarter[:, 3], quarter[:, 5])
    return np.stack([cfx, turns], -1)


def turns_text(flag: int) -> str:
    """A turn flag of :func:`config_of` in the words of a robtarget's confdata."""
    return "cf1, cf4, cf6 = {}, {}, {}".format(*unpack_turns(flag))


def confdata(robot, q: np.ndarray) -> tuple[int, int, int, int]:
    """[cf1, cf4, cf6, cfx] of one joint vector (rad)."""
    front, elbow_up = posture(robot, q[None])
    cf1, cf4, cf6 = (int(math.floor(q[j] / (math.pi / 2))) for j in (0, 3, 5))
    return cf1, cf4, cf6, int(4 * (not front[0]) + 2 * (not elbow_up[0]) + (q[4] < 0))


def _num(x: float, digits: int) -> str:
    return f"{round(float(x), digits) + 0.0:.{digits}f}"


def _pose(pose: np.ndarray) -> str:
    """``[[x,y,z],[q1,q2,q3,q4]]`` of a pose (4, 4) in metres."""
    xyz = ",".join(_num(v, 3) for v in pose[:3, 3] * 1e3)
    return f"[[{xyz}],[{','.join(_num(v, 6) for v in quaternion(pose[:3, :3]))}]]"


def robtarget(pose: np.ndarray, conf: tuple[int, int, int, int]) -> str:
    return f"{_pose(pose)[:-1]},[{','.join(map(str, conf))}],{NO_AXES}]"


def tooldata(tool: np.ndarray, payload: Payload | None) -> str:
    """``[TRUE,[[x,y,z],[q..]],[mass,[cx,cy,cz],[aom],ix,iy,iz]]`` over two lines (the controller
    needs a mass above 0: without a payload, 0.001 kg at the flange)."""
    if payload is None:
        load = "[0.001,[0,0,0.001],[1,0,0,0],0,0,0]"
    else:
        cog = ",".join(_num(v, 2) for v in payload.cog * 1e3)
        aom = ",".join(_num(v, 6) for v in quaternion(payload.axes))
        ix, iy, iz = (_num(v, 6) for v in payload.inertia)
        load = f"[{_num(max(payload.mass, 0.001), 3)},[{cog}],[{aom}],{ix},{iy},{iz}]"
    return f"[TRUE,{_pose(tool)},\n    {load}]"  # the load on a line of its own


def speeddata(speed: float) -> str:
    """``[v_tcp mm/s, v_ori °/s, v_leax, v_reax]`` of a TCP speed in m/s (v_ori as v-speeds')."""
    return f"[{_num(speed * 1e3, 2)},500,5000,1000]"


def _comment(text: str) -> str:
    return "    ! " + one_line(text)


def write(program: Program, robot) -> dict[str, str]:
    """``{NAME.mod: text}`` (``NAME`` = :func:`program_name`)."""
    name = program_name(program.name)
    s = program.settings
    do = signal(s.output)
    ovr = f"{100 * program.override:.0f}"
    speeds: dict[float, str] = {}
    data: list[str] = []
    body: list[str] = []
    velset = None

    def vel(value: str) -> None:
        nonlocal velset
        if value != velset:
            body.append(f"    VelSet {value}, 5000;")
            velset = value

    n = 1
    for i, step in enumerate(program.steps):
        after = program.steps[i + 1] if i + 1 < len(program.steps) else None
        if step.comment:
            body.append(_comment(step.comment))
        if step.kind == "home":
            vel(ovr)
            body.append(f"    MoveAbsJ {HOME}\\NoEOffs, {JOINT_SPEED}, fine, {TOOL};")
            continue
        target = f"p{n}"
        n += 1
        data.append(f"  CONST robtarget {target} := {robtarget(step.target.pose, confdata(robot, step.target.q))};")
        if step.kind == "movej":
            vel(ovr)
            body.append(f"    MoveJ {target}, {JOINT_SPEED}, fine, {TOOL};")
            continue
        vel("100")
        if step.speed not in speeds:
            speeds[step.speed] = SPEED if not speeds else f"{SPEED}{len(speeds) + 1}"
        v, zone = speeds[step.speed], ZONE if step.blend else "fine"
        if after is not None and after.output is not None:  # switched at this move's end point
            p, value = after.output
            trig = TRIGGERS[0] if value else TRIGGERS[1]
            body.append(f"    TriggEquip {trig}, 0, {_num(-after.delay, 3)}\\DOp:={signal(p)}, {int(value)};"
                        if after.delay else f"    TriggIO {trig}, 0\\DOp:={signal(p)}, {int(value)};")
            body.append(f"    TriggL {target}, {v}, {trig}, {zone}, {TOOL};")
        else:
            body.append(f"    MoveL {target}, {v}, {zone}, {TOOL};")
    head = [f"MODULE {name}"] + [f"  ! {one_line(h)}" for h in program.header] + [
        "  ! positions: TCP in the robot base frame (wobj0), mm; orientation quaternion [q1 scalar, q2, q3, q4];",
        "  ! confdata [cf1, cf4, cf6, cfx]; the scanner tool tScan on tool0 (its load: kg, mm, kg*m2)",
        f"  ! the scanner trigger: digital output {do} (define it in the I/O configuration)",
    ]
    payload = [] if program.payload is None else [f"  ! payload: {one_line(program.payload.name)}"]
    decl = payload + [f"  PERS tooldata {TOOL} := {tooldata(program.tool, program.payload)};",
            f"  CONST jointtarget {HOME} := [[{','.join(_num(v, 4) for v in np.degrees(program.home))}],{NO_AXES}];"]
    decl += [f"  CONST speeddata {nm} := {speeddata(v)};" for v, nm in speeds.items()]
    decl += [f"  VAR triggdata {t};" for t in TRIGGERS]
    decl += data
    proc = ["  PROC main()", "    ConfJ \\On;", "    ConfL \\Off;", f"    AccSet {ovr}, 100;",
            f"    SetDO {do}, 0;"] + body + [f"    SetDO {do}, 0;", "  ENDPROC"]
    return {name + SUFFIX: "\n".join(head + decl + proc + ["ENDMODULE"]) + "\n"}


