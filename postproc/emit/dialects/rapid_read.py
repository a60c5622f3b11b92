"""ABB RAPID reader: a ``.mod`` as :mod:`.rapid` writes it or edited by hand (:func:`parse`),
for the round trips and ``scanpost check``."""

from __future__ import annotations

import math
import re

import numpy as np

from ...errors import InputError
from . import (
    Instruction,
    ParsedProgram,
    ReadBack,
    Refused,
    foreign,
    in_range,
    left_over,
    lines_of,
    pack_turns,
    port,
    scalar,
)
from .rapid_names import check_program_name

# scipy is imported where used: heavy to load, and `import postproc` stays fast

#: the TriggEquip equipment lag the check reads without a fault, s (--trigger-delay's range)
EQUIP_LAG = 1.0
#: predefined zones: ``fine`` (an exact stop) and the path zones z0 … z200
_ZONE = re.compile(r"^(?:FINE|Z(?:0|1|5|10|15|20|30|40|50|60|80|100|150|200))$", re.I)
#: the predefined speeds v5 … v7000 (TCP mm/s) and vmax (taken as 7000 mm/s on a linear move)
_SPEED = re.compile(r"^V(5|10|20|30|40|50|60|80|100|150|200|300|400|500|600|800|1000|1500|2000|2500|3000|4000"
                    r"|5000|6000|7000|MAX)$", re.I)
#: the deepest nesting of brackets a RAPID value has (a robtarget: 2; a tooldata: 3)
NESTING = 8
#: data types read; others are declared with a note
_TYPES = ("ROBTARGET", "JOINTTARGET", "TOOLDATA", "SPEEDDATA", "ZONEDATA", "TRIGGDATA")
_DECL = re.compile(r"^(?:LOCAL\s+|TASK\s+)?(CONST|PERS|VAR)\s+(\w+)\s+(\w+)\s*(?::=\s*(.*))?$", re.I | re.S)
#: instructions that change the flow or move in ways a straight-line reading cannot follow
_FLOW = frozenset("""
    IF ELSEIF ELSE ENDIF FOR ENDFOR WHILE ENDWHILE TEST CASE DEFAULT ENDTEST GOTO RAISE RETRY TRYNEXT
    MOVEC MOVECDO MOVELDO MOVEJDO MOVELSYNC MOVEJSYNC MOVEEXTJ MOVEABSJDO TRIGGC TRIGGJ SEARCHL SEARCHC
    WAITDI WAITDO WAITUNTIL WAITSYNCTASK CALLBYVAR STOPMOVE STARTMOVE
""".split())
#: instructions that do not move the robot nor switch outputs: read with a note
_QUIET = frozenset("""
    TPWRITE TPERASE TPREADFK TPREADNUM SINGAREA PATHRESOLUTION CIRPATHMODE CONFJ CONFL ERRWRITE
    STOP BREAK SOFTACT SOFTDEACT GRIPLOAD WORLDACCLIM PATHACCLIM MOTIONSUP COMMENT
""".split())


def rotation(q: np.ndarray) -> np.ndarray:
    """(3, 3) of a quaternion [q1, q2, q3, q4] (scalar first); Refused unless it is a unit one."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, float)
    if abs(float(np.linalg.norm(q)) - 1.0) > 1e-3:
        raise Refused(f"the quaternion [{', '.join(f'{v:g}' for v in q)}] is not normalised (the controller "
                      "refuses it)")
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def _split(text: str, sep: str = ",") -> list[str]:
    """``text`` split at ``sep`` outside brackets, parentheses and strings."""
    out, depth, start, quoted = [], 0, 0, False
    for i, c in enumerate(text):
        if c == '"':
            quoted = not quoted
        elif not quoted and c in "[(":
            depth += 1
        elif not quoted and c in "])":
            depth -= 1
        elif not quoted and depth == 0 and c == sep:
            out.append(text[start:i])
            start = i + 1
    out.append(text[start:])
    return [p.strip() for p in out]


def _aggregate(text: str, depth: int = 0):
    """A RAPID value: a number, TRUE/FALSE, or an aggregate ``[…]`` of them (nested lists, at
    most :data:`NESTING` deep)."""
    text = text.strip()
    if text.startswith("["):
        if not text.endswith("]"):
            raise Refused(f"the aggregate {text[:30]!r}… is not closed")
        if depth >= NESTING:
            raise Refused(f"the aggregate nests deeper than {NESTING} brackets, which no RAPID data does")
        inner = text[1:-1].strip()
        return [_aggregate(p, depth + 1) for p in _split(inner)] if inner else []
    if text.upper() in ("TRUE", "FALSE"):
        return text.upper() == "TRUE"
    return scalar(text)


def _shape(value, shape: tuple, what: str) -> list:
    """``value`` if it has the nesting ``shape``: a tuple with, for each part, None (one value),
    a count (a list of that many numbers) or a tuple (nested); Refused naming ``what``."""
    if not isinstance(value, list) or len(value) != len(shape):
        raise Refused(f"this is not {what}")
    for v, s in zip(value, shape):
        if isinstance(s, tuple):
            _shape(v, s, what)
        elif s is None and isinstance(v, list) or isinstance(s, int) and (
                not isinstance(v, list) or len(v) != s or any(isinstance(x, (list, bool)) for x in v)):
            raise Refused(f"this is not {what}")
    return value


def _frame(value) -> np.ndarray:
    """(4, 4) m of a ``[[x,y,z],[q1..q4]]`` pose (mm)."""
    t = np.eye(4)
    t[:3, 3] = np.asarray(value[0], float) * 1e-3
    t[:3, :3] = rotation(value[1])
    return t


def _robtarget(value) -> tuple[np.ndarray, tuple[int, int]]:
    """(TCP pose (4, 4) m, flags as :func:`config_of` gives them) of a robtarget's value."""
    v = _shape(value, (3, 4, 4, 6), "a robtarget [[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[eax_a..eax_f]]")
    conf = [float(c) for c in v[2]]
    if any(c != int(c) for c in conf) or not 0 <= conf[3] <= 7 or any(not -8 <= c <= 7 for c in conf[:3]):
        raise Refused(f"the confdata {conf} is not [cf1, cf4, cf6, cfx]: whole quarter turns, cfx 0..7")
    cf1, cf4, cf6, cfx = (int(c) for c in conf)
    return _frame(v), (cfx, pack_turns(cf1, cf4, cf6))


def _jointtarget(value) -> np.ndarray:
    """(6,) rad of a jointtarget's value (degrees)."""
    v = _shape(value, (6, 6), "a jointtarget [[j1..j6],[eax_a..eax_f]]")
    return np.radians(np.asarray(v[0], float))


def _tooldata(value) -> np.ndarray:
    """(4, 4) m: the TCP of a tooldata's value; Refused for a stationary tool or no mass."""
    v = _shape(value, (None, (3, 4), (None, 3, 4, None, None, None)),
               "a tooldata [robhold,[[x,y,z],[q1..q4]],[mass,[cx,cy,cz],[q1..q4],ix,iy,iz]]")
    if v[0] is not True:
        raise Refused("a tool the robot does not hold (robhold FALSE: a stationary tool) is not supported")
    in_range("the tool's mass", float(v[2][0]), 0.0)
    rotation(v[2][2])
    return _frame(v[1])


def _speeddata(value) -> float:
    """The TCP speed (m/s) of a speeddata's value."""
    v = _shape(value, (None,) * 4, "a speeddata [v_tcp,v_ori,v_leax,v_reax]")
    for k, x in zip(("v_tcp", "v_ori", "v_leax", "v_reax"), v):
        in_range(f"the speeddata's {k}", float(x), 0.0)
    return float(v[0]) * 1e-3


def _zonedata(value) -> bool:
    """Whether a zonedata's value blends (not finep)."""
    if not isinstance(value, list) or len(value) != 7 or not isinstance(value[0], bool):
        raise Refused("a zonedata is [finep, pzone_tcp, pzone_ori, pzone_eax, zone_ori, zone_leax, zone_reax]")
    return not value[0]


#: the check of a declared value, by its type
_CHECKS = {"ROBTARGET": _robtarget, "JOINTTARGET": _jointtarget, "TOOLDATA": _tooldata, "SPEEDDATA": _speeddata,
           "ZONEDATA": _zonedata}


def parse(files: dict[str, str]) -> ParsedProgram:
    """Read a RAPID module (``{file name: text}``; the first).

    Understood: ``!`` comments, statements over several lines, any letter case; the data
    ``robtarget``, ``jointtarget``, ``tooldata``, ``speeddata``, ``zonedata`` and
    ``triggdata`` (others are declared with a note); in ``PROC main()`` and the procedures it
    calls: ``MoveAbsJ`` (to a jointtarget), ``MoveJ``, ``MoveL`` and ``TriggL`` (to a robtarget
    or one written in the move, ``\\WObj:=wobj0`` only), ``TriggIO`` and ``TriggEquip`` (at
    distance 0 from the end point), ``SetDO``/``Set``/``Reset`` of a signal ``do<n>``,
    ``VelSet``, ``AccSet``, ``WaitTime``; instructions that neither move nor switch
    (:data:`_QUIET`) are skipped with a note.

    Raises InputError naming ``file:line`` for what the controller refuses (an unknown name,
    a quaternion that is not a unit one, a confdata that is none, a speed of zero, VelSet or
    AccSet outside 0..100, a name defined twice, no MODULE or ENDMODULE, no PROC main) and for
    what a straight-line reading cannot follow (branches, loops, circular moves, waits on
    inputs). A TriggEquip lag beyond ±1 s is read, with a fault."""
    names = list(files)
    if not names:
        raise InputError("no program to read", stage="read")
    reader = _Reader(names[0], files[names[0]])
    reader.call("MAIN", f"{names[0]}:1")
    return reader.result()


def read(files: dict[str, str]) -> ReadBack:
    """Read back a program (see :func:`parse`)."""
    return parse(files).readback()


class _Statement:
    """One statement: its text (comments gone, on one line) and where it starts."""

    def __init__(self, fname: str, no: int, text: str) -> None:
        self.where, self.text = f"{fname}:{no}", " ".join(text.split())
        self.up = self.text.upper()
        self.word = (re.match(r"[A-Z_][A-Z0-9_]*", self.up) or re.match("", self.up)).group()

    def bad(self, what: str) -> InputError:
        return InputError(f"{what}: {self.text[:60]!r}", file=self.where, stage="read")


def _statements(fname: str, text: str) -> list[_Statement]:
    """The statements of a module text: ``;`` ends one; MODULE, PROC and the END words stand
    alone on their line."""
    out: list[_Statement] = []
    buf, start = "", 0
    for no, raw in enumerate(lines_of(text, fname), 1):
        code = raw
        quoted = False
        for i, c in enumerate(raw):  # '!' outside a string starts a comment
            quoted ^= c == '"'
            if c == "!" and not quoted:
                code = raw[:i]
                break
        if (c := foreign(code)) is not None:
            raise InputError(f"a character RAPID code cannot hold ({c!r}, U+{ord(c):04X}): {code.strip()[:60]!r}",
                             file=f"{fname}:{no}", stage="read")
        if not buf.strip() and re.match(r"\s*(MODULE|ENDMODULE|(LOCAL\s+)?PROC|ENDPROC)\b", code, re.I):
            out.append(_Statement(fname, no, code.strip()))
            continue
        if not buf.strip():
            start = no
        buf += " " + code
        if ";" in code:  # the statements the text so far ends (split outside brackets and strings)
            parts = _split(buf, ";")
            for part in parts[:-1]:
                out.append(_Statement(fname, start, part))
                start = no
            buf = parts[-1]
    if buf.strip():
        raise InputError(f"a statement without its ';': {' '.join(buf.split())[:60]!r}", file=f"{fname}:{start}",
                         stage="read")
    return out


class _Reader:
    """A RAPID module as it is read (:func:`parse`): its data and procedures, then the moves of
    ``main`` in order with the settings in force (VelSet, the tool, the output pending)."""

    def __init__(self, fname: str, text: str) -> None:
        self.fname = fname
        self.data: dict[str, tuple[str, object, str]] = {}  # NAME → (type, value, where)
        self.procs: dict[str, list[_Statement]] = {}
        self.moves: list[Instruction] = []
        self.notes: list[str] = []
        self.faults: list[tuple[str, str]] = []
        self.triggers: dict[str, tuple[int, bool, float]] = {}
        self.tool: np.ndarray | None = None
        self.tool_name = ""
        self.override, self.vmax = 1.0, math.inf
        self.slow_joints: set[str] = set()  # the speeds of joint moves other than vmax, noted once each
        self.out: tuple[int, bool] | None = None
        self.wait = 0.0
        self.stack: list[str] = []
        self._module(_statements(fname, text))

    def _module(self, statements: list[_Statement]) -> None:
        if not statements or statements[0].word != "MODULE":
            raise InputError("a RAPID program starts with MODULE name", file=f"{self.fname}:1", stage="read")
        m = re.fullmatch(r"MODULE\s+(\w+)\s*(\([^)]*\))?", statements[0].text, re.I)
        if not m:
            raise statements[0].bad("cannot read the module's name")
        check_program_name(m.group(1), file=statements[0].where, stage="read")
        proc: str | None = None
        for st in statements[1:]:
            if st.word == "ENDMODULE":
                if proc is not None:
                    raise st.bad(f"PROC {proc.lower()} has no ENDPROC")
                return
            if proc is None:
                pm = re.fullmatch(r"(?:LOCAL\s+)?PROC\s+(\w+)\s*\(\s*\)", st.text, re.I)
                if pm:
                    proc = pm.group(1).upper()
                    if proc in self.procs or proc in self.data:
                        raise st.bad(f"{pm.group(1)} is defined twice")
                    self.procs[proc] = []
                elif st.word == "PROC":
                    raise st.bad("scanpost check reads procedures without parameters")
                else:
                    self._declare(st)
            elif st.word == "ENDPROC":
                proc = None
            else:
                self.procs[proc].append(st)
        raise InputError("the module has no ENDMODULE (the file is cut short?)",
                         file=statements[-1].where, stage="read")

    def _declare(self, st: _Statement) -> None:
        m = _DECL.match(st.text)
        if not m:
            raise st.bad("a module holds declarations and procedures; this is neither")
        kind, typ, name = m.group(1).upper(), m.group(2).upper(), m.group(3)
        if name.upper() in self.data:
            raise st.bad(f"{name} is defined twice (also at {self.data[name.upper()][2]})")
        try:
            value = None if m.group(4) is None else _aggregate(m.group(4))
        except Refused as exc:
            raise st.bad(f"cannot read the value ({exc})") from None
        if typ in _TYPES[:5] and value is None:
            raise st.bad(f"the {typ.lower()} {name} has no value")
        if typ in _CHECKS:
            try:
                _CHECKS[typ](value)
            except Refused as exc:
                raise st.bad(f"cannot read the {typ.lower()} {name} ({exc})") from None
        if typ not in _TYPES:
            self.notes.append(f"{st.where}: {kind} {typ.lower()} {name} not used by the check")
        self.data[name.upper()] = (typ, value, st.where)

    def result(self) -> ParsedProgram:
        if not self.moves:
            raise InputError("the program has no MoveAbsJ, MoveJ or MoveL move", file=self.fname, stage="read")
        self.notes += left_over(self.out)
        return ParsedProgram(moves=self.moves, tool=np.eye(4) if self.tool is None else self.tool,
                             files=[self.fname], wait_end=self.wait, notes=self.notes, faults=self.faults)

    def call(self, name: str, where: str) -> None:
        if name not in self.procs:
            raise InputError("the module has no PROC main()" if name == "MAIN" else
                             f"{name} is no procedure of the module", file=where, stage="read")
        if name in self.stack:
            raise InputError(f"the procedure calls itself ({' → '.join(self.stack + [name])})", file=where,
                             stage="read")
        self.stack.append(name)
        for st in self.procs[name]:
            try:
                self.statement(st)
            except Refused as exc:
                raise st.bad(str(exc)) from None
            except (ValueError, IndexError, TypeError):
                raise st.bad("cannot read the value") from None
        self.stack.pop()

    # -- the statements -------------------------------------------------------------------------
    def statement(self, st: _Statement) -> None:
        word = st.word
        args = _split(st.text[len(word):]) if st.text[len(word):].strip() else []
        handler = self._WORDS.get(word)
        if handler is not None:
            handler(self, st, args)
        elif word in _FLOW:
            raise st.bad("scanpost check reads straight-line programs of MoveAbsJ, MoveJ, MoveL and TriggL; "
                         "this instruction is not supported")
        elif word in self.procs and not args:
            self.call(word, st.where)
        elif word in _QUIET:
            self.notes.append(f"{st.where}: {st.text[:40]} not used by the check")
        elif re.match(r"^\w+\s*:=", st.text):
            raise st.bad("values computed in the program cannot be checked")
        else:
            raise st.bad(f"{word[:20] or st.text[:20]!r} is no procedure of the module, nor a RAPID instruction "
                         "that scanpost check reads")

    def _options(self, arg: str) -> tuple[str, dict[str, str]]:
        """(the value, {OPTION: value or ""}) of an argument with optional ``\\Name:=value`` parts."""
        parts = [p.strip() for p in re.split(r"\\(?![^\[]*\])", arg)]
        opts = {}
        for p in parts[1:]:
            k, _, v = p.partition(":=")
            opts[k.strip().upper()] = v.strip()
        return parts[0], opts

    def _value(self, text: str, typ: str):
        """The value of a data name or an aggregate written in place, of type ``typ``."""
        if text.startswith("["):
            return _aggregate(text)
        found = self.data.get(text.upper())
        if found is None:
            raise Refused(f"{text} is not defined")
        if found[0] != typ:
            raise Refused(f"{text} is a {found[0].lower()}, not a {typ.lower()}")
        return found[1]

    def _signal(self, text: str) -> int:
        m = re.fullmatch(r"do(\d+)", text.strip(), re.I)
        if not m:
            raise Refused(f"the signal {text[:20]!r} is not a do<n> (the scanner output as scanpost writes it)")
        return port(m.group(1))

    def set_do(self, st: _Statement, args: list[str]) -> None:
        if len(args) != 2 or self._options(args[0])[1]:
            raise st.bad("SetDO is SetDO signal, value")
        value = scalar(args[1])
        if value not in (0, 1):
            raise Refused("a digital output is 0 or 1")
        self.out = (self._signal(args[0]), value == 1)

    def set_reset(self, st: _Statement, args: list[str]) -> None:
        if len(args) != 1:
            raise st.bad(f"{st.word.capitalize()} is {st.word.capitalize()} signal")
        self.out = (self._signal(args[0]), st.word == "SET")

    def vel_set(self, st: _Statement, args: list[str]) -> None:
        if len(args) != 2:
            raise st.bad("VelSet is VelSet override, max")
        self.override = in_range("VelSet override", scalar(args[0]), 0.0, 100.0) / 100.0
        self.vmax = in_range("VelSet max", scalar(args[1]), 0.0) * 1e-3

    def acc_set(self, st: _Statement, args: list[str]) -> None:
        if len(args) < 2:
            raise st.bad("AccSet is AccSet acc, ramp")
        in_range("AccSet acc", scalar(self._options(args[0])[0]), 0.0, 100.0)
        in_range("AccSet ramp", scalar(self._options(args[1])[0]), 0.0, 100.0)
        self.notes.append(f"{st.where}: AccSet not used by the check")

    def wait_time(self, st: _Statement, args: list[str]) -> None:
        value, _ = self._options(args[0]) if len(args) == 1 else (None, None)
        if value is None:
            raise st.bad("WaitTime is WaitTime seconds")
        self.wait += in_range("WaitTime", scalar(value), 0.0, low_open=False)

    def trigg(self, st: _Statement, args: list[str]) -> None:
        equip = st.word == "TRIGGEQUIP"
        if len(args) != (4 if equip else 3):
            raise st.bad("TriggEquip is TriggEquip data, distance, lag \\DOp:=signal, value" if equip else
                         "TriggIO is TriggIO data, distance \\DOp:=signal, value")
        name = args[0].upper()
        if self.data.get(name, ("",))[0] != "TRIGGDATA":
            raise Refused(f"{args[0]} is not a triggdata")
        dist, opts = self._options(args[1])
        lag_text, lag_opts = self._options(args[2]) if equip else ("0", {})
        opts.update(lag_opts)
        if scalar(dist) != 0 or "START" in opts or "TIME" in opts or set(opts) != {"DOP"}:
            raise st.bad("scanpost check reads triggers at distance 0 from the end point that set a \\DOp")
        lag = scalar(lag_text)
        if abs(lag) > EQUIP_LAG:
            self.faults.append((st.where, f"the TriggEquip lag of {lag:g} s shifts the switching {abs(lag):g} s "
                                f"from its point (scanpost writes and checks at most {EQUIP_LAG:g} s either way)"))
        value = scalar(args[-1])
        if value not in (0, 1):
            raise Refused("a digital output is 0 or 1")
        self.triggers[name] = (self._signal(opts["DOP"]), value == 1, lag)

    def move(self, st: _Statement, args: list[str]) -> None:
        word = st.word
        count = {"MOVEABSJ": 4, "MOVEJ": 4, "MOVEL": 4, "TRIGGL": 5}[word]
        if len(args) != count:
            raise st.bad(f"{word.capitalize()} has {count} arguments ("
                         + ("target, speed, trigger, zone, tool" if word == "TRIGGL" else "target, speed, zone, tool")
                         + ")")
        target, t_opts = self._options(args[0])
        speed, s_opts = self._options(args[1])
        zone, z_opts = self._options(args[-2])
        tool, tool_opts = self._options(args[-1])
        if s_opts or z_opts or set(t_opts) - {"NOEOFFS"}:
            raise st.bad("scanpost check reads moves without \\V, \\T, \\Z, \\Conc or \\ID")
        if set(tool_opts) - {"WOBJ"} or tool_opts.get("WOBJ", "wobj0").lower() != "wobj0":
            raise st.bad("a work object other than wobj0 (the robot base) is not supported")
        self._tool(st, tool)
        kind = "joint" if word in ("MOVEABSJ", "MOVEJ") else "linear"
        pose = q = flags = None
        if word == "MOVEABSJ":
            q = _jointtarget(self._value(target, "JOINTTARGET"))
        else:
            pose, flags = _robtarget(self._value(target, "ROBTARGET"))
        v = self._speed(speed)
        if kind == "joint" and speed.upper() != "VMAX" and speed.upper() not in self.slow_joints:
            self.slow_joints.add(speed.upper())
            self.notes.append(f"{st.where}: the joint moves at {speed} (its TCP speed) are timed at the joint "
                              "limits × VelSet, as with vmax: the controller may take longer")
        v = v if kind == "linear" else float("nan")
        blend = self._blend(zone)
        self.moves.append(Instruction(kind, target if not target.startswith("[") else f"line {st.where}",
                                      st.where, pose=pose, joints=q, flags=flags,
                                      speed=min(v * self.override, self.vmax) if kind == "linear" else v,
                                      blend=blend, output=self.out, override=self.override, wait=self.wait))
        self.out, self.wait = None, 0.0
        if word == "TRIGGL":
            name, opts = self._options(args[2])
            if opts or name.upper() not in self.triggers:
                raise st.bad(f"{name} is no trigger set by TriggIO or TriggEquip before (scanpost check reads one)")
            p, value, _ = self.triggers[name.upper()]
            self.out = (p, value)  # at the end point: where the next move starts

    def _tool(self, st: _Statement, name: str) -> None:
        if name.lower() == "tool0":
            pose = np.eye(4)
        else:
            pose = _tooldata(self._value(name, "TOOLDATA"))
        if self.tool is not None and (name.upper() != self.tool_name or not np.allclose(pose, self.tool)):
            raise st.bad("a tool change after the first move is not supported")
        self.tool, self.tool_name = pose, name.upper()

    def _speed(self, text: str) -> float:
        m = _SPEED.match(text)
        if m and text.upper() not in self.data:
            return (7000.0 if m.group(1).upper() == "MAX" else float(m.group(1))) * 1e-3
        return _speeddata(self._value(text, "SPEEDDATA"))

    def _blend(self, text: str) -> bool:
        if _ZONE.match(text) and text.upper() not in self.data:
            return text.upper() != "FINE"
        return _zonedata(self._value(text, "ZONEDATA"))

    _WORDS = {"SETDO": set_do, "SET": set_reset, "RESET": set_reset, "VELSET": vel_set, "ACCSET": acc_set,
              "WAITTIME": wait_time, "TRIGGIO": trigg, "TRIGGEQUIP": trigg, "MOVEABSJ": move, "MOVEJ": move,
              "MOVEL": move, "TRIGGL": move}
