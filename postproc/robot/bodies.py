"""The bodies of the collision model: the robot's links as capsules or boxes
(``robots/<model>/collision.yaml``, fitted to the published collision meshes by
``robots/make_collision.py``), the scanner's housing as boxes in the scanner frame
(:attr:`postproc.model.Scanner.body`) and the mount between the flange and the housing as a
capsule, both carried by the flange (:mod:`.collision` checks them)."""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

# yaml is imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")
_WARNED: set[str] = set()  # the robot models warned of having no collision model, once a process


@dataclass(frozen=True)
class Body:
    """One body of the robot or the tool: name, the link that carries it (0 base, 1..6; the
    tool bodies 6), kind "capsule" (dims: radius, length; centred, along z) or "box" (dims:
    x, y, z sizes; centred), its pose (4, 4) in its frame — the link's, or the flange's
    where ``on_flange`` (the scanner and its mount) —, and a bounding sphere (centre (3,) in
    that frame, radius), m."""

    name: str
    link: int
    kind: str
    dims: tuple
    pose: np.ndarray
    centre: np.ndarray
    radius: float
    on_flange: bool = False


def _capsule(name: str, link: int, a: np.ndarray, b: np.ndarray, r: float) -> Body:
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
    pose[:3, 3] = 0.5 * (a + b)
    return Body(name, link, "capsule", (r, length), pose, pose[:3, 3].copy(), 0.5 * length + r)


def robot_bodies(robot) -> list[Body]:
    """The capsules and boxes of ``robot``'s links (its folder's collision.yaml); none, with
    a warning, for a robot folder without one (then only the scanner is checked)."""
    import yaml

    path = Path(robot.folder) / "collision.yaml"
    if not path.is_file():
        if robot.name not in _WARNED:
            _WARNED.add(robot.name)
            log.warning("the robot model %r has no collision model (%s): its links are not checked for "
                        "collisions, only the scanner is", robot.name, path)
        return []
    names = ["base"] + [f"link_{i}" for i in range(1, 7)]
    out = []
    try:
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's where installed: 9× faster
        data = yaml.load(path.read_text(), Loader=loader)
        for link, caps in (data.get("links") or {}).items():
            if link not in names:
                raise InputError(f"unknown link {link!r}", file=str(path), stage="collision")
            for k, c in enumerate(caps):
                name = f"{link}" + (f" ({k + 1})" if len(caps) > 1 else "")
                out.append(_body_of(name, names.index(link), c))
    except InputError:
        raise
    except (OSError, yaml.YAMLError, AttributeError, TypeError, KeyError, ValueError) as exc:
        raise InputError(f"cannot read the collision model ({type(exc).__name__}: {str(exc)[:100]}): 'links' "
                         "maps base, link_1 … link_6 to lists of {box: {center, axes, size}} or {a, b, radius}, "
                         "in metres", file=str(path), stage="collision") from None
    return out


def _body_of(name: str, link: int, c: dict) -> Body:
    """One body of a link as collision.yaml gives it; ValueError for numbers that are not
    finite, sizes and radii not above zero, axes that are not a rotation."""
    def finite(value, shape) -> np.ndarray:
        arr = np.asarray(value, float)
        if arr.shape != shape or not np.isfinite(arr).all():
            raise ValueError(f"{name}: {value!r} is not {'×'.join(map(str, shape))} finite numbers")
        return arr

    if "box" in c:
        box = c["box"]
        pose = np.eye(4)
        pose[:3, :3] = finite(box["axes"], (3, 3)).T  # listed as the axes, each a column
        pose[:3, 3] = finite(box["center"], (3,))
        size = finite(box["size"], (3,))
        if not (size > 0).all() or not np.allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-3):
            raise ValueError(f"{name}: a box needs sizes above 0 and three unit axes at right angles")
        return Body(name, link, "box", tuple(size), pose, pose[:3, 3].copy(), 0.5 * float(np.linalg.norm(size)))
    radius = float(c["radius"])
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"{name}: the radius {radius!r} is not above 0")
    return _capsule(name, link, finite(c["a"], (3,)), finite(c["b"], (3,)), radius)


def tool_bodies(flange_to_scanner: np.ndarray, scanner) -> list[Body]:
    """The scanner's housing boxes and the mount (a capsule of 35 mm radius from the flange to
    the back of the housing, where that is in front of the flange), in the flange frame."""
    out = []
    backs = []
    for k, (centre, size) in enumerate(scanner.body):
        pose = flange_to_scanner @ _translation(centre)
        c = pose[:3, 3].copy()
        out.append(Body(f"scanner housing{'' if len(scanner.body) == 1 else f' {k + 1}'}", 6, "box",
                        tuple(float(s) for s in size), pose, c, 0.5 * float(np.linalg.norm(size)), on_flange=True))
        backs.append((flange_to_scanner @ np.r_[centre[0], centre[1], centre[2] - 0.5 * size[2], 1.0])[:3])
    if backs:
        back = min(backs, key=lambda p: float(np.linalg.norm(p)))
        if float(flange_to_scanner[:3, 2] @ back) > 1e-3:  # the housing starts ahead of the flange
            out.append(dataclasses.replace(_capsule("scanner mount", 6, np.zeros(3), back, 0.035), on_flange=True))
    return out


def _translation(v) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = v
    return out
