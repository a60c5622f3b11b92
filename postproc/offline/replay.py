"""The digitizing a program achieves as written (``scanpost check --part``).

The checked program's motion (:func:`~postproc.offline.check.check_program`: each linear move
followed in 1 mm / 0.5° steps from where the arm is, at its programmed speed) is carried into
the part frame of the cell, with the scanner on from the start of the move that switches it on
to the start of the move that switches it off (``Wth M_Out(n)`` and KRL's TRIGGER as the
readers place them; a TRIGGER DELAY is not applied). Each stretch with the scanner on is a
pass; its laser lines come ``speed / frame rate`` apart. The digitizing is then simulated on
the part with the scanner model, as the main command simulates its plan
(:func:`~postproc.scanner.simulate.simulate`).

Approximations: the blending of ``Cnt 1`` / ``C_DIS`` (0.5 mm in the programs scanpost
writes) is not modelled — the corners are followed sharply, within the blend distance of the
controller's path; joint moves never scan (a scanner on during one is a check failure).

Coverage is given of the area the main command's headline ``coverage`` is a share of: for a
part planned whole, every face not facing the table (n·up > −0.2, ``up`` the cell's); for an
open sheet seen from one side, the sheet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry.mesh import is_sheet, prepare, select_surface
from ..model import Mesh, ScanPath, Surface
from ..planning.views import TABLE_FACING
from ..scanner.simulate import SimSettings, simulate
from .check import _LinearMove


@dataclass(frozen=True)
class Replay:
    """coverage: share of ``area_mm2`` digitized. coverage_of: what that area is. passes:
    stretches with the scanner on. scanned_mm: their length. pass_moves: (first move index,
    last move index) of each pass."""

    coverage: float
    coverage_of: str
    area_mm2: float
    passes: int
    scanned_mm: float
    pass_moves: list[tuple[int, int]]


def scanning_moves(program, port: int) -> np.ndarray:
    """(M,) bool: the moves along which the scanner output ``port`` is on (switched when a
    move starts; outputs start off)."""
    on, out = False, np.zeros(len(program.moves), dtype=bool)
    for k, mv in enumerate(program.moves):
        if mv.output is not None and mv.output[0] == port:
            on = mv.output[1]
        out[k] = on and mv.kind == "linear"
    return out


def replay_coverage(result, program, robot, mesh, part_in_base: np.ndarray, up: np.ndarray, scanner,
                    port: int) -> Replay:
    """Simulate the digitizing of the checked program ``result`` (its followed moves) on the part
    ``mesh`` (part frame, m) placed at ``part_in_base`` (4, 4) with ``up`` (3,) its up."""
    on = scanning_moves(program, port)
    index = {id(m): k for k, m in enumerate(program.moves)}
    pieces = [p for p in result.pieces if isinstance(p, _LinearMove) and on[index[id(p.move)]]]
    if not pieces:
        raise InputError("the program has no linear move with the scanner on to replay", stage="replay")
    # passes: consecutive scanning moves (a move not scanning, or missing, between them ends one)
    runs: list[list] = []
    for p in pieces:
        k = index[id(p.move)]
        if runs and index[id(runs[-1][-1].move)] == k - 1:
            runs[-1].append(p)
        else:
            runs.append([p])
    base_to_part = np.linalg.inv(part_in_base)
    pos, vc, vl, pass_no, speeds = [], [], [], [], []
    for n, run in enumerate(runs):
        q = np.vstack([run[0].q_from[None]] + [p.q for p in run])
        tcp = base_to_part @ (robot.fk_fast(q) @ program.tool)
        keep = np.r_[True, np.linalg.norm(np.diff(tcp[:, :3, 3], axis=0), axis=1) > 1e-9]
        tcp = tcp[keep]
        pos.append(tcp[:, :3, 3])
        vc.append(tcp[:, :3, 2])
        vl.append(tcp[:, :3, 0])
        pass_no.append(np.full(len(tcp), n, dtype=np.int64))
        speeds += [p.move.speed for p in run]
    position = np.vstack(pos)
    path = ScanPath(position=position, laser_dir=np.vstack(vl), beam_axis=np.vstack(vc),
                    pass_index=np.concatenate(pass_no), segment_index=np.zeros(len(position), dtype=np.int64),
                    strategy="isovscan", pass_interval=scanner.laser_width * (1.0 - scanner.overlap),
                    laser_width=scanner.laser_width, standoff=scanner.standoff)
    part = prepare(mesh)
    solid = Mesh(part.vertices, part.faces, mesh.source)
    up = np.asarray(up, float) / np.linalg.norm(up)
    if is_sheet(part):
        surface, of = select_surface(part), "the surface (an open sheet)"
    else:
        keep = part.normals @ up > TABLE_FACING
        surface = Surface(vertices=part.vertices, faces=part.faces[keep], normals=part.normals[keep],
                          areas=part.areas[keep], boundary_loops=0, source=mesh.source, face_ids=part.face_ids[keep])
        of = f"every face not facing the table (n·up > {TABLE_FACING:g})"
    pitch = max(speeds) / scanner.frame_rate
    cov = simulate(solid, surface, path, scanner,
                   SimSettings(max_view_angle=math.radians(60.0),
                               frame_spacing=pitch if pitch > scanner.line_pitch else None))
    w = cov.samples.weight
    done = cov.sample_passes > 0
    length = sum(float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in pos)
    return Replay(coverage=float(w[done].sum() / w.sum()), coverage_of=of, area_mm2=float(w.sum()) * 1e6,
                  passes=len(runs), scanned_mm=length * 1e3,
                  pass_moves=[(index[id(r[0].move)], index[id(r[-1].move)]) for r in runs])
