"""Values derived from a mesh, computed once while the mesh lives (a :class:`~postproc.model.Mesh`'s
arrays are read-only): the ray caster, the face normals, the planner's housing check."""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: (id(mesh), key) -> (weak reference to the mesh, the value)
_HELD: dict[tuple, tuple[weakref.ref, object]] = {}


def per_mesh(mesh, key, make: Callable[[], T]) -> T:
    """``make()`` for ``mesh`` and ``key`` (hashable), made once while the mesh lives. The
    value must not hold the mesh (it would then never be let go)."""
    k = (id(mesh), key)
    held = _HELD.get(k)
    if held is not None and held[0]() is mesh:
        return held[1]
    value = make()
    _HELD[k] = (weakref.ref(mesh, lambda _, k=k: _HELD.pop(k, None)), value)
    return value
