"""The planner's entry points: a part file or mesh in, a :class:`~.stages.Plan` out."""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from ..errors import InputError
from ..geometry.mesh import is_sheet, load_mesh, prepare, select_surface
from ..geometry.simplify import planning_copy
from ..model import Mesh, Patch
from .stages import Plan, PlanSettings, mean_beam, plan_surface, stage
from .whole import plan_part


def plan_file(part: str | os.PathLike, settings: PlanSettings = PlanSettings()) -> Plan:
    """Read ``part`` and plan its scan path (see :func:`plan_mesh`)."""
    settings.validate()  # before reading a large file for nothing
    timings: dict[str, float] = {}
    read: dict[str, float] = {}
    with stage("read", read, os.fspath(part)):
        mesh = load_mesh(part, settings.units, settings.tessellation, timings, settings.scale)
    if "read" not in timings:  # a CAD file's reader times its read and tessellate stages itself
        timings["read"] = read["read"]
    return plan_mesh(mesh, settings, timings)


def plan_mesh(mesh: Mesh, settings: PlanSettings = PlanSettings(),
              timings: dict[str, float] | None = None) -> Plan:
    """Plan the scan path of ``mesh``: one surface (``settings.view``, or an open sheet seen
    from one side), or else the whole part in patches (:func:`plan_part`). A part of more
    than ``settings.plan_faces`` faces is planned on its simplified copy
    (:mod:`~postproc.geometry.simplify`), which becomes the plan's ``mesh``."""
    settings.validate()
    timings = {} if timings is None else timings
    src = mesh.source
    with stage("select", timings, src):
        part = prepare(mesh)
    if len(part.faces) > settings.plan_faces > 0:
        with stage("simplify", timings, src):
            copy = planning_copy(part, settings.plan_faces)
            if copy is not None:
                mesh = dataclasses.replace(copy, source=src)
                part = prepare(mesh)
    with stage("select", timings, src):
        whole = settings.view is None and (settings.up is not None or not is_sheet(part))
        surface = None if whole else select_surface(part, settings.view, settings.max_angle)
    if whole:
        return plan_part(part, mesh, settings, timings)
    solid = Mesh(part.vertices, part.faces, src, deviation=mesh.deviation, faces_read=mesh.faces_read)  # wound outwards: where the scanner may be
    flat, path, hit, paper = plan_surface(surface, solid, settings, timings)
    if path.n_passes == 0:
        why = ("the scanner's housing would come nearer the part than the clearance at every point "
               "of the path, leaning or not" if hit is not None else
               "no point of the path leaves room for the scanner (it would be inside the part, against "
               "a wall, or see the part nearer than its field of view begins)")
        raise InputError(why, file=src, stage="passes")
    path = dataclasses.replace(path, patch_index=np.zeros(len(path.position), dtype=np.int64))
    patch = Patch(surface=surface, flattening=flat, view=mean_beam(path, surface), passes=path.n_passes)
    return Plan(surface=surface, flattening=flat, path=path, settings=settings, timings=timings,
                mesh=mesh, patches=(patch,), solid=solid, collided=hit,
                paper=paper or settings.orientation == "normal")
