"""Bad input: a one-line error naming the file and the problem, exit 2, nothing on stdout,
no output file left behind."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from postproc.model import Mesh

from conftest import REPO, plane, write_stl


def closed_box(size=0.1) -> Mesh:
    import trimesh

    box = trimesh.creation.box(extents=(size, size * 0.8, size * 0.5))
    return Mesh(np.asarray(box.vertices), np.asarray(box.faces))


def check_fails(cli, tmp_path, argv, *words, code=2):
    out = tmp_path / "out.csv"
    report = tmp_path / "plan.json"
    run = cli("plan", *argv, "-o", out, "--report", report)
    assert run.code == code, run.err
    assert run.out == ""
    assert not out.exists() and not report.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".scanpost-")] == []
    lines = run.err.strip().splitlines()
    assert lines[-1].startswith("scanpost: error: ")
    for w in words:
        assert w in lines[-1], lines[-1]
    return lines[-1]


def test_missing_file(cli, tmp_path):
    check_fails(cli, tmp_path, [tmp_path / "nope.stl"], "nope.stl", "no such file")


def test_unreadable_and_pipe_part_files(cli, tmp_path, monkeypatch):
    """Issue 28: a part file that cannot be opened (PermissionError: faked, as root reads any
    file) is one line, exit 2; a FIFO is refused at once instead of blocking the read."""
    import builtins

    path = tmp_path / "locked.stl"
    write_stl(plane(n=5, m=5), path)
    real_open = builtins.open

    def denied(file, *args, **kwargs):
        if os.fspath(file) == str(path):
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", denied)
    check_fails(cli, tmp_path, [path], "locked.stl: read: cannot read the mesh file (Permission denied)")
    monkeypatch.undo()
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.stl")
        check_fails(cli, tmp_path, [tmp_path / "pipe.stl"], "pipe.stl: read: not a regular file")


def _ply(path, faces_said: int, binary: bool = False):
    """A pyramid's PLY (5 vertices, 4 faces) whose header says ``faces_said`` faces."""
    import struct

    v = [(0, 0, 0), (100, 0, 0), (100, 100, 0), (0, 100, 0), (50, 50, 10)]
    f = [(0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]
    head = (f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\nelement vertex 5\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {faces_said}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    if binary:
        body = b"".join(struct.pack("<3f", *p) for p in v) + b"".join(struct.pack("<B3i", 3, *t) for t in f)
    else:
        body = "".join(f"{x} {y} {z}\n" for x, y, z in v).encode() + "".join(
            f"3 {a} {b} {c}\n" for a, b, c in f).encode()
    path.write_bytes(head + body)
    return path


@pytest.mark.parametrize("said, binary", [(2, False), (6, False), (2, True), (6, True)])
def test_ply_whose_header_disagrees_with_its_body(cli, tmp_path, said, binary):
    """Issue 28: such files were read as far as the header said, exit 0 and no word."""
    path = _ply(tmp_path / "p.ply", said, binary)
    check_fails(cli, tmp_path, [path], "p.ply: read: the PLY header promises 5 vertices and "
                f"{said} faces", "the file is cut short or its header is wrong")


def test_ply_and_obj_as_written_are_read(cli, tmp_path):
    for binary in (False, True):
        path = _ply(tmp_path / f"ok{int(binary)}.ply", 4, binary)
        run = cli("plan", path, "-o", tmp_path / "p.csv")
        assert run.code == 0, run.err


def test_obj_face_index_zero_is_refused(cli, tmp_path):
    """Issue 28: OBJ counts vertices from 1; a 0 was dropped as a degenerate face."""
    path = tmp_path / "zero.obj"
    path.write_text("v 0 0 0\nv 100 0 0\nv 0 100 0\nv 100 100 5\nf 1 2 3\nf 0/1 2 4\nf 2 3 4\n")
    check_fails(cli, tmp_path, [path], "zero.obj:6: read: a face names vertex 0, which OBJ does not have")


def test_empty_file(cli, tmp_path):
    f = tmp_path / "empty.stl"
    f.write_bytes(b"")
    check_fails(cli, tmp_path, [f], "empty.stl", "empty")


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply"])
def test_garbage_file(cli, tmp_path, suffix):
    f = tmp_path / f"garbage{suffix}"
    f.write_bytes(bytes(range(256)) * 3)
    check_fails(cli, tmp_path, [f], f"garbage{suffix}", "read")


def test_ascii_text_that_is_not_a_mesh(cli, tmp_path):
    f = tmp_path / "notes.obj"
    f.write_text("these are my notes\nnot a mesh\n")
    check_fails(cli, tmp_path, [f], "notes.obj", "no triangles")


def test_unsupported_type(cli, tmp_path):
    f = tmp_path / "part.3mf"
    f.write_text("<model/>")
    check_fails(cli, tmp_path, [f], "part.3mf", "unsupported file type")


def test_step_cut_short(cli, tmp_path):
    f = tmp_path / "part.step"
    f.write_text("ISO-10303-21;")
    check_fails(cli, tmp_path, [f], "part.step", "cut short")


def test_nan_coordinates(cli, tmp_path):
    mesh = plane()
    v = mesh.vertices.copy()
    v[5, 2] = np.nan
    f = write_stl(Mesh(v, mesh.faces), tmp_path / "nan.stl")
    check_fails(cli, tmp_path, [f], "nan.stl", "NaN or infinite")


def test_infinite_coordinates_in_obj(cli, tmp_path):
    f = tmp_path / "inf.obj"
    f.write_text("v 0 0 0\nv 100 0 0\nv 0 inf 0\nv 100 100 0\nf 1 2 3\nf 2 4 3\n")
    check_fails(cli, tmp_path, [f], "inf.obj", "NaN or infinite")


def test_non_manifold_edge(cli, tmp_path):
    mesh = plane(n=5, m=5)
    # a fin: a third face on an interior edge
    a, b = mesh.faces[0][[0, 2]]  # the diagonal: an interior edge
    top = len(mesh.vertices)
    v = np.vstack([mesh.vertices, (mesh.vertices[a] + mesh.vertices[b]) / 2 + [0, 0, 0.05]])
    f = write_stl(Mesh(v, np.vstack([mesh.faces, [[a, b, top]]])), tmp_path / "fin.stl")
    run = cli("plan", f, "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    assert "1 non-manifold edges" in run.err and "dropped 1 faces" in run.err
    # the fin (standing off the plate) went, the plate stayed whole: its area is all there
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["surface_faces"] == len(mesh.faces) and r["surface_area_mm2"] == pytest.approx(300 * 200)


def test_closed_surface_without_selection(cli, tmp_path):
    """A closed part is planned whole (its top, with +z up); one surface of it needs --view."""
    f = write_stl(closed_box(), tmp_path / "box.stl")
    check_fails(cli, tmp_path, [f, "--up", "0,0,1", "--view", "0,0,1"], "--view", "--up")
    run = cli("plan", f, "--up", "0,0,0")
    assert run.code == 2 and "--up" in run.err and "three numbers" in run.err and run.out == ""
    run = cli("plan", f, "--up", "1,0,0", "--views", "up", "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err  # resting on its side: the +x face (80 × 50 mm) is the top
    assert json.loads((tmp_path / "r.json").read_text())["scannable_area_mm2"] == pytest.approx(80 * 50)
    run = cli("plan", f, "--views", "up", "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["scannable_area_mm2"] == pytest.approx(100 * 80) and len(r["patches"]) == 1
    # every side (the default): all but the bottom, the top and the four walls each a patch
    run = cli("plan", f, "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["scannable_area_mm2"] == pytest.approx(100 * 80 + 2 * (100 + 80) * 50)
    assert len([p for p in r["patches"] if p["passes"]]) == 5


def test_empty_selection(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plane.stl")
    check_fails(cli, tmp_path, [f, "--view", "1,0,0", "--max-angle", "30"], "plane.stl",
                "no face has its normal within 30°")


def test_selection_of_a_closed_piece_is_refused(cli, tmp_path):
    f = write_stl(closed_box(), tmp_path / "box.stl")
    check_fails(cli, tmp_path, [f, "--view", "0,0,1", "--max-angle", "180"], "box.stl", "no boundary")


@pytest.mark.parametrize("units,scale,hint", [("mm", 1.0, "--units m"), ("m", 1e3, "--units mm")])
def test_absurd_size_for_the_units(cli, tmp_path, units, scale, hint):
    # a 0.3 m plate written in metres read as mm (0.36 mm), or written in mm read as m (360 m)
    f = write_stl(plane(), tmp_path / "plate.stl", scale=scale)
    check_fails(cli, tmp_path, [f, "--units", units], "plate.stl", "across", hint)


def test_unknown_units_is_a_usage_error(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f, "--units", "furlong")
    assert run.code == 2 and run.out == "" and "--units" in run.err


@pytest.mark.parametrize("argv,words", [
    (["--overlap", "1.2"], ["overlap"]),
    (["--standoff", "120"], ["standoff 120 mm", "35–79 mm"]),
    (["--laser-width", "-5"], ["laser_width"]),
    (["--pass-interval", "0"], ["pass-interval"]),
    (["--max-angle", "0", "--view", "0,0,1"], ["--max-angle"]),
])
def test_bad_settings(cli, tmp_path, argv, words):
    f = write_stl(plane(), tmp_path / "plate.stl")
    check_fails(cli, tmp_path, [f, *argv], *words)


@pytest.mark.parametrize("view", ["0,0", "a,b,c", "0,0,0", "nan,0,1"])
def test_bad_view(cli, tmp_path, view):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f, "--view", view)
    assert run.code == 2 and run.out == "" and "--view" in run.err


def test_bad_scanner_file(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    s = tmp_path / "scanner.toml"
    s.write_text("[scanner]\nlaser_width_mm = 'wide'\n")
    check_fails(cli, tmp_path, [f, "--scanner", s], "scanner.toml", "laser_width_mm must be a number")
    s.write_text("[scanner]\nlaserwidth_mm = 70\n")
    check_fails(cli, tmp_path, [f, "--scanner", s], "scanner.toml", "unknown key 'laserwidth_mm'")
    s.write_text("not toml at all [")
    check_fails(cli, tmp_path, [f, "--scanner", s], "scanner.toml", "not valid TOML")
    check_fails(cli, tmp_path, [f, "--scanner", tmp_path / "none.toml"], "none.toml", "no such file")


def test_unknown_output_format(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    run = cli("plan", f, "-o", tmp_path / "path.txt")
    assert run.code == 2 and run.out == "" and "path.txt" in run.err and ".csv or .json" in run.err
    assert not (tmp_path / "path.txt").exists()


def test_output_into_missing_folder_leaves_nothing(cli, tmp_path):
    f = write_stl(plane(), tmp_path / "plate.stl")
    report = tmp_path / "plan.json"
    run = cli("plan", f, "--report", report, "-o", tmp_path / "no" / "path.csv")
    assert run.code == 2 and run.out == "" and "does not exist" in run.err
    assert not report.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["plate.stl"]


def test_degenerate_faces_are_dropped_with_a_warning(cli, tmp_path):
    mesh = plane(n=11, m=11)
    faces = np.vstack([mesh.faces, [[0, 1, 1]], [[0, 0, 0]]])
    f = write_stl(Mesh(mesh.vertices, faces), tmp_path / "degenerate.stl")
    run = cli("plan", f, "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    assert "degenerate" in run.err and "WARNING" in run.err


def test_main_job_bad_input_writes_nothing(cli, tmp_path):
    f = tmp_path / "empty.stl"
    f.write_bytes(b"")
    run = cli(f, "--robot", "melfa", "-o", tmp_path / "P.prg")
    assert run.code == 2 and run.out == "" and "empty" in run.err
    assert not (tmp_path / "P.prg").exists()


def test_no_arguments_is_a_usage_error(cli):
    run = cli()
    assert run.code == 2 and run.out == "" and "usage" in run.err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full here")
@pytest.mark.parametrize("argv", [["robots"], ["plan", "{part}", "--report", "{tmp}/r.json"]])
def test_standard_output_on_a_full_disk_is_one_error_line_and_no_file(tmp_path, argv):
    """stdout on /dev/full (ENOSPC): one error line naming standard output, exit 2, no
    traceback, and no report left (the files are renamed into place only once stdout took
    the text)."""
    part = write_stl(plane(width=0.12, height=0.08, n=7, m=5), tmp_path / "plate.stl")
    argv = [a.format(part=part, tmp=tmp_path) for a in argv]
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "postproc", *argv], stdout=full, stderr=subprocess.PIPE,
                              text=True, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == ("scanpost: error: <stdout>: write: cannot write to standard "
                                                    "output (No space left on device)")
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate.stl"]


@pytest.mark.parametrize("option", ["-o", "--report", "--html", "--trajectory"])
def test_an_empty_file_name_is_refused(cli, tmp_path, option):
    """Issue 28: `-o ""` wrote to stdout, `--report ""` wrote nothing, without a word."""
    path = write_stl(plane(n=5, m=5), tmp_path / "p.stl")
    run = cli(path, "--robot", "melfa", option, "")
    assert run.code == 2 and run.out == "" and "is empty: give a file name" in run.err, run.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.stl"]


def test_memory_that_runs_out_is_said(cli, tmp_path, monkeypatch):
    """Issue 28: under a memory limit the run ended "scanpost: interrupted", exit 130."""
    from postproc.cli import main_job

    path = write_stl(plane(n=5, m=5), tmp_path / "p.stl")

    def greedy(*args, **kwargs):
        raise MemoryError("Unable to allocate 22.9 GiB for an array")

    monkeypatch.setattr(main_job, "run_args", greedy)
    run = cli(path, "--robot", "melfa", "-o", tmp_path / "P.prg")
    assert run.code == 2 and run.out == "", run.err
    assert run.err.startswith("scanpost: error: memory ran out (Unable to allocate 22.9 GiB"), run.err
    assert not (tmp_path / "P.prg").exists()


@pytest.mark.skipif(sys.platform != "linux", reason="RLIMIT_AS as Linux keeps it")
def test_a_memory_limit_too_small_to_start_is_said(tmp_path):
    """Under `ulimit -v 400000` the BLAS library's start raised SIGINT: "interrupted", 130."""
    import resource

    path = write_stl(plane(n=5, m=5), tmp_path / "p.stl")

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (400_000 * 1024, resource.getrlimit(resource.RLIMIT_AS)[1]))

    done = subprocess.run([sys.executable, "-m", "postproc", str(path), "--robot", "melfa", "-o",
                           str(tmp_path / "P.prg")], capture_output=True, text=True, timeout=120,
                          preexec_fn=limit)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    assert "the memory limit (ulimit -v) is 391 MiB; scanpost needs at least 768 MiB" in done.stderr


def test_a_robot_of_another_language_is_named_so(cli, tmp_path):
    """Issue 28: "the model 'rm' is a unknown robot"."""
    import shutil

    path = write_stl(plane(n=5, m=5), tmp_path / "p.stl")
    run = cli(path, "--robot", "melfa", "--robot-model", "kr16-2")
    assert run.code == 2 and "but the model 'kr16-2' is a KRL robot" in run.err, run.err
    folder = tmp_path / "mine"
    shutil.copytree(REPO / "robots" / "rv-7frl", folder)
    limits = folder / "limits.yaml"
    limits.write_text("\n".join(ln for ln in limits.read_text().splitlines() if not ln.startswith("dialect")))
    run = cli(path, "--robot", "melfa", "--robot-model", folder)
    assert run.code == 2 and "is a robot of no controller language (its limits.yaml gives no dialect)" in run.err, \
        run.err


def test_a_unit_normalised_scan_is_scaled(cli, tmp_path):
    """Issue 28: a scan normalised to 1.0 long cannot be read in any unit; --scale makes it a
    part of 200 mm (the plan's area is that of the scaled plate), and absurd factors are refused."""
    unit = plane(width=1.0, height=0.6, n=11, m=7)
    path = write_stl(unit, tmp_path / "unit.stl", scale=1.0)  # coordinates 0..1
    check_fails(cli, tmp_path, [path], "(or scale it with --scale FACTOR)")
    report = tmp_path / "r.json"
    run = cli("plan", path, "--scale", "200", "-o", tmp_path / "p.csv", "--report", report)
    assert run.code == 0, run.err
    assert json.loads(report.read_text())["scannable_area_mm2"] == pytest.approx(200 * 120, rel=1e-6)
    for bad in ("0", "-3", "1e9"):
        check_fails(cli, tmp_path, [path, "--scale", bad], "--scale must be 1e-06 to 1e+06")
    run = cli("plan", path, "--scale", "nan", "-o", tmp_path / "p.csv")
    assert run.code == 2 and "--scale: expected a finite number" in run.err
