"""How the report writes a number."""

from __future__ import annotations

import math


def rounded(x: float | None, digits: int = 6) -> float | None:
    """A report number: rounded to ``digits``, or None where there is none (or it is not
    finite)."""
    return None if x is None or not math.isfinite(x) else float(round(x, digits))
