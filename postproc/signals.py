"""SIGINT and SIGTERM stop a run; where a library swallows the interrupt (trimesh imports its
optional modules under ``except BaseException``), the next checkpoint raises it again. Inside
a library that would also print what it swallowed (rtree's loader of its shared library),
the interrupt is not raised there but left to the next checkpoint."""

from __future__ import annotations

from .errors import Interrupted

_pending: int | None = None
#: where an interrupt is only remembered: code that swallows it and prints it (path parts)
_QUIET = ("/rtree/", "\\rtree\\")


def handler(signum: int, frame: object) -> None:
    """Signal handler: remember the signal and raise :class:`Interrupted` (not inside the
    code of ``_QUIET``: the next checkpoint raises it)."""
    global _pending
    _pending = signum
    f = frame
    while f is not None:
        if any(part in f.f_code.co_filename for part in _QUIET):
            return
        f = f.f_back
    raise Interrupted(signum)


def pending() -> int | None:
    """The signal received and not yet handled, if any."""
    return _pending


def checkpoint() -> None:
    """Raise :class:`Interrupted` if a signal came and was swallowed since."""
    if _pending is not None:
        raise Interrupted(_pending)


def clear() -> None:
    global _pending
    _pending = None
