"""The planning copy of a large mesh: its deviation bound holds, the plan uses it, and the
collision checks allow for it."""

from __future__ import annotations

import numpy as np
import pytest

from postproc.geometry.mesh import prepare
from postproc.geometry.simplify import DEVIATION_MAX, deviation, planning_copy, simplified
from postproc.model import Mesh

from conftest import sphere_cap, wavy


def surface_samples(part, n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) points spread over the faces of ``part`` (uniform barycentric corners, not the
    vertices only)."""
    rng = np.random.default_rng(seed)
    f = rng.integers(0, len(part.faces), n)
    a, b = rng.random(n), rng.random(n)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    tri = part.vertices[part.faces[f]]
    return tri[:, 0] + a[:, None] * (tri[:, 1] - tri[:, 0]) + b[:, None] * (tri[:, 2] - tri[:, 0])


@pytest.mark.parametrize("mesh", [wavy(), sphere_cap(n=161, m=161)], ids=["wavy sheet", "sphere cap"])
def test_the_deviation_bounds_the_distance_from_the_part_to_its_copy(mesh):
    """Every point of the part (sampled on its faces, and its vertices) is within the bound of
    the copy, measured exactly (trimesh's nearest point); the bound is not loose beyond the
    part's own triangle size."""
    import trimesh

    part = prepare(mesh)
    v, f = simplified(part.vertices, part.faces, 4000)
    assert 3500 <= len(f) <= 4000
    copy = Mesh(v, f)
    delta = deviation(part, copy)
    points = np.vstack([surface_samples(part, 20000), part.vertices])
    got = trimesh.proximity.closest_point(trimesh.Trimesh(v, f, process=False), points)[1]
    assert got.max() <= delta
    e = np.linalg.norm(part.vertices[part.faces] - np.roll(part.vertices[part.faces], 1, axis=1), axis=2)
    # the vertices' bounds (where the normal lines meet the copy) are near their exact distances
    assert delta - e.max() / np.sqrt(3.0) <= 2.0 * got.max() + 1e-6
    # the outline is kept: the copy's extent is the part's
    assert np.allclose(v.min(axis=0)[:2], part.vertices.min(axis=0)[:2], atol=1e-9)
    assert np.allclose(v.max(axis=0)[:2], part.vertices.max(axis=0)[:2], atol=1e-9)


def test_a_part_within_the_face_count_or_from_cad_gets_no_copy():
    part = prepare(wavy(41, 31))
    assert planning_copy(part, 10_000) is None  # 2400 faces
    assert planning_copy(part, 0) is None
    big = prepare(wavy(401, 241))  # 192k faces, edges up to 1.2 mm
    copy = planning_copy(big, 10_000)
    assert copy is not None and len(copy.faces) <= 10_000 and copy.faces_read == len(big.faces)
    assert 0 < copy.deviation <= DEVIATION_MAX
    cad = Mesh(big.vertices, big.faces, cad_face=np.zeros(len(big.faces), dtype=np.int64))
    assert planning_copy(prepare(cad), 10_000) is None
    # a copy of a mesh whose own triangles are large would be too far off it (the bound grows
    # with them): planned as read
    assert planning_copy(prepare(wavy()), 10_000) is None  # 48k faces, edges up to 2.4 mm


def test_a_large_part_is_planned_on_its_copy_and_the_collision_check_allows_for_it():
    """A 192k-face sheet with plan_faces 10k: the plan's mesh is the copy (its deviation and
    the face count read recorded), the collision scene subtracts the deviation from every
    distance to the part, and the plan has as many passes as at full resolution."""
    import copy

    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.solve import collision_scene
    from postproc.robot.arm import load_robot
    from postproc.robot.cell import default_mount, translation

    mesh = wavy(401, 241)
    plan = plan_mesh(mesh, PlanSettings(plan_faces=10_000))
    assert plan.mesh.faces_read == len(mesh.faces) and len(plan.mesh.faces) <= 10_000
    assert plan.solid.deviation == plan.mesh.deviation > 0
    assert "simplify" in plan.timings
    full = plan_mesh(mesh, PlanSettings(plan_faces=0))
    assert full.mesh.deviation == 0 and full.path.n_passes == plan.path.n_passes
    assert abs(plan.surface.area - full.surface.area) < 1e-3 * full.surface.area
    robot = load_robot("rv-7frl")
    tool = default_mount(False) @ translation(0, 0, 0.060)
    pose = translation(0.5, -0.15, 0.2)
    q = robot.home
    near = collision_scene(None, robot, tool, plan, pose)
    exact = copy.copy(near)  # the same scene (the scenes built last are kept: not to be changed)
    exact.slack = 0.0
    assert near.slack == plan.mesh.deviation
    assert near.exact(q, "scanner housing", "part") == pytest.approx(
        exact.exact(q, "scanner housing", "part") - plan.mesh.deviation, abs=1e-12)
    assert near.exact(q, "scanner housing", "table") == exact.exact(q, "scanner housing", "table")


def test_plan_faces_has_a_checked_range(cli, tmp_path):
    from conftest import write_stl

    part = write_stl(wavy(41, 31), tmp_path / "wavy.stl")
    for bad in ("5", "-1", "20000000"):
        r = cli("plan", part, "--plan-faces", bad)
        assert r.code == 2 and r.out == "" and "--plan-faces must be 0 or 10000 to 10000000" in r.err
