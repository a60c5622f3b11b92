"""KUKA KRL (KR C4): ``name.src`` + ``name.dat`` writer; its names are :mod:`.krl_names`,
its reader :mod:`.krl_read` (both part of this dialect: ``dialect("kuka")`` has them all).

Positions are E6POS in the robot base frame ($BASE the robot's own, {0}) with the scanner TCP
as $TOOL on the FLANGE frame; X, Y, Z in mm, A, B, C in degrees with R = Rz(A)·Ry(B)·Rx(C).
Status S: bit 0 the wrist centre behind axis 1 (overhead area), bit 1 A3 ≥ φ (φ the A3 angle
of the stretched arm; the usual pose has S = 2), bit 2 A5 ≤ 0. Turn T: bit i set where axis i+1 is
negative. The S bit definitions follow public summaries of the KUKA manual and are marked
"check" in FORMATS.md: verify on the controller before production use.

The program sets the scanner's payload (``$LOAD``: mass, centre of gravity and inertia axes on
the flange, principal moments) before the first motion; home is the program's own E6AXIS
``XSCANHOME`` (the controller's global ``XHOME`` stays untouched; the reader takes either).
Program and module names are KRL names (letters, digits, '_', starting with a letter, at most
24 characters) that are no KRL keyword, data type or system name (:data:`.krl_names.RESERVED`).

Moves: ``PTP`` to home and to approach poses (S and T select the configuration), ``LIN``
along passes with ``$VEL.CP`` in m/s and ``C_DIS`` approximation, the scanner output switched
by ``TRIGGER WHEN PATH=0 DELAY=d DO $OUT[n]=TRUE`` placed before the LIN that ends where the
scanned region starts (and ``=FALSE`` before the one that ends where it ends), DELAY in ms:
PATH=0 is the end point of the next motion, where DISTANCE=0/1 is read both ways in public
sources (FORMATS.md). Beyond
``max_positions`` the passes go into modules ``name1`` … called from the main program. On
stdout the ``.src`` carries its positions inline.
"""

from __future__ import annotations

from string import Template

import numpy as np

from ...robot.arm import posture
from ..program import Payload, Program, Step, split_runs, zyx_angles
from . import one_line, template
from .krl_names import check_program_name, is_part_of, module_name, part_of, program_name  # noqa: F401
from .krl_read import parse, read, references  # noqa: F401 - the dialect's reader, as ``dialect("kuka")``

#: the main file (its .dat beside it)
SUFFIX = ".src"
#: LIN ignores S and T: a linear move may arrive in another configuration than its target says
LINEAR_KEEPS_CONFIG = False
#: the program's home position, an E6AXIS in its .dat (not the controller's global XHOME)
HOME = "XSCANHOME"


def load_text(payload: Payload) -> str:
    """``$LOAD = {M ..,CM {X ..,Y ..,Z ..,A ..,B ..,C ..},J {X ..,Y ..,Z ..}}``: mass kg, the
    centre-of-gravity frame on the flange (mm, deg), principal moments of inertia kg·m²."""
    j = np.round(payload.inertia, 6) + 0.0
    return (f"$LOAD = {{M {payload.mass:.3f},CM {frame_text(payload.frame)},"
            f"J {{X {j[0]:.6f},Y {j[1]:.6f},Z {j[2]:.6f}}}}}")


def frame_text(pose: np.ndarray) -> str:
    """``{X ..,Y ..,Z ..,A ..,B ..,C ..}`` of a pose (4, 4) in metres."""
    r, p, w = np.round(zyx_angles(pose[:3, :3]), 4) + 0.0
    x, y, z = np.round(pose[:3, 3] * 1e3, 4) + 0.0
    return f"{{X {x:.4f},Y {y:.4f},Z {z:.4f},A {w:.4f},B {p:.4f},C {r:.4f}}}"


def status_turn(robot, q: np.ndarray) -> tuple[int, int]:
    """(S, T) of one joint vector (rad)."""
    s, t = config_of(robot, q[None])[0]
    return int(s), int(t)


def config_of(robot, q: np.ndarray) -> np.ndarray:
    """(n, 2) int: (S, T) of joint vectors q (n, 6) rad — the configuration, then the turns.
    S bit 1 is the joint criterion A3 ≥ φ, φ the A3 angle with the arm stretched (upper arm
    and the line elbow → wrist centre aligned)."""
    q = np.atleast_2d(q)
    front, _ = posture(robot, q)
    p = robot.opw
    phi = (-np.arctan2(p.a2, p.c3) - p.offset[2]) * p.sign[2]  # θ2 + θ3 + ψ3 = θ2: stretched
    s = (~front).astype(int) | ((q[:, 2] >= phi).astype(int) << 1) | ((q[:, 4] <= 0).astype(int) << 2)
    t = ((q < 0).astype(int) << np.arange(6)).sum(axis=1)
    return np.stack([s, t], -1)


def e6pos(pose: np.ndarray, s: int, t: int) -> str:
    return frame_text(pose)[:-1] + f",S {s},T {t},E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}"


def e6axis(q: np.ndarray) -> str:
    a = np.round(np.degrees(q), 4) + 0.0
    return "{" + ",".join(f"A{j + 1} {v:.4f}" for j, v in enumerate(a)) + \
        ",E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}"


def _body(steps: list[Step], robot, decl: list[str], inline: bool) -> list[str]:
    lines: list[str] = []
    vel = None
    n = 1
    for i, step in enumerate(steps):
        after = steps[i + 1] if i + 1 < len(steps) else None
        if step.comment:
            lines.append(f"; {one_line(step.comment)}")
        if step.kind == "home":
            lines.append(f"PTP {HOME}" if not inline else f"PTP {e6axis(step.q)}")
            continue
        s, t = status_turn(robot, step.target.q)
        name = f"XP{n}"
        n += 1
        value = e6pos(step.target.pose, s, t)
        if not inline:
            decl.append(f"DECL E6POS {name}={value}")
        where = value if inline else name
        if step.kind == "movej":
            lines.append(f"PTP {where}")
            continue
        if step.speed is not None and step.speed != vel:
            lines.append(f"$VEL.CP = {step.speed:.5f}")
            vel = step.speed
        if after is not None and after.output is not None:
            # the output belongs to the start of the next move, the end point of this one:
            # PATH=0 before this LIN fires there (unambiguous, unlike DISTANCE; FORMATS.md)
            p, v = after.output
            lines.append(f"TRIGGER WHEN PATH=0 DELAY={after.delay * 1e3:.0f} DO "
                         f"$OUT[{p}]={'TRUE' if v else 'FALSE'}")
        lines.append(f"LIN {where}" + (" C_DIS" if step.blend else ""))
    return lines


def write(program: Program, robot, inline: bool = False) -> dict[str, str]:
    """``{name.src: …, name.dat: …}`` (and modules beyond ``max_positions``); with
    ``inline`` one ``.src`` with the positions in the motion lines."""
    s = program.settings
    name = program_name(program.name)
    header = "\n".join(f"; {one_line(h)}" for h in program.header)
    src = Template(template("krl.src"))
    dat = Template(template("krl.dat"))
    home = f"DECL E6AXIS {HOME}={e6axis(program.home)}"
    load = "" if program.payload is None else (
        f"; payload: {one_line(program.payload.name)} on the flange (M kg, CM mm and deg, J kg*m2)\n"
        + load_text(program.payload))

    def render_src(nm: str, body: list[str], setup: bool = True, head: str = header) -> str:
        text = src.substitute(name=nm, header=head, tool=frame_text(program.tool), load=load,
                              override=f"{100 * program.override:.0f}", cdis="0.5",
                              port=s.output, body="\n".join(body))
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if not setup:  # a module: $TOOL, $BASE, $LOAD and the overrides are the caller's (global)
            keep = ("&", "DEF ", "END", ";", "PTP", "LIN", "$VEL", "TRIGGER")
            gone = ("; payload", "; $OV_PRO")  # the comments of statements a module leaves out
            lines = [ln for ln in lines if ln.startswith(keep) and not ln.startswith(gone)]
        return "\n".join(lines) + "\n"

    def render_dat(nm: str, decl: list[str]) -> str:
        return dat.substitute(name=nm, header=header, declarations="\n".join(decl)) + ""

    n_positions = sum(1 for st in program.steps if st.target is not None)
    if inline:
        return {name + ".src": render_src(name, _body(program.steps, robot, [], True))}
    if n_positions <= s.max_positions:
        decl = [home]
        body = _body(program.steps, robot, decl, False)
        return {name + ".src": render_src(name, body), name + ".dat": render_dat(name, decl)}
    groups = split_runs(program)
    files: dict[str, str] = {}
    calls = []
    for g, steps in enumerate(groups, 1):
        mod = module_name(name, g, len(groups))
        decl: list[str] = []
        files[mod + ".src"] = render_src(mod, _body(steps, robot, decl, False), setup=False,
                                         head=f"; {part_of(g, len(groups), name)}\n{header}")
        files[mod + ".dat"] = render_dat(mod, decl)
        calls.append(f"{mod}( )")
    main = ["; home", f"PTP {HOME}"] + calls + ["; home", f"PTP {HOME}"]
    return {name + ".src": render_src(name, main), name + ".dat": render_dat(name, [home]), **files}
