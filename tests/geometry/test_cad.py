"""STEP and IGES parts: read through gmsh's OpenCASCADE kernel and tessellated (postproc.geometry.cad).

The files are built here with gmsh's own OCC kernel (no CAD binary in the repository): a block
with a cylindrical boss, a pocket and filleted top edges; the same in inches; two solids; a
STEP of curves only; and broken files.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from postproc.errors import InputError
from postproc.geometry.cad import TESSELLATION, load_cad
from postproc.geometry.mesh import load_mesh, prepare
from postproc.geometry.segment import split_by_normals
from postproc.model import edge_topology

from conftest import REPO

gmsh = pytest.importorskip("gmsh")

BOX = (160.0, 100.0, 30.0)  # mm
BOSS = (40.0, 50.0, 15.0, 15.0)  # centre x, y, radius, height (mm) on the top
POCKET = (90.0, 25.0, 50.0, 50.0, 15.0)  # x, y, width, length, depth (mm) from the top
FILLET = 5.0  # mm, the top edges of the block's outline


def _session():
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)


def _block(free_curve: bool = False) -> dict:
    """Build the block in gmsh's OCC; return its reference figures (mm, from OCC itself)."""
    occ = gmsh.model.occ
    x, y, z = BOX
    b = occ.addBox(0, 0, 0, x, y, z)
    cx, cy, r, h = BOSS
    boss = occ.addCylinder(cx, cy, z, 0, 0, h, r)
    px, py, pw, pl, pd = POCKET
    pocket = occ.addBox(px, py, z - pd, pw, pl, pd + 1)
    out, _ = occ.fuse([(3, b)], [(3, boss)])
    out, _ = occ.cut(out, [(3, pocket)])
    occ.synchronize()
    near = lambda a, b: abs(a - b) < 1e-3  # noqa: E731
    top = []
    for _, c in gmsh.model.getEntities(1):
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(1, c)
        if near(z0, z) and near(z1, z) and ((near(x0, x1) and (near(x0, 0) or near(x0, x))) or
                                            (near(y0, y1) and (near(y0, 0) or near(y0, y)))):
            top.append(c)
    occ.fillet([out[0][1]], top, [FILLET])
    occ.synchronize()
    vol = gmsh.model.getEntities(3)[0][1]
    ref = {"volume": occ.getMass(3, vol), "faces": len(gmsh.model.getEntities(2)),
           "area": sum(occ.getMass(2, s) for _, s in gmsh.model.getEntities(2))}
    if free_curve:
        occ.addLine(occ.addPoint(0, 0, 100), occ.addPoint(10, 0, 100))
        occ.synchronize()
    return ref


def _write(path: Path, build, *args) -> dict:
    _session()
    try:
        ref = build(*args)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return ref


def _curves_only():
    occ = gmsh.model.occ
    occ.addCircle(0, 0, 0, 20)
    occ.addLine(occ.addPoint(0, 0, 0), occ.addPoint(50, 0, 0))
    occ.synchronize()
    return {}


def _two_solids():
    occ = gmsh.model.occ
    occ.addBox(0, 0, 0, 100, 60, 20)
    occ.addCylinder(150, 30, 0, 0, 0, 30, 20)
    occ.synchronize()
    return {}


def _in_inches(text: str) -> str:
    """The same STEP with its length unit declared as the inch (the numbers unchanged)."""
    mm = re.search(r"#(\d+) = \( LENGTH_UNIT\(\) NAMED_UNIT\(\*\) SI_UNIT\(\.MILLI\.,\.METRE\.\) \);", text)
    assert mm, "gmsh's STEP writer changed its unit entity"
    n = int(re.findall(r"#(\d+)\s*=", text)[-1])
    inch = (f"#{mm.group(1)} = ( CONVERSION_BASED_UNIT('INCH',#{n + 1}) LENGTH_UNIT() NAMED_UNIT(#{n + 3}) );")
    extra = (f"#{n + 1} = LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#{n + 2});\n"
             f"#{n + 2} = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n"
             f"#{n + 3} = DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);\n")
    text = text.replace(mm.group(0), inch)
    return text.replace("ENDSEC;\nEND-ISO-10303-21;", extra + "ENDSEC;\nEND-ISO-10303-21;")


def _small_block():
    """A 40 × 30 × 10 box with a boss of radius 5, 5 high (in mm; in inches, 1 m long)."""
    occ = gmsh.model.occ
    box, boss = occ.addBox(0, 0, 0, 40, 30, 10), occ.addCylinder(20, 15, 10, 0, 0, 5, 5)
    occ.fuse([(3, box)], [(3, boss)])
    occ.synchronize()
    return {}


def _cone():
    gmsh.model.occ.addCone(0, 0, 0, 0, 0, 60, 30, 0)  # a full cone: its apex is a singular point
    gmsh.model.occ.synchronize()
    return {}


@pytest.fixture(scope="module")
def cad_dir(tmp_path_factory) -> tuple[Path, dict]:
    d = tmp_path_factory.mktemp("cad")
    ref = _write(d / "block.step", _block)
    _write(d / "block.igs", _block)
    _write(d / "annotated.step", _block, True)
    _write(d / "curves.step", _curves_only)
    _write(d / "two.step", _two_solids)
    _write(d / "cone.step", _cone)
    text = (d / "two.step").read_text()
    names = iter(["Bracket", "Pin"])
    for old in sorted(set(re.findall(r"PRODUCT\('([^']*\.\d+)'", text))):
        text = text.replace(f"'{old}'", f"'{next(names)}'")
    (d / "two.step").write_text(text)
    _write(d / "small.step", _small_block)
    _write(d / "small.igs", _small_block)
    (d / "inch.step").write_text(_in_inches((d / "small.step").read_text()))
    return d, ref


@pytest.fixture(scope="module")
def block(cad_dir):
    d, ref = cad_dir
    return load_mesh(d / "block.step"), ref


def _volume(v: np.ndarray, f: np.ndarray) -> float:
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def test_step_block_is_closed_and_matches_the_cad(block):
    mesh, ref = block
    assert mesh.cad.format == "STEP" and mesh.cad.faces == ref["faces"] == 17
    assert mesh.cad.tessellation == TESSELLATION
    topo = edge_topology(mesh.faces)
    assert (topo.edge_face_count == 2).all()  # conforming: a closed solid
    part = prepare(mesh)
    assert part.solid.all()
    area = float(part.areas.sum()) * 1e6
    assert area == pytest.approx(ref["area"], rel=2e-3)
    assert abs(_volume(part.vertices, part.faces)) * 1e9 == pytest.approx(ref["volume"], rel=2e-3)
    lo, hi = mesh.vertices.min(axis=0) * 1e3, mesh.vertices.max(axis=0) * 1e3
    np.testing.assert_allclose(lo, [0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(hi, [BOX[0], BOX[1], BOX[2] + BOSS[3]], atol=1e-6)


def test_every_triangle_keeps_its_cad_face(block):
    mesh, _ = block
    assert mesh.cad_face.shape == (len(mesh.faces),)
    assert sorted(set(mesh.cad_face.tolist())) == list(range(1, 18))
    part = prepare(mesh)
    np.testing.assert_array_equal(part.cad_face, mesh.cad_face[part.face_ids])
    # a planar CAD face has one normal: the boss top (z = 45 mm) is flat
    top = part.vertices[part.faces].mean(axis=1)[:, 2] > (BOX[2] + BOSS[3] - 1e-3) * 1e-3
    assert len(set(part.cad_face[top].tolist())) == 1
    np.testing.assert_allclose(part.normals[top] @ [0, 0, 1], 1.0, atol=1e-9)


@pytest.mark.parametrize("tol_mm", [0.05, 0.3])
def test_chordal_tolerance_on_the_boss(cad_dir, tol_mm):
    """Every vertex of the cylinder face lies on it; edge midpoints (where a chord sags most)
    stay within the chordal tolerance of it."""
    d, _ = cad_dir
    mesh = load_mesh(d / "block.step", tessellation=tol_mm * 1e-3)
    cx, cy, r, h = (x * 1e-3 for x in BOSS)
    v = mesh.vertices
    radial = np.hypot(v[:, 0] - cx, v[:, 1] - cy)
    side = np.abs(radial[mesh.faces] - r).max(axis=1) < 1e-7
    side &= (v[mesh.faces][:, :, 2] > BOX[2] * 1e-3 - 1e-9).all(axis=1)
    assert side.sum() > 20
    assert len(set(mesh.cad_face[side].tolist())) == 1  # the boss's side is one CAD face
    f = mesh.faces[side]
    mids = 0.5 * (v[f] + v[np.roll(f, -1, axis=1)])
    sag = r - np.hypot(mids[..., 0] - cx, mids[..., 1] - cy)
    assert sag.max() <= tol_mm * 1e-3 * 1.001
    assert sag.max() >= 0.2 * tol_mm * 1e-3  # not much finer than asked


def test_tessellation_is_the_same_every_time(cad_dir, block):
    d, _ = cad_dir
    again = load_mesh(d / "block.step")
    np.testing.assert_array_equal(again.vertices, block[0].vertices)
    np.testing.assert_array_equal(again.faces, block[0].faces)
    np.testing.assert_array_equal(again.cad_face, block[0].cad_face)


def test_units_come_from_the_file(cad_dir, caplog):
    """A STEP file in inches (a 40 × 30 × 10 box with a boss; 1 m long) is read in inches, and
    --units given with it is ignored, saying so."""
    d, _ = cad_dir
    inch = load_mesh(d / "inch.step")
    np.testing.assert_allclose(inch.vertices.min(axis=0), [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(inch.vertices.max(axis=0), np.array([40, 30, 15]) * 25.4e-3, rtol=1e-9)
    with caplog.at_level("WARNING", logger="scanpost"):
        again = load_mesh(d / "inch.step", units="mm")
    assert "--units mm is ignored" in caplog.text
    np.testing.assert_array_equal(again.vertices, inch.vertices)


def test_iges_is_sewn_closed(cad_dir, block):
    d, ref = cad_dir
    mesh = load_mesh(d / "block.igs")
    assert mesh.cad.format == "IGES" and mesh.cad.faces == 17 and mesh.cad.solids == () and mesh.cad.sheets == 17
    assert (edge_topology(mesh.faces).edge_face_count == 2).all()
    part = prepare(mesh)
    assert float(part.areas.sum()) * 1e6 == pytest.approx(ref["area"], rel=2e-3)


def test_assembly_solids_are_all_read_and_named(cad_dir):
    d, _ = cad_dir
    mesh = load_mesh(d / "two.step")
    assert mesh.cad.solids == ("Bracket", "Pin")
    assert mesh.cad.faces == 9
    part = prepare(mesh)
    assert len(part.solid) == 2 and part.solid.all()


def test_annotation_curves_and_pmi_are_counted_and_left_out(cad_dir, tmp_path, caplog):
    d, _ = cad_dir
    text = (d / "annotated.step").read_text()
    pmi = ("#90001 = DIMENSIONAL_SIZE(#90002,'diameter');\n#90002 = SHAPE_ASPECT('','',#90003,.T.);\n"
           "#90004 = ( GEOMETRIC_TOLERANCE('flatness','',#90005,#90002) FLATNESS_TOLERANCE() );\n")
    (tmp_path / "pmi.step").write_text(text.replace("ENDSEC;\nEND-ISO-10303-21;", pmi + "ENDSEC;\nEND-ISO-10303-21;"))
    with caplog.at_level("WARNING", logger="scanpost"):
        mesh = load_mesh(tmp_path / "pmi.step")
    ignored = dict(mesh.cad.ignored)
    assert ignored["free (annotation) curves"] == 1
    assert ignored["PMI items (dimensions, tolerances, datums)"] == 2
    assert "left out" in caplog.text and "1 free (annotation) curves" in caplog.text
    assert mesh.cad.faces == 17  # the solid is all there


def test_split_by_normals_keeps_cad_faces_whole(block):
    """The top of the block with its fillets, split in two by its normals: each CAD face
    falls whole into one region."""
    mesh, _ = block
    part = prepare(mesh)
    up = part.normals @ [0, 0, 1] > 0.5
    from postproc.geometry.mesh import face_components

    idx = np.flatnonzero(up)
    comp = face_components(part.faces[idx])
    patch = idx[comp == np.argmax(np.bincount(comp, weights=part.areas[idx]))]
    assert len(set(part.cad_face[patch].tolist())) >= 3
    regions = split_by_normals(part, patch)
    assert len(regions) == 2
    owner = {}
    for r, faces in enumerate(regions):
        for c in set(part.cad_face[faces].tolist()):
            assert owner.setdefault(c, r) == r, f"CAD face {c} cut between regions"


@pytest.mark.parametrize("make, problem", [
    (lambda t: t[: len(t) // 2], "cut short"),
    (lambda t: "hello, I am not a STEP file\n", "not a STEP file"),
    (lambda t: re.sub(r"#\d+ = ADVANCED_FACE\([^;]*;\n", "", t), None),  # no faces left in the data
    (lambda t: "", "empty"),
])
def test_bad_step_exits_2_with_one_line(cad_dir, tmp_path, cli, make, problem):
    d, _ = cad_dir
    bad = tmp_path / "bad.step"
    bad.write_text(make((d / "block.step").read_text()))
    run = cli("plan", bad, "-o", tmp_path / "p.csv")
    assert run.code == 2 and run.out == ""
    lines = run.err.strip().splitlines()
    assert len(lines) == 1 and "bad.step" in lines[0], run.err
    if problem:
        assert problem in lines[0]
    assert not (tmp_path / "p.csv").exists()


def test_step_of_curves_only_exits_2(cad_dir, tmp_path, cli):
    d, _ = cad_dir
    run = cli("plan", d / "curves.step", "-o", tmp_path / "p.csv")
    assert run.code == 2 and run.out == ""
    assert "no solid or surface" in run.err and len(run.err.strip().splitlines()) == 1


def test_bad_iges_exits_2(tmp_path, cli, cad_dir):
    d, _ = cad_dir
    text = (d / "block.igs").read_text()
    for name, body, problem in [("cut.igs", text[: len(text) // 3], "cut short"),
                                ("junk.iges", "solid x\nfacet normal 0 0 1\n", "not an IGES file")]:
        (tmp_path / name).write_text(body)
        run = cli("plan", tmp_path / name)
        assert run.code == 2 and run.out == "" and problem in run.err, run.err


@pytest.mark.parametrize("value", ["0", "-1", "100", "nan"])
def test_tessellation_out_of_range_exits_2(cad_dir, cli, value):
    d, _ = cad_dir
    run = cli("plan", d / "block.step", "--tessellation", value)
    assert run.code == 2 and run.out == "" and "tessellation" in run.err


def test_load_cad_checks_its_tolerance(cad_dir):
    d, _ = cad_dir
    with pytest.raises(InputError, match="tessellation"):
        load_cad(d / "block.step", tessellation=1.0)


def test_gmsh_chatter_stays_off_the_console(cad_dir, tmp_path, capfd):
    """OpenCASCADE prints to file descriptors 1 and 2 itself: none of it shows."""
    from postproc.cli import main

    d, _ = cad_dir
    capfd.readouterr()
    code = main(["plan", str(d / "small.igs"), "-o", str(tmp_path / "p.csv"), "-q", "--views", "up"])
    out, err = capfd.readouterr()
    assert code == 0 and out == "" and err == ""
    code = main(["plan", str(d / "small.step"), "-o", str(tmp_path / "p.csv"), "--views", "up"])
    out, err = capfd.readouterr()
    assert code == 0 and out == ""
    assert all(line.startswith(("scanpost", "  ", "    ")) for line in err.splitlines()), err
    assert "Total number" not in err and "***" not in err and "Info" not in err


def test_plan_summary_and_report_show_the_cad_and_its_stages(cad_dir, tmp_path, cli):
    d, _ = cad_dir
    run = cli("plan", d / "two.step", "-o", tmp_path / "p.csv", "--report", tmp_path / "r.json")
    assert run.code == 0, run.err
    assert "CAD       STEP, 2 solids (Bracket, Pin): 9 faces tessellated to 0.1 mm" in run.err
    assert re.search(r"read \d+\.\d\d s, tessellate \d+\.\d\d s", run.err)
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["cad"]["solids"] == ["Bracket", "Pin"] and r["cad"]["cad_faces"] == 9
    assert r["cad"]["tessellate_s"] > 0 and r["cad"]["triangles"] > 100
    planned = [p for p in r["patches"] if p["passes"]]
    assert planned and all(p["cad_faces"] for p in planned)


def test_main_command_digitizes_the_block(cad_dir, tmp_path, cli):
    """The main command on the STEP block, replayed independently on gmsh's own tessellation
    of the file: at least 93 % of the up-facing area digitized. Only the up-facing faces are
    planned (--views up): the whole-part job is tested on the STL block (test_whole_part.py),
    and here it would only add half a minute."""
    from replay import replay

    d, _ = cad_dir
    traj, rep = tmp_path / "t.csv", tmp_path / "r.json"
    run = cli(d / "block.step", "--robot", "melfa", "-o", tmp_path / "BLOCK.prg", "--trajectory", traj,
              "--report", rep, "--save-cell", tmp_path / "cell.toml", "--views", "up")
    assert run.code == 0, run.err
    assert "tessellate" in run.err.splitlines()[-1]
    # the program, checked with the STEP part where the cell put it: no collision
    check = cli("check", tmp_path / "BLOCK.prg", "--robot", "melfa", "--part", d / "block.step",
                "--cell", tmp_path / "cell.toml")
    assert check.code == 0, check.err
    got = replay(d / "block.step", "mm", traj, rep)
    assert got["coverage"] >= 0.93, got
    r = json.loads(rep.read_text())
    assert abs(r["coverage_up"] - got["coverage"]) <= 0.03 and r["coverage_up"] <= got["coverage"] + 0.02
    # the up-facing area replayed is the block's: the flat top (boss top and pocket floor in
    # its place) and the fillets' arcs within 60° of up
    flat = (BOX[0] - 2 * FILLET) * (BOX[1] - 2 * FILLET)
    arcs = 2 * (BOX[0] + BOX[1] - 4 * FILLET) * FILLET * math.pi / 3
    assert got["up_area_mm2"] == pytest.approx(flat + arcs, rel=0.02)


def test_a_crash_of_the_reader_is_an_input_error():
    """OpenCASCADE may crash on a broken file: the read runs in a child process, and its
    death is one error line, not a crash of scanpost."""
    import os
    import signal

    from postproc.geometry.cad import _in_child

    with pytest.raises(InputError, match="crashed reading the file.*SIGSEGV"):
        _in_child(lambda name: os.kill(os.getpid(), signal.SIGSEGV), "part.step")
    with pytest.raises(InputError, match="from the child"):
        _in_child(lambda name: (_ for _ in ()).throw(InputError("from the child")), "part.step")
    assert _in_child(lambda name, x: (name, x * 2), "part.step", 21) == ("part.step", 42)


def test_a_read_that_hangs_is_stopped(monkeypatch):
    """Issue 28: no timeout on a hung OpenCASCADE read; the child is stopped at the limit."""
    import time

    from postproc.geometry import cad

    monkeypatch.setattr(cad, "CAD_TIME_LIMIT", 0.5)
    start = time.monotonic()
    with pytest.raises(InputError, match=r"part.step: read: gmsh \(OpenCASCADE\) did not finish reading the file "
                                         r"in 0.5 s and was stopped"):
        cad._in_child(lambda name: time.sleep(60), "part.step")
    assert time.monotonic() - start < 10


def test_tessellated_only_step_is_refused_before_it_is_read(tmp_path, cli):
    """AP242 tessellated geometry without a B-rep (OpenCASCADE crashes on some)."""
    f = tmp_path / "tess.stp"
    f.write_text("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1 = TRIANGULATED_FACE('',#2,3,(),$,(),());\n"
                 "ENDSEC;\nEND-ISO-10303-21;\n")
    run = cli("plan", f)
    assert run.code == 2 and run.out == "" and "only triangulated" in run.err


def test_an_interrupt_while_tessellating_is_one_line_and_no_output(cad_dir, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    d, _ = cad_dir
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-m", "postproc", "plan", str(d / "block.step"), "--tessellation",
                             "0.01", "-o", "p.csv"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)  # the imports done; gmsh meshing (some 10 s at 0.01 mm)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the run finished before the signal")
    assert proc.returncode == 130 and out == "" and err.strip() == "scanpost: interrupted", err
    assert list(tmp_path.iterdir()) == []


def test_a_cone_apex_does_not_make_the_whole_cone_fine(cad_dir):
    d, _ = cad_dir
    mesh = load_mesh(d / "cone.step")
    assert len(mesh.faces) < 20000, len(mesh.faces)  # its curvature is sampled away from the apex
    part = prepare(mesh)
    slant = math.hypot(30, 60)
    assert float(part.areas.sum()) * 1e6 == pytest.approx(math.pi * 30 * slant + math.pi * 30 ** 2, rel=5e-3)


def test_a_caller_gmsh_session_does_not_change_the_tessellation(cad_dir, block):
    d, _ = cad_dir
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFactor", 3)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        mesh = load_mesh(d / "block.step")
    finally:
        if gmsh.isInitialized():
            gmsh.finalize()
    np.testing.assert_array_equal(mesh.faces, block[0].faces)


def test_iges_records_without_line_breaks(cad_dir, tmp_path):
    d, _ = cad_dir
    lines = (d / "block.igs").read_text().splitlines()
    assert all(len(x) == 80 for x in lines)
    f = tmp_path / "flat.igs"
    f.write_bytes("".join(lines).encode() + b"\x1a")
    mesh = load_mesh(f)
    assert mesh.cad.faces == 17


def test_flat_patch_is_not_split(cad_dir):
    """Every normal alike (a plane of several CAD faces): nothing to split, no error."""
    d, _ = cad_dir
    part = prepare(load_mesh(d / "two.step"))
    top = np.flatnonzero(part.normals @ [0, 0, 1] > 0.999)
    box_top = top[part.vertices[part.faces[top]].mean(axis=1)[:, 0] < 0.1]
    assert len(split_by_normals(part, box_top)) == 1


def test_tessellation_is_ignored_for_a_mesh_file(tmp_path, caplog):
    from conftest import plane, write_stl

    f = tmp_path / "p.stl"
    write_stl(plane(), f)
    with caplog.at_level("WARNING", logger="scanpost"):
        load_mesh(f, tessellation=1e-4)
    assert "--tessellation is ignored" in caplog.text


def test_an_interrupt_crosses_from_the_child_with_its_signal():
    import os
    import signal

    from postproc.errors import Interrupted
    from postproc.geometry.cad import _in_child

    def stopped(name):
        raise Interrupted(signal.SIGTERM)

    with pytest.raises(Interrupted) as got:
        _in_child(stopped, "part.step")
    assert got.value.signum == signal.SIGTERM and os.getpid()


def test_gmsh_output_reaches_the_log_at_debug_level(cad_dir, tmp_path, cli):
    """What OpenCASCADE prints (in the child process) comes back as scanpost's debug lines."""
    d, _ = cad_dir
    run = cli("plan", d / "small.igs", "-o", tmp_path / "p.csv", "-vv", "--views", "up")
    assert run.code == 0 and "DEBUG" in run.err and "gmsh: Total number of loaded entities" in run.err
    quiet = cli("plan", d / "small.igs", "-o", tmp_path / "p.csv", "--views", "up")
    assert "gmsh:" not in quiet.err
