"""ABB RAPID names: the identifiers a module may have (:mod:`.rapid`)."""

from __future__ import annotations

import re

from ...errors import InputError

SUFFIX = ".mod"
#: longest identifier (RAPID overview: identifiers of up to 32 characters; check)
NAME_LIMIT = 32
#: the reserved words of RAPID (RAPID overview manual, "Reserved words"), which no name may be
RESERVED = frozenset("""
    ALIAS AND BACKWARD CASE CONNECT CONST DEFAULT DIV DO ELSE ELSEIF ENDFOR ENDFUNC ENDIF ENDMODULE
    ENDPROC ENDRECORD ENDTEST ENDTRAP ENDWHILE ERROR EXIT FALSE FOR FROM FUNC GOTO IF INOUT LOCAL
    MOD MODULE NOSTEPIN NOT NOVIEW OR PERS PROC RAISE READONLY RECORD RETRY RETURN STEP SYSMODULE
    TEST THEN TO TRAP TRUE TRYNEXT UNDO VAR VIEWONLY WHILE WITH XOR
""".split())


#: the names the module's own data and procedure have (:mod:`.rapid`): a module of one of
#: these names would clash with them
OWN = re.compile(r"^(?:MAIN|TSCAN|JSCANHOME|VSCAN\d*|TSCANON|TSCANOFF|P\d+|DO\d+)$", re.I)


def program_name(name: str) -> str:
    """A RAPID identifier from ``name`` (a part's file name): '_' for other characters, a
    letter first (``P`` put before), at most :data:`NAME_LIMIT`; ``_scan`` after a reserved word
    or one of the program's own names (:data:`OWN`)."""
    text = re.sub(r"[^A-Za-z0-9_]", "_", name) or "P"
    if not text[0].isalpha():
        text = "P" + text
    text = text[:NAME_LIMIT]
    return (text[:NAME_LIMIT - 5] + "_scan") if text.upper() in RESERVED or OWN.match(text) else text


def check_program_name(name: str, file: str | None = None, stage: str = "settings") -> None:
    """Raise InputError (naming ``file``) unless ``name`` can name a RAPID module: an
    identifier, no reserved word, and none of the names of the module's own data (:data:`OWN`)."""
    ok = re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,%d}" % (NAME_LIMIT - 1), name) and name.upper() not in RESERVED
    if not ok or OWN.match(name):
        fixed = program_name(name)
        raise InputError(f"a RAPID module name is a letter, then letters, digits or '_', at most {NAME_LIMIT} "
                         "characters, no reserved word, and none of the program's own names (main, tScan, "
                         f"vScan, p1, …): {name!r} cannot be one; name the file "
                         f"{fixed if not OWN.match(fixed) else fixed + '_scan'}{SUFFIX}, for instance",
                         file=file, stage=stage)
