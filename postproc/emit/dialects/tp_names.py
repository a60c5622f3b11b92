"""FANUC TP names and configuration strings (:mod:`.tp`): the program names the controller
takes, and the ``CONFIG`` of a position as the flags the check compares."""

from __future__ import annotations

import re

from ...errors import InputError
from . import pack_turns

SUFFIX = ".ls"
#: longest program name (R-30iB: 36 characters; older controllers 8 — check and lower it there)
NAME_LIMIT = 36


def program_name(name: str) -> str:
    """A TP program name from ``name`` (a part's file name): capitals, digits and '_', a letter
    first (``P`` put before), at most :data:`NAME_LIMIT`."""
    text = re.sub(r"[^A-Z0-9_]", "_", name.upper()) or "P"
    if not text[0].isalpha():
        text = "P" + text
    return text[:NAME_LIMIT]


def check_program_name(name: str, file: str | None = None, stage: str = "settings") -> None:
    """Raise InputError (naming ``file``) unless ``name`` can name a TP program: a capital
    letter, then capitals, digits or '_', at most :data:`NAME_LIMIT` characters."""
    if not re.fullmatch(r"[A-Z][A-Z0-9_]{0,%d}" % (NAME_LIMIT - 1), name):
        raise InputError(f"a FANUC program name is a capital letter, then capitals, digits or '_', at most "
                         f"{NAME_LIMIT} characters: {name!r} cannot be one; name the file {program_name(name)}"
                         f"{SUFFIX}, for instance", file=file, stage=stage)


def flags(noflip: bool, up: bool, front: bool, turns: tuple[int, int, int]) -> tuple[int, int]:
    """(configuration, turns) as the check compares them: 4 × T (front) + 2 × U (elbow up)
    + N (no flip); the turn numbers of J1, J4, J6 four bits each, two's complement, J1 lowest."""
    t1, t4, t6 = turns
    return 4 * int(front) + 2 * int(up) + int(noflip), pack_turns(t1, t4, t6)
