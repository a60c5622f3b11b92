"""Work cell: where the robot, the part and the scanner are, read from a TOML file.

Frames (DESIGN.md): the robot base frame is the reference; a cell file may place the base in
a world frame of its own, and then the part is given in that world. Poses in files are
``xyz_mm`` and ``rpy_deg`` with R = Rz(yaw)·Ry(pitch)·Rx(roll), the URDF convention.

The scanner frame has its origin at the scanner origin C0, z along the beam axis (from the
scanner towards the part) and x along the laser line. The TCP is on the beam axis at the
standoff d*: flange → TCP = mount · Trans(0, 0, d*).

A cell file::

    [robot]
    model = "rv-7frl"              # optional; --robot-model wins
    base_xyz_mm = [0, 0, 0]        # robot base in the cell's world
    base_rpy_deg = [0, 0, 0]
    home_deg = [0, 0, 90, 0, 90, 0]
    [part]
    place = "auto"                 # or "fixed" with xyz_mm / rpy_deg (part frame in the world)
    xyz_mm = [450, 0, 100]
    rpy_deg = [0, 0, 0]
    up = [0, 0, 1]                 # the part's up as it rests (part frame); --up wins
    table_up = [0, 0, 1]           # which way the table's top faces (part frame), for check;
                                   # default: up, else +z
    [scanner]
    mount_xyz_mm = [0, 0, 100]     # flange → scanner origin
    mount_rpy_deg = [0, 0, 0]
    [motion]
    approach_mm = 50               # approach and retract along the beam axis
    clearance_mm = 50              # between patches: the scanner this far above the part's top
    joint_margin_deg = 2           # keep this far from every joint limit
    max_joint_step_deg = 30        # continuity bound between neighbouring points
    singularity_deg = 5            # keep |θ5| (wrist) above this
    flip_laser = true              # allow turning the scanner 180° about its beam axis
    rise_always = false            # every crossing between runs rises to the clearance height
    [collision]
    clearance_mm = 5               # the robot and the scanner keep this far from the part,
                                   # the table and each other
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from ..config import read_toml
from ..errors import InputError


def pose(xyz: np.ndarray | list[float], rpy: np.ndarray | list[float]) -> np.ndarray:
    """(4, 4) pose from a translation (m) and roll, pitch, yaw (rad): R = Rz·Ry·Rx."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    out = np.eye(4)
    out[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                   [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                   [-sp, cp * sr, cp * cr]]
    out[:3, 3] = xyz
    return out


def translation(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


@dataclasses.dataclass(frozen=True)
class Motion:
    """Motion settings. approach: m. clearance: m, the height of the scanner origin above the
    part's top while it crosses from one patch to another. joint_margin, max_joint_step,
    singularity: rad. collision: m, how far the robot and the scanner keep from the part, the
    table and each other (the cell's [collision] clearance_mm). rise_always: every crossing
    between two runs rises to the clearance height, inside a patch too (the remedy for a
    linking move that came too near)."""

    approach: float = 0.05
    clearance: float = 0.05
    joint_margin: float = math.radians(2.0)
    max_joint_step: float = math.radians(30.0)
    singularity: float = math.radians(5.0)
    flip_laser: bool = True
    collision: float = 0.005
    rise_always: bool = False


@dataclasses.dataclass(frozen=True)
class Cell:
    """The work cell.

    robot_model: model name or None (the command line's choice). base: (4, 4) robot base in
    the world. part: (4, 4) part frame in the world, or None for automatic placement.
    up: (3,) the part's up as it rests, in the part frame, or None (the command line's).
    mount: (4, 4) flange → scanner origin, or None for the robot's default mount.
    home: (6,) rad or None for the robot's home. motion: :class:`Motion`. table_up: (3,)
    which way the table's top faces, part frame, or None (``up``, else +z): the collision
    check of ``scanpost check``. source: the file it was read from, for messages (or None).
    start: (3,) the automatic placement's first try (distance from axis 1 m, height m, turn
    rad), or None: the job sets it to the placement it found when it plans again.
    """

    robot_model: str | None = None
    base: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4))
    part: np.ndarray | None = None
    up: np.ndarray | None = None
    mount: np.ndarray | None = None
    home: np.ndarray | None = None
    motion: Motion = Motion()
    table_up: np.ndarray | None = None
    source: str | None = None
    start: np.ndarray | None = None

    def part_in_base(self) -> np.ndarray | None:
        """(4, 4) part frame in the robot base frame, or None when placed automatically."""
        return None if self.part is None else np.linalg.solve(self.base, self.part)


def rpy_of(rotation: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (rad) of a rotation, R = Rz(yaw)·Ry(pitch)·Rx(roll) (:func:`pose`'s
    convention); at pitch ±90° the roll is 0."""
    r = np.asarray(rotation, float)
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    if abs(r[2, 0]) < 1.0 - 1e-12:
        return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])
    return np.array([0.0, pitch, math.atan2(-r[0, 1], r[1, 1])])


def cell_toml(cell: Cell, robot_model: str, part: np.ndarray, mount: np.ndarray, up: np.ndarray | None,
              table_up: np.ndarray) -> str:
    """The text of a cell file (the module docstring's format) for ``cell`` with the robot
    ``robot_model``, the part fixed at ``part`` (part frame → robot base, (4, 4), m), the
    scanner mount ``mount`` (flange → scanner origin), the part's ``up`` (part frame; None
    for a plan of one surface) and the way the table's top faces (``table_up``)."""
    def v(x, fmt: str = ".6f") -> str:
        return "[" + ", ".join(format(0.0 if abs(float(a)) < 5e-13 else float(a), fmt) for a in x) + "]"

    world = cell.base @ part
    m = cell.motion
    lines = ["# Work cell written by scanpost --save-cell: the part fixed where the placement put it.",
             "[robot]", f'model = "{robot_model}"',
             f"base_xyz_mm = {v(cell.base[:3, 3] * 1e3)}",
             f"base_rpy_deg = {v(np.degrees(rpy_of(cell.base[:3, :3])), '.9f')}"]
    if cell.home is not None:
        lines.append(f"home_deg = {v(np.degrees(cell.home), '.9f')}")
    lines += ["", "[part]", 'place = "fixed"', f"xyz_mm = {v(world[:3, 3] * 1e3)}",
              f"rpy_deg = {v(np.degrees(rpy_of(world[:3, :3])), '.9f')}"]
    if up is not None:
        lines.append(f"up = {v(up, '.9f')}")
    lines.append(f"table_up = {v(np.asarray(table_up) / np.linalg.norm(table_up), '.9f')}")
    lines += ["", "[scanner]", f"mount_xyz_mm = {v(mount[:3, 3] * 1e3)}",
              f"mount_rpy_deg = {v(np.degrees(rpy_of(mount[:3, :3])), '.9f')}",
              "", "[motion]", f"approach_mm = {m.approach * 1e3:.6f}", f"clearance_mm = {m.clearance * 1e3:.6f}",
              f"joint_margin_deg = {math.degrees(m.joint_margin):.9f}",
              f"max_joint_step_deg = {math.degrees(m.max_joint_step):.9f}",
              f"singularity_deg = {math.degrees(m.singularity):.9f}",
              f"flip_laser = {'true' if m.flip_laser else 'false'}",
              f"rise_always = {'true' if m.rise_always else 'false'}",
              "", "[collision]", f"clearance_mm = {m.collision * 1e3:.6f}", ""]
    return "\n".join(lines)


def default_mount(tool_axis_is_x: bool, offset: float = 0.100) -> np.ndarray:
    """Flange → scanner origin for a Zephyr-like scanner on an adapter plate: the scanner
    origin ``offset`` out along the flange's tool axis, beam along that axis.

    tool_axis_is_x: True for KUKA, whose FLANGE frame has x out of the flange.
    """
    if tool_axis_is_x:  # Ry(90°): scanner z = flange x, scanner x = flange −z, y = y
        return pose((offset, 0.0, 0.0), (0.0, math.pi / 2, 0.0))
    return translation(0.0, 0.0, offset)


_SECTIONS = {
    "robot": {"model", "base_xyz_mm", "base_rpy_deg", "home_deg"},
    "part": {"place", "xyz_mm", "rpy_deg", "up", "table_up"},
    "scanner": {"mount_xyz_mm", "mount_rpy_deg"},
    "motion": {"approach_mm", "clearance_mm", "joint_margin_deg", "max_joint_step_deg", "singularity_deg",
               "flip_laser", "rise_always"},
    "collision": {"clearance_mm"},
}


#: (section, key) -> (least, largest, unit) of the cell's numbers
_NUMBER_RANGES = {
    ("motion", "approach_mm"): (0.0, 1000.0, "mm"),
    ("motion", "clearance_mm"): (0.0, 2000.0, "mm"),
    ("motion", "joint_margin_deg"): (0.0, 45.0, "°"),
    ("motion", "max_joint_step_deg"): (1e-3, 90.0, "°"),
    ("motion", "singularity_deg"): (0.0, 45.0, "°"),
    ("collision", "clearance_mm"): (0.0, 100.0, "mm"),
}
#: vector key -> (largest absolute value, unit)
_VECTOR_BOUNDS = {
    "base_xyz_mm": (1e5, "mm"), "xyz_mm": (1e5, "mm"), "mount_xyz_mm": (2000.0, "mm"),
    "base_rpy_deg": (360.0, "°"), "rpy_deg": (360.0, "°"), "mount_rpy_deg": (360.0, "°"),
    "home_deg": (720.0, "°"),
}


def load_cell(path: str | os.PathLike) -> Cell:
    """Read a cell TOML file (see the module docstring)."""
    name = os.fspath(path)
    data = read_toml(name, "cell")

    def err(msg: str) -> InputError:
        return InputError(msg, file=name, stage="cell")

    for section, table in data.items():
        if section not in _SECTIONS or not isinstance(table, dict):
            raise err(f"unknown section [{section}]; known: {', '.join(_SECTIONS)}")
        unknown = sorted(set(table) - _SECTIONS[section])
        if unknown:
            raise err(f"unknown key {unknown[0]!r} in [{section}]")

    def vec(section: str, key: str, n: int, default: list[float] | None) -> list[float] | None:
        value = data.get(section, {}).get(key, default)
        if value is None:
            return None
        if (not isinstance(value, list) or len(value) != n or
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
            raise err(f"[{section}] {key} must be a list of {n} numbers")
        bound = _VECTOR_BOUNDS.get(key)
        if bound is not None and max(abs(float(v)) for v in value) > bound[0]:
            raise err(f"[{section}] {key}: each value must be within ±{bound[0]:g} {bound[1]}")
        return [float(v) for v in value]

    def num(section: str, key: str, default: float) -> float:
        value = data.get(section, {}).get(key, default)
        lo, hi, unit = _NUMBER_RANGES[section, key]
        if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                or not lo <= value <= hi):
            raise err(f"[{section}] {key} must be a number from {lo:g} to {hi:g} {unit}, not {value!r}")
        return float(value)

    robot = data.get("robot", {})
    model = robot.get("model")
    if model is not None and not isinstance(model, str):
        raise err("[robot] model must be a string")
    base = pose(np.array(vec("robot", "base_xyz_mm", 3, [0, 0, 0])) * 1e-3,
                np.radians(vec("robot", "base_rpy_deg", 3, [0, 0, 0])))
    home = vec("robot", "home_deg", 6, None)
    place = data.get("part", {}).get("place", "auto")
    if place not in ("auto", "fixed"):
        raise err(f"[part] place must be \"auto\" or \"fixed\", not {place!r}")
    part = None
    if place == "fixed":
        if "xyz_mm" not in data.get("part", {}):
            raise err("[part] place = \"fixed\" needs xyz_mm (and optionally rpy_deg)")
        part = pose(np.array(vec("part", "xyz_mm", 3, None)) * 1e-3,
                    np.radians(vec("part", "rpy_deg", 3, [0, 0, 0])))
    mount = None
    sc = data.get("scanner", {})
    if "mount_xyz_mm" in sc or "mount_rpy_deg" in sc:
        mount = pose(np.array(vec("scanner", "mount_xyz_mm", 3, [0, 0, 0])) * 1e-3,
                     np.radians(vec("scanner", "mount_rpy_deg", 3, [0, 0, 0])))
    flip = data.get("motion", {}).get("flip_laser", True)
    if not isinstance(flip, bool):
        raise err("[motion] flip_laser must be true or false")
    rise = data.get("motion", {}).get("rise_always", False)
    if not isinstance(rise, bool):
        raise err("[motion] rise_always must be true or false")
    d = Motion()
    up = vec("part", "up", 3, None)
    if up is not None and not any(up):
        raise err("[part] up must not be all zero")
    table_up = vec("part", "table_up", 3, None)
    if table_up is not None and not any(table_up):
        raise err("[part] table_up must not be all zero")
    motion = Motion(approach=num("motion", "approach_mm", d.approach * 1e3) * 1e-3,
                    clearance=num("motion", "clearance_mm", d.clearance * 1e3) * 1e-3,
                    joint_margin=math.radians(num("motion", "joint_margin_deg", math.degrees(d.joint_margin))),
                    max_joint_step=math.radians(num("motion", "max_joint_step_deg", math.degrees(d.max_joint_step))),
                    singularity=math.radians(num("motion", "singularity_deg", math.degrees(d.singularity))),
                    flip_laser=flip, rise_always=rise,
                    collision=num("collision", "clearance_mm", d.collision * 1e3) * 1e-3)
    return Cell(robot_model=model, base=base, part=part, up=None if up is None else np.array(up), mount=mount,
                home=None if home is None else np.radians(home), motion=motion,
                table_up=None if table_up is None else np.array(table_up), source=name)
