"""Awkward meshes: nearly closed solids, slivers, winding, folds, duplicates, degenerate maps."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from postproc.geometry.mesh import load_mesh, select_surface
from postproc.model import Mesh

from conftest import REPO, cylinder, plane, write_stl

PARTS = REPO / "examples" / "parts"


def closed_part() -> Mesh:
    return load_mesh(PARTS / "closed_part.stl")


def read_path(text: str) -> np.ndarray:
    return np.array([line.split(",") for line in text.splitlines()[1:]], float)


def test_cracked_solid_is_still_scanned_from_outside(cli, tmp_path):
    m = closed_part()
    top = int(np.flatnonzero(m.vertices[m.faces].mean(axis=1)[:, 2] > 0.045)[0])
    cracked = write_stl(Mesh(m.vertices, np.delete(m.faces, top, 0)), tmp_path / "crack.stl")
    run = cli("plan", cracked, "--view", "0,0,1")
    assert run.code == 0, run.err
    data = read_path(run.out)
    assert data[:, 4].min() > 40  # on the curved top (41–50 mm), not the bottom at z = 0
    assert (data[:, 10] < 0).all()  # looking down
    whole = cli("plan", cracked, "--views", "up")  # planned whole from above with +z up: the same top
    assert whole.code == 0, whole.err
    assert read_path(whole.out)[:, 4].min() > 40


def test_zero_area_sliver_does_not_open_a_solid(cli, tmp_path):
    m = closed_part()
    v, f = m.vertices, m.faces
    # split a top edge with a vertex on it: one face becomes two plus a zero-area sliver
    i = int(np.flatnonzero(v[f].mean(axis=1)[:, 2] > 0.045)[0])
    a, b, c = f[i]
    verts = np.vstack([v, (v[a] + v[b]) / 2])
    mid = len(verts) - 1
    faces = np.vstack([np.delete(f, i, 0), [a, mid, c], [mid, b, c], [b, a, mid]])
    obj = tmp_path / "sliver.obj"
    obj.write_text("".join(f"v {float(x) * 1e3!r} {float(y) * 1e3!r} {float(z) * 1e3!r}\n" for x, y, z in verts)
                   + "".join(f"f {p + 1} {q + 1} {r + 1}\n" for p, q, r in faces))
    run = cli("plan", obj, "--views", "up", "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0 and "degenerate" in run.err
    r = json.loads((tmp_path / "r.json").read_text())  # still a solid: from above, only its top is scanned
    assert r["scannable_area_mm2"] == pytest.approx(r["patches"][0]["area_mm2"], rel=1e-6)
    assert read_path((tmp_path / "p.csv").read_text())[:, 4].min() > 40


def test_open_sheet_keeps_the_winding_of_most_of_its_area():
    mesh = plane(n=21, m=21)
    faces = mesh.faces.copy()
    faces[1:] = faces[1:, ::-1]  # all but one face wound towards −z
    surf = select_surface(Mesh(mesh.vertices, faces))
    np.testing.assert_allclose(surf.mean_normal, [0, 0, -1], atol=1e-12)


def test_scrambled_winding_is_made_consistent_and_outward_on_every_piece():
    """A closed solid, a sheet and a second solid, each with a random third of its faces
    reversed: every shared edge is run through both ways after prepare (the winding
    agrees), the solids' normals point out and the sheet keeps its majority side."""
    from postproc.geometry.mesh import consistently_wound, prepare
    from postproc.model import edge_topology

    solid = closed_part()
    sheet = plane(n=31, m=21)
    v = np.vstack([solid.vertices, sheet.vertices + [0.5, 0.0, 0.0], solid.vertices + [0.0, 0.5, 0.0]])
    f = np.vstack([solid.faces, sheet.faces + len(solid.vertices),
                   solid.faces + len(solid.vertices) + len(sheet.vertices)])
    rng = np.random.default_rng(3)
    back = rng.random(len(f)) < 0.33
    back[len(solid.faces)] = False  # the sheet's first face as read: most of it is reversed below
    back[len(solid.faces) + 1:len(solid.faces) + len(sheet.faces)] = True
    scrambled = f.copy()
    scrambled[back] = scrambled[back][:, ::-1]
    part = prepare(Mesh(v, scrambled))
    assert len(part.faces) == len(f)
    assert consistently_wound(part.faces, edge_topology(part.faces))
    centre = part.vertices[part.faces].mean(axis=1)
    for piece in np.unique(part.piece):
        sel = part.piece == piece
        if part.solid[piece]:  # outward: the normals point away from the piece's middle
            out = centre[sel] - centre[sel].mean(axis=0)
            assert (np.einsum("ij,ij->i", out, part.normals[sel]) > 0).mean() > 0.95
        else:  # the side most of the sheet's area had: −z
            assert (part.normals[sel][:, 2] < 0).all()


def test_tube_is_refused_in_the_flatten_stage(cli, tmp_path):
    mesh = cylinder(radius=0.04, length=0.2, angle=2 * np.pi, n=21, m=65)  # seam welded on reading
    f = write_stl(mesh, tmp_path / "tube.stl")
    run = cli("plan", f, "--view", "0,0,1", "--max-angle", "180", "-o", tmp_path / "p.csv")
    assert run.code == 2 and "flatten" in run.err and ("folds" in run.err or "developable" in run.err)
    assert len(run.err.strip().splitlines()) == 1
    run = cli("plan", f, "-o", tmp_path / "p.csv")  # whole: the top of the tube, seen from above
    assert run.code == 0, run.err
    data = read_path(run.out if run.out else (tmp_path / "p.csv").read_text())
    assert (data[:, 10] < -0.4).all() and data[:, 4].min() > 0


def test_folded_quad_gives_a_clean_error(cli, tmp_path):
    f = tmp_path / "bowtie.obj"
    f.write_text("v 0 0 0\nv 100 0 0\nv 0 100 0\nv 100 100 0\nf 1 2 3 4\n")
    run = cli("plan", f, "-o", tmp_path / "p.csv", "--report", tmp_path / "r.json")
    assert run.code == 0, run.err  # whole: its two triangles fold, one looks up and is planned
    assert json.loads((tmp_path / "r.json").read_text())["scannable_area_mm2"] == pytest.approx(5000)
    (tmp_path / "p.csv").unlink()
    (tmp_path / "r.json").unlink()
    run = cli("plan", f, "--view", "0,0,1", "--max-angle", "180", "-o", tmp_path / "p.csv",
              "--report", tmp_path / "r.json")
    assert run.code == 2 and run.out == ""
    assert run.err.startswith("scanpost: error: ") and "Traceback" not in run.err
    assert not (tmp_path / "p.csv").exists() and not (tmp_path / "r.json").exists()


def test_zigzag_follows_the_surface_where_the_projection_folds(cli, tmp_path):
    # 240° of a cylinder: seen along the mean normal, its flanks fold under each other
    mesh = cylinder(radius=0.06, length=0.06, angle=np.radians(240), n=21, m=121)
    f = write_stl(mesh, tmp_path / "c240.stl")
    for strategy in ("zigzag", "isovscan"):
        rep = tmp_path / f"{strategy}.json"
        assert cli("plan", f, "--strategy", strategy, "-q", "--report", rep, "-o", tmp_path / "p.csv").code == 0
        data = read_path((tmp_path / "p.csv").read_text())
        steps = np.linalg.norm(np.diff(data[:, 2:5], axis=0), axis=1)
        same = (np.diff(data[:, 0]) == 0) & (np.diff(data[:, 1]) == 0)
        assert steps[same].max() < 10.0, strategy  # no jumps between the layers (mm)


def test_a_pass_interval_wider_than_the_part_gives_one_pass(cli, tmp_path):
    rep = tmp_path / "r.json"
    run = cli("plan", PARTS / "test_surface.stl", "--pass-interval", "250", "--report", rep,
              "-o", tmp_path / "p.csv", "--orientation", "normal")
    assert run.code == 0, run.err
    assert json.loads(rep.read_text())["passes"] == 1 and "gaps" in run.err


def test_absurd_pass_count_is_refused(cli, tmp_path):
    run = cli("plan", PARTS / "test_surface.stl", "--pass-interval", "0.01", "-o", tmp_path / "p.csv")
    assert run.code == 2 and "--pass-interval" in run.err and "0.77 to 770 mm" in run.err


def test_duplicate_faces_are_dropped_with_a_warning(cli, tmp_path):
    mesh = plane(n=11, m=11)
    f = write_stl(Mesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces[:5]])), tmp_path / "dup.stl")
    run = cli("plan", f, "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    assert "duplicate faces" in run.err


def test_two_outputs_on_one_file_are_refused(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f, "-o", tmp_path / "x.json", "--report", tmp_path / "x.json")
    assert run.code == 2 and "same file" in run.err and not (tmp_path / "x.json").exists()


def test_outputs_do_not_depend_on_the_blas_thread_count(tmp_path):
    out = {}
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        target = tmp_path / f"p{threads}.json"
        subprocess.run([sys.executable, "-m", "postproc.cli", "plan", str(PARTS / "ski_mask.stl"),
                        "-q", "-o", str(target)], check=True, env=env)
        out[threads] = target.read_bytes()
    assert out["1"] == out["2"]


def test_binary_stl_is_read_as_trimesh_reads_it():
    """The binary STL reader (numpy records) gives trimesh's vertices and faces, corner by corner."""
    import trimesh

    from postproc.geometry.mesh import _read_binary_stl

    part = REPO / "examples" / "parts" / "half_tube.stl"
    vertices, faces = _read_binary_stl(str(part))
    ref = trimesh.load(part, file_type="stl", force="mesh", process=False)
    assert np.array_equal(vertices, np.asarray(ref.vertices, dtype=np.float64))
    assert np.array_equal(faces, np.asarray(ref.faces))


def test_float32_corners_weld_as_float64_ones():
    """A binary STL's corners are welded in float32, as stored: the same vertices and faces
    as welding them in float64, on a real part and on a sheet whose corners touch cell edges."""
    from postproc.geometry.mesh import _merge_vertices, _read_binary_stl
    from postproc.model import bounds

    corners, faces = _read_binary_stl(str(REPO / "examples" / "parts" / "half_tube.stl"))
    assert corners.dtype == np.float32
    rng = np.random.default_rng(3)
    grid = (rng.integers(0, 50, (3000, 3)) * 0.25).astype(np.float32)  # on cell-aligned values
    for pts, tri in ((corners, faces), (grid, np.arange(3000).reshape(-1, 3))):
        v32, f32 = _merge_vertices(pts, tri)
        v64, f64 = _merge_vertices(pts.astype(np.float64), tri)
        assert v32.dtype == np.float64
        assert np.array_equal(v32, v64) and np.array_equal(f32, f64)
        assert len(v32) < len(pts)  # copies were welded
        lo, hi = bounds(pts)
        assert np.array_equal(lo, pts.min(axis=0)) and np.array_equal(hi, pts.max(axis=0))


def test_a_warning_is_said_once_though_the_plan_is_solved_again(capsys, tmp_path):
    """Issue 28: "371 separate pieces …" was printed twice: a plan solved again (the paper's
    orientation, a re-plan after a collision) repeats its warnings word for word. Each run of
    the command line says a warning once; the next run says it again."""
    import logging

    from postproc.cli import _configure_logging
    from postproc.pipeline import PlanSettings, plan_mesh

    a = plane(width=0.15, height=0.1, n=9, m=7)
    two = Mesh(np.vstack([a.vertices, a.vertices + [0.2, 0.0, 0.0]]), np.vstack([a.faces, a.faces + len(a.vertices)]))
    settings = PlanSettings(view=(0.0, 0.0, 1.0))
    for run in range(2):
        _configure_logging(0)
        for _ in range(2):
            plan_mesh(two, settings)
        logging.getLogger("scanpost").info("not a warning")
        err = capsys.readouterr().err
        assert err.count("the surface has 2 separate pieces") == 1, (run, err)


def test_a_triangle_soup_is_planned_not_dropped_as_debris(cli, tmp_path):
    """Issue 28: faces that share no edge are each a "small separate piece" (under 0.2 % of the
    area): all were dropped, and segment failed on an empty part (a traceback). They are kept,
    with a warning that says what the file is."""
    rng = np.random.default_rng(1)
    n = 600
    corner = np.c_[rng.uniform(0.0, 0.2, (n, 2)), np.zeros(n)]
    v = np.repeat(corner, 3, axis=0) + np.tile([[0, 0, 0], [0.003, 0, 0], [0, 0.003, 0]], (n, 1))
    f = write_stl(Mesh(v, np.arange(3 * n).reshape(n, 3)), tmp_path / "soup.stl")
    run = cli("plan", f, "--up", "0,0,1", "-o", tmp_path / "p.csv")
    assert "Traceback" not in run.err and "RuntimeWarning" not in run.err, run.err
    assert "the part is 600 separate pieces, none of 0.2 % of the area or more" in run.err, run.err
    assert run.code == 0, run.err
