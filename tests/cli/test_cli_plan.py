"""``scanpost plan`` end to end, in process: files, formats, streams, determinism."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys

import numpy as np
import pytest

from postproc.export import PATH_COLUMNS

from conftest import REPO, cylinder, plane, write_stl

EXAMPLES = REPO / "examples"


def read_csv(text: str) -> tuple[list[str], np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_csv_columns_units_and_summary(cli, tmp_path):
    f = write_stl(plane(width=0.3, height=0.2, tilt=0.3), tmp_path / "plate.stl")
    out = tmp_path / "path.csv"
    run = cli("plan", f, "-o", out)
    assert run.code == 0, run.err
    assert run.out == ""  # the path went to the file
    assert "3 passes" in run.err and "e_LSCM" in run.err
    header, data = read_csv(out.read_text())
    assert header == list(PATH_COLUMNS)
    assert set(data[:, 0]) == {1, 2, 3} and set(data[:, 1]) == {1}
    assert np.ptp(data[:, 2]) == pytest.approx(300.0)  # mm
    np.testing.assert_allclose(np.linalg.norm(data[:, 5:8], axis=1), 1, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(data[:, 8:11], axis=1), 1, atol=1e-8)
    np.testing.assert_allclose(data[:, 8:11], np.tile([0, np.sin(0.3), -np.cos(0.3)], (len(data), 1)), atol=1e-6)  # float32 STL


def test_csv_to_stdout_without_output(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f)
    assert run.code == 0
    header, data = read_csv(run.out)
    assert header == list(PATH_COLUMNS) and len(data) > 10
    assert "scanpost plan" in run.err  # the summary is on stderr, not mixed into the CSV


def test_quiet_prints_nothing_on_success(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f, "-q", "-o", tmp_path / "p.csv")
    assert run.code == 0 and run.out == "" and run.err == ""


def test_json_path_report_and_uv_mesh(cli, tmp_path):
    f = write_stl(cylinder(radius=0.3, length=0.4, angle=0.8), tmp_path / "cyl.stl")
    out, report, obj = tmp_path / "path.json", tmp_path / "plan.json", tmp_path / "flat.obj"
    run = cli("plan", f, "-o", out, "--report", report, "--uv-mesh", obj)
    assert run.code == 0, run.err
    doc = json.loads(out.read_text())
    assert doc["length_unit"] == "mm" and doc["strategy"] == "isovscan"
    pts = doc["points"]
    assert len(pts["pass"]) == len(pts["position"]) == len(pts["laser_dir"]) == len(pts["beam_axis"])
    rep = json.loads(report.read_text())
    for key in ("e_lscm", "k", "passes", "points", "path_length_mm"):
        assert key in rep
    assert rep["points"] == len(pts["pass"]) and rep["passes"] == max(pts["pass"])
    assert rep["e_lscm"] < 1e-3 and rep["pass_spacing_cv"] < 5e-3
    # OBJ: 3D vertices in mm, texture coordinates in [0, 1], faces with v/vt
    lines = obj.read_text().splitlines()
    v = np.array([l.split()[1:] for l in lines if l.startswith("v ")], float)
    vt = np.array([l.split()[1:] for l in lines if l.startswith("vt ")], float)
    fs = [l for l in lines if l.startswith("f ")]
    assert len(v) == len(vt) and len(fs) == rep["surface_faces"]
    assert vt.min() >= 0 and vt.max() == pytest.approx(1.0)
    assert np.ptp(v[:, 0]) == pytest.approx(400.0, rel=1e-6)
    assert all(len(tok.split("/")) == 2 for l in fs[:10] for tok in l.split()[1:])


def test_same_inputs_give_identical_outputs(cli, tmp_path):
    f = write_stl(cylinder(jitter=0.3), tmp_path / "cyl.stl")
    texts = []
    for i in range(2):
        out, rep, obj = (tmp_path / f"p{i}.csv", tmp_path / f"r{i}.json", tmp_path / f"f{i}.obj")
        assert cli("plan", f, "-o", out, "--report", rep, "--uv-mesh", obj).code == 0
        texts.append((out.read_bytes(), rep.read_bytes(), obj.read_bytes()))
    assert texts[0] == texts[1]


def test_pass_interval_wins_over_overlap_and_laser_width_sets_i3d(cli, tmp_path):
    f = write_stl(plane(width=0.3, height=0.2), tmp_path / "plate.stl")
    rep = tmp_path / "r.json"
    cli("plan", f, "--overlap", "0.5", "--pass-interval", "40", "--report", rep, "-q", "-o", tmp_path / "a.csv")
    assert json.loads(rep.read_text())["pass_interval_mm"] == 40.0
    cli("plan", f, "--laser-width", "50", "--overlap", "0.2", "--report", rep, "-q", "-o", tmp_path / "b.csv")
    r = json.loads(rep.read_text())
    assert r["pass_interval_mm"] == pytest.approx(40.0) and r["laser_width_mm"] == 50.0


def test_scanner_file_values_and_override(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    rep = tmp_path / "r.json"
    assert cli("plan", f, "--scanner", EXAMPLES / "scanners" / "zephyr2.toml", "--report", rep,
               "-o", tmp_path / "p.csv").code == 0
    r = json.loads(rep.read_text())
    assert (r["laser_width_mm"], r["overlap"], r["standoff_mm"]) == (77.0, 0.15, 60.0)
    assert r["pass_interval_mm"] == pytest.approx(65.45)
    cli("plan", f, "--scanner", EXAMPLES / "scanners" / "zephyr2.toml", "--standoff", "40",
        "--report", rep, "-o", tmp_path / "p.csv")
    assert json.loads(rep.read_text())["standoff_mm"] == 40.0


def test_shipped_scanner_file_equals_the_built_in_default():
    from postproc.config import load_scanner
    from postproc.model import Scanner

    assert load_scanner(EXAMPLES / "scanners" / "zephyr2.toml") == Scanner()


@pytest.mark.parametrize("fmt", ["stl_ascii", "obj", "ply"])
def test_other_mesh_formats_and_units(cli, tmp_path, fmt):
    import trimesh

    mesh = plane()
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)  # in metres
    if fmt == "stl_ascii":
        f = tmp_path / "plate.stl"
        f.write_text(trimesh.exchange.stl.export_stl_ascii(tm))
    else:
        f = tmp_path / f"plate.{fmt}"
        tm.export(f)
    rep = tmp_path / "r.json"
    run = cli("plan", f, "--units", "m", "--report", rep, "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    assert json.loads(rep.read_text())["surface_area_mm2"] == pytest.approx(300 * 200)


def test_closed_part_with_view(cli, tmp_path):
    rep = tmp_path / "r.json"
    run = cli("plan", EXAMPLES / "parts" / "closed_part.stl", "--view", "0,0,1", "--report", rep,
              "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    r = json.loads(rep.read_text())
    assert r["boundary_loops"] == 1 and r["e_lscm"] < 0.01


def test_zigzag_strategy(cli, tmp_path):
    f = write_stl(cylinder(radius=0.2, angle=1.4), tmp_path / "cyl.stl")
    out, rep = tmp_path / "z.csv", tmp_path / "z.json"
    assert cli("plan", f, "--strategy", "zigzag", "-o", out, "--report", rep).code == 0
    _, data = read_csv(out.read_text())
    assert np.ptp(data[:, 8:11], axis=0).max() < 1e-9  # constant beam axis
    assert json.loads(rep.read_text())["strategy"] == "zigzag"


def test_import_is_light_and_console_script_runs(tmp_path):
    code = ("import sys, postproc, postproc.cli; "
            "heavy = [m for m in ('trimesh', 'scipy', 'pinocchio', 'toppra', 'matplotlib') if m in sys.modules]; "
            "print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    ver = subprocess.run([sys.executable, "-m", "postproc.cli", "--version"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert ver.returncode == 0 and ver.stdout.startswith("scanpost ")


def test_data_folders_are_found():
    from postproc.resources import data_dir

    assert (data_dir("robots") / "README.md").is_file()
    assert (data_dir("templates") / "README.md").is_file()
