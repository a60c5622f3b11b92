"""KRL names: what a program or module may be called (letters, digits, '_', starting with a
letter, at most 24 characters, and no KRL keyword, data type or system name), and the names
and marks of the modules of a program split beyond ``--max-positions``."""

from __future__ import annotations

import re

from ...errors import InputError

NAME_LIMIT = 24
#: KRL's keywords: those of the KRL grammar by J. Schlößin (LGPL; the ANTLR 4 port by
#: T. Everett in antlr/grammars-v4, krl/krl.g4), the spline and motion words of KSS 8
#: (SPLINE … SPTP, TIME_BLOCK, CONST_VEL, ON_ERROR_PROCEED) and the words of TRIGGER and
#: parameter lists (PATH, DISTANCE, ONSTART, IN, OUT, STEP)
KEYWORDS = frozenset("""
    AND ANIN ANOUT B_AND B_EXOR B_NOT B_OR BRAKE C_DIS C_ORI C_PTP C_VEL CASE CAST_FROM CAST_TO
    CIRC CIRC_REL CONST CONTINUE DECL DEF DEFAULT DEFDAT DEFFCT DELAY DO ELSE END ENDDAT ENDFCT
    ENDFOR ENDIF ENDLOOP ENDSWITCH ENDWHILE ENUM EXIT EXOR EXT EXTFCT FALSE FOR GLOBAL GOTO HALT
    IF IMPORT INTERRUPT IS LIN LIN_REL LOOP MAXIMUM MINIMUM NOT OR PRIO PTP PTP_REL PUBLIC REPEAT
    RETURN SEC SIGNAL STRUC SWITCH THEN TO TRIGGER TRUE UNTIL WAIT WHEN WHILE
    SPLINE ENDSPLINE SPL SLIN SCIRC SPTP PTP_SPLINE TIME_BLOCK CONST_VEL ON_ERROR_PROCEED
    PATH DISTANCE ONSTART IN OUT STEP
""".split())
#: the predefined data types (simple ones and the system's structures)
TYPES = frozenset("""
    INT REAL BOOL CHAR FRAME POS E6POS E3POS AXIS E6AXIS E3AXIS LOAD INERTIA FDAT PDAT LDAT
""".split())
#: names of the controller's own programs, data lists and functions that a program of the
#: same name would shadow: the system programs BAS, IR_STOPM, P00, SPS (sps.sub), CELL,
#: the usual built-in functions; the data lists $CONFIG, $MACHINE … cannot clash (a name
#: starts with a letter)
SYSTEM_NAMES = frozenset("""
    BAS IR_STOPM P00 SPS CELL MASREF_MAIN MASREF_USER
    ABS SQRT SIN COS TAN ACOS ATAN2 MIRROR INV_POS FORWARD INVERSE VARSTATE STRLEN
    CREAD CWRITE SREAD SWRITE COPEN CCLOSE CIOCTL PULSE
""".split())
#: the names a program or module must not have
RESERVED = KEYWORDS | TYPES | SYSTEM_NAMES


def check_program_name(name: str, file: str | None = None, stage: str = "settings") -> None:
    """Raise InputError (naming ``file``) unless ``name`` can name a KRL program: letters,
    digits and '_', starting with a letter, at most 24 characters, and not a KRL keyword,
    data type or system name (any letter case)."""
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,%d}" % (NAME_LIMIT - 1), name):
        raise InputError(f"a KRL program is named after its file: {name!r} cannot be one (the name "
                         f"must be letters, digits and '_', start with a letter, at most "
                         f"{NAME_LIMIT} characters)", file=file, stage=stage)
    if name.upper() in RESERVED:
        kind = ("a KRL keyword" if name.upper() in KEYWORDS else "a KRL data type"
                if name.upper() in TYPES else "the name of a program or function of the controller")
        raise InputError(f"a KRL program cannot be named {name!r}: it is {kind} (DEF {name}( ) would "
                         "not compile or would shadow it); choose another file name",
                         file=file, stage=stage)


def program_name(name: str) -> str:
    """A KRL program name from ``name`` (letters, digits and '_' from the part's file name):
    itself where it is one, else prefixed ``P_`` (``end`` → ``P_end``)."""
    name = name[:NAME_LIMIT]
    if not re.fullmatch(r"[A-Za-z]\w*", name) or name.upper() in RESERVED:
        name = ("P_" + re.sub(r"\W", "_", name))[:NAME_LIMIT]
    check_program_name(name)
    return name


def part_of(number: int, count: int, main: str) -> str:
    """The comment that marks module ``number`` of ``count`` of the program ``main``."""
    return f"module {number} of {count} of {main}"


def is_part_of(text: str, main: str) -> bool:
    """Whether a program text is a module of the program ``main`` (its mark in the first lines)."""
    return re.search(r"^; module \d+ of \d+ of " + re.escape(main) + r"$", "\n".join(text.splitlines()[:6]),
                     re.M | re.I) is not None


def module_name(main: str, number: int, count: int) -> str:
    """Name of module ``number`` of ``count`` of the program ``main``: ``main_01`` …, with as
    many digits as ``count`` needs (at least two), shortened to fit 24 characters."""
    digits = max(2, len(str(count)))
    name = f"{main[:NAME_LIMIT - 1 - digits]}_{number:0{digits}d}"
    check_program_name(name)
    return name
