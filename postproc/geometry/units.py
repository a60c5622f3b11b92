"""Length units of part files and the sizes a part may have."""

from __future__ import annotations

#: --units: the factor from a mesh file's unit to metres
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}
_UNIT_NAMES = {"mm": "millimetres", "cm": "centimetres", "m": "metres", "in": "inches"}
#: A part whose bounding-box diagonal falls outside this range (m) is taken as a unit error.
SIZE_RANGE = (0.010, 20.0)
#: --scale: the factor on a part file's coordinates, beside its units
SCALE_RANGE = (1e-6, 1e6)
