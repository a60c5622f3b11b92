"""Cases from the review and the fuzzing campaign (issue 13): outputs all-or-nothing, inputs
never overwritten, interrupts, ranges checked before any work, no tracebacks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from postproc import fileio
from postproc.errors import InputError

from conftest import REPO, plane, write_stl

PART = REPO / "examples" / "parts" / "test_surface.stl"


def leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".scanpost"))


# --- all-or-nothing outputs ----------------------------------------------------------------

@pytest.mark.parametrize("argv", [["part.stl", "--report", "part.stl"],
                                  ["part.stl", "--save-cell", "part.stl"],
                                  ["part.stl", "--trajectory", "./part.stl"],
                                  ["part.stl", "--scanner", "s.prg", "-o", "s.prg"]])
def test_an_output_that_is_an_input_is_refused(cli, tmp_path, argv, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "part.stl").write_bytes(PART.read_bytes())
    (tmp_path / "s.prg").write_text("[scanner]\n")
    run = cli(*argv, "--robot", "melfa", "--report" if "--report" not in argv else "--rate", "r.json"
              if "--report" not in argv else "250")
    assert run.code == 2 and run.out == "" and "would overwrite an input file" in run.err, run.err
    assert (tmp_path / "part.stl").read_bytes() == PART.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["part.stl", "s.prg"]


def test_a_folder_in_the_way_leaves_no_output(cli, tmp_path):
    (tmp_path / "t.csv").mkdir()
    run = cli(PART, "--robot", "melfa", "-o", tmp_path / "P.prg", "--report", tmp_path / "r.json",
              "--trajectory", tmp_path / "t.csv")
    assert run.code == 2 and run.out == ""
    assert "t.csv" in run.err and "folder" in run.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_two_outputs_with_one_name_are_refused(cli, tmp_path):
    run = cli("plan", PART, "-o", tmp_path / "a.json", "--report", tmp_path / "a.json")
    assert run.code == 2 and "name the same file" in run.err and list(tmp_path.iterdir()) == []


def test_a_failed_rename_puts_every_target_back(tmp_path, monkeypatch):
    old = tmp_path / "old.txt"
    old.write_text("before")
    new = tmp_path / "new.txt"
    third = tmp_path / "third.txt"
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if str(dst) == str(third):
            raise PermissionError(13, "Permission denied", str(dst))
        return real(src, dst)

    monkeypatch.setattr(fileio.os, "replace", flaky)
    with pytest.raises(InputError) as info:
        fileio.write_all({str(old): "after", str(new): "new", str(third): "x"})
    assert "third.txt" in str(info.value) and ".scanpost" not in str(info.value)
    assert old.read_text() == "before" and not new.exists() and not third.exists()
    assert leftovers(tmp_path) == []


def test_temp_files_of_dead_runs_are_cleaned(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = tmp_path / f"{fileio.TEMP_PREFIX}{dead}-prog.prg-abcd"
    stale.write_text("half a program")
    mine = tmp_path / f"{fileio.TEMP_PREFIX}{os.getpid()}-other-abcd"
    mine.write_text("a run still going")
    fileio.write_all({str(tmp_path / "a.txt"): "a"})
    assert not stale.exists() and mine.exists() and (tmp_path / "a.txt").read_text() == "a"


# --- interrupts ------------------------------------------------------------------------------

def _start(tmp_path, *argv):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-m", "postproc", *map(str, argv)], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("sig, delay, code", [
    (signal.SIGINT, 0.15, 130), (signal.SIGINT, 0.4, 130), (signal.SIGINT, 0.9, 130),
    (signal.SIGINT, 2.5, 130), (signal.SIGTERM, 0.3, 143), (signal.SIGTERM, 2.5, 143), (signal.SIGINT, 5.0, 130)])
def test_an_interrupt_at_any_moment_is_one_line_and_no_output(tmp_path, sig, delay, code):
    """Start-up (the imports; trimesh swallows an interrupt while it imports networkx), the
    planning or the timing: one line, 128 + the signal, nothing written. The late signals go to
    a longer job (the corrugated sheet, 9 s idle): test_surface's ends within 2.5 s on a fast day."""
    part = PART if delay < 2.0 else REPO / "examples" / "parts" / "corrugated_sheet.stl"
    proc = _start(tmp_path, part, "--robot", "kuka", "-o", "p.src", "--report", "r.json",
                  "--trajectory", "t.csv")
    time.sleep(delay)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the run finished before the signal")  # a very fast machine
    assert proc.returncode == code, err
    lines = err.strip().splitlines()  # the run's warnings may come before it: no other error
    assert out == "" and lines[-1] == "scanpost: interrupted", err
    assert all(ln.startswith("scanpost: WARNING: ") for ln in lines[:-1]), err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_interrupt_that_an_import_turns_into_an_import_error_is_an_interrupt(monkeypatch, capsys):
    """A SIGINT while numpy's C extension imports ``datetime`` surfaces as an ImportError
    ("PyCapsule_Import could not import module datetime"; seen once in CI under load, exit 1
    with a traceback): with the signal pending, it is the interrupt — one line, 130."""
    import builtins

    from postproc import launch, signals

    real_import = builtins.__import__

    def importing(name, globals=None, locals=None, fromlist=(), level=0):
        if level == 1 and name == "cli" and (globals or {}).get("__name__") == "postproc.launch":
            signals._pending = signal.SIGINT  # the handler ran; the extension turned it into this
            raise ImportError('PyCapsule_Import could not import module "datetime"')
        return real_import(name, globals, locals, fromlist, level)

    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.setattr(builtins, "__import__", importing)
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)
    try:
        with pytest.raises(SystemExit) as exit_:
            launch.run()
    finally:
        for sig, h in saved.items():
            signal.signal(sig, h)
        signals.clear()
    assert exit_.value.code == 130
    assert capsys.readouterr().err == "scanpost: interrupted\n"


def test_an_interrupt_inside_rtree_s_loader_waits_for_the_next_checkpoint():
    """rtree's loader of its shared library catches BaseException and prints it ("rtree.finder
    ... unexpected error: signal 2", seen at 0.9 s into a run): an interrupt there is only
    remembered, and the next checkpoint raises it."""
    import types

    from postproc import signals
    from postproc.errors import Interrupted

    ours = types.SimpleNamespace(f_code=compile("pass", "/work/postproc/geometry/rays.py", "exec"), f_back=None)
    loader = types.SimpleNamespace(f_code=compile("pass", "/venv/site-packages/rtree/finder.py", "exec"),
                                   f_back=ours)  # rtree's loader, called (through trimesh) from our code
    try:
        signals.handler(signal.SIGINT, loader)  # no raise: inside rtree
        assert signals.pending() == signal.SIGINT
        with pytest.raises(Interrupted):
            signals.checkpoint()
        with pytest.raises(Interrupted):  # in our own code it raises at once
            signals.handler(signal.SIGINT, ours)
    finally:
        signals.clear()


# --- ranges checked before any work ---------------------------------------------------------

SCANNER = """[scanner]
{line}
"""


@pytest.mark.parametrize("line, words", [
    ("laser_width_mm = 1e9", ["laser_width", "1 to 1000 mm"]),
    ("line_pitch_mm = 0.001", ["line_pitch", "0.01 to 100 mm"]),
    ("frame_rate_hz = 1e9", ["frame_rate"]),
    ("overlap = 0.99", ["overlap", "0.9"]),
    ("noise_threshold_mm = 1e6", ["noise_threshold"]),
    ("frame_rate_hz = 20000.0\nline_pitch_mm = 1.0", ["frame rate × line pitch", "--scan-speed"]),
    # issue 28: a name that would add lines to the programs' comments
    ('name = "evil\\nDEF evil( )"', ["name must be one line of 1 to 100 printable characters"]),
    ('name = "bell\\u0007"', ["name must be one line"]),
    ('name = ""', ["name must be one line"]),
])
def test_absurd_scanner_values_are_refused(cli, tmp_path, line, words):
    s = tmp_path / "s.toml"
    s.write_text(SCANNER.format(line=line))
    run = cli(PART, "--robot", "melfa", "--scanner", s, "-o", tmp_path / "P.prg")
    assert run.code == 2 and run.out == "", run.err
    assert "Traceback" not in run.err and all(w in run.err for w in words), run.err
    assert not (tmp_path / "P.prg").exists()


@pytest.mark.parametrize("argv, words", [
    (["--rate", "1e9"], ["--rate", "1 to 2000"]),
    (["--override", "0.001"], ["--override"]),
    (["--override", "0.5"], ["--override"]),
    (["--override", "50.5"], ["--override 50.5 is not a whole percentage"]),
    (["--output-port", "100000"], ["--output-port"]),
    (["--max-positions", "1000000000"], ["--max-positions"]),
    (["--trigger-delay", "1e7"], ["--trigger-delay"]),
    (["--position-tolerance", "1e6"], ["--position-tolerance"]),
    (["--angle-tolerance", "90"], ["--angle-tolerance"]),
    (["--program-tolerance", "1e-9"], ["--program-tolerance"]),
    (["--pass-interval", "1e-6"], ["--pass-interval", "0.77 to 770 mm"]),
    (["--bridge", "1e9"], ["--bridge"]),
    (["--laser-width", "1e9"], ["laser_width"]),
    (["--standoff", "1e9"], ["standoff"]),
])
def test_absurd_options_are_refused(cli, tmp_path, argv, words):
    run = cli(PART, "--robot", "melfa", *argv, "-o", tmp_path / "P.prg")
    assert run.code == 2 and run.out == "", run.err
    assert all(w in run.err for w in words), run.err


@pytest.mark.parametrize("angle", ["0", "95", "-5"])
def test_simulate_view_angle_is_checked(cli, tmp_path, angle):
    run = cli("simulate", PART, "--max-view-angle", angle, "--report", tmp_path / "r.json")
    assert run.code == 2 and "--max-view-angle" in run.err and not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("text, words", [
    ("[motion]\napproach_mm = 1e9\n", ["approach_mm", "0 to 1000"]),
    ("[motion]\nmax_joint_step_deg = 0\n", ["max_joint_step_deg"]),
    ("[robot]\nbase_xyz_mm = [1e12, 0, 0]\n", ["base_xyz_mm"]),
    ("[collision]\nclearance_mm = 500\n", ["clearance_mm"]),
])
def test_absurd_cell_values_are_refused(cli, tmp_path, text, words):
    c = tmp_path / "cell.toml"
    c.write_text(text)
    run = cli(PART, "--robot", "melfa", "--cell", c, "-o", tmp_path / "P.prg")
    assert run.code == 2 and all(w in run.err for w in words), run.err


def test_a_tiny_plane_is_fine(cli, tmp_path):
    """Not every small value is absurd: a 40 mm plate still plans."""
    f = write_stl(plane(width=0.04, height=0.03, n=9, m=7), tmp_path / "small.stl")
    run = cli("plan", f, "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err


# --- silently wrong results -------------------------------------------------------------------

@pytest.mark.parametrize("how", ["same vertices", "copied vertices", "reversed", "rotated corners"])
def test_duplicated_faces_leave_the_coverage_unchanged(tmp_path, how):
    import numpy as np

    from postproc import PlanSettings, plan_file
    from postproc.model import Mesh
    from postproc.pipeline import simulate_plan

    m = plane(width=0.3, height=0.2, n=61, m=41)
    f = m.faces
    twice = {"same vertices": Mesh(m.vertices, np.vstack([f, f])),
             "copied vertices": Mesh(np.vstack([m.vertices, m.vertices]), np.vstack([f, f + len(m.vertices)])),
             "reversed": Mesh(m.vertices, np.vstack([f, f[:, ::-1]])),
             "rotated corners": Mesh(m.vertices, np.vstack([f, f[:, [1, 2, 0]]]))}[how]
    one = simulate_plan(plan_file(write_stl(m, tmp_path / "one.stl"), PlanSettings()))[1]
    two = simulate_plan(plan_file(write_stl(twice, tmp_path / "two.stl"), PlanSettings()))[1]
    assert two.coverage == pytest.approx(one.coverage, abs=1e-9)
    assert two.overlap_fraction == pytest.approx(one.overlap_fraction, abs=1e-9)


def test_float32_coordinates_far_from_the_origin_are_refused(cli, tmp_path):
    m = plane(width=0.3, height=0.2, n=31, m=21)
    far = write_stl(type(m)(m.vertices + 1e6, m.faces), tmp_path / "far.stl")  # 1e9 mm off
    run = cli("plan", far, "-o", tmp_path / "p.csv")
    assert run.code == 2 and "32-bit" in run.err and "64 mm apart" in run.err, run.err
    near = write_stl(type(m)(m.vertices + 10.0, m.faces), tmp_path / "near.stl")  # 10 m off: fine
    assert cli("plan", near, "-o", tmp_path / "p.csv").code == 0


def test_a_path_that_digitizes_nothing_is_a_failed_check():
    import dataclasses

    from postproc import PlanSettings, plan_mesh
    from postproc.errors import CheckError
    from postproc.pipeline import simulate_plan

    plan = plan_mesh(plane(width=0.3, height=0.2), PlanSettings())
    away = dataclasses.replace(plan.path, position=plan.path.position + [0.0, 0.0, 1.0])  # 1 m above
    with pytest.raises(CheckError, match="digitize none"):
        simulate_plan(plan, away)


def test_a_pass_left_without_points_is_skipped_by_the_ik():
    """Pass numbers with a gap (a pass emptied upstream) used to crash the IK on an empty array."""
    import dataclasses

    import numpy as np

    from postproc import PlanSettings, plan_mesh
    from postproc.robot.arm import load_robot
    from postproc.robot.branches import solve_path
    from postproc.robot.cell import pose

    plan = plan_mesh(plane(width=0.3, height=0.2), PlanSettings())
    path = plan.path
    gap = dataclasses.replace(path, pass_index=np.where(path.pass_index > 0, path.pass_index + 1, 0))
    robot = load_robot("rv-7frl")
    tool = pose((0, 0, 0.16), (0, 0, 0))
    part = pose((0.45, -0.15, 0.25), (0, 0, 0))
    joints = solve_path(robot, gap, part, tool)
    assert len(joints.q) == len(path.position) and np.isfinite(joints.q).all()


# --- API --------------------------------------------------------------------------------------

def test_load_robot_is_public_and_lazy():
    code = ("import sys, postproc; assert 'numpy' not in sys.modules; "
            "r = postproc.load_robot('kr6-r900-sixx'); assert r.name == 'kr6-r900-sixx'; "
            "assert 'load_robot' in postproc.__all__ and 'rv-7frl' in postproc.list_robots(); "
            "assert set(postproc.__all__) <= set(dir(postproc))")  # the lazy API is listed
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def _fin(path, height, side, flip):
    """test_surface.stl with a fin standing on one side of its outline (sharing the outline
    edges: every edge still has at most two faces)."""
    import numpy as np
    import trimesh

    m = trimesh.load(PART, process=True)
    edges, count = np.unique(m.edges_sorted, axis=0, return_counts=True)
    rim = edges[count == 1]
    v = m.vertices
    axis = "xy".index(side[0])
    mid = v[rim].mean(1)[:, axis]
    sel = rim[mid < v[:, axis].min() + 2.0] if side[1] == "-" else rim[mid > v[:, axis].max() - 2.0]
    verts, faces, top = list(v), list(m.faces), {}
    for a in np.unique(sel):
        top[a] = len(verts)
        verts.append(v[a] + [0.0, 0.0, height])
    for a, c in sel:
        pair = [[a, c, top[c]], [a, top[c], top[a]]]
        faces += [f[::-1] for f in pair] if flip else pair
    trimesh.Trimesh(np.array(verts), np.array(faces), process=False).export(path)
    return path


@pytest.mark.parametrize("height, side, flip", [(20.0, "x-", True), (100.0, "y-", False)])
def test_a_fin_on_the_outline_is_planned_or_refused(cli, tmp_path, height, side, flip):
    part = _fin(tmp_path / "fin.stl", height, side, flip)
    run = cli(part, "--robot", "melfa", "-o", tmp_path / "P.prg", "--orientation", "normal")
    assert run.code in (0, 1), run.err
    assert "Traceback" not in run.err
    assert (tmp_path / "P.prg").exists() == (run.code == 0)
    if run.code:
        assert run.out == "" and run.err.strip().splitlines()[-1].startswith("scanpost: error: ")


def test_check_does_not_write_its_report_over_the_programs_dat(cli, tmp_path):
    src = tmp_path / "scan.src"
    assert cli(PART, "--robot", "kuka", "-q", "-o", src).code == 0
    dat = (tmp_path / "scan.dat").read_text()
    for report in ("scan.dat", "scan.src"):
        run = cli("check", src, "--robot", "kuka", "--report", tmp_path / report)
        assert run.code == 2 and run.out == "", run.err
    assert (tmp_path / "scan.dat").read_text() == dat and leftovers(tmp_path) == []



@pytest.mark.parametrize("argv", [["--override", "1"], ["--scan-speed", "1000"], ["--scan-speed", "0.1"]])
def test_extreme_speeds_finish(cli, tmp_path, argv):
    """Limits at 1 % (the least the programs can set), a scan at 1 m/s or at 0.1 mm/s: a program,
    in seconds (--override 0.01 took over five minutes, --scan-speed 1000 found no placement);
    and `check` passes it (at 0.01 % the programs said JOvrd 0 and Accel 0,0, which the
    controller refuses)."""
    import json

    part = write_stl(plane(width=0.12, height=0.08, n=13, m=9), tmp_path / "plate.stl")
    run = cli(part, "--robot", "melfa", *argv, "-q", "-o", tmp_path / "P.prg", "--report", tmp_path / "r.json")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["cycle_time_s"] >= r["cycle_time_lower_bound_s"] > 0
    assert max(r["peak_velocity_fraction"]) <= 1.01 and max(r["peak_jerk_fraction"]) <= 1.05
    speed = ["--scan-speed", argv[1]] if argv[0] == "--scan-speed" else []
    checked = cli("check", tmp_path / "P.prg", "--robot", "melfa", *speed)
    assert checked.code == 0, checked.err


@pytest.mark.parametrize("argv, code", [(("plan", PART), 2), (("plan", PART, "-o", "p.csv"), 0), (("robots",), 2)])
def test_closed_stdout_is_an_error_where_the_output_goes_there(tmp_path, argv, code):
    """Started with stdout closed (`>&-`): one error line where the output would go to stdout,
    else the run as usual; never a traceback."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.run([sys.executable, "-m", "postproc", *map(str, argv), "-q"] if argv[0] != "robots"
                         else [sys.executable, "-m", "postproc", *argv], cwd=tmp_path, env=env,
                         stderr=subprocess.PIPE, text=True, preexec_fn=lambda: os.close(1), timeout=300)
    assert run.returncode == code, run.stderr
    assert "Traceback" not in run.stderr
    if code == 2:
        assert run.stderr.strip().startswith("scanpost: error: standard output is closed")


def test_an_interrupt_inside_a_finalizer_is_not_printed(capsys):
    """A signal landing in a ``__del__`` (numpy's NpzFile, say) is not printed as "Exception
    ignored": it is pending, and the next checkpoint raises it; other unraisables still are."""
    import types

    from postproc import signals
    from postproc.errors import Interrupted
    from postproc.launch import quiet_unraisable

    seen = []
    hook = quiet_unraisable(seen.append)
    try:
        signals._pending = signal.SIGINT
        hook(types.SimpleNamespace(exc_value=Interrupted(signal.SIGINT)))
        assert seen == []
        with pytest.raises(Interrupted):
            signals.checkpoint()
        other = types.SimpleNamespace(exc_value=ValueError("in a finalizer"))
        hook(other)
        assert seen == [other]
    finally:
        signals.clear()


# --- a robot folder of one's own that is broken (issue 28) ----------------------------------

def _robot_folder(tmp_path, name, change):
    import re
    import shutil

    folder = tmp_path / name
    shutil.copytree(REPO / "robots" / "rv-7frl", folder)
    for file, (pattern, repl) in change.items():
        path = folder / file
        text = path.read_text()
        new = re.sub(pattern, repl, text, count=1, flags=re.S) if pattern else repl
        assert new != text
        path.write_text(new)
    return folder


@pytest.mark.parametrize("name, change, words", [
    ("garbage", {"robot.urdf": (None, "<robot><link")}, ["robot.urdf: robot: not a valid URDF robot model"]),
    ("nan-origin", {"robot.urdf": (r'xyz="[^"]*"', 'xyz="nan 0 0"')}, ["robot.urdf: robot: not a valid URDF"]),
    ("nan-limit", {"robot.urdf": (r'lower="[^"]*"', 'lower="nan"')}, ["robot.urdf: robot:"]),
    ("collision-list", {"collision.yaml": (None, "links: [1, {a: nan}]\n")},
     ["collision.yaml: collision: cannot read the collision model"]),
    ("collision-nan", {"collision.yaml": (r"radius: [\d.]+|size: \[[^\]]*\]", "size: [nan, 0.1, 0.1]")},
     ["collision.yaml: collision: cannot read the collision model", "finite numbers"]),
])
def test_a_broken_robot_folder_is_one_line(cli, tmp_path, name, change, words):
    """A URDF that does not parse or holds NaN, a collision model that is no list of bodies:
    one line naming the file, exit 2 (they were Python tracebacks)."""
    folder = _robot_folder(tmp_path, name, change)
    stl = write_stl(plane(width=0.12, height=0.08, n=7, m=5), tmp_path / "p.stl")
    run = cli(stl, "--robot", "melfa", "--robot-model", folder, "-o", tmp_path / "P.prg")
    assert run.code == 2 and run.out == "" and "Traceback" not in run.err, run.err
    assert len(run.err.strip().splitlines()) == 1 and all(w in run.err for w in words), run.err
    assert not (tmp_path / "P.prg").exists()
