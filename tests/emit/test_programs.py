"""Robot programs: MELFA-BASIC, KUKA KRL, ABB RAPID, FANUC TP, URScript, RoboDK — round trips, conventions,
golden files."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from postproc.emit.dialects import dialect
from postproc.emit.program import ProgramSettings, build_program, zyx_angles, zyx_matrix
from postproc.errors import InputError

from conftest import REPO, plane, small_plan, write_stl

GOLDEN = REPO / "tests" / "golden"
PARTS = REPO / "examples" / "parts"
ROBOTS = {"melfa": "rv-7frl", "kuka": "kr6-r900-sixx", "abb": "irb120", "fanuc": "lrmate200id", "ur": "ur5e",
          "robodk": "kr6-r900-sixx"}


def cartesian(robot: str, program) -> list:
    """The steps whose targets a program writes as Cartesian poses: all, but in URScript, whose
    joint moves carry the IK's joints, only the linear moves."""
    return [s for s in program.steps if s.target is not None and (robot != "ur" or s.kind == "movel")]


@pytest.fixture(scope="module", params=["melfa", "kuka", "abb", "fanuc", "ur", "robodk"])
def generated(request):
    robot = request.param
    tp = small_plan(robot)
    program = build_program(tp, "plate.stl")
    files = dialect(robot).write(program, tp.robot_plan.robot)
    return robot, tp, program, files


def test_read_back_equals_the_plan(generated):
    robot, tp, program, files = generated
    back = dialect(robot).read(files)
    kinds = cartesian(robot, program)
    planned = np.array([s.target.pose for s in kinds])
    assert back.poses.shape == planned.shape
    np.testing.assert_allclose(back.poses[:, :3, 3], planned[:, :3, 3], atol=0.01e-3)  # 0.01 mm
    angle = np.degrees(np.arccos(np.clip(
        (np.trace(np.swapaxes(back.poses[:, :3, :3], 1, 2) @ planned[:, :3, :3], axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert angle.max() < 0.01
    np.testing.assert_allclose(back.tool, program.tool, atol=1e-9)
    np.testing.assert_allclose(back.home, program.home, atol=1e-6)
    # speeds of the linear moves and the trigger: on where scanning starts, off where it ends
    for got, step in zip(back.speeds, kinds):
        if step.kind == "movel":
            assert got == pytest.approx(step.speed, rel=1e-6)
    expected = [(i, *s.output) for i, s in enumerate(kinds) if s.output is not None]
    assert back.outputs == expected
    assert [o[2] for o in back.outputs] == [True, False] * tp.robot_plan.plan.path.n_passes


def test_no_text_from_input_adds_a_statement(generated):
    """Issue 28: header and comment texts (the scanner's and robot's names, the part file's)
    with line breaks of every kind, control and non-ASCII characters stay one comment line: the
    program reads back the same, its line count is that of the clean program, and no line of
    the injected text starts a line."""
    robot, tp, program, files = generated
    evil = "x\nDEF evil( )\r\x0bEND\x0c\x1c\x85\u2028import os\x07; é"
    bad = dataclasses.replace(program, header=[*program.header, evil],
                              steps=[dataclasses.replace(s, comment=s.comment + evil) if s.comment else s
                                     for s in program.steps])
    out = dialect(robot).write(bad, tp.robot_plan.robot)
    for name, text in out.items():
        lines = text.splitlines()
        if robot == "fanuc":  # long texts wrap into more remarks of 32 characters: the rest is the same
            def code(t):
                body = [re.sub(r"^\s*\d+:", "", ln) for ln in t.splitlines() if not re.match(r"LINE_COUNT", ln)]
                return [ln for ln in body if not ln.startswith("  !")]
            assert code(text) == code(files[name]), name
        else:
            assert len(lines) == len(files[name].splitlines()) + files[name].count(program.header[-1]), name
        assert not any(re.match(r"(\d+ )?(DEF evil|END\x0c|import os)", ln) for ln in lines), name
        assert "\x07" not in text and "\u2028" not in text
        if robot != "robodk":
            assert text.isascii()
    back, clean = dialect(robot).read(out), dialect(robot).read(files)
    np.testing.assert_array_equal(back.poses, clean.poses)
    assert back.outputs == clean.outputs


def test_configuration_flags_follow_the_branch(generated):
    robot, tp, program, files = generated
    if robot in ("robodk", "ur"):
        pytest.skip("RoboDK and URScript programs carry joints, not flags")
    back = dialect(robot).read(files)
    module = dialect(robot)
    rob = tp.robot_plan.robot
    if robot == "melfa":
        fn = module.flags
    elif robot == "kuka":
        fn = module.status_turn
    else:
        def fn(r, q):
            return tuple(module.config_of(r, q[None])[0])
    expected = np.array([fn(rob, t.q) for t in program.targets])
    np.testing.assert_array_equal(back.flags, expected)


def test_euler_conventions_against_robodk_robomath():
    robomath = pytest.importorskip("robodk.robomath")
    rng = np.random.default_rng(5)
    for _ in range(50):
        r, p, w = rng.uniform(-170, 170, 3)
        p = rng.uniform(-85, 85)
        rot = zyx_matrix(r, p, w)
        m = robomath.Mat(np.r_[np.c_[rot, [10.0, 20.0, 30.0]], [[0, 0, 0, 1]]].tolist())
        # MELFA (A, B, C) and RoboDK (r, p, w): R = Rz·Ry·Rx
        np.testing.assert_allclose(robomath.pose_2_xyzrpw(m)[3:], zyx_angles(rot), atol=1e-9)
        # KUKA (A, B, C) = (yaw, pitch, roll)
        a, b, c = robomath.Pose_2_KUKA(m)[3:]
        np.testing.assert_allclose([c, b, a], zyx_angles(rot), atol=1e-9)


def test_rapid_quaternions_and_confdata_against_robodk_robomath():
    """RAPID's [q1 scalar, q2, q3, q4] against robodk.robomath's pose_2_quaternion, and the
    confdata quarter turns of a few joint vectors."""
    robomath = pytest.importorskip("robodk.robomath")
    from postproc.emit.dialects import rapid
    from postproc.emit.dialects.rapid_read import rotation
    from postproc.robot.arm import load_robot

    rng = np.random.default_rng(7)
    for _ in range(50):
        rot = zyx_matrix(*rng.uniform(-179, 179, 3))
        q = rapid.quaternion(rot)
        ref = np.array(robomath.pose_2_quaternion(robomath.Mat(np.r_[np.c_[rot, [0, 0, 0]], [[0, 0, 0, 1]]].tolist())))
        np.testing.assert_allclose(q, ref if ref[0] >= 0 else -ref, atol=1e-9)
        np.testing.assert_allclose(rotation(q), rot, atol=1e-9)
    robot = load_robot("irb120")
    q = np.radians([100.0, 10.0, 20.0, -30.0, 40.0, 200.0])
    cf1, cf4, cf6, cfx = rapid.confdata(robot, q)
    assert (cf1, cf4, cf6) == (1, -1, 2)  # quarter turns: 100° → 1, −30° → −1, 200° → 2
    assert cfx & 1 == 0  # axis 5 positive
    assert rapid.confdata(robot, q * [1, 1, 1, 1, -1, 1])[3] & 1 == 1


def test_rapid_program_rules():
    tp = small_plan("abb")
    program = build_program(tp, "plate 2.stl")
    files = dialect("abb").write(program, tp.robot_plan.robot)
    (name, text), = files.items()
    assert name == "plate_2.mod"
    lines = text.splitlines()
    assert lines[0] == "MODULE plate_2" and lines[-1] == "ENDMODULE"
    assert "  PROC main()" in lines and lines[-2] == "  ENDPROC"
    targets = [ln for ln in lines if "CONST robtarget" in ln]
    assert len(targets) == len(program.targets)
    number = r"-?\d+\.\d+"
    for ln in targets:
        assert re.fullmatch(rf"  CONST robtarget p\d+ := \[\[{number},{number},{number}\],\[{number},{number},"
                            rf"{number},{number}\],\[-?\d+,-?\d+,-?\d+,[0-7]\],\[9E9,9E9,9E9,9E9,9E9,9E9\]\];", ln), ln
    code = [ln for ln in lines if not ln.strip().startswith("!")]
    body = code[code.index("  PROC main()") + 1:-2]
    assert all(ln.endswith(";") for ln in body)
    assert sum("TriggIO tScanOn, 0\\DOp:=do1, 1;" in ln for ln in body) == tp.robot_plan.plan.path.n_passes
    assert body[-1] == "    SetDO do1, 0;" and "    ConfL \\Off;" in body
    assert re.search(r"^  PERS tooldata tScan := \[TRUE,\[\[", text, re.M)
    assert dialect("abb").program_name("MODULE") == "MODULE_scan"  # no reserved word
    assert dialect("abb").program_name("main") == "main_scan"  # nor a name of the program's own
    for name in ("ENDPROC", "main", "p12", "tScan"):
        with pytest.raises(InputError, match="reserved word"):
            dialect("abb").check_program_name(name)


def test_tp_program_rules():
    """The sections in order, LINE_COUNT the /MN lines, numbered 1…n, every position used and
    defined once with UF 0, UT 1 and a CONFIG, remarks of at most 32 characters, the outputs on
    the path; a long program split into CALLed sub-programs reads back the same."""
    tp = small_plan("fanuc")
    program = build_program(tp, "plate 2.stl")
    (name, text), = dialect("fanuc").write(program, tp.robot_plan.robot).items()
    assert name == "PLATE_2.ls"
    lines = text.splitlines()
    heads = [ln.split()[0] for ln in lines if ln.startswith("/")]
    assert heads == ["/PROG", "/ATTR", "/MN", "/POS", "/END"] and lines[0] == "/PROG  PLATE_2"
    mn = lines[lines.index("/MN") + 1:lines.index("/POS")]
    assert [int(ln.split(":")[0]) for ln in mn] == list(range(1, len(mn) + 1))
    assert f"LINE_COUNT\t= {len(mn)};" in lines and all(ln.endswith(" ;") for ln in mn)
    assert all(len(m.group(1)) <= 32 for m in re.finditer(r"^\s+\d+:  !(.*) ;$", text, re.M))
    used = [int(n) for n in re.findall(r"^\s+\d+:[JL] P\[(\d+)\]", text, re.M)]
    defined = [int(n) for n in re.findall(r"^P\[(\d+)\]\{$", text, re.M)]
    assert used == defined == list(range(1, len(defined) + 1))
    assert len(re.findall(r"CONFIG : '[NF] [UD] [TB], -?\d, -?\d, -?\d'", text)) == len(program.targets)
    assert text.count("TB 0.00sec,DO[1]=ON") == tp.robot_plan.plan.path.n_passes
    with pytest.raises(InputError, match="capital letter"):
        dialect("fanuc").check_program_name("plate")
    split = dialect("fanuc").write(dataclasses.replace(program, settings=ProgramSettings(max_positions=3)),
                                   tp.robot_plan.robot)
    assert len(split) > 2 and all(dialect("fanuc").is_part_of(t, "PLATE_2") for t in list(split.values())[1:])
    whole, parts = dialect("fanuc").read({name: text}), dialect("fanuc").read(split)
    np.testing.assert_allclose(parts.poses, whole.poses, atol=1e-9)
    assert parts.outputs == whole.outputs


def test_melfa_program_rules(tmp_path):
    tp = small_plan("melfa")
    program = build_program(tp, "plate.stl")
    text = next(iter(dialect("melfa").write(program, tp.robot_plan.robot).values()))
    numbered = [ln for ln in text.splitlines() if re.match(r"^\d+ ", ln)]
    steps = [int(ln.split()[0]) for ln in numbered]
    assert steps == sorted(steps) and len(set(steps)) == len(steps)
    assert all(len(ln) <= 127 for ln in text.splitlines())
    assert numbered[-1].endswith(" End")
    positions = [ln for ln in text.splitlines() if re.match(r"^P\d+=", ln)]
    assert positions and all(re.search(r"\)\(\d+,\d+\)$", ln) for ln in positions)
    assert "Wth M_Out(1)=1" in text and "Wth M_Out(1)=0" in text
    assert re.search(r"^\d+ Tool \(", text, re.M) and "Mov JHome" in text and "Spd 30.00" in text


def test_melfa_split_into_callp_programs_reads_back_the_same():
    tp = small_plan("melfa")
    program = build_program(tp, "plate.stl", ProgramSettings(max_positions=5))
    mod = dialect("melfa")
    split = mod.write(program, tp.robot_plan.robot)
    assert len(split) > 2 and "CallP" in next(iter(split.values()))
    for text in list(split.values())[1:]:  # each sub-program holds whole runs
        first = next(ln for ln in text.splitlines() if "' pass" in ln)
        assert first.endswith(": approach")
    # the CallP rule (FORMATS.md): a sub-program does not keep the caller's Accel, so each
    # sets the override's own
    slow = mod.write(dataclasses.replace(program, override=0.5), tp.robot_plan.robot)
    assert all(re.search(r"^\d+ Accel 50,50$", text, re.M) for text in slow.values())
    assert all(not re.search(r"^\d+ (Tool|JOvrd) ", text, re.M) for text in list(slow.values())[1:])
    whole = mod.write(build_program(tp, "plate.stl"), tp.robot_plan.robot)
    a, b = mod.read(split), mod.read(whole)
    np.testing.assert_allclose(a.poses, b.poses)
    assert a.outputs == b.outputs


def test_krl_program_rules_and_modules():
    tp = small_plan("kuka")
    mod = dialect("kuka")
    program = build_program(tp, "a very-long part name (v2).stl")
    files = mod.write(program, tp.robot_plan.robot)
    src, dat = files.keys()
    assert src.endswith(".src") and dat.endswith(".dat") and len(Path(src).stem) <= 24
    assert re.fullmatch(r"[A-Za-z]\w*", Path(src).stem)
    text = files[src]
    assert text.startswith("&ACCESS RVP") and f"DEF {Path(src).stem}( )" in text
    assert "BAS(#INITMOV,0)" in text and "$TOOL = {" in text and text.rstrip().endswith("END")
    assert "TRIGGER WHEN PATH=0 DELAY=0 DO $OUT[1]=TRUE" in text
    assert "$VEL.CP = 0.03000" in text and " C_DIS" in text
    assert re.search(r"DECL E6POS XP1=\{X [-\d.]+,.*,S \d+,T \d+", files[dat])
    inline = mod.write(program, tp.robot_plan.robot, inline=True)
    assert len(inline) == 1 and "PTP {X" in next(iter(inline.values()))
    np.testing.assert_allclose(mod.read(inline).poses, mod.read(files).poses)
    parts = mod.write(build_program(tp, "plate.stl", ProgramSettings(max_positions=5)), tp.robot_plan.robot)
    assert len(parts) > 4
    np.testing.assert_allclose(mod.read(parts).poses, mod.read(files).poses)
    # a module leaves the set-up out, and the comments of what it leaves out (issue 28)
    for name, text in list(parts.items())[2:]:
        if name.endswith(".src"):
            assert re.search(r"^; module \d+ of \d+ of plate$", text, re.M), name
            for gone in ("$LOAD", "$OV_PRO", "$TOOL =", "BAS(", "; payload"):
                assert not any(ln.startswith(gone) for ln in text.splitlines()), (name, gone)


def test_robodk_program_compiles_and_escapes_names():
    tp = small_plan("robodk")
    tricky = "part'\"\\\nname.stl"
    files = dialect("robodk").write(build_program(tp, tricky), tp.robot_plan.robot)
    source = next(iter(files.values()))
    compile(source, "prog.py", "exec")
    back = dialect("robodk").read(files)
    assert len(back.poses) == len(build_program(tp, tricky).targets)


_NUMBER = re.compile(r"-?\d+\.\d+")


@pytest.mark.parametrize("robot", ["melfa", "kuka", "abb", "fanuc", "ur", "robodk"])
def test_golden_programs(robot):
    """The small plate's programs: the text byte for byte but for the decimals, which may
    differ by 0.05 (mm, °, s: the spline fit and the timing move that little between
    releases of splipy, toppra and numpy). After a deliberate format change, rewrite them
    with: python tests/make_golden.py"""
    from make_golden import golden_files

    for name, text in golden_files(robot).items():
        want = (GOLDEN / name).read_text()
        assert _NUMBER.sub("#", want) == _NUMBER.sub("#", text), name
        a = np.array([float(x) for x in _NUMBER.findall(want)])
        b = np.array([float(x) for x in _NUMBER.findall(text)])
        assert np.abs(a - b).max(initial=0.0) <= 0.05, (name, np.abs(a - b).max())


def test_main_command_program_to_stdout_and_files(cli, tmp_path):
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "-q")
    assert run.code == 0, run.err
    assert run.out.startswith("1 ' scanpost") and run.out.rstrip().splitlines()[-1].startswith("JHome=")
    again = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--report", tmp_path / "s.json")
    assert again.out == run.out  # byte-identical
    # no file was written: the summary and the report do not name one
    assert "positions to standard output" in again.err and "test_surface.prg" not in again.err
    assert json.loads((tmp_path / "s.json").read_text())["program_files"] == ["<stdout>"]
    out = tmp_path / "scan.src"
    run = cli(PARTS / "test_surface.stl", "--robot", "kuka", "-o", out, "--report", tmp_path / "r.json")
    assert run.code == 0 and run.out == ""
    assert out.exists() and (tmp_path / "scan.dat").exists()
    assert "DEF scan( )" in out.read_text() and "DEFDAT scan" in (tmp_path / "scan.dat").read_text()


def test_main_command_errors_write_nothing(cli, tmp_path):
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "-o", tmp_path / "p.src")
    assert run.code == 2 and ".prg" in run.err and run.out == ""
    cell = tmp_path / "cell.toml"
    cell.write_text('[part]\nplace = "fixed"\nxyz_mm = [3000, 0, 0]\n')
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--cell", cell, "-o", tmp_path / "P.prg",
              "--report", tmp_path / "r.json")
    assert run.code == 1 and run.out == "" and "pass 1, point 1" in run.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cell.toml"]
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--max-positions", "60")
    assert run.code == 2 and "give -o" in run.err and run.out == ""


def test_override_slows_joint_moves_not_the_scan(cli, tmp_path):
    out = tmp_path / "OV.prg"
    assert cli(PARTS / "test_surface.stl", "--robot", "melfa", "--override", "10", "-q", "-o", out).code == 0
    text = out.read_text()
    assert re.search(r"^\d+ Ovrd 100$", text, re.M) and re.search(r"^\d+ JOvrd 10$", text, re.M)
    assert "Spd 30.00" in text
    krl = tmp_path / "ov.src"
    assert cli(PARTS / "test_surface.stl", "--robot", "kuka", "--override", "10", "-q", "-o", krl).code == 0
    assert "$OV_PRO = 100" in krl.read_text() and "BAS(#VEL_PTP,10)" in krl.read_text()


def test_output_names_are_kept_and_sub_programs_never_overwrite_them(cli, tmp_path):
    main = tmp_path / "ABCDEF1.prg"
    assert cli(PARTS / "test_surface.stl", "--robot", "melfa", "--max-positions", "10", "-q", "-o", main).code == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert "ABCDEF1.prg" in names and len(names) > 2
    # sub-programs: the main name and a number, capitals and digits only (TS01, not TS_01)
    subs = re.findall(r'CallP "(\w+)"', main.read_text())
    assert subs[0] == "ABCDEF101" and all(re.fullmatch(r"[A-Z0-9]{1,12}", n) for n in subs)
    assert sorted(names) == sorted(["ABCDEF1.prg"] + [n + ".prg" for n in subs])
    assert "Tool (" in main.read_text()
    odd = tmp_path / "2024JOB.prg"  # a digit first is allowed
    assert cli(PARTS / "test_surface.stl", "--robot", "melfa", "-q", "-o", odd).code == 0 and odd.exists()
    run = cli(PARTS / "test_surface.stl", "--robot", "kuka", "-q", "-o", tmp_path / "out-kr6.src")
    assert run.code == 2 and "KRL" in run.err and not (tmp_path / "out-kr6.src").exists()


@pytest.mark.parametrize("name", ["2024-job", "abcdef1", "TS_01", "Plate", "ABCDEFGHIJKLM", "P 1"])
def test_melfa_names_the_controller_cannot_take_are_refused(cli, tmp_path, name):
    """MELFA program names are the capitals A-Z and the digits 0-9, at most 12 characters."""
    out = tmp_path / f"{name}.prg"
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "-q", "-o", out)
    assert run.code == 2 and run.out == "" and not out.exists()
    assert re.search(r"capital letters A-Z and the digits 0-9 only, 1 to 12 characters", run.err), run.err
    assert len(run.err.strip().splitlines()) == 1 and f"{name!r} cannot be one" in run.err


@pytest.mark.parametrize("name", ["end", "LIN", "Ptp", "def", "if", "bas", "loop", "for", "while", "decl",
                                  "int", "real", "bool", "frame", "pos", "e6pos", "axis", "e6axis",
                                  "global", "true", "false", "ir_stopm", "sps", "cell"])
def test_krl_names_that_are_keywords_or_system_names_are_refused(cli, tmp_path, name):
    out = tmp_path / f"{name}.src"
    run = cli(PARTS / "test_surface.stl", "--robot", "kuka", "-q", "-o", out)
    assert run.code == 2 and run.out == "" and not out.exists() and not out.with_suffix(".dat").exists()
    assert re.search(rf"a KRL program cannot be named '{name}': it is (a KRL keyword|a KRL data type|the "
                     r"name of a program or function of the controller)", run.err), run.err


def test_krl_and_melfa_name_rules_in_the_dialects():
    from postproc.emit.dialects import krl, melfa

    for ok in ("plate", "scan_01", "Endless", "A" * 24, "lin2"):
        krl.check_program_name(ok)
    for bad in ("end", "1plate", "a-b", "A" * 25, "_x", "", "E6POS", "Bas"):
        with pytest.raises(InputError):
            krl.check_program_name(bad)
    assert krl.program_name("end") == "P_end" and krl.program_name("plate") == "plate"
    assert krl.module_name("plate", 3, 120) == "plate_003" and len(krl.module_name("x" * 24, 1, 5)) == 24
    for ok in ("PLATE", "1", "2024JOB", "A" * 12):
        melfa.check_program_name(ok)
    for bad in ("plate", "TS_01", "A" * 13, "", "A-B"):
        with pytest.raises(InputError):
            melfa.check_program_name(bad)
    assert melfa.sub_program_name("TS", 1, 2) == "TS01"
    assert melfa.sub_program_name("plate_v2", 7, 150) == "PLATEV2007"
    assert melfa.sub_program_name("ABCDEFGHIJ01", 1, 2) == "ABCDEFGHIZ01"  # never the main one's name


def test_krl_status_bit_1_is_the_a3_criterion():
    from postproc.emit.dialects.krl import status_turn
    from postproc.robot.arm import load_robot

    robot = load_robot("kr6-r900-sixx")
    up = np.radians([0, -90, 90, 0, 45, 0])  # the usual pose: S = 2
    assert status_turn(robot, up)[0] == 2
    for a2 in (-90, -150, -20):  # A3 below φ ≈ 4.8°: bit 1 clear, wherever the wrist centre is
        assert (status_turn(robot, np.radians([0, a2, -60, 0, 45, 0]))[0] >> 1) & 1 == 0
    assert status_turn(robot, np.radians([0, -90, 90, 0, -45, 0]))[0] == 6  # A5 ≤ 0: bit 2


def test_model_and_cell_mistakes_are_caught_before_any_work(cli, tmp_path):
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--robot-model", "kr6-r900-sixx")
    assert run.code == 2 and "MELFA" in run.err and run.out == ""
    cell = tmp_path / "cell.toml"
    cell.write_text("[robot]\nhome_deg = [0, 0, 200, 0, 90, 0]\n")
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--cell", cell)
    assert run.code == 2 and "joint 3" in run.err and run.out == ""
    import shutil

    from postproc.robot.arm import robots_dir

    folder = tmp_path / "rv-bad"
    shutil.copytree(robots_dir() / "rv-4fr", folder)
    text = (folder / "limits.yaml").read_text()
    (folder / "limits.yaml").write_text(re.sub(r"acceleration: \[[^\]]*\]", "acceleration: [1, 2, 3, 4, 5]", text))
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--robot-model", folder)
    assert run.code == 2 and "limits.yaml" in run.err and "six positive numbers" in run.err



def test_scanner_payload_keys_are_read_and_validated(tmp_path):
    from postproc.config import load_scanner
    from postproc.model import Scanner

    f = tmp_path / "s.toml"
    f.write_text("[scanner]\nmass_kg = 1.25\ncog_mm = [10, -20, -40]\ninertia_kgm2 = [0.001, 0.002, 0.003]\n")
    sc = load_scanner(f)
    assert sc.mass == 1.25 and sc.cog == pytest.approx((0.010, -0.020, -0.040))
    assert sc.inertia == pytest.approx((0.001, 0.002, 0.003))
    assert (Scanner().mass, Scanner().cog) == (0.5, (0.0, 0.0, -0.045))  # the Zephyr II's estimates
    for body, why in (("mass_kg = 0", "mass_kg must be above 0"), ("mass_kg = 150", "at most 100 kg"),
                      ("mass_kg = nan", "mass_kg must be above 0"),
                      ("cog_mm = [0, 0, 2000]", "within ±1000 mm"), ("cog_mm = [0, 0]", "three numbers"),
                      ("cog_mm = [0, 0, inf]", "cog_mm must be finite"),
                      ("inertia_kgm2 = [0, -1, 0]", "inertia_kgm2 must be three moments"),
                      ("mass_kg = '1'", "mass_kg must be a number")):
        f.write_text(f"[scanner]\n{body}\n")
        with pytest.raises(InputError, match=re.escape(why)) as e:
            load_scanner(f)
        assert "s.toml" in str(e.value)


def test_every_program_sets_the_scanners_payload(generated):
    """KRL $LOAD before the first move, MELFA LoadSet (with the values for HNDDAT1), the RAPID
    tool's load, a RoboDK comment: the scanner's mass and centre of gravity carried onto the
    flange through the mount."""
    import dataclasses

    from postproc.emit.program import scanner_payload
    from postproc.model import Scanner

    robot, tp, program, files = generated
    sc = dataclasses.replace(Scanner(), mass=1.25, cog=(0.010, -0.020, -0.040), inertia=(0.001, 0.002, 0.003))
    load = scanner_payload(sc, program.tool)
    flange_scanner = program.tool.copy()
    flange_scanner[:3, 3] -= sc.standoff * program.tool[:3, 2]
    cog = (flange_scanner @ np.r_[sc.cog, 1.0])[:3]
    np.testing.assert_allclose(load.cog, cog, atol=1e-12)
    np.testing.assert_allclose(load.axes, program.tool[:3, :3], atol=1e-12)
    np.testing.assert_allclose(program.payload.cog, (flange_scanner @ [0, 0, -0.045, 1])[:3], atol=1e-12)
    out = dialect(robot).write(dataclasses.replace(program, payload=load), tp.robot_plan.robot)
    text = next(iter(out.values()))
    first_move = re.search(r"^(\d+ Mov|PTP|    for op|    MoveAbsJ|\s+\d+:J |  movej)", text, re.M).start()
    if robot == "abb":  # the tooldata's load: kg, centre of gravity mm, its axes and moments
        from postproc.emit.dialects.rapid_read import rotation

        m = re.search(r"^  PERS tooldata tScan := \[TRUE,\[\[[^]]*\],\[[^]]*\]\],\s*\[([\d.]+),\[([-\d.]+),([-\d.]+),"
                      r"([-\d.]+)\],\[([-\d.]+),([-\d.]+),([-\d.]+),([-\d.]+)\],([\d.]+),([\d.]+),([\d.]+)\]\];",
                      text, re.M)
        assert m and m.start() < first_move
        v = [float(x) for x in m.groups()]
        assert v[0] == 1.25 and v[8:] == [0.001, 0.002, 0.003]
        np.testing.assert_allclose(v[1:4], cog * 1e3, atol=0.006)
        np.testing.assert_allclose(rotation(v[4:8]), program.tool[:3, :3], atol=1e-5)
        dialect(robot).parse(out)
    elif robot == "fanuc":  # the remarks give the payload schedule's values; PAYLOAD[1] selects it
        m = re.search(r"^\s+\d+:  PAYLOAD\[1\] ;$", text, re.M)
        assert m and m.start() < first_move
        x, y, z = (f"{v:.3f}" for v in np.round(cog * 1e3, 3) + 0.0)
        said = " ".join(re.findall(r"^\s+\d+:  !(.*) ;$", text, re.M))
        assert f"PAYLOAD 1: 1.250 kg, centre of gravity X {x} Y {y} Z {z} mm on the flange" in said
        dialect(robot).parse(out)
    elif robot == "kuka":
        m = re.search(r"^\$LOAD = \{M ([\d.]+),CM \{X ([-\d.]+),Y ([-\d.]+),Z ([-\d.]+),A ([-\d.]+),B ([-\d.]+),"
                      r"C ([-\d.]+)\},J \{X ([\d.]+),Y ([\d.]+),Z ([\d.]+)\}\}$", text, re.M)
        assert m and m.start() < first_move
        v = [float(x) for x in m.groups()]
        assert v[0] == 1.25 and v[7:] == [0.001, 0.002, 0.003]
        np.testing.assert_allclose(v[1:4], cog * 1e3, atol=1e-4)
        np.testing.assert_allclose(zyx_matrix(v[6], v[5], v[4]), program.tool[:3, :3], atol=1e-6)
        dialect(robot).parse(out)  # the reader takes it
    elif robot == "ur":  # kg and m on the flange
        m = re.search(r"^  set_payload\(([\d.]+), \[([-\d.]+), ([-\d.]+), ([-\d.]+)\]\)$", text, re.M)
        assert m and m.start() < first_move
        v = [float(x) for x in m.groups()]
        assert v[0] == 1.25
        np.testing.assert_allclose(v[1:], cog, atol=1e-6)
        dialect(robot).parse(out)
    elif robot == "melfa":
        m = re.search(r"^\d+ LoadSet 1,0$", text, re.M)
        assert m and m.start() < first_move
        x, y, z = np.round(cog * 1e3, 2) + 0.0
        assert f"1.250 kg, centre of gravity X {x:.2f}, Y {y:.2f}, Z {z:.2f} mm on the flange" in text
        assert "parameter HNDDAT1" in text
    else:
        x, y, z = np.round(cog * 1e3, 2) + 0.0
        assert f"# payload: Kreon Zephyr II, 1.250 kg, centre of gravity X {x:.2f}, Y {y:.2f}, Z {z:.2f} mm" in text
        compile(text, "p.py", "exec")


def test_robodk_exact_stops_are_minus_one_and_home_a_joint_target():
    """setRounding(-1) for every exact stop (0 would blend in RoboDK's posts: ABB z0, Fanuc
    CNT0), the passes blended; home a joint target, never MoveJ to a list of joints."""
    from postproc.emit.dialects import robodk

    tp = small_plan("robodk")
    program = build_program(tp, "plate.stl")
    log = robodk.calls(robodk.write(program))
    prog = [(name, args) for kind, _, name, args in log if kind == "AddProgram"]
    joint_targets = {n for kind, n, name, _ in log if kind == "target" and name == "setAsJointTarget"}
    assert len(joint_targets) == 1
    home = next(a[0] for kind, n, name, a in log if n in joint_targets and name == "setJoints")
    np.testing.assert_allclose(np.radians(home), program.home, atol=1e-6)
    rounding, seen = None, []
    for name, args in prog:
        if name == "setRounding":
            rounding = args[0]
        elif name in ("MoveJ", "MoveL"):
            assert not isinstance(args[0], list)
            seen.append((name, rounding, args[0].number in joint_targets))
    assert {r for _, r, _ in seen} == {-1, robodk.BLEND_MM}
    assert all(r == -1 for name, r, _ in seen if name == "MoveJ")  # joint moves stop exactly
    steps = [s for s in program.steps]
    assert [r == robodk.BLEND_MM for _, r, _ in seen] == [s.kind == "movel" and s.blend for s in steps]
    assert seen[0][2] and seen[-1][2] and sum(h for *_, h in seen) == 2  # home at both ends


@pytest.mark.parametrize("robot, main, sub", [("melfa", "PLATE.prg", "PLATE01.prg"),
                                             ("kuka", "plate.src", "plate_01.src")])
def test_sub_programs_do_not_replace_another_program_of_their_name(cli, tmp_path, robot, main, sub):
    """Issue 28: the sub-program 1 of PLATE is PLATE01, which may be another program in the
    folder: it is refused (exit 2, the other program untouched); its own sub-programs from an
    earlier run are replaced."""
    plate = plane(width=0.12, height=0.08, n=13, m=9)
    part = write_stl(plate, tmp_path / "plate.stl")
    other = tmp_path / sub
    assert cli(part, "--robot", robot, "-q", "-o", other).code == 0  # a program of its own
    before = other.read_bytes()
    run = cli(part, "--robot", robot, "-q", "--max-positions", "10", "-o", tmp_path / main)
    assert run.code == 2 and f"would replace {sub}, which is another program" in run.err, run.err
    assert other.read_bytes() == before and not (tmp_path / main).exists()
    other.unlink()
    for _ in range(2):  # written, then written again over its own sub-programs
        run = cli(part, "--robot", robot, "-q", "--max-positions", "10", "-o", tmp_path / main)
        assert run.code == 0 and other.exists(), run.err


def test_a_trigger_lead_switches_before_the_point_in_every_dialect():
    """Issue 28: a scanner's latency needs the output switched before the point. KRL delays
    natively (TRIGGER DELAY=-50); MELFA and RoboDK switch at a position of its own, where the
    timed trajectory is 50 ms before scanning starts (and ends)."""
    from postproc.errors import InputError

    for robot in ("melfa", "robodk", "kuka"):
        tp = small_plan(robot)
        native = robot == "kuka"
        lead = ProgramSettings(delay_on=-0.05, delay_off=-0.05, native_delay=native)
        plain = dialect(robot).read(dialect(robot).write(build_program(tp, "plate.stl"), tp.robot_plan.robot))
        files = dialect(robot).write(build_program(tp, "plate.stl", lead), tp.robot_plan.robot)
        back = dialect(robot).read(files)
        passes = tp.robot_plan.plan.path.n_passes
        if native:
            text = next(iter(files.values()))
            assert text.count("TRIGGER WHEN PATH=0 DELAY=-50 DO") == 2 * passes
            assert len(back.poses) == len(plain.poses)
            continue
        assert len(back.poses) == len(plain.poses) + 2 * passes  # a position for each switching
        scans = [m for m in tp.trajectory.moves if m.kind == "scan"]
        for k, (index, port, on) in enumerate(back.outputs):
            move = scans[k // 2]
            t = move.scan_window[0 if on else 1] - 0.05
            q = move.evaluate(np.array([t]))[0][0]
            want = tp.robot_plan.robot.fk_fast(q[None])[0] @ tp.robot_plan.tool
            # the output switches when the move to the target ``index`` starts: at the one before
            np.testing.assert_allclose(back.poses[index - 1][:3, 3], want[:3, 3], atol=2e-6)
    with pytest.raises(InputError, match="switches outside the run"):
        build_program(tp, "plate.stl", ProgramSettings(delay_on=-1.0, delay_off=-1.0, native_delay=False))


def test_every_dialect_has_the_protocol():
    """Issue 29: one protocol for a controller language (write, read, suffix); the ones check
    reads have its reader, flags, name rules and sub-program marks too."""
    from postproc.emit.dialects import CheckedDialect, Dialect

    for name in ("melfa", "kuka", "robodk"):
        assert isinstance(dialect(name), Dialect), name
    assert isinstance(dialect("melfa"), CheckedDialect) and isinstance(dialect("kuka"), CheckedDialect)
    assert not isinstance(dialect("robodk"), CheckedDialect)
    assert [dialect(n).SUFFIX for n in ("melfa", "kuka", "robodk")] == [".prg", ".src", ".py"]


@pytest.mark.parametrize("robot", ["melfa", "kuka", "abb", "fanuc", "ur"])
def test_every_target_lies_on_the_timed_trajectory(robot, tmp_path):
    """Issue 30: each Cartesian target of the program, as read back, is within 0.5 mm of the
    timed trajectory's TCP (Pinocchio FK of its joints at 250 Hz, the segments between samples);
    a joint target (URScript's movej), within 0.01° of its joints."""
    import postproc
    from postproc.robot.arm import load_robot

    ext = {"melfa": ".prg", "kuka": ".src", "abb": ".mod", "fanuc": ".ls", "ur": ".script"}[robot]
    out = tmp_path / (("PLATE" if robot in ("melfa", "fanuc") else "plate") + ext)
    job = postproc.run_job(PARTS / "test_surface.stl", robot=robot, output=str(out))
    files = {Path(k).name: v for k, v in job.files.items() if Path(k).suffix in (ext, ".dat")}
    text = files.pop(out.name)
    back = dialect(robot).read({out.name: text, **files})
    tcp = (load_robot(ROBOTS[robot]).fk(job.timed.trajectory.q) @ back.tool)[:, :3, 3]
    a, d = tcp[:-1], np.diff(tcp, axis=0)
    far = 0.0
    for p in back.poses[:, :3, 3]:
        f = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-30), 0, 1)
        far = max(far, float(np.linalg.norm(a + f[:, None] * d - p, axis=1).min()))
    assert far < 0.5e-3, far * 1e3
    if robot == "ur":  # its joint moves carry the joints: each is on the trajectory
        q = job.timed.trajectory.q
        for mv in dialect(robot).parse({out.name: text}).moves:
            if mv.joints is not None:
                assert np.degrees(np.abs(q - mv.joints).max(axis=1).min()) < 0.01, mv.where


def test_turn_flags_unpack_to_the_counts_packed():
    """RAPID's cf1, cf4, cf6 and TP's turn numbers, packed four bits each for the check and
    unpacked for its messages: the same signed counts back, in the dialect's words."""
    from postproc.emit.dialects import pack_turns, unpack_turns

    for counts in [(0, 0, 0), (0, 0, 5), (-1, 2, -8), (7, -3, 1)]:
        assert unpack_turns(pack_turns(*counts)) == counts
    assert dialect("fanuc").turns_text(pack_turns(0, 1, -2)) == "the turn numbers 0, 1, -2"
    assert dialect("abb").turns_text(pack_turns(-1, 0, 3)) == "cf1, cf4, cf6 = -1, 0, 3"
