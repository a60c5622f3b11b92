"""Settings files (TOML): the scanner description.

A scanner file has one ``[scanner]`` table with lengths in millimetres::

    [scanner]
    name = "Kreon Zephyr II"
    laser_width_mm = 77.0      # Lopt, laser-line width at the standoff
    standoff_mm = 60.0         # d*, scanning distance
    distance_min_mm = 35.0     # admissible scanning-distance range
    distance_max_mm = 79.0
    fov_depth_mm = 115.0       # H, depth of the field of view
    overlap = 0.15             # wanted overlap, fraction of the laser width
    frame_rate_hz = 30.0
    noise_threshold_mm = 0.015
    line_pitch_mm = 1.0        # laser lines 1 mm apart: scan speed = 30 mm/s
    mass_kg = 0.5              # the payload the programs set (KRL $LOAD, MELFA LoadSet)
    cog_mm = [0.0, 0.0, -45.0] # its centre of gravity in the scanner frame (below)
    inertia_kgm2 = [0, 0, 0]   # principal moments about it along the scanner axes (optional)
    fan_apex_mm = 60.0         # the laser fan's apex, behind C0 (or give the line's width
                               # laser_width_near_mm at C0 and/or laser_width_far_mm at H)
    camera_base_mm = 45.0      # triangulation base: the camera's offset from the laser plane
    camera_angle_deg = 30.0    # its line of sight to the driven point, against the beam
    camera_side = "+y"         # "+y", "-y" (scanner frame) or "both" (two cameras)
    camera_max_angle_deg = 80.0  # the camera sees the line on faces up to this angle
    noise_distance_mm = [0, 15, 30, 45, 60, 75, 90, 105, 115]   # noise table: distances from C0,
    noise_mm = [0.040, 0.026, 0.01675, 0.0115, 0.009, 0.013, 0.0205, 0.030, 0.038]  # σ there,
    noise_angle_deg = [0, 30, 45, 60, 75, 90]                   # and its growth with the view
    noise_factor = [1.0, 1.05, 1.15, 1.35, 1.8, 3.0]            # angle (multiplied in)

The housing, for the collision checks, is one or more boxes in the scanner frame (origin at
C0, z along the beam towards the part, x along the laser line)::

    [[scanner.body]]
    center_mm = [0.0, 0.0, -45.0]
    size_mm = [70.0, 110.0, 90.0]

Missing keys take the Zephyr II values of the paper (:class:`~postproc.model.Scanner`), its
housing an estimate.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib

from .errors import InputError
from .fileio import check_readable
from .model import Scanner

# file key -> (Scanner field, factor from file units to SI)
_SCANNER_KEYS = {
    "name": ("name", None),
    "laser_width_mm": ("laser_width", 1e-3),
    "standoff_mm": ("standoff", 1e-3),
    "distance_min_mm": ("distance_min", 1e-3),
    "distance_max_mm": ("distance_max", 1e-3),
    "fov_depth_mm": ("fov_depth", 1e-3),
    "overlap": ("overlap", 1.0),
    "frame_rate_hz": ("frame_rate", 1.0),
    "noise_threshold_mm": ("noise_threshold", 1e-3),
    "line_pitch_mm": ("line_pitch", 1e-3),
    "mass_kg": ("mass", 1.0),
    "fan_apex_mm": ("fan_apex", 1e-3),
    "camera_base_mm": ("camera_base", 1e-3),
    "camera_angle_deg": ("camera_angle", math.pi / 180),
    "camera_side": ("camera_side", None),
    "camera_max_angle_deg": ("camera_max_angle", math.pi / 180),
}
#: file key -> (Scanner field, factor) of the tables (lists of numbers)
_SCANNER_TABLES = {
    "noise_distance_mm": ("noise_distance", 1e-3),
    "noise_mm": ("noise_sigma", 1e-3),
    "noise_angle_deg": ("noise_angle", math.pi / 180),
    "noise_factor": ("noise_factor", 1.0),
}
#: the line's width at the near (C0) and far (H) end of the field of view: they set fan_apex
_FAN_WIDTHS = ("laser_width_near_mm", "laser_width_far_mm")
CAMERA_SIDES = ("+y", "-y", "both")
#: file key -> (Scanner field, factor) of the three-number keys
_SCANNER_VECTORS = {
    "cog_mm": ("cog", 1e-3),
    "inertia_kgm2": ("inertia", 1.0),
}
#: the payload's bounds: mass (kg], centre of gravity within this of the scanner origin (m),
#: moments of inertia (kg·m²]
MASS_LIMIT, COG_LIMIT, INERTIA_LIMIT = 100.0, 1.0, 100.0


def read_toml(path: str | os.PathLike, stage: str) -> dict:
    """The parsed TOML file, or an InputError naming the file and the stage."""
    name = os.fspath(path)
    check_readable(name, stage, "TOML file")
    try:
        with open(name, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError("no such file", file=name, stage=stage) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the file ({exc})", file=name, stage=stage) from exc
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML ({exc})", file=name, stage=stage) from exc


def load_scanner(path: str | os.PathLike) -> Scanner:
    """Read a scanner TOML file (see the module docstring) and validate it."""
    name = os.fspath(path)
    data = read_toml(name, "scanner")
    table = data.get("scanner")
    if not isinstance(table, dict):
        raise InputError("no [scanner] table", file=name, stage="scanner")
    known = [*_SCANNER_KEYS, *_SCANNER_VECTORS, *_SCANNER_TABLES, *_FAN_WIDTHS]
    unknown = sorted(set(table) - set(known) - {"body"})
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in [scanner]; known keys: {', '.join(known)}",
                         file=name, stage="scanner")
    values: dict[str, object] = {}
    if "body" in table:
        values["body"] = _bodies(table["body"], name)
    for key, raw in table.items():
        if key in ("body", *_FAN_WIDTHS):
            continue
        if key in _SCANNER_TABLES:
            field, factor = _SCANNER_TABLES[key]
            if (not isinstance(raw, list) or not 2 <= len(raw) <= 1000 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in raw)):
                raise InputError(f"{key} must be a list of 2 to 1000 numbers, not {raw!r}", file=name,
                                 stage="scanner")
            values[field] = tuple(float(x) * factor for x in raw)
            continue
        if key in _SCANNER_VECTORS:
            field, factor = _SCANNER_VECTORS[key]
            if (not isinstance(raw, list) or len(raw) != 3 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in raw)):
                raise InputError(f"{key} must be three numbers, not {raw!r}", file=name, stage="scanner")
            values[field] = tuple(float(x) * factor for x in raw)
            continue
        field, factor = _SCANNER_KEYS[key]
        if factor is None:
            if not isinstance(raw, str):
                raise InputError(f"{key} must be a string", file=name, stage="scanner")
            if not raw.isprintable() or not 0 < len(raw) <= 100:
                raise InputError(f"{key} must be one line of 1 to 100 printable characters (it is written "
                                 f"into the programs' comments), not {raw[:40]!r}", file=name, stage="scanner")
            values[field] = raw
        else:
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                raise InputError(f"{key} must be a number, not {raw!r}", file=name, stage="scanner")
            values[field] = float(raw) * factor
    scanner = dataclasses.replace(Scanner(), **values)
    try:
        scanner = _fan_from_widths(scanner, {k: table[k] for k in _FAN_WIDTHS if k in table})
        validate_scanner(scanner)
    except InputError as exc:
        raise exc.located(file=name, stage="scanner") from None
    return scanner


def _fan_from_widths(s: Scanner, widths: dict) -> Scanner:
    """The scanner with ``fan_apex`` set from the line's width at the near end (C0) and/or
    the far end (H) of the field of view (file keys, mm); both must agree with Lopt at d*."""
    if not widths:
        return s
    for key, raw in widths.items():
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw) or raw < 0:
            raise InputError(f"{key} must be a length of 0 mm or more, not {raw!r}", stage="scanner")
    lopt, d, h = s.laser_width, s.standoff, s.fov_depth
    near, far = widths.get("laser_width_near_mm"), widths.get("laser_width_far_mm")
    if near is not None:
        near *= 1e-3
        if not near < lopt:
            raise InputError(f"laser_width_near_mm ({near * 1e3:g} mm) must be less than the laser width at the "
                             f"standoff ({lopt * 1e3:g} mm): a fan widens with the distance", stage="scanner")
        apex = d * near / (lopt - near)
    if far is not None:
        far *= 1e-3
        if near is None:
            if not (far > lopt and lopt * h >= far * d):
                raise InputError(f"laser_width_far_mm ({far * 1e3:g} mm) must be more than the laser width at the "
                                 f"standoff ({lopt * 1e3:g} mm), and at most {lopt * h / d * 1e3:g} mm (a fan whose "
                                 "apex is not ahead of C0)", stage="scanner")
            apex = (lopt * h - far * d) / (far - lopt)
        elif abs(s.laser_width * (apex + h) / (apex + d) - far) > 0.02 * far:
            raise InputError(f"laser_width_near_mm, laser_width_mm and laser_width_far_mm ({near * 1e3:g}, "
                             f"{lopt * 1e3:g} and {far * 1e3:g} mm at 0, {d * 1e3:g} and {h * 1e3:g} mm) are not "
                             "one straight fan", stage="scanner")
    return dataclasses.replace(s, fan_apex=apex)


def _bodies(raw: object, name: str) -> tuple:
    """The [[scanner.body]] boxes: ((centre, size), ...) in metres."""
    if not isinstance(raw, list) or not raw or not all(isinstance(b, dict) for b in raw):
        raise InputError("[[scanner.body]] must be one or more tables with center_mm and size_mm",
                         file=name, stage="scanner")
    out = []
    for i, box in enumerate(raw):
        unknown = sorted(set(box) - {"center_mm", "size_mm"})
        if unknown:
            raise InputError(f"unknown key {unknown[0]!r} in [[scanner.body]] {i + 1}; known: center_mm, "
                             "size_mm", file=name, stage="scanner")
        vals = []
        for key in ("center_mm", "size_mm"):
            v = box.get(key)
            if (not isinstance(v, list) or len(v) != 3 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)):
                raise InputError(f"[[scanner.body]] {i + 1}: {key} must be three numbers (mm)",
                                 file=name, stage="scanner")
            vals.append(tuple(float(x) * 1e-3 for x in v))
        out.append(tuple(vals))
    return tuple(out)


#: Scanner field -> (least, largest, file unit, factor from SI to it): what laser-line scanners
#: are, with room to spare; beyond, the planner's passes, lines or rays would be absurdly many
#: or the path meaningless.
SCANNER_RANGES = {
    "laser_width": (1e-3, 1.0, "mm", 1e3),
    "standoff": (1e-3, 2.0, "mm", 1e3),
    "distance_min": (1e-3, 3.0, "mm", 1e3),
    "distance_max": (1e-3, 3.0, "mm", 1e3),
    "fov_depth": (1e-3, 3.0, "mm", 1e3),
    "frame_rate": (0.1, 20000.0, "Hz", 1.0),
    "noise_threshold": (1e-7, 0.01, "mm", 1e3),
    "line_pitch": (1e-5, 0.1, "mm", 1e3),
    "fan_apex": (0.0, 2.0, "mm", 1e3),
    "camera_base": (1e-3, 1.0, "mm", 1e3),
    "camera_angle": (math.radians(1.0), math.radians(80.0), "deg", 180 / math.pi),
    "camera_max_angle": (math.radians(10.0), math.radians(90.0), "deg", 180 / math.pi),
}
#: table field -> (least, largest value, file unit, factor from SI)
TABLE_RANGES = {
    "noise_distance": (0.0, 3.0, "mm", 1e3),
    "noise_sigma": (1e-9, 0.01, "mm", 1e3),
    "noise_angle": (0.0, math.pi / 2, "deg", 180 / math.pi),
    "noise_factor": (0.0, 1000.0, "", 1.0),
}

#: the TCP speed while scanning, m/s: --scan-speed, or frame rate × line pitch
SCAN_SPEED_RANGE = (1e-4, 1.0)


def validate_scanner(s: Scanner) -> Scanner:
    """Check that the settings make sense together; return ``s`` or raise InputError."""
    for field, (lo, hi, unit, k) in SCANNER_RANGES.items():
        v = getattr(s, field)
        if not (math.isfinite(v) and lo <= v <= hi):
            raise InputError(f"{field} must be {lo * k:g} to {hi * k:g} {unit}, not {v * k:g} {unit}",
                             stage="scanner")
    if s.camera_side not in CAMERA_SIDES:
        raise InputError(f"camera_side must be one of {', '.join(map(repr, CAMERA_SIDES))}, not "
                         f"{s.camera_side!r}", stage="scanner")
    for field, (lo, hi, unit, k) in TABLE_RANGES.items():
        v = getattr(s, field)
        if not all(math.isfinite(x) and lo <= x <= hi for x in v):
            raise InputError(f"every value of {field} must be {lo * k:g} to {hi * k:g} {unit}".rstrip(),
                             stage="scanner")
    for a, b in (("noise_distance", "noise_sigma"), ("noise_angle", "noise_factor")):
        xs = getattr(s, a)
        if len(xs) != len(getattr(s, b)) or len(xs) < 2 or any(y <= x for x, y in zip(xs, xs[1:])):
            raise InputError(f"{a} must be increasing, and as many values as {b} (2 or more)", stage="scanner")
    if not (0.0 <= s.overlap <= 0.9):
        raise InputError(f"overlap must be a fraction from 0 to 0.9, not {s.overlap:g}", stage="scanner")
    if s.distance_min > s.distance_max:
        raise InputError(f"distance_min ({s.distance_min * 1e3:g} mm) exceeds distance_max "
                         f"({s.distance_max * 1e3:g} mm)", stage="scanner")
    if not (s.distance_min <= s.standoff <= s.distance_max):
        raise InputError(f"the standoff {s.standoff * 1e3:g} mm is outside the admissible "
                         f"scanning distance {s.distance_min * 1e3:g}–{s.distance_max * 1e3:g} mm",
                         stage="scanner")
    if not (math.isfinite(s.mass) and 0 < s.mass <= MASS_LIMIT):
        raise InputError(f"mass_kg must be above 0 and at most {MASS_LIMIT:g} kg, not {s.mass:g}",
                         stage="scanner")
    if not all(math.isfinite(x) and abs(x) <= COG_LIMIT for x in s.cog):
        raise InputError(f"cog_mm must be finite and within ±{COG_LIMIT * 1e3:g} mm of the scanner "
                         f"origin, not {[round(x * 1e3, 3) for x in s.cog]}", stage="scanner")
    if not all(math.isfinite(x) and 0 <= x <= INERTIA_LIMIT for x in s.inertia):
        raise InputError(f"inertia_kgm2 must be three moments from 0 to {INERTIA_LIMIT:g} kg·m², not "
                         f"{list(s.inertia)}", stage="scanner")
    for i, (centre, size) in enumerate(s.body):
        if not all(0 < x <= 2.0 for x in size) or not all(abs(x) <= 2.0 for x in centre):
            raise InputError(f"scanner body {i + 1}: sizes must be positive and the box within 2 m of the "
                             "scanner origin", stage="scanner")
        if centre[2] + 0.5 * size[2] > s.distance_min:
            raise InputError(f"scanner body {i + 1} reaches {1e3 * (centre[2] + 0.5 * size[2]):g} mm ahead of the "
                             f"scanner origin, into the field of view (from {s.distance_min * 1e3:g} mm)",
                             stage="scanner")
    return s
