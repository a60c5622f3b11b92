"""KUKA KRL reader: a ``.src`` with its ``.dat`` and the modules it calls, as written by
:mod:`.krl` or edited by hand (:func:`parse`), for the round trips and ``scanpost check``."""

from __future__ import annotations

import math
import re

import numpy as np

from ...errors import InputError
from ..program import zyx_matrix
from . import (
    NUMBER,
    Instruction,
    ParsedProgram,
    ReadBack,
    Refused,
    foreign,
    in_range,
    left_over,
    lines_of,
    port,
    scalar,
)
from .krl_names import TYPES, check_program_name

#: the TRIGGER DELAY, ms, that the check reads without a fault: the main command's
#: --trigger-delay range, either way
TRIGGER_DELAY_MS = 1000.0

#: a KRL value inside an aggregate: a number or a 'B0101' / 'H1F' literal
_VALUE = r"(" + NUMBER + r"|'[Bb][01]+'|'[Hh][0-9A-Fa-f]+')"
_FIELD = re.compile(r"([A-Za-z]\w*)\s+" + _VALUE)
#: a declaration of a position: DECL (GLOBAL) TYPE NAME (= {…})
_DECL = re.compile(r"^(?:DECL\s+)?(?:GLOBAL\s+)?(?:CONST\s+)?(E6POS|POS|FRAME|E6AXIS|AXIS)\s+(\w+)"
                   r"(?:\s*=\s*(\{[^{}]*\}))?$", re.I)
#: a line that starts like one (a declaration of a position that the rule above must read)
_DECL_START = re.compile(r"^(?:DECL\s+)?(?:GLOBAL\s+)?(?:CONST\s+)?(E6POS|POS|FRAME|E6AXIS|AXIS)\b", re.I)
_EXTERNAL = tuple(f"E{i}" for i in range(1, 7))
_AXES = tuple(f"A{i}" for i in range(1, 7))
#: the components each position type has
_FIELDS = {"E6POS": ("X", "Y", "Z", "A", "B", "C", "S", "T", *_EXTERNAL),
           "POS": ("X", "Y", "Z", "A", "B", "C", "S", "T"),
           "FRAME": ("X", "Y", "Z", "A", "B", "C"),
           "E6AXIS": (*_AXES, *_EXTERNAL),
           "AXIS": _AXES}
#: bits of Status and Turn: S has 3 (0..7), T one per axis (0..63)
_BITS = {"S": 7, "T": 63}
#: words that start a KRL statement (KEYWORDS that can, and the data types of declarations)
_STATEMENTS = frozenset("""
    CONTINUE EXIT FOR ENDFOR GOTO HALT IF ELSE ENDIF LOOP ENDLOOP REPEAT UNTIL SWITCH CASE DEFAULT
    ENDSWITCH WAIT WHILE ENDWHILE RETURN BRAKE INTERRUPT GLOBAL PTP PTP_REL LIN LIN_REL CIRC
    CIRC_REL TRIGGER ANIN ANOUT DECL SIGNAL STRUC ENUM EXT EXTFCT IMPORT CONST DEF DEFFCT ENDFCT
    END SPLINE ENDSPLINE SPL SLIN SCIRC SPTP PTP_SPLINE TIME_BLOCK CONST_VEL ON_ERROR_PROCEED INI
""".split()) | TYPES
#: statements that change the flow or move in ways a straight-line reading cannot follow
_UNSUPPORTED = frozenset("""
    IF ELSE ENDIF FOR ENDFOR WHILE ENDWHILE LOOP ENDLOOP REPEAT UNTIL GOTO SWITCH CASE DEFAULT
    ENDSWITCH EXIT RETURN CIRC CIRC_REL PTP_REL LIN_REL SPLINE ENDSPLINE SPL SLIN SPTP SCIRC
    PTP_SPLINE TIME_BLOCK CONST_VEL
""".split())
#: system variables of speed and acceleration: name → (low bound, high bound, low bound open);
#: percentages of the maxima are above 0 and at most 100, absolute values above 0
_RATES = {"$VEL.CP": (0.0, math.inf, True), "$VEL.ORI1": (0.0, math.inf, True),
          "$VEL.ORI2": (0.0, math.inf, True), "$ACC.CP": (0.0, math.inf, True),
          "$ACC.ORI1": (0.0, math.inf, True), "$ACC.ORI2": (0.0, math.inf, True),
          "$VEL_AXIS": (0.0, 100.0, True), "$ACC_AXIS": (0.0, 100.0, True),
          "$OV_PRO": (0.0, 100.0, True), "$APO.CDIS": (0.0, math.inf, False),
          "$APO.CORI": (0.0, math.inf, False), "$APO.CVEL": (0.0, 100.0, False),
          "$APO.CPTP": (0.0, 100.0, False), "BAS(#VEL_PTP": (0.0, 100.0, True),
          "BAS(#ACC_PTP": (0.0, 100.0, True), "BAS(#VEL_CP": (0.0, math.inf, True),
          "BAS(#ACC_CP": (0.0, math.inf, True)}


def _literal(text: str) -> float:
    if text.startswith("'"):
        return float(int(text[2:-1], 2 if text[1] in "Bb" else 16))
    return scalar(text)


def _aggregate(text: str, typ: str = "") -> dict[str, float]:
    """``{X 1.0,Y 2,S 'B010'}`` → {"X": 1.0, "Y": 2.0, "S": 2.0} (names upper case). Refused:
    a component the type (``typ``, or for a literal the kind its first component says) does
    not have, one given twice, S or T beyond their bits or not whole, a number the controller
    cannot hold."""
    inner = text.strip()[1:-1]
    if ":" in inner.split(",")[0]:  # {E6POS: X 1, ...}
        given, inner = (p.strip() for p in inner.split(":", 1))
        if given.upper() not in _FIELDS or (typ and given.upper() != typ):
            raise Refused(f"{given} is not a position type here")
        typ = given.upper()
    out: dict[str, float] = {}
    for part in inner.split(","):
        m = _FIELD.fullmatch(part.strip())
        if not m:
            raise Refused(f"cannot read the component {part.strip()[:30]!r}")
        key = m.group(1).upper()
        if key in out:
            raise Refused(f"{key} is given twice")
        out[key] = _literal(m.group(2))
    kind = typ or ("E6AXIS" if any(k in _AXES for k in out) else "E6POS")
    unknown = [k for k in out if k not in _FIELDS[kind]]
    if unknown:
        raise Refused(f"{unknown[0]} is not a component of {'an' if kind[0] in 'AE' else 'a'} {kind}")
    for key, top in _BITS.items():
        if key in out and (out[key] != int(out[key]) or not 0 <= out[key] <= top):
            raise Refused(f"{key} {out[key]:g} is outside its bits: {key} is a whole number "
                          f"0..{top} ({'three status bits' if key == 'S' else 'one turn bit per axis'})")
    return out


def _frame(values: dict[str, float]) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = zyx_matrix(values["C"], values["B"], values["A"])
    t[:3, 3] = np.array([values["X"], values["Y"], values["Z"]]) * 1e-3
    return t


def references(text: str) -> list[str]:
    """The modules a KRL program calls (``NAME( )``), by name, in the order of the calls."""
    found: list[str] = []
    for m in re.finditer(r"^\s*(\w+)\s*\(\s*\)\s*(?:;.*)?$", text, re.M):
        if m.group(1).upper() not in ("DEF", "END") and m.group(1) not in found:
            found.append(m.group(1))
    return found


def _code_lines(fname: str, text: str):
    """(line number, code without comment and blanks) of the lines that hold code; InputError
    at a character in the code that is not ASCII."""
    for no, raw in enumerate(lines_of(text, fname), 1):
        code = raw.split(";")[0].strip()
        if code and not code.startswith("&"):
            if (c := foreign(code)) is not None:
                raise InputError(f"a character KRL code cannot hold ({c!r}, U+{ord(c):04X}): {code[:60]!r}",
                                 file=f"{fname}:{no}", stage="read")
            yield no, code


def _load(target: str, value: str) -> None:
    """Refuse a ``$LOAD`` (or ``$LOAD.M``, ``.CM``, ``.J``) value the controller would not take:
    ``{M m,CM {frame},J {X ..,Y ..,Z ..}}``, the mass at least 0 (or -1, the default load)."""
    part = target.upper().replace(" ", "")[len("$LOAD"):]
    value = value.strip()
    if part == "":
        m = re.fullmatch(r"\{\s*M\s+(\S+?)\s*,\s*CM\s*(\{[^{}]*\})\s*,\s*J\s*(\{[^{}]*\})\s*\}", value, re.I)
        if not m:
            raise Refused("$LOAD is {M mass,CM {X ..,Y ..,Z ..,A ..,B ..,C ..},J {X ..,Y ..,Z ..}}")
        mass, cm, inertia = m.groups()
    else:
        mass, cm, inertia = (value if part == ".M" else None, value if part == ".CM" else None,
                             value if part == ".J" else None)
        if part not in (".M", ".CM", ".J"):
            raise Refused(f"$LOAD has no component {part[1:]}")
    if mass is not None and (kg := scalar(mass)) != -1 and kg < 0:
        raise Refused(f"the load mass {kg:g} kg is refused: at least 0 (or -1, the default load)")
    if cm is not None:
        if not cm.startswith("{"):
            raise Refused("$LOAD.CM must be a literal frame {X ..,Y ..,Z ..,A ..,B ..,C ..}")
        _aggregate(cm, "FRAME")
    if inertia is not None:
        j = _aggregate(inertia, "FRAME") if inertia.startswith("{") else None
        if j is None or set(j) - {"X", "Y", "Z"} or any(v < 0 for v in j.values()):
            raise Refused("$LOAD.J is {X ..,Y ..,Z ..}, principal moments of inertia of 0 or more")


def _declarations(fname: str, text: str) -> dict[str, tuple]:
    """The positions a .dat declares: NAME → (type, values or None, file, line). Refuses, naming
    the line, a .dat that does not start with DEFDAT (its own name) and end with ENDDAT, and a
    position declaration it cannot read."""
    stem = fname.rsplit(".", 1)[0]
    found: dict[str, tuple] = {}
    state = "start"
    last = 0
    for no, code in _code_lines(fname, text):
        last = no
        where = f"{fname}:{no}"
        up = code.upper()
        if state == "start":
            m = re.fullmatch(r"DEFDAT\s+(\w+)(\s+PUBLIC)?", code, re.I)
            if not m:
                raise InputError(f"a .dat starts with DEFDAT {stem}: {code[:60]!r}", file=where, stage="read")
            if m.group(1).upper() != stem.upper():
                raise InputError(f"DEFDAT {m.group(1)} in {fname}: the data list must have the name of "
                                 f"its file ({stem})", file=where, stage="read")
            state = "body"
            continue
        if state == "end":
            raise InputError(f"code after ENDDAT: {code[:60]!r}", file=where, stage="read")
        if up == "ENDDAT":
            state = "end"
            continue
        if _DECL_START.match(code):
            m = _DECL.match(code)
            try:
                if not m:
                    raise Refused("cannot read this declaration")
                typ, name = m.group(1).upper(), m.group(2).upper()
                if name in found:
                    raise Refused(f"{m.group(2)} is declared twice (also at {found[name][2]}:{found[name][3]})")
                found[name] = (typ, None if m.group(3) is None else _aggregate(m.group(3), typ), fname, no)
            except Refused as exc:
                raise InputError(f"{exc}: {code[:60]!r}", file=where, stage="read") from None
    if state != "end":
        raise InputError("the data list has no ENDDAT (the file is cut short?)" if state == "body"
                         else "the data list is empty (no DEFDAT … ENDDAT)", file=f"{fname}:{last}",
                         stage="read")
    return found


def parse(files: dict[str, str]) -> ParsedProgram:
    """Read a KRL program: the main ``.src`` with its ``.dat``, and the modules it calls.

    Understood, in any letter case: ``;`` comments, ``&`` lines and folds, ``DEF name( )`` …
    ``END`` (the name that of the file), ``DEFDAT name`` … ``ENDDAT``, ``$TOOL`` and ``$BASE``
    as literal frames, ``$VEL.CP``, ``$OV_PRO``, ``BAS(#VEL_PTP, n)``, ``$OUT[n]=…``,
    ``TRIGGER WHEN PATH=0`` (or ``DISTANCE=0|1``) ``DELAY=d DO $OUT[n]=…``, ``WAIT SEC``,
    ``PTP``/``LIN`` to a declared or literal E6POS, POS, FRAME, E6AXIS or AXIS (declared in
    the .dat or the .src; missing components kept from the previous target of the same kind,
    as KRL does — after a target of the other kind they are refused), with
    ``C_DIS``/``C_VEL``/``C_ORI``/``C_PTP``, and module calls ``NAME( )``. Poses are returned in
    the robot base frame ($BASE applied). Other system-variable settings and KRL statements
    that do not move the robot are skipped with a note.

    Raises InputError naming ``file:line`` for what the controller refuses — a word that is
    no KRL statement (``LNI XP1``), a control character, a motion without a target, a speed,
    acceleration or override of zero or below (or a percentage above 100), S or T beyond
    their bits, a component a position type does not have, a number that is none (``nan``) or
    beyond a REAL, a missing DEF, END, DEFDAT or ENDDAT, a called module that moves nothing —
    and for what a straight-line reading cannot follow (loops, branches, CIRC, splines).
    """
    decls: dict[str, dict[str, tuple]] = {}
    for fname, text in files.items():
        if fname.lower().endswith(".dat"):
            decls[fname[:-4].upper()] = _declarations(fname, text)
    srcs = {k[:-4].upper(): k for k in files if k.lower().endswith(".src")}
    if not srcs:
        raise InputError("no .src file to read", stage="read")
    reader = _Reader(files, srcs, decls)
    reader.run(reader.main)
    return reader.result()


class _Line:
    """One code line as the reader sees it: where, the code, its upper case, its upper case
    without blanks (``BAS (#VEL_PTP, 50)`` as ``BAS(#VEL_PTP,50)``) and its first word."""

    def __init__(self, fname: str, no: int, code: str) -> None:
        self.fname, self.no, self.code = fname, no, code
        self.where = f"{fname}:{no}"
        self.up = code.upper()
        self.compact = re.sub(r"\s+", "", self.up)
        self.word = (re.match(r"[A-Za-z_$][\w$]*", code) or re.match("", code)).group().upper()

    def bad(self, what: str) -> InputError:
        return InputError(f"{what}: {self.code[:60]!r}", file=self.where, stage="read")


class _Reader:
    """The state of a KRL program as it is read, statement by statement (:func:`parse`): the
    moves so far, the settings in force ($TOOL, $BASE, $OV_PRO, BAS(#VEL_PTP), $VEL.CP), what
    is pending for the next move (an output, a trigger, a wait), the last target of each kind
    (KRL keeps the components a target leaves out) and the modules being read."""

    def __init__(self, files: dict[str, str], srcs: dict[str, str], decls: dict[str, dict[str, tuple]]) -> None:
        self.files, self.srcs, self.decls = files, srcs, decls
        self.main = next(iter(srcs))
        self.moves: list[Instruction] = []
        self.notes: list[str] = []
        self.faults: list[tuple[str, str]] = []
        self.tool: np.ndarray | None = None
        self.base = np.eye(4)
        self.ov = self.ptp = 1.0
        self.vel = float("nan")
        self.out: tuple[int, bool] | None = None
        self.wait = 0.0
        self.last: dict[str, dict] = {}
        self.last_kind: str | None = None
        self.trigger: tuple[bool, tuple[int, bool]] | None = None
        self.stack: list[str] = []

    def result(self) -> ParsedProgram:
        if not self.moves:
            raise InputError("the program has no PTP or LIN move", file=self.srcs[self.main], stage="read")
        if self.tool is None:
            self.faults.insert(0, (f"{self.srcs[self.main]}:1", "the program sets no $TOOL: the controller would "
                                   "move the TCP of whatever tool is active to the positions (give $TOOL = "
                                   "{X ..,Y ..,Z ..,A ..,B ..,C ..} before the first move)"))
        self.notes += left_over(self.out)
        return ParsedProgram(moves=self.moves, tool=np.eye(4) if self.tool is None else self.tool,
                             files=list(self.files), wait_end=self.wait, notes=self.notes, faults=self.faults)

    def run(self, module: str) -> None:
        """Read the module ``module`` from its DEF to its END, calls included."""
        fname = self.srcs[module]
        if module in self.stack:
            raise InputError(f"the program calls itself ({' → '.join(self.stack + [module])})",
                             file=fname, stage="read")
        self.stack.append(module)
        local = {**self.decls.get(self.main, {}), **self.decls.get(module, {})}
        defined = ended = False
        last = 0
        for no, code in _code_lines(fname, self.files[fname]):
            last = no
            ln = _Line(fname, no, code)
            if not defined:
                m = re.fullmatch(r"(?:GLOBAL\s+)?DEF\s+(\w+)\s*\(.*\)", code, re.I)
                if not m:
                    raise ln.bad(f"a KRL module starts with DEF {module.lower()}( )")
                if m.group(1).upper() != module:
                    raise ln.bad(f"DEF {m.group(1)} in {fname}: the program must have the name of its file")
                check_program_name(m.group(1), file=ln.where, stage="read")
                defined = True
                continue
            if ln.up == "END":
                ended = True
                break
            try:
                self.statement(ln, local)
            except Refused as exc:
                raise ln.bad(str(exc)) from None
            except (ValueError, IndexError, KeyError):
                raise ln.bad("cannot read the value") from None
        if not defined:
            raise InputError("the module is empty (no DEF … END)", file=f"{fname}:{last}", stage="read")
        if not ended:
            raise InputError(f"DEF {module.lower()}( ) has no END (the file is cut short?)",
                             file=f"{fname}:{last}", stage="read")
        self.stack.pop()

    def statement(self, ln: _Line, local: dict) -> None:
        """Carry out one statement (InputError for what the controller refuses or the check
        cannot follow; Refused for a value out of its range)."""
        code, up, compact, word = ln.code, ln.up, ln.compact, ln.word
        decl = _DECL.match(code)
        if decl:  # a declaration in the .src itself
            typ = decl.group(1).upper()
            local[decl.group(2).upper()] = (typ, None if decl.group(3) is None else
                                            _aggregate(decl.group(3), typ), ln.fname, ln.no)
            return
        if _DECL_START.match(code):
            raise ln.bad("cannot read this declaration")
        if up in ("INI", "ENDFOLD") or word in ("DEF", "DEFFCT") or compact.startswith("BAS(#INITMOV") \
                or up.startswith("DECL "):
            if word in ("DEF", "DEFFCT"):
                raise ln.bad("a DEF inside the program (its END is missing?)")
            return
        if up.startswith(("$TOOL", "$BASE")):
            self.frame(ln)
        elif rate := next((k for k in _RATES if compact.startswith(k) if k.startswith("BAS") or
                           re.match(re.escape(k) + r"\s*(\[\s*\d+\s*\])?\s*=", up)), None):
            self.rate(ln, rate)
        elif re.match(r"^(PDAT_ACT|LDAT_ACT|FDAT_ACT)\s*=", up) or \
                compact.startswith(("BAS(#PTP_PARAMS", "BAS(#CP_PARAMS", "BAS(#PTP_DAT", "BAS(#CP_DAT")):
            raise ln.bad("a KUKA inline form (PDAT_ACT, LDAT_ACT, FDAT_ACT and their BAS calls) moves "
                         "with the tool and base numbers and the speed percentages of the .dat's "
                         "FDAT/PDAT/LDAT, which this check cannot resolve: check a program written "
                         "with $TOOL, $BASE and $VEL.CP (as scanpost writes it)")
        elif compact.startswith(("BAS(#TOOL", "BAS(#BASE", "BAS(#FRAMES", "BAS(#POINT")):
            raise ln.bad("tool and base numbers cannot be resolved here: give $TOOL and $BASE "
                         "as literal frames")
        elif word == "TRIGGER":
            self.trigger_statement(ln)
        elif re.match(r"^\$OUT\s*\[", up):
            m = re.fullmatch(r"\$OUT\s*\[\s*(\d+)\s*\]\s*=\s*(TRUE|FALSE)", up)
            if not m:
                raise ln.bad("cannot read the output")
            self.out = (port(m.group(1)), m.group(2) == "TRUE")
        elif word == "WAIT":
            self.wait_statement(ln)
        elif word in ("PTP", "LIN"):
            self.motion(ln, local)
        elif re.fullmatch(r"\w+\s*\(\s*\)", code):
            self.call(ln)
        elif re.fullmatch(r"[A-Za-z_]\w*\s*\(.*\)", code):
            self.notes.append(f"{ln.where}: {code[:40]} not used by the check")
        elif re.match(r"^\$[\w$]*(\[[^\]]*\])?(\.\w+)*\s*=", code):
            target, value = code.split("=", 1)
            if re.fullmatch(r"\$LOAD\s*(\.\s*\w+)?", target.strip(), re.I):
                _load(target, value)
            elif value.count("{") != value.count("}"):
                raise ln.bad("the braces of the value do not pair")
            self.notes.append(f"{ln.where}: {code[:40]} not used by the check")
        elif re.match(r"^[A-Za-z_]\w*(\[[^\]]*\])?(\.\w+)*\s*=", code):
            raise ln.bad("positions and variables computed in the program cannot be checked")
        elif word in _UNSUPPORTED:
            raise ln.bad("scanpost check reads straight-line programs of PTP and LIN moves; "
                         "this instruction is not supported")
        elif word in _STATEMENTS or re.fullmatch(r"[A-Za-z_]\w*\s*:", code):
            self.notes.append(f"{ln.where}: {code[:40]} not used by the check")
        else:
            raise ln.bad(f"{word or code[:20]!r} is not a KRL instruction")

    # -- one method per statement kind ------------------------------------------------------
    def frame(self, ln: _Line) -> None:
        """``$TOOL = {…}`` or ``$BASE = {…}``, before the first move."""
        if self.moves:
            raise ln.bad("a tool or base change after the first move is not supported")
        value = ln.code.split("=", 1)[1].strip()
        if not value.startswith("{"):
            raise ln.bad("the frame must be a literal {X ..,Y ..,Z ..,A ..,B ..,C ..}")
        frame = _frame(_aggregate(value, "FRAME"))
        if ln.up.startswith("$TOOL"):
            self.tool = frame
        else:
            self.base = frame

    def rate(self, ln: _Line, rate: str) -> None:
        """A speed, acceleration, override or approximation setting (:data:`_RATES`)."""
        low, high, low_open = _RATES[rate]
        if rate.startswith("BAS"):
            m = re.fullmatch(r"BAS\s*\(\s*#\w+\s*,\s*([^,()]*)\)", ln.code, re.I)
            if not m:
                raise ln.bad("cannot read this BAS call")
            shown, raw = rate + ")", m.group(1)
        else:
            shown, raw = ln.code.split("=", 1)[0].strip(), ln.code.split("=", 1)[1]
        value = in_range(shown, scalar(raw), low, high, low_open)
        if rate == "$VEL.CP":
            self.vel = value
        elif rate == "$OV_PRO":
            self.ov = value / 100.0
        elif rate == "BAS(#VEL_PTP":
            self.ptp = value / 100.0
        else:
            self.notes.append(f"{ln.where}: {ln.code[:40]} not used by the check")

    def trigger_statement(self, ln: _Line) -> None:
        """``TRIGGER WHEN PATH=0|DISTANCE=0|1 DELAY=d DO $OUT[n]=…``: for the next move."""
        m = re.fullmatch(r"TRIGGER\s+WHEN\s+(PATH|DISTANCE)\s*=\s*(" + NUMBER + r")\s+DELAY\s*=\s*("
                         + NUMBER + r")\s+DO\s+\$OUT\s*\[\s*(\d+)\s*\]\s*=\s*(TRUE|FALSE)"
                         r"(?:\s+PRIO\s*=\s*-?\d+)?", ln.up)
        if not m or (m.group(1) == "PATH" and scalar(m.group(2)) != 0) or \
                (m.group(1) == "DISTANCE" and scalar(m.group(2)) not in (0, 1)):
            raise ln.bad("scanpost check reads TRIGGER WHEN PATH=0 or DISTANCE=0|1 DELAY=d DO "
                         "$OUT[n]=TRUE|FALSE")
        delay = scalar(m.group(3))
        if abs(delay) > TRIGGER_DELAY_MS:
            self.faults.append((ln.where, f"the TRIGGER DELAY={delay:g} ms shifts the switching "
                                f"{abs(delay) / 1e3:g} s from its point (scanpost writes and "
                                f"checks at most {TRIGGER_DELAY_MS:g} ms either way)"))
        at_end = m.group(1) == "PATH" or scalar(m.group(2)) == 1
        self.trigger = (at_end, (port(m.group(4)), m.group(5) == "TRUE"))

    def wait_statement(self, ln: _Line) -> None:
        if re.match(r"WAIT\s+SEC\b", ln.up):
            self.wait += in_range("WAIT SEC", scalar(ln.code[ln.code.upper().index("SEC") + 3:]),
                                  0.0, low_open=False)
        elif re.match(r"WAIT\s+FOR\s+\S", ln.up):
            self.notes.append(f"{ln.where}: {ln.code[:40]}: waiting for a signal is not in the cycle time")
        else:
            raise ln.bad("WAIT is WAIT SEC t or WAIT FOR a condition")

    def call(self, ln: _Line) -> None:
        callee = ln.code.split("(")[0].strip().upper()
        if callee not in self.srcs:
            raise ln.bad("the called module is not among the files read")
        before = len(self.moves)
        self.run(callee)
        if len(self.moves) == before:
            raise ln.bad(f"the called module {self.srcs[callee]} has no PTP or LIN move (an empty "
                         "sub-program)")

    def motion(self, ln: _Line, local: dict) -> None:
        """``PTP`` or ``LIN`` to a declared or a literal target, with an approximation."""
        word = ln.word
        kind = "joint" if word == "PTP" else "linear"
        rest = ln.code[len(word):].strip()
        blend = False
        m = re.search(r"(?:^|\s)(?:C_PTP\s+)?(C_DIS|C_VEL|C_ORI|C_PTP)$", rest, re.I)
        if m:
            blend = True
            rest = rest[:m.start()].strip()
        if not rest:
            raise ln.bad(f"{word} without a target")
        name, typ, values = self.target(ln, rest, local)
        pose = q = flags = None
        if typ.endswith("AXIS"):
            if kind == "linear":
                raise ln.bad("a linear move to an axis position")
            # missing axes keep their values only after an axis target
            last_axes = self.last.get("axis", {}) if self.last_kind == "axis" else {}
            values = {**last_axes, **values}
            if not all(f"A{j}" in values for j in range(1, 7)):
                raise ln.bad("an axis position needs A1..A6 (after a Cartesian target all of them)")
            self.last_kind = "axis"
            self.last["axis"] = values
            q = np.radians([values[f"A{j}"] for j in range(1, 7)])
        else:
            # missing components keep their values only after a Cartesian target
            last_frame = self.last.get("frame", {}) if self.last_kind == "frame" else {}
            given = values
            values = {**{k: v for k, v in last_frame.items() if k not in ("S", "T")}, **values}
            if not all(k in values for k in "XYZABC"):
                raise ln.bad("a position needs X, Y, Z, A, B, C (after an axis target all of them)")
            self.last_kind = "frame"
            self.last["frame"] = values
            pose = self.base @ _frame(values)
            if "S" in given and "T" in given:
                flags = (int(given["S"]), int(given["T"]))
        if kind == "linear" and not np.isfinite(self.vel):
            raise ln.bad("no $VEL.CP is set before this LIN")
        output = self.out
        trig = self.trigger
        if trig is not None and not trig[0]:  # DISTANCE=0: at the start of this move
            output, trig = trig[1], None
        self.moves.append(Instruction(kind, name, ln.where, pose=pose, joints=q, flags=flags,
                                      speed=self.vel * self.ov if kind == "linear" else float("nan"),
                                      blend=blend, output=output, override=self.ov * self.ptp, wait=self.wait))
        self.out, self.wait = None, 0.0
        # PATH=0 / DISTANCE=1: at the end of this move, the start of the next one
        self.trigger = None
        if trig is not None:
            self.out = trig[1]

    @staticmethod
    def target(ln: _Line, rest: str, local: dict) -> tuple[str, str, dict]:
        """(name, type, components) of a motion's target: a literal aggregate or a declared name."""
        if rest.startswith("{"):
            if not rest.endswith("}") or rest.count("{") != 1:
                raise ln.bad("cannot read the target")
            values = _aggregate(rest)
            return f"line {ln.no}", "E6AXIS" if any(k in _AXES for k in values) else "E6POS", values
        if not re.fullmatch(r"[A-Za-z_]\w*", rest):
            raise ln.bad("cannot read the target")
        key = rest.upper()
        if key not in local:
            raise ln.bad(f"{rest} is not declared (in the .dat beside the .src)")
        typ, values, dfile, dno = local[key]
        if values is None:
            raise ln.bad(f"{rest} is declared without a value ({dfile}:{dno})")
        return rest, typ, values


def read(files: dict[str, str]) -> ReadBack:
    """Read back a program (see :func:`parse`)."""
    return parse(files).readback()
