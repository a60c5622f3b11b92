"""Checks of mesh files that trimesh reads without a word: a PLY body that does not hold what
its header promises, an OBJ face that names vertex 0 (OBJ counts from 1). Each raises
InputError naming the file (and the line)."""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError

#: PLY scalar types and their sizes in bytes
_PLY_SIZES = {"char": 1, "uchar": 1, "short": 2, "ushort": 2, "int": 4, "uint": 4, "float": 4, "double": 8,
              "int8": 1, "uint8": 1, "int16": 2, "uint16": 2, "int32": 4, "uint32": 4, "float32": 4,
              "float64": 8}


def _ply_header(data: bytes, name: str):
    """(format, [(element, count, [property types: a size, or (count size, item size)])],
    the body's offset) of a PLY file's bytes."""
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise InputError("not a PLY file: no 'ply' … 'end_header' header", file=name, stage="read")
    body = data.index(b"\n", end) + 1 if b"\n" in data[end:] else len(data)
    fmt, elements = None, []
    for line in data[:end].decode("ascii", errors="replace").splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            if len(words) >= 5 and words[1] == "list":
                elements[-1][2].append((_PLY_SIZES.get(words[2], 0), _PLY_SIZES.get(words[3], 0)))
            elif len(words) >= 3:
                elements[-1][2].append(_PLY_SIZES.get(words[1], 0))
    return fmt, elements, body


def _counted(elements) -> str:
    plural = {"vertex": "vertices"}
    return " and ".join(f"{n:,} {e if n == 1 else plural.get(e, e + 's')}" for e, n, _ in elements)


def check_ply(name: str) -> None:
    """Refuse a PLY file whose body holds more or fewer records than its header's element
    counts (ASCII: a line a record; binary: the bytes the records take, where every list of
    an element has the same length — else the check is left to the reader)."""
    with open(name, "rb") as fh:
        data = fh.read()
    fmt, elements, body = _ply_header(data, name)
    if fmt == "ascii":
        lines = sum(1 for ln in data[body:].splitlines() if ln.strip())
        want = sum(n for _, n, _ in elements)
        if lines != want:
            raise InputError(f"the PLY header promises {_counted(elements)} ({want:,} lines), but the body "
                             f"has {lines:,} lines: the file is cut short or its header is wrong",
                             file=name, stage="read")
        return
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        return
    at = body
    for element, n, props in elements:
        if any(p == 0 or (isinstance(p, tuple) and 0 in p) for p in props):
            return  # a type the check does not know: the reader decides
        fixed = sum(p for p in props if not isinstance(p, tuple))
        lists = [p for p in props if isinstance(p, tuple)]
        if not lists:
            at += n * fixed
            continue
        if len(lists) > 1 or props[-1] != lists[0] or lists[0][0] != 1:
            return  # several lists, one not last, or a count wider than a byte: not walked here
        if n == 0:
            continue
        first = at + fixed  # the count byte of the first record
        if first >= len(data):
            at = len(data) + 1  # cut short before it
            break
        k, item = data[first], lists[0][1]
        record = fixed + 1 + k * item
        end = at + n * record
        if end <= len(data) and (np.frombuffer(data[first:end:record], np.uint8) != k).any():
            return  # lists of varying length (quads and triangles): left to the reader
        at = end
    if at > len(data) or data[at:].strip(b" \t\r\n") or len(data) - at > 16:  # a newline may end it
        raise InputError(f"the PLY header promises {_counted(elements)} ({at - body:,} bytes of records), "
                         f"but the body has {len(data) - body:,} bytes: the file is cut short or its header "
                         "is wrong", file=name, stage="read")


def check_obj(name: str) -> None:
    """Refuse an OBJ file with a face that names vertex 0 (OBJ counts vertices from 1, and
    from -1 backwards): the first such line is named."""
    with open(name, "rb") as fh:
        for no, raw in enumerate(fh, 1):
            if raw[:2] in (b"f ", b"f\t") and re.search(rb"(?:^|\s)[-+]?0+(?:/|\s|$)", raw[2:]):
                raise InputError(f"a face names vertex 0, which OBJ does not have (it counts from 1): "
                                 f"{raw.decode('ascii', errors='replace').strip()[:60]!r}",
                                 file=f"{name}:{no}", stage="read")
