"""Shared helpers: analytic test surfaces and an in-process CLI runner."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

if os.environ.get("PYTEST_XDIST_WORKER"):  # one BLAS thread a worker (pytest -n): the workers share the cores
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402 (after the thread count)
import pytest

from postproc.cli import main
from postproc.model import Mesh

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"


#: the files that take longest (each runs on one worker with ``pytest -n auto --dist
#: loadfile``), collected first so that the workers end on the short ones together
SLOW_FILES = ("test_whole_part_jobs.py", "test_whole_part.py", "test_cad.py", "test_hardening.py",
              "test_simulate.py", "test_check.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(SLOW_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: a file's tests stay in order


def grid_faces(n: int, m: int) -> np.ndarray:
    """Faces of an n × m vertex grid (row-major), counter-clockwise seen from +z."""
    idx = np.arange(n * m).reshape(n, m)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)


def grid_mesh(fn, n: int = 61, m: int = 41, jitter: float = 0.0, seed: int = 0) -> Mesh:
    """Mesh of the parametric surface fn(u, v) -> (N, 3) metres over (u, v) ∈ [0, 1]²."""
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, m), indexing="ij")
    if jitter:
        rng = np.random.default_rng(seed)
        interior = (u > 0) & (u < 1) & (v > 0) & (v < 1)
        u = u + interior * rng.uniform(-jitter, jitter, u.shape) / (n - 1)
        v = v + interior * rng.uniform(-jitter, jitter, v.shape) / (m - 1)
    return Mesh(vertices=fn(u.ravel(), v.ravel()), faces=grid_faces(n, m))


def plane(width=0.3, height=0.2, tilt=0.0, **kw) -> Mesh:
    """A rectangle width × height (m), rotated by ``tilt`` rad about x."""
    c, s = np.cos(tilt), np.sin(tilt)
    return grid_mesh(lambda u, v: np.stack([width * u, height * v * c, height * v * s], 1), **kw)


def cylinder(radius=0.3, length=0.4, angle=0.8, **kw) -> Mesh:
    """A patch of the cylinder y² + z² = r² along x, normals outwards (+z at v = 0.5)."""
    def fn(u, v):
        th = (v - 0.5) * angle
        return np.stack([length * u, radius * np.sin(th), radius * np.cos(th)], 1)
    return grid_mesh(fn, **kw)


def sphere_cap(radius=0.25, half_angle=0.6, **kw) -> Mesh:
    """A cap of the sphere of ``radius`` around +z, outward normals (polar grid in disguise)."""
    def fn(u, v):
        a, b = (u - 0.5) * 2 * half_angle, (v - 0.5) * 2 * half_angle
        d = np.stack([np.tan(a), np.tan(b), np.ones_like(a)], 1)
        return radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    return grid_mesh(fn, **kw)


def wavy(n: int = 201, m: int = 121) -> Mesh:
    """A 0.3 × 0.2 m sheet waving ±20 mm, 2 (n − 1)(m − 1) faces (48k by default)."""
    def fn(u, v):
        x, y = 0.3 * u, 0.2 * v
        return np.stack([x, y, 0.02 * np.sin(10 * x) * np.cos(12 * y) + 0.01 * np.sin(25 * x + 7 * y)], 1)
    return grid_mesh(fn, n, m)


def _polygon_area(r: float, n: int) -> float:
    return 0.5 * n * r * r * np.sin(2 * np.pi / n)


def machined_block(extra=None):
    """A 200 × 140 × 60 mm block (mm, z up): a boss R 25 × 30 mm at (150, 70), a pocket
    60 × 40 × 20 mm at x 20–80, y 50–90, four through holes R 6, a 6 mm 45° chamfer round the
    top edges. Returns (trimesh, its up-facing area in mm²: top, chamfer, boss top, pocket
    floor). ``extra``: a function (manifold3d module, the part) -> the part, for variants."""
    import manifold3d as m3d
    import trimesh

    L, W, H, c, R, r = 200.0, 140.0, 60.0, 6.0, 25.0, 6.0
    corners = [(x, y, 0) for x in (0, L) for y in (0, W)] + [(x, y, H - c) for x in (0, L) for y in (0, W)] \
        + [(x, y, H) for x in (c, L - c) for y in (c, W - c)]
    part = m3d.Manifold.hull_points(np.array(corners, float))
    part = part + m3d.Manifold.cylinder(30.0, R, R, 64).translate((150.0, 70.0, H))
    part = part - m3d.Manifold.cube((60.0, 40.0, 21.0)).translate((20.0, 50.0, H - 20.0))
    for x, y in ((100.0, 25.0), (100.0, 115.0), (185.0, 20.0), (185.0, 120.0)):
        part = part - m3d.Manifold.cylinder(H + 2, r, r, 32).translate((x, y, -1.0))
    if extra is not None:
        part = extra(m3d, part)
    mesh = part.to_mesh()
    # the top less the holes (the pocket floor and the boss top stand in for their openings)
    # and the four chamfer trapezoids, c·√2 wide
    up = (L - 2 * c) * (W - 2 * c) - 4 * _polygon_area(r, 32) + 2 * ((L - c) + (W - c)) * c * np.sqrt(2)
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)), up


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    """The machined block (:func:`machined_block`) as an STL in mm, and its up-facing area (mm²)."""
    import trimesh

    mesh, up = machined_block()
    path = tmp_path_factory.mktemp("block") / "block.stl"
    trimesh.Trimesh(mesh.vertices, mesh.faces).export(path)
    return path, up


def write_stl(mesh: Mesh, path: Path, scale: float = 1e3) -> Path:
    """Write ``mesh`` as binary STL in millimetres (scale 1e3 from metres)."""
    import trimesh

    trimesh.Trimesh(mesh.vertices * scale, mesh.faces, process=False).export(path)
    return path


@dataclasses.dataclass
class Run:
    code: int
    out: str
    err: str


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: cli("plan", "part.stl", ...) -> Run(code, out, err)."""
    def run(*argv: str) -> Run:
        capsys.readouterr()
        code = main([str(a) for a in argv])
        cap = capsys.readouterr()
        return Run(code, cap.out, cap.err)
    return run


def small_plan(robot: str):
    """A 120 × 80 mm plate at a fixed place, timed on ``robot``: a small, stable program for
    each dialect (the golden programs, tests/make_golden.py)."""
    import logging

    from postproc.pipeline import PlanSettings, plan_mesh, plan_timed
    from postproc.robot.cell import Cell, pose

    logging.getLogger("scanpost").setLevel(logging.ERROR)
    plan = plan_mesh(plane(width=0.12, height=0.08, n=13, m=9), PlanSettings())
    # the IRB 120 reaches 0.58 m; the LR Mate's base frame is at the height of its J2
    at = {"abb": (0.3, -0.06, 0.1), "fanuc": (0.4, -0.06, -0.2)}.get(robot, (0.45, -0.06, 0.2))
    cell = Cell(part=pose(at, (0, 0, 0)))
    return plan_timed(plan, robot, cell)
