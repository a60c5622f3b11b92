"""A second set-up: the part turned so that the scanner reaches what the first set-up left,
the side it stood on above all; their coverage merged on the whole part.

The second set-up's up is the user's, or the one of the candidates — the part turned over
(−up) and laid on each of its four sides (± the two axes of its box across up) — under which
the most area that the first set-up left undigitized is accessible
(:func:`~postproc.planning.views.accessible`). It is planned like the first, on the faces the
first left undigitized only (``PlanSettings.skip_faces``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..emit.dialects import krl, melfa, rapid, tp, urscript
from ..model import Surface, bounds, used_vertices
from ..planning.views import accessible
from ..robot.placement import align
from ..scanner.simulate import SimSettings, simulate
from .stages import Plan


def whole_surface(plan: Plan) -> Surface:
    """Every face of the part as planned (wound outwards; face_ids index ``plan.mesh``)."""
    seg = plan.segmentation
    solid = plan.solid if plan.solid is not None else plan.mesh
    v, f = solid.vertices, solid.faces
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area = 0.5 * np.linalg.norm(n, axis=1)
    ids = seg.face_ids if seg is not None else np.arange(len(f))
    return Surface(vertices=v, faces=f, normals=n / np.maximum(2 * area, 1e-300)[:, None], areas=area,
                   boundary_loops=0, source=plan.surface.source, face_ids=np.asarray(ids))


def digitized_samples(plan: Plan, surface: Surface, path, scanning, frame_spacing=None):
    """((S,) bool, the :class:`~postproc.scanner.simulate.Samples`): the samples of
    ``surface`` (:func:`whole_surface` of the first set-up) that ``path`` digitizes with the
    laser on where ``scanning``."""
    cov = simulate(plan.solid or plan.mesh, surface, path, plan.settings.scanner,
                   SimSettings(frame_spacing=frame_spacing), scanning)
    return cov.sample_passes > 0, cov.samples


def candidate_ups(plan: Plan) -> list[np.ndarray]:
    """The second set-up's candidate ups (part frame): −up, then ± the two axes of the part's
    box across up (the bounding box of its vertices turned with up to +z)."""
    up = np.asarray(plan.up, float)
    solid = plan.solid if plan.solid is not None else plan.mesh
    pts = solid.vertices[used_vertices(solid.faces, len(solid.vertices))]
    rest = align(up, np.array([0.0, 0.0, 1.0]))[:3, :3]
    flat = (pts @ rest.T)[:, :2]
    flat = flat - flat.mean(axis=0)
    _, vecs = np.linalg.eigh(flat.T @ flat)  # the box's axes across up: the principal ones
    axes = [rest.T @ np.r_[vecs[:, k], 0.0] for k in (1, 0)]
    return [-up] + [sign * a for a in axes for sign in (1.0, -1.0)]


def choose_second_up(plan: Plan, surface: Surface, done: np.ndarray, samples) -> tuple[np.ndarray, float]:
    """(up, area m²): of :func:`candidate_ups`, the one under which the most of the area the
    first set-up left undigitized (``done``: per sample of ``surface``) is accessible."""
    solid = plan.solid if plan.solid is not None else plan.mesh
    pts = solid.vertices[used_vertices(solid.faces, len(solid.vertices))]
    lo, hi = bounds(pts)
    scale = float(np.linalg.norm(hi - lo))
    left = np.flatnonzero(~done)
    best, gain = None, -1.0
    for up in candidate_ups(plan):
        up = up / np.linalg.norm(up)
        rest = float((pts @ up).min())
        sel = left[samples.normals[left] @ up > -0.2]
        got = accessible(solid, samples.points[sel], samples.normals[sel], up, rest, scale) if len(sel) else []
        area = float(samples.weight[sel][np.asarray(got, dtype=bool)].sum()) if len(sel) else 0.0
        if area > gain + 1e-12:
            best, gain = up, area
    return best, gain


def second_settings(plan: Plan, up: np.ndarray, surface: Surface, done: np.ndarray, samples):
    """The second set-up's settings: ``up``, and the faces (of ``plan.mesh``) the first set-up
    digitized most of skipped."""
    face = surface.face_ids[samples.face]
    w = samples.weight
    total = np.bincount(face, weights=w, minlength=len(plan.mesh.faces))
    got = np.bincount(face, weights=w * done, minlength=len(plan.mesh.faces))
    skip = np.flatnonzero((total > 0) & (got >= 0.5 * total))
    return dataclasses.replace(plan.settings, up=tuple(float(x) for x in up), skip_faces=tuple(int(i) for i in skip))


def merged_report(surface: Surface, samples, digitized: list[np.ndarray]) -> dict:
    """The set-ups' coverage merged on the whole part: {"whole_area_mm2", "coverage_whole" (a
    sample digitized in any set-up), "coverage_whole_by_setup" (each alone)}."""
    w = samples.weight
    total = float(w.sum())
    anyone = np.logical_or.reduce(digitized)
    return {"whole_area_mm2": round(total * 1e6, 3),
            "coverage_whole": round(float(w[anyone].sum()) / total, 6),
            "coverage_whole_by_setup": [round(float(w[d].sum()) / total, 6) for d in digitized]}


def setup_name(robot: str, base: str, k: int) -> str:
    """The program name of set-up ``k`` (1-based; the first keeps ``base``) by the dialect's
    rules: MELFA capitals and digits (``BASES2``), TP ``BASE_S2``, KRL, RAPID and RoboDK ``base_s2``."""
    if k == 1:
        return base
    if robot == "melfa":
        return base[:melfa.NAME_LIMIT - 2] + f"S{k}"
    if robot == "kuka":
        return base[:krl.NAME_LIMIT - 3] + f"_s{k}"
    if robot == "abb":
        return base[:rapid.NAME_LIMIT - 3] + f"_s{k}"
    if robot == "fanuc":
        return base[:tp.NAME_LIMIT - 3] + f"_S{k}"
    if robot == "ur":
        return base[:urscript.NAME_LIMIT - 3] + f"_s{k}"
    return f"{base}_s{k}"


def describe_up(up: np.ndarray) -> str:
    """The up as a short text, mm-free: ``(0, 0, -1)``."""
    return "(" + ", ".join(f"{x:.3g}" if abs(x) > 1e-9 else "0" for x in up) + ")"

