"""``scanpost check``: generated programs pass with the main command's cycle time; hand edits
are read; infeasible edits fail naming the position; unreadable files exit 2."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from postproc.emit.program import zyx_angles
from postproc.errors import InputError

from conftest import REPO, SHARED

ROBOTS = {"melfa": "rv-7frl", "kuka": "kr6-r900-sixx", "abb": "irb120", "fanuc": "lrmate200id"}
MAIN = {"melfa": ".prg", "kuka": ".src", "abb": ".mod", "fanuc": ".ls"}
#: the program's name: MELFA names are capitals and digits, TP's capitals, digits and '_'
STEM = {"melfa": "PLATE", "kuka": "plate", "abb": "plate", "fanuc": "PLATE"}
#: check's cycle estimate against the main command's: within 2 % on the MELFA and KUKA arms; on
#: the IRB 120, whose acceleration limits (MoveIt's defaults) are a tenth of the others', its
#: runs timed along the programmed points come out slower: 56.56 s against 53.02 s (+6.7 %)
CYCLE = {"melfa": 0.02, "kuka": 0.02, "abb": 0.08, "fanuc": 0.02}


PART = REPO / "examples" / "parts" / "test_surface.stl"


_WRITTEN: dict = {}


def written(tmp_path_factory, robot: str, *extra: str):
    """test_surface.stl's program written by the main command with ``extra`` options (once per
    robot and options): its main file and the report."""
    from postproc.cli import main

    key = (robot, *extra)
    if key not in _WRITTEN:
        folder = tmp_path_factory.mktemp(robot)
        path, rep = folder / (STEM[robot] + MAIN[robot]), folder / "plate.json"
        assert main([str(PART), "--robot", robot, "-o", str(path), "--report", str(rep), "-q", *extra]) == 0
        _WRITTEN[key] = path, json.loads(rep.read_text())
    return _WRITTEN[key]


@pytest.fixture(scope="module", params=["melfa", "kuka", "abb", "fanuc"])
def plate(request, tmp_path_factory):
    """test_surface.stl's program written by the main command, and the cycle time it reported."""
    path, report = written(tmp_path_factory, request.param)
    return request.param, path, report["cycle_time_s"], report


def check(cli, path, robot, *extra):
    out = path.parent / "check.json"
    r = cli("check", path, "--robot", robot, "--report", out, *extra)
    assert r.out == ""
    return r, (json.loads(out.read_text()) if r.code in (0, 1) else None)


def edit(path, name, change):
    text = path.read_text()
    new = change(text)
    assert new != text, "the edit changed nothing"
    target = path.parent / name
    target.write_text(new)
    return target


def test_generated_program_passes_with_the_main_commands_cycle_time(cli, plate):
    """The issue's measurement: test_surface.stl's program, checked: the same cycle time ± 2 %."""
    robot, path, cycle, main_report = plate
    r, rep = check(cli, path, robot)
    assert r.code == 0, r.err
    assert rep["ok"] and rep["findings"] == [] and rep["robot_model"] == ROBOTS[robot]
    assert rep["cycle_time_s"] == pytest.approx(cycle, rel=CYCLE[robot])
    assert rep["positions"] == main_report["program_positions"]
    assert "cycle" in r.err and "ok" in r.err


@pytest.mark.skipif(not (SHARED / "parts" / "fandisk.obj").exists(), reason="../shared/parts is not here")
def test_the_cycle_estimate_of_a_curved_part_is_the_main_commands(cli, tmp_path):
    """Issue 28: check's estimate was 5 % off the main command's on a curved part (fandisk:
    21.04 against 21.89 s), its passes timed without the jerk limit: now as the main command
    times its runs (measured: 21.89 s)."""
    path, rep = tmp_path / "FAN.prg", tmp_path / "fan.json"
    run = cli(SHARED / "parts" / "fandisk.obj", "--units", "in", "--robot", "melfa", "-o", path, "--report", rep)
    assert run.code == 0, run.err
    cycle = json.loads(rep.read_text())["cycle_time_s"]
    r, checked = check(cli, path, "melfa")
    assert r.code == 0, r.err
    assert checked["cycle_time_s"] == pytest.approx(cycle, rel=0.01)


def _scan_position(path, robot) -> str:
    """Name of a position in the middle of the first pass's scan moves."""
    text = path.read_text()
    pattern = {"melfa": r"^\d+ Mvs (P\d+)", "kuka": r"^LIN (XP\d+)", "abb": r"^\s+(?:MoveL|TriggL) (p\d+),",
               "fanuc": r"^\s+\d+:L (P\[\d+\])"}[robot]
    moves = re.findall(pattern, text, re.M)
    return moves[len(moves) // 4]


def _moved(text: str, robot: str, name: str, axis: int, by: float) -> str:
    """The program text with the position ``name`` moved ``by`` mm along base axis ``axis``."""
    pattern = {"melfa": rf"^({name}=\()([-\d.]+),([-\d.]+),([-\d.]+)",
               "kuka": rf"(DECL E6POS {name}=\{{)X ([-\d.]+),Y ([-\d.]+),Z ([-\d.]+)",
               "abb": rf"(CONST robtarget {name} := \[\[)([-\d.]+),([-\d.]+),([-\d.]+)",
               "fanuc": rf"(^{re.escape(name)}\{{\n   GP1:\n.*\n)\tX = *([-\d.]+)  mm,\tY = *([-\d.]+)  mm,\tZ = *"
                        r"([-\d.]+)  mm"}[robot]

    def move(m):
        xyz = [float(v) for v in m.groups()[1:]]
        xyz[axis] += by
        if robot == "kuka":
            return f"{m.group(1)}X {xyz[0]:.4f},Y {xyz[1]:.4f},Z {xyz[2]:.4f}"
        if robot == "fanuc":
            return f"{m.group(1)}\tX = {xyz[0]:.3f}  mm,\tY = {xyz[1]:.3f}  mm,\tZ = {xyz[2]:.3f}  mm"
        return m.group(1) + ",".join(f"{v:.3f}" for v in xyz)
    new, n = re.subn(pattern, move, text, flags=re.M)
    assert n == 1
    return new


def _scan_ends(path, robot) -> list[str]:
    """The first two and the last scan targets of the first pass (scan start, the first point
    after it, the last before the run-out)."""
    text = path.read_text()
    pattern = {"melfa": r"^\d+ (Mov|Mvs) (P\d+)", "kuka": r"^(PTP|LIN) (XP\d+)",
               "abb": r"^\s+(MoveJ|MoveL|TriggL) (p\d+),", "fanuc": r"^\s+\d+:(J|L) (P\[\d+\])"}[robot]
    moves = re.findall(pattern, text, re.M)
    first = next(i for i, (kind, _) in enumerate(moves) if kind.upper() not in ("MOV", "PTP", "MOVEJ", "J"))
    last = next(i for i in range(first, len(moves)) if moves[i][0].upper() in ("MOV", "PTP", "MOVEJ", "J")) - 2
    return [moves[first][1], moves[first + 1][1], moves[last][1]]


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("where", ["middle", "ends"])
def test_a_scan_target_moved_50_mm_fails_naming_it(cli, plate, axis, where):
    """Issue 30: one scan target moved 50 mm (along x, y or z of the base) makes the scanning
    path turn back at it: the check fails there, whichever the dialect — in the middle of a
    pass and at its ends (the scan start, the point after it, the last before the run-out)."""
    robot, path, _, _ = plate
    if where == "ends":
        for k, name in enumerate(_scan_ends(path, robot)):
            bad = _variant(path, f"end{axis}{k}", lambda t, n=name: _moved(t, robot, n, axis, 50.0))
            r, rep = check(cli, bad, robot)
            assert r.code == 1, (name, r.err)
            assert any(f["position"] == name and "turns back" in f["problem"] for f in rep["findings"]), (name, r.err)
        return
    name = _scan_position(path, robot)
    bad = _variant(path, f"moved{axis}", lambda t: _moved(t, robot, name, axis, 50.0))
    r, rep = check(cli, bad, robot)
    assert r.code == 1, r.err
    assert any(f["position"] == name and "turns back" in f["problem"] for f in rep["findings"]), r.err


def test_a_point_moved_out_of_reach_is_named(cli, plate):
    robot, path, _, _ = plate
    name = _scan_position(path, robot)
    bad = _variant(path, "far", lambda t: _moved(t, robot, name, 0, 2500.0))
    r, rep = check(cli, bad, robot)
    assert r.code == 1
    assert re.search(rf"FAILED  {re.escape(name)} \({bad.name}:\d+[^)]*\): .*reach", r.err), r.err
    assert {f["position"] for f in rep["findings"]} == {name}  # out of reach, and off its pass
    assert rep["cycle_time_s"] is None


def test_hand_edits_are_read_speed_removed_and_added_lines(cli, plate):
    robot, path, cycle, _ = plate
    if robot == "melfa":
        edit(path, "FAST.prg", lambda t: t.replace("Spd 30.00", "spd 60"))
        lines = path.read_text().splitlines()
        mvs = [i for i, ln in enumerate(lines) if re.match(r"^\d+ Mvs P\d+$", ln)]
        removed = lines[:mvs[3]] + lines[mvs[3] + 1:]  # one scan move less
        (path.parent / "REMOVED.prg").write_text("\n".join(removed).lower() + "\n")
        # a point added between two scan points, halfway, unnumbered and without flags
        a, b = (re.search(rf"^{n}=\(([^)]*)\)", path.read_text(), re.M).group(1) for n in
                (lines[mvs[3]].split()[-1], lines[mvs[4]].split()[-1]))
        mid = (np.array(a.split(","), float) + np.array(b.split(","), float)) / 2
        added = lines[:mvs[4]] + ["Mvs P999 ' added"] + lines[mvs[4]:] + [
            "P999=(" + ",".join(f"{v:.3f}" for v in mid) + ")"]
        (path.parent / "ADDED.prg").write_text("\n".join(added) + "\n")
        names = ["FAST.prg", "REMOVED.prg", "ADDED.prg"]
    elif robot == "kuka":
        text = path.read_text()
        fast = text.replace("DEF plate(", "DEF fast(").replace("$VEL.CP = 0.03000", "$vel.cp=0.06")
        assert fast != text
        dat = path.with_suffix(".dat").read_text()
        (path.parent / "fast.src").write_text(fast)
        (path.parent / "fast.dat").write_text(dat.replace("DEFDAT plate", "DEFDAT fast"))
        lines = text.replace("DEF plate(", "DEF removed(").splitlines()
        lins = [i for i, ln in enumerate(lines) if re.match(r"^LIN XP\d+ C_DIS$", ln)]
        del lines[lins[3]]
        (path.parent / "removed.src").write_text("\n".join(lines) + "\n")
        (path.parent / "removed.dat").write_text(dat.replace("DEFDAT plate", "DEFDAT removed"))
        names = ["fast.src", "removed.src"]
    if robot == "abb":
        text = path.read_text()
        edit(path, "fast.mod", lambda t: t.replace("CONST speeddata vScan := [30.00,", "const speeddata vscan:=[60,"))
        lines = text.splitlines()
        moves = [i for i, ln in enumerate(lines) if re.match(r"^\s+MoveL p\d+, vScan, z0, tScan;$", ln)]
        del lines[moves[3]]
        (path.parent / "removed.mod").write_text("\n".join(lines) + "\n")
        names = ["fast.mod", "removed.mod"]
    if robot == "fanuc":
        text = path.read_text()
        edit(path, "FAST.ls", lambda t: t.replace("/PROG  PLATE", "/PROG  FAST").replace("30mm/sec", "60mm/sec"))
        lines = text.replace("/PROG  PLATE", "/PROG  REMOVED").splitlines()
        moves = [i for i, ln in enumerate(lines) if re.match(r"^\s+\d+:L P\[\d+\] 30mm/sec CNT100 ;$", ln)]
        del lines[moves[3]]
        (path.parent / "REMOVED.ls").write_text(_renumbered("\n".join(lines) + "\n"))
        names = ["FAST.ls", "REMOVED.ls"]
    # the fast one scans at 60 mm/s: the check holds it to the scan speed it was written for
    too_fast = check(cli, path.parent / names[0], robot)[0]
    assert too_fast.code == 1 and "above the scan speed 30 mm/s" in too_fast.err, too_fast.err
    results = {n: check(cli, path.parent / n, robot, *(("--scan-speed", "60") if n == names[0] else ()))
               for n in names}
    for n, (r, rep) in results.items():
        assert r.code == 0, (n, r.err)
    fast = results[names[0]][1]["cycle_time_s"]
    assert fast < cycle - 1.0  # scanning at twice the speed
    if robot == "melfa":
        assert results["ADDED.prg"][1]["positions"] == results["REMOVED.prg"][1]["positions"] + 2


def _renumbered(text: str) -> str:
    """A TP program with its /MN lines numbered 1, 2, … again and LINE_COUNT set (as the
    controller's editor keeps them)."""
    head, rest = text.split("/MN\n", 1)
    mn, pos = rest.split("/POS\n", 1)
    body = [re.sub(r"^\s*\d+:", f"{k:4d}:", ln) for k, ln in enumerate(mn.splitlines(), 1)]
    head = re.sub(r"LINE_COUNT\t= \d+;", f"LINE_COUNT\t= {len(body)};", head)
    return head + "/MN\n" + "\n".join(body) + "\n/POS\n" + pos


def _variant(path, name: str, change) -> object:
    """A copy of the program (a KRL .src with its .dat, renamed) with ``change`` applied to
    the file that holds the positions; its path."""
    if path.suffix in (".prg", ".mod"):
        return edit(path, name + path.suffix, change)
    if path.suffix == ".ls":  # TP: the name in /PROG, in capitals
        renamed = f"/PROG  {name.upper()}"
        return edit(path, name.upper() + ".ls", lambda t: change(t).replace(f"/PROG  {path.stem}", renamed))
    (path.parent / (name + ".src")).write_text(path.read_text().replace(f"DEF {path.stem}(", f"DEF {name}("))
    dat = path.with_suffix(".dat").read_text().replace(f"DEFDAT {path.stem}", f"DEFDAT {name}")
    assert change(dat) != dat
    (path.parent / (name + ".dat")).write_text(change(dat))
    return path.parent / (name + ".src")


def test_wrong_flags_fail_naming_the_position(cli, plate):
    robot, path, _, _ = plate
    text = path.read_text()
    if robot == "melfa":
        # the run-in start of pass 1 (a joint move) asked with the wrist flipped: another
        # configuration, which the linear moves after it carry on in, against their flags
        run_in = re.findall(r"^\d+ Mov (P\d+)", text, re.M)[1]
        # (J6's turn flag 0: the one the flipped wrist reaches it with here)
        flipped = _variant(path, "flip", lambda t: re.sub(rf"^({run_in}=\([^)]*\))\(7,\d+\)", r"\1(6,0)", t,
                                                          flags=re.M))
        r, rep = check(cli, flipped, robot)
        assert r.code == 1, r.err
        after = re.search(rf"Mov {run_in}\n(?:.*\n)*?\d+ Mvs (P\d+)", text).group(1)
        assert rep["findings"][0]["position"] == after
        assert "arrives with the configuration 6, the position says 7" in rep["findings"][0]["problem"]
    elif robot == "abb":
        # the wrist flipped in cfx (axis 5's sign) but not in cf4, cf6: no solution has both
        run_in = re.findall(r"^\s+MoveJ (p\d+),", text, re.M)[1]
        target = rf"^(  CONST robtarget {run_in} := .*,\[-?\d+,-?\d+,-?\d+),0\]"
        flipped = _variant(path, "flip", lambda t: re.sub(target, r"\1,1]", t, flags=re.M))
        r, rep = check(cli, flipped, robot)
        assert r.code == 1, r.err
        assert rep["findings"][0]["position"] == run_in
        assert re.search(r"(in the configuration 1 it is reachable .* only with cf1, cf4, cf6 = -?\d+, -?\d+, -?\d+|"
                         r"with the flags \(1, \d+\) joint \d would be at .*, beyond its limits)",
                         rep["findings"][0]["problem"]), rep["findings"][0]["problem"]
    elif robot == "fanuc":
        # J6 five turns round at the run-in start (CONFIG's last turn number): beyond its limits
        # (a flipped wrist, N → F, may be within them, where the placement leaves J4 room)
        run_in = re.findall(r"^\s+\d+:J (P\[\d+\])", text, re.M)[2]
        target = rf"(^{re.escape(run_in)}\{{\n   GP1:\n.*CONFIG : '[NF] [UD] [TB], -?\d+, -?\d+, )-?\d+'"
        flipped = _variant(path, "flip", lambda t: re.sub(target, r"\g<1>5'", t, flags=re.M))
        r, rep = check(cli, flipped, robot)
        assert r.code == 1, r.err
        first = rep["findings"][0]
        assert first["position"] == run_in and re.search(r"reachable within the joint limits only with the turn "
                                                          r"numbers .* not the turn numbers -?\d+, -?\d+, 5$",
                                                          first["problem"]), first
    else:
        # the wrist flipped in S but not in T: no solution has both
        run_in = re.findall(r"^PTP (XP\d+)", text, re.M)[1]
        flipped = _variant(path, "flip", lambda t: re.sub(rf"^(DECL E6POS {run_in}=.*),S 2,", r"\1,S 6,", t, flags=re.M))
        r, rep = check(cli, flipped, robot)
        assert r.code == 1, r.err
        assert rep["findings"][0]["position"] == run_in
        assert re.search(r"in the configuration 6 it is reachable .* only with the turn flag \d+", rep["findings"][0]["problem"])


def test_joint_limits_fail_and_undefined_positions_are_refused_naming_them(cli, plate):
    robot, path, _, _ = plate
    if robot == "melfa":
        over = _variant(path, "over", lambda t: re.sub(r"^JHome=\(0\.000,", "JHome=(250.000,", t, flags=re.M))
        home = "JHOME"
    elif robot == "abb":
        over = _variant(path, "over", lambda t: t.replace("jScanHome := [[0.0000,", "jScanHome := [[250.0000,"))
        home = "jScanHome"
    elif robot == "fanuc":
        over = _variant(path, "over", lambda t: t.replace("\tJ1=      0.000 deg,", "\tJ1=    250.000 deg,", 1))
        home = "P[1]"
    else:
        over = _variant(path, "over", lambda t: t.replace("XSCANHOME={A1 0.0000,", "XSCANHOME={A1 250.0000,"))
        home = "XSCANHOME"
    r, rep = check(cli, over, robot)
    assert r.code == 1
    assert rep["findings"][0]["position"] == home
    assert "joint 1 at 250.0° is beyond its limits" in rep["findings"][0]["problem"]
    first = re.search({"melfa": r"^\d+ Mov (P\d+)", "kuka": r"^PTP (XP\d+)", "abb": r"^\s+MoveJ (p\d+),",
                       "fanuc": r"^\s+\d+:J (P\[2\])"}[robot], path.read_text(), re.M).group(1)
    if robot == "fanuc":
        undefined = _variant(path, "undef", lambda t: re.sub(r"^P\[2\]\{\n(.*\n){4}\};\n", "", t, flags=re.M))
    else:
        undefined = _variant(path, "undef", lambda t: re.sub(rf"^(DECL E6POS |  CONST robtarget )?{first}( :)?=.*\n",
                                                             "", t, flags=re.M))
    r = cli("check", undefined, "--robot", robot)
    assert r.code == 2 and re.search(rf"{undefined.name}:\d+: read: {re.escape(first)} is not (defined|declared)",
                                     r.err), r.err


def test_linear_move_through_the_wrist_singularity_fails(cli, tmp_path):
    """A hand-written program: two poses with θ5 = ±20° (the other joints equal), a linear move
    between them."""
    from postproc.robot.arm import load_robot

    robot = load_robot("rv-7frl")
    q = np.radians([0.0, 10.0, 100.0, 0.0, 20.0, 0.0])

    def pos(qq):
        t = robot.fk_fast(qq[None])[0]
        return "(" + ",".join(f"{v:.3f}" for v in np.r_[t[:3, 3] * 1e3, zyx_angles(t[:3, :3])]) + ")"

    text = "\n".join(["10 Tool (0,0,0,0,0,0)", "20 Mov P1", "30 Spd 50", "40 Mvs P2", "50 End",
                      f"P1={pos(q)}(7,0)", f"P2={pos(np.radians([0.0, 10.0, 100.0, 0.0, -20.0, 0.0]))}"]) + "\n"
    prg = tmp_path / "wrist.prg"
    prg.write_text(text)
    r = cli("check", prg, "--robot", "melfa")
    assert r.code == 1
    assert re.search(r"FAILED  P2 \(wrist.prg:4 step 40\): at [\d.]+ of [\d.]+ mm of the linear move to "
                     r"it, (joint 5 is [\d.]+° from the wrist singularity|the arm joint \d jumps)", r.err), r.err


def test_kuka_turn_flags_of_joints_at_zero_match(cli, tmp_path):
    """Positions written from joint vectors with axes at exactly 0° (their T bit is then a
    matter of rounding) are found with the flags the writer gave them."""
    from postproc.emit.dialects import krl
    from postproc.robot.arm import load_robot

    robot = load_robot("kr6-r900-sixx")
    qs = np.radians([[0, -90, 90, 0, 45, 0], [0, -80, 100, 0, -30, 0], [10, -90, 90, 0, 60, 0],
                     [0, -100, 110, 20, 45, 0]])
    lines = ["DEF zeros( )", "$TOOL = {X 0,Y 0,Z 0,A 0,B 0,C 0}"]
    lines += [f"PTP {krl.e6pos(robot.fk_fast(q[None])[0], *krl.status_turn(robot, q))}" for q in qs]
    (tmp_path / "zeros.src").write_text("\n".join(lines + ["END"]) + "\n")
    r = cli("check", tmp_path / "zeros.src", "--robot", "kuka", "--output-port", "0")
    assert r.code == 0, r.err


def test_split_programs_read_with_their_sub_programs(cli, plate, tmp_path):
    robot, path, cycle, _ = plate
    main_file = tmp_path / (("SPLIT" if robot in ("melfa", "fanuc") else "split") + MAIN[robot])
    r = cli(PART, "--robot", robot, "-o", main_file, "--max-positions", "80", "-q")
    assert r.code == 0, r.err
    r, rep = check(cli, main_file, robot)
    assert r.code == 0, r.err
    assert len(rep["files"]) >= {"melfa": 3, "kuka": 6, "abb": 1, "fanuc": 3}[robot]  # RAPID: one module
    assert rep["cycle_time_s"] == pytest.approx(cycle, rel=CYCLE[robot])


def test_unreadable_programs_exit_2(cli, tmp_path, plate):
    robot, path, _, _ = plate
    cases = {}
    (tmp_path / "bin.prg").write_bytes(b"\x00\x01\x02garbage")
    cases["bin.prg"] = "binary"
    (tmp_path / "goto.prg").write_text("10 Mov P1\n20 GoTo *LBL\nP1=(400,0,400,180,0,0)(7,0)\n")
    cases["goto.prg"] = "goto.prg:2: read: scanpost check reads straight-line programs"
    (tmp_path / "call.prg").write_text('10 CallP "NOSUCH"\n')
    cases["call.prg"] = "NOSUCH.prg is not beside it"
    (tmp_path / "comment.prg").write_text("5 Tool (0,0,0,0,0,0)\n10 Mov JHome ' CallP \"NOSUCH\" was here\n"
                                          "20 End\nJHome=(0,0,90,0,90,0)\n")
    (tmp_path / "badpos.prg").write_text("10 Mov P1\nP1=(400,zero,400,180,0,0)(7,0)\n")
    cases["badpos.prg"] = "cannot read the position"
    (tmp_path / "empty.prg").write_text("")
    cases["empty.prg"] = "no Mov or Mvs move"
    (tmp_path / "prog.src").write_text("DEF prog( )\nCIRC XP1, XP2\nEND\n")
    for name, why in cases.items():
        r = cli("check", tmp_path / name, "--robot", "melfa")
        assert r.code == 2 and why in r.err and r.out == "", (name, r.err)
    # a CallP in a comment; a program that scans nothing, checked without its scanner output
    assert cli("check", tmp_path / "comment.prg", "--robot", "melfa", "--output-port", "0").code == 0
    r = cli("check", tmp_path / "prog.src", "--robot", "kuka")
    assert r.code == 2 and "straight-line programs" in r.err
    r = cli("check", tmp_path / "prog.src", "--robot", "melfa")
    assert r.code == 2 and "--robot melfa reads .prg programs" in r.err
    r = cli("check", tmp_path / "missing.prg", "--robot", "melfa")
    assert r.code == 2 and "missing.prg: read: no such file" in r.err
    if hasattr(os, "mkfifo"):  # a FIFO would block the read for ever (issue 28)
        os.mkfifo(tmp_path / "fifo.prg")
        r = cli("check", tmp_path / "fifo.prg", "--robot", "melfa")
        assert r.code == 2 and "fifo.prg: read: not a regular file (a pipe or a device)" in r.err, r.err
    r = cli("check", tmp_path / "no" / "such" / "folder.prg", "--robot", "melfa")
    assert r.code == 2 and "cannot read the folder" in r.err
    krl_cases = {
        "calls.src": ("DEF calls( )\nPTP {A1 0,A2 -90,A3 90,A4 0,A5 90,A6 0}\nmissing_mod( )\nEND\n",
                      "the program calls missing_mod, but missing_mod.src is not beside it"),
        "bastool.src": ("DEF bastool( )\nBAS(#TOOL,1)\nPTP {A1 0,A2 -90,A3 90,A4 0,A5 90,A6 0}\nEND\n",
                        "tool and base numbers cannot be resolved"),
        # issue 28: a KUKA inline form, as the teach pendant writes it
        "inline.src": ("DEF inline( )\n;FOLD PTP P1 Vel=100 % PDAT1 Tool[1] Base[0];%{PE}\n$BWDSTART=FALSE\n"
                       "PDAT_ACT=PPDAT1\nFDAT_ACT=FP1\nBAS(#PTP_PARAMS,100)\nPTP XP1\n;ENDFOLD\nEND\n",
                       "inline.src:4: read: a KUKA inline form (PDAT_ACT, LDAT_ACT, FDAT_ACT and their BAS calls)"),
        "assign.src": ("DEF assign( )\nPTP {A1 0,A2 -90,A3 90,A4 0,A5 90,A6 0}\nXP1.X = XP1.X + 900\nEND\n",
                       "computed in the program cannot be checked"),
        "nospeed.src": ("DEF nospeed( )\nPTP {X 500,Y 0,Z 400,A 0,B 90,C 0}\nLIN {X 510,Y 0,Z 400,A 0,B 90,C 0}\nEND\n",
                        "no $VEL.CP is set before this LIN"),
    }
    for name, (text, why) in krl_cases.items():
        (tmp_path / name).write_text(text)
        r = cli("check", tmp_path / name, "--robot", "kuka")
        assert r.code == 2 and why in r.err and r.out == "", (name, r.err)
    for name, text, why in (("assign.prg", "10 Mov P1\n20 P1.X=P1.X+900\nP1=(400,0,400,180,0,0)(7,0)\n",
                             "computed in the program"),
                            ("nospeed.prg", "10 Mov P1\n20 Mvs P1\nP1=(400,0,400,180,0,0)(7,0)\n",
                             "no Spd is set before this linear move"),
                            ("toolchange.prg", "10 Mov P1\n20 Tool (0,0,100,0,0,0)\n30 Mov P1\n"
                             "P1=(400,0,400,180,0,0)(7,0)\n", "a tool change after the first move")):
        (tmp_path / name).write_text(text)
        r = cli("check", tmp_path / name, "--robot", "melfa")
        assert r.code == 2 and why in r.err, (name, r.err)
    other = "rv-7frl" if robot == "abb" else "irb120"  # a model of another controller
    r = cli("check", path, "--robot", robot, "--robot-model", other)
    assert r.code == 2 and other in r.err


def test_krl_reader_takes_literals_partial_aggregates_and_case():
    from postproc.emit.dialects import krl

    src = "\n".join([
        "def demo( )", "$tool = {x 0, y 0, z 160, a 0, b 0, c 0}", "$vel.cp = 0.05",
        "ptp {a1 0, a2 -90, a3 90, a4 0, a5 90, a6 0}",
        "lin {X 500.0,Y 0,Z 400,A 0,B 90,C 0,S 'B010',T 'B000010'} c_dis",
        "TRIGGER WHEN DISTANCE=0 DELAY=0 DO $OUT[3]=TRUE",
        "lin {Y 50}", "wait sec 1.5", "$OUT[3]=FALSE", "PTP {A1 5,A2 -90,A3 90,A4 0,A5 90,A6 0}",
        "DECL E6AXIS XLAST={A1 10}", "PTP XLAST", "end"])
    p = krl.parse({"demo.src": src})
    kinds = [m.kind for m in p.moves]
    assert kinds == ["joint", "linear", "linear", "joint", "joint"]
    assert p.tool[2, 3] == pytest.approx(0.160)
    assert p.moves[1].flags == (2, 2) and p.moves[1].blend
    np.testing.assert_allclose(p.moves[2].pose[:3, 3], [0.5, 0.05, 0.4])  # X, Z kept from before
    assert p.moves[2].output == (3, True) and p.moves[2].speed == pytest.approx(0.05)
    assert p.moves[3].wait == 1.5 and p.moves[3].output == (3, False)
    # a partial axis target (declared in the .src) keeps the other axes of the one before
    np.testing.assert_allclose(np.degrees(p.moves[4].joints), [10, -90, 90, 0, 90, 0])
    # after an axis target a partial Cartesian one is refused: the pose there is not known
    with pytest.raises(InputError, match="after an axis target all of them"):
        krl.parse({"p.src": "DEF p( )\n$VEL.CP=0.1\nPTP {A1 0,A2 -90,A3 90,A4 0,A5 90,A6 0}\nLIN {X 500}\nEND\n"})


def test_melfa_reader_takes_hex_flags_offsets_and_unnumbered_lines():
    from postproc.emit.dialects import melfa

    text = "\n".join(["Tool (0,0,100,0,0,0)", "Ovrd 50", "JOvrd 80", "Mov P1, -50", "Spd 20",
                      "Cnt 1,1,1", "Mvs P1 Wth M_Out(2)=1", "Dly 0.5", "M_Out(2)=0", "Mvs P2", "Hlt",
                      "Mov P2", "P1=(500,0,300,180,0,0)(7,&H00100000)", "P2=(520,0,300,180,0,0)"])
    p = melfa.parse({"demo.prg": text})
    assert [m.kind for m in p.moves] == ["joint", "linear", "linear"]  # Hlt ends the reading
    assert p.moves[0].flags == (7, 0x00100000) and p.moves[0].override == pytest.approx(0.4)
    # Mov P1, -50: 50 mm back along the tool's Z (the tool points down here, so 50 mm up)
    np.testing.assert_allclose(p.moves[0].pose[:3, 3], [0.5, 0.0, 0.35], atol=1e-12)
    assert p.moves[1].output == (2, True) and p.moves[1].speed == pytest.approx(0.010)  # Ovrd 50 %
    assert p.moves[2].wait == 0.5 and p.moves[2].output == (2, False) and p.moves[2].flags is None



def _copy(path, folder):
    """The program's files (a KRL .src with its .dat, or the MELFA main and its sub-programs)
    copied into ``folder``; the main file's copy."""
    import shutil

    for f in path.parent.iterdir():
        if f.suffix.lower() in (".prg", ".src", ".dat", ".mod", ".ls"):
            shutil.copy(f, folder / f.name)
    return folder / path.name


def _nth(lines: list[str], pattern: str, n: int = 0) -> int:
    """Index of the n-th line matching ``pattern`` (the last if fewer match)."""
    found = [i for i, ln in enumerate(lines) if re.search(pattern, ln)]
    assert found, pattern
    return found[min(n, len(found) - 1)]


def _sub(pattern: str, repl: str):
    def change(line: str) -> str:
        new = re.sub(pattern, repl, line, count=1)
        assert new != line, (pattern, line)
        return new
    return change


#: what the controllers refuse, as edits of one line of a program scanpost wrote:
#: (robot, case, file (suffix of the main file's stem), the line (a regex; its 4th match, or
#: the last where fewer match), the edit, exit code, what stderr says). The error names
#: the edited line, file:line — for a FAILED position, the line of the move that uses it.
REFUSED = [
    ("kuka", "unknown-word", ".src", r"^LIN XP\d+ C_DIS$", _sub("LIN", "LNI"), 2, "'LNI' is not a KRL instruction"),
    ("kuka", "control-byte", ".src", r"^LIN XP\d+ C_DIS$", _sub(" C_DIS", "\x01 C_DIS"), 2,
     "a control character (0x01)"),
    ("kuka", "delete-char", ".src", r"^; pass 1: approach", _sub("approach", "appr\x7foach"), 2,
     "a control character (0x7F)"),
    ("kuka", "form-feed", ".src", r"^PTP XP\d+$", _sub(" ", "\x0c"), 2, "a control character (0x0C)"),
    ("kuka", "vel-zero", ".src", r"^\$VEL\.CP = ", _sub(r"= .*", "= 0"), 2, "$VEL.CP 0 is refused by the controller"),
    ("kuka", "vel-negative", ".src", r"^\$VEL\.CP = ", _sub(r"= .*", "= -0.03"), 2, "$VEL.CP -0.03 is refused"),
    ("kuka", "vel-nan", ".src", r"^\$VEL\.CP = ", _sub(r"= .*", "= NaN"), 2, "'NaN' is not a number"),
    ("kuka", "override-zero", ".src", r"^\$OV_PRO = ", _sub(r"= .*", "= 0"), 2, "$OV_PRO 0 is refused"),
    ("kuka", "ptp-speed-zero", ".src", r"^BAS\(#VEL_PTP", _sub(r",\d+\)", ",0)"), 2, "BAS(#VEL_PTP) 0 is refused"),
    ("kuka", "ptp-acc-negative", ".src", r"^BAS\(#ACC_PTP", _sub(r",\d+\)", ",-5)"), 2, "BAS(#ACC_PTP) -5 is refused"),
    ("kuka", "cp-acc-zero", ".src", r"^\$APO\.CDIS", _sub(r".*", "$ACC.CP = 0"), 2, "$ACC.CP 0 is refused"),
    ("kuka", "axis-vel-over", ".src", r"^\$APO\.CDIS", _sub(r".*", "$VEL_AXIS[2] = 150"), 2,
     "$VEL_AXIS[2] 150 is refused by the controller: it must be above 0 and at most 100"),
    ("kuka", "approximation-negative", ".src", r"^\$APO\.CDIS", _sub(r"= .*", "= -1"), 2, "$APO.CDIS -1 is refused"),
    ("kuka", "wait-negative", ".src", r"^; pass 2: approach", _sub(r".*", "WAIT SEC -1"), 2, "WAIT SEC -1 is refused"),
    ("kuka", "load-negative", ".src", r"^\$LOAD", _sub(r"M 0\.500", "M -2"), 2, "the load mass -2 kg is refused"),
    ("kuka", "absurd-coordinate", ".dat", r"^DECL E6POS XP\d+=", _sub(r"\{X [-\d.]+", "{X -1E22"), 1,
     "out of reach (flange at -1e+22,"),
    ("kuka", "nan-coordinate", ".dat", r"^DECL E6POS XP\d+=", _sub(r"\{X [-\d.]+", "{X nan"), 2,
     "cannot read the component 'X nan'"),
    ("kuka", "infinite-coordinate", ".dat", r"^DECL E6POS XP\d+=", _sub(r"\{X [-\d.]+", "{X 1e999"), 2,
     "beyond the range of a controller's REAL"),
    ("kuka", "status-beyond-bits", ".dat", r"^DECL E6POS XP\d+=", _sub(r",S \d+", ",S 8"), 2,
     "S 8 is outside its bits: S is a whole number 0..7"),
    ("kuka", "turn-beyond-bits", ".dat", r"^DECL E6POS XP\d+=", _sub(r",T \d+", ",T 64"), 2,
     "T 64 is outside its bits: T is a whole number 0..63"),
    ("kuka", "unknown-component", ".dat", r"^DECL E6POS XP\d+=", _sub(r",Y ", ",Q "), 2,
     "Q is not a component of an E6POS"),
    ("kuka", "bare-lin", ".src", r"^LIN XP\d+ C_DIS$", _sub(r".*", "LIN"), 2, "LIN without a target"),
    ("kuka", "bare-ptp", ".src", r"^PTP XP\d+$", _sub(r".*", "PTP C_PTP"), 2, "PTP without a target"),
    ("kuka", "def-of-another-name", ".src", r"^DEF ", _sub(r"DEF \w+", "DEF other"), 2,
     "the program must have the name of its file"),
    ("melfa", "unknown-word", ".prg", r"^\d+ Mvs P\d+$", _sub("Mvs", "Msv"), 2,
     "'Msv' is not a MELFA-BASIC instruction"),
    ("melfa", "control-byte", ".prg", r"^\d+ Mvs P\d+$", _sub("Mvs", "M\x02vs"), 2, "a control character (0x02)"),
    ("melfa", "speed-zero", ".prg", r"^\d+ Spd ", _sub(r"Spd .*", "Spd 0"), 2, "Spd 0 is refused by the controller"),
    ("melfa", "speed-negative", ".prg", r"^\d+ Spd ", _sub(r"Spd .*", "Spd -30"), 2, "Spd -30 is refused"),
    ("melfa", "override-zero", ".prg", r"^\d+ Ovrd ", _sub(r"Ovrd .*", "Ovrd 0"), 2, "Ovrd 0 is refused"),
    ("melfa", "joint-override-over", ".prg", r"^\d+ JOvrd ", _sub(r"JOvrd .*", "JOvrd 101"), 2,
     "JOvrd 101 is refused by the controller: it must be at least 1 and at most 100"),
    ("melfa", "accel-zero", ".prg", r"^\d+ Accel ", _sub(r"Accel .*", "Accel 0,100"), 2,
     "Accel acceleration 0 is refused"),
    ("melfa", "cnt-two", ".prg", r"^\d+ Cnt 1", _sub(r"Cnt 1", "Cnt 2"), 2, "Cnt is Cnt 0, or Cnt 1"),
    ("melfa", "dly-negative", ".prg", r"^\d+ ' pass 2: approach", _sub(r"' .*", "Dly -1"), 2, "Dly -1 is refused"),
    ("melfa", "absurd-coordinate", ".prg", r"^P\d+=\(", _sub(r"\([-\d.]+", "(-1e22"), 1,
     "out of reach (flange at -1e+22,"),
    ("melfa", "nan-coordinate", ".prg", r"^P\d+=\(", _sub(r"\([-\d.]+", "(nan"), 2, "'nan' is not a number"),
    ("melfa", "fl1-beyond-bits", ".prg", r"^P\d+=\(", _sub(r"\(7,", "(8,"), 2, "FL1 8 is outside its bits"),
    ("melfa", "fl2-negative", ".prg", r"^P\d+=\(", _sub(r",\d+\)$", ",-1)"), 2, "FL2 -1 is outside its bits"),
    ("melfa", "fl2-beyond-bits", ".prg", r"^P\d+=\(", _sub(r",\d+\)$", ",&H100000000)"), 2,
     "FL2 4294967296 is outside its bits"),
    ("melfa", "bare-mvs", ".prg", r"^\d+ Mvs P\d+$", _sub(r"Mvs P\d+", "Mvs"), 2, "Mvs without a position"),
    ("melfa", "bare-mov", ".prg", r"^\d+ Mov P\d+$", _sub(r"Mov P\d+", "Mov "), 2, "Mov without a position"),
    ("melfa", "step-out-of-order", ".prg", r"^\d+ Mvs P\d+$", _sub(r"^\d+", "3"), 2,
     "the controller keeps the steps in the order of their numbers"),
    # the hostile campaign of issue 28: what the controller or the main command's ranges refuse
    ("melfa", "accel-over", ".prg", r"^\d+ Accel ", _sub(r"Accel .*", "Accel 1000,1000"), 2,
     "Accel acceleration 1000 is refused by the controller: it must be above 0 and at most 100"),
    ("melfa", "output-beyond", ".prg", r"Wth M_Out\(1\)=1", _sub(r"M_Out\(1\)", "M_Out(99999999)"), 2,
     "output 99999999 is outside 1..4096"),
    ("melfa", "line-too-long", ".prg", r"^\d+ ' pass 2: approach", _sub(r"' .*", "' " + "x" * 200), 2,
     "the line is 205 characters long; the controller takes at most 127"),
    ("kuka", "output-beyond", ".src", r"DO \$OUT\[1\]=TRUE", _sub(r"\$OUT\[1\]", "$OUT[99999]"), 2,
     "output 99999 is outside 1..4096"),
    # found by fuzzing (random byte flips of written programs)
    ("melfa", "fuzz-digit-to-letter", ".prg", r"^P\d+=\(", _sub(r"\.(\d)", r"n\1"), 2, "is not a number"),
    ("melfa", "fuzz-bad-utf8", ".prg", r"^P\d+=\(", _sub(r",", ",\ufffd"), 2,
     "a character MELFA-BASIC code cannot hold"),
    ("melfa", "fuzz-step-glued", ".prg", r"^\d+ Mvs P\d+$", _sub(r"^(\d+) ", r"\1q"), 2,
     "is not a MELFA-BASIC instruction"),
    ("kuka", "fuzz-space-lost", ".src", r"^LIN XP\d+ C_DIS$", _sub(r"LIN ", "LIN6"), 2, "is not a KRL instruction"),
    ("kuka", "fuzz-cut-declaration", ".dat", r"^DECL E6POS XP\d+=", _sub(r"\}$", ""), 2,
     "cannot read this declaration"),
    ("kuka", "fuzz-bad-utf8-load", ".src", r"^\$LOAD", _sub(r",CM", ",\ufffdM"), 2,
     "a character KRL code cannot hold"),
    # RAPID (issue 30)
    ("abb", "unknown-word", ".mod", r"^    MoveL p\d+,", _sub("MoveL", "MoevL"), 2,
     "'MOEVL' is no procedure of the module, nor a RAPID instruction"),
    ("abb", "quaternion", ".mod", r"^  CONST robtarget p\d+ :=", _sub(r"\],\[([-\d.]+),", r"],[7,"), 2,
     "is not normalised"),
    ("abb", "confdata", ".mod", r"^  CONST robtarget p\d+ :=",
     _sub(r",\[(-?\d+),(-?\d+),(-?\d+),(\d)\],", r",[\1,\2,\3,9],"), 2, "is not [cf1, cf4, cf6, cfx]"),
    ("abb", "speed-zero", ".mod", r"^  CONST speeddata vScan", _sub(r"\[[\d.]+,", "[0,"), 2,
     "the speeddata's v_tcp 0 is refused"),
    ("abb", "velset", ".mod", r"^    VelSet ", _sub(r"VelSet \d+", "VelSet 250"), 2, "VelSet override 250 is refused"),
    ("abb", "signal", ".mod", r"^    SetDO do1", _sub("do1", "doScan"), 2, "is not a do<n>"),
    ("abb", "port", ".mod", r"^    SetDO do1", _sub("do1", "do99999"), 2, "output 99999 is outside 1..4096"),
    ("abb", "wobj", ".mod", r"^    MoveL p\d+,", _sub(r"tScan;", r"tScan\\WObj:=wTable;"), 2,
     "a work object other than wobj0"),
    ("abb", "circular", ".mod", r"^    MoveL p\d+,", _sub("MoveL", "MoveC"), 2, "straight-line programs"),
    ("abb", "speed-name", ".mod", r"^    MoveL p\d+,", _sub("vScan", "v123"), 2, "v123 is not defined"),
    ("abb", "nesting", ".mod", r"^  CONST robtarget p\d+ :=",
     _sub(r":= .*;$", ":= " + "[" * 3000 + "1" + "]" * 3000 + ";"), 2, "nests deeper than 8 brackets"),
    ("abb", "no-semicolon", ".mod", r"^ENDMODULE", _sub("ENDMODULE", "MoveL p1, vScan, z0, tScan"), 2,
     "a statement without its ';'"),
    # FANUC TP (issue 30)
    ("fanuc", "unknown-word", ".ls", r"^\s+\d+:  UFRAME_NUM", _sub("UFRAME_NUM=0", "UFRAM=0"), 2,
     "is not a TP instruction that scanpost check reads"),
    ("fanuc", "line-order", ".ls", r"^\s+\d+:L P\[", _sub(r"^\s*(\d+):", "9999:"), 2, "the lines are numbered 1, 2, 3"),
    ("fanuc", "cnt", ".ls", r"^\s+\d+:L P\[\d+\] [\d.]+mm/sec CNT100 ;", _sub("CNT100", "CNT150"), 2,
     "CNT 150 is refused"),
    ("fanuc", "percent", ".ls", r"^\s+\d+:J P\[", _sub(r"\d+% FINE", "150% FINE"), 2, "the joint speed 150 is refused"),
    ("fanuc", "config", ".ls", r"CONFIG : '", _sub(r"CONFIG : '[NF]", "CONFIG : 'Q"), 2, "is not 'N|F U|D T|B"),
    ("fanuc", "user-frame", ".ls", r"^\s+\d+:  UFRAME_NUM", _sub("UFRAME_NUM=0", "UFRAME_NUM=3"), 2,
     "user frame other than 0"),
    ("fanuc", "port", ".ls", r"^\s+\d+:  DO\[1\]=OFF", _sub(r"DO\[1\]", "DO[9999]"), 2, "output 9999 is outside"),
    ("fanuc", "jump", ".ls", r"^\s+\d+:  DO\[1\]=OFF", _sub(r"DO\[1\]=OFF", "JMP LBL[1]"), 2, "straight-line programs"),
]


@pytest.mark.parametrize("robot,case,suffix,pattern,change,code,why", REFUSED,
                         ids=[f"{r[0]}-{r[1]}" for r in REFUSED])
def test_what_the_controller_refuses_is_refused_naming_file_and_line(cli, tmp_path_factory, tmp_path, robot, case,
                                                                     suffix, pattern, change, code, why):
    path, _ = written(tmp_path_factory, robot)
    main = _copy(path, tmp_path)
    target = main.with_suffix(suffix)
    lines = target.read_text().splitlines()
    k = _nth(lines, pattern, 3)
    old = lines[k]
    lines[k] = change(old)
    target.write_bytes(("\n".join(lines) + "\n").encode("utf-8"))
    line = k + 1
    if code == 1:  # a position: named at the move to it
        name = re.match(r"(?:DECL E6POS )?(X?P\d+)=", old).group(1)
        text = main.read_text().splitlines()
        line = _nth(text, rf"^(\d+ )?(Mvs|Mov|LIN|PTP) {name}\b") + 1
        target = main
    r = cli("check", main, "--robot", robot)
    assert r.code == code, r.err
    assert r.out == "" and "Traceback" not in r.err
    assert f"{target.name}:{line}" in r.err and why in r.err, r.err
    if code == 1:
        assert re.search(rf"FAILED  X?P\d+ \({re.escape(target.name)}:{line}\b", r.err), r.err
    else:
        assert len(r.err.strip().splitlines()) == 1 and r.err.startswith("scanpost: error: "), r.err


#: broken scan programs the controller would run: (robot, case, the line edited (a regex; its
#: 2nd match), the edit (None: the line deleted), the line named (a regex on the edited file;
#: its 2nd match), what stderr says). Each fails the check (exit 1) naming the file and line.
FAULTY = [
    ("melfa", "scanner-on-removed", r"Wth M_Out\(1\)=1$", _sub(r" Wth .*", ""), r"Wth M_Out\(1\)=0$",
     "switches the scanner output 1 off where it is not on"),
    ("melfa", "scanner-off-removed", r"Wth M_Out\(1\)=0$", _sub(r" Wth .*", ""), r"^\d+ Mov P\d+$",
     "the scanner output 1 is on during the joint move to it"),
    ("melfa", "speed-times-100", r"^\d+ Spd 30\.00$", _sub(r"Spd .*", "Spd 3000"), r"Wth M_Out\(1\)=1$",
     "it scans at 3000 mm/s, above the scan speed 30 mm/s"),
    ("melfa", "speed-absurd", r"^\d+ Spd 30\.00$", _sub(r"Spd .*", "Spd 1E30"), r"Wth M_Out\(1\)=1$",
     "it scans at 1e+30 mm/s"),
    ("melfa", "speed-crawling", r"^\d+ Spd 30\.00$", _sub(r"Spd .*", "Spd 0.0001"), r"^\d+ Mvs P\d+$",
     "runs at 0.0001 mm/s, slower than the 0.1 mm/s"),
    ("melfa", "wait-absurd", r"^\d+ ' pass \d: approach$", _sub(r"' .*", "Dly 1E30"), r"^\d+ Mov P\d+$",
     "the program waits 1e+30 s before the move to it, longer than the 3600 s"),
    ("melfa", "end-removed", r"^\d+ End$", None, r"^\d+ M_Out\(1\)=0$", "the program has no End"),
    ("melfa", "tool-removed", r"^\d+ Tool ", None, None, "the program sets no Tool"),
    ("kuka", "scanner-on-removed", r"\$OUT\[1\]=TRUE$", None, r"^LIN XP\d+",
     "switches the scanner output 1 off where it is not on"),
    ("kuka", "scanner-off-removed", r"\$OUT\[1\]=FALSE$", None, r"^PTP XP\d+$",
     "the scanner output 1 is on during the joint move to it"),
    ("kuka", "speed-times-100", r"^\$VEL\.CP = ", _sub(r"= .*", "= 3.0"), r"^LIN XP\d+ C_DIS$",
     "it scans at 3000 mm/s, above the scan speed 30 mm/s"),
    ("kuka", "speed-crawling", r"^\$VEL\.CP = ", _sub(r"= .*", "= 0.0000001"), r"^LIN XP\d+ C_DIS$",
     "runs at 0.0001 mm/s"),
    ("kuka", "trigger-delay-absurd", r"DELAY=0 DO \$OUT\[1\]=TRUE$", _sub(r"DELAY=0", "DELAY=-999999"),
     r"DELAY=-999999", "the TRIGGER DELAY=-999999 ms shifts the switching 999.999 s"),
]


@pytest.mark.parametrize("robot,case,pattern,change,named,why", FAULTY, ids=[f"{r[0]}-{r[1]}" for r in FAULTY])
def test_broken_scan_programs_fail_naming_file_and_line(cli, tmp_path_factory, tmp_path, robot, case, pattern,
                                                        change, named, why):
    """Issue 28: what check passed with "ok" — the scanner output switched wrong, speeds the
    scanner cannot digitize at or absurd ones, an absurd wait, End or Tool gone — fails."""
    path, _ = written(tmp_path_factory, robot)
    main = _copy(path, tmp_path)
    lines = main.read_text().splitlines()
    k = _nth(lines, pattern, 1)
    if change is None:
        del lines[k]
    else:
        lines[k] = change(lines[k])
    main.write_text("\n".join(lines) + "\n")
    r, rep = check(cli, main, robot)
    assert r.code == 1 and "Traceback" not in r.err, r.err
    hit = next((f for f in rep["findings"] if why in f["problem"]), None)
    assert hit is not None and why in r.err, r.err
    file, no = re.match(r"([^:]+):(\d+)", hit["where"]).groups()
    assert file == main.name and (int(no) == 1 if named is None else re.search(named, lines[int(no) - 1])), hit
    assert rep["cycle_time_s"] is None and not rep["ok"]


def test_a_keyword_program_name_is_refused_as_the_writer_refuses_it(cli, tmp_path_factory, tmp_path):
    """Issue 28: a KRL file lin.src with DEF lin( ) (a keyword, which the writer refuses)."""
    path, _ = written(tmp_path_factory, "kuka")
    src = tmp_path / "lin.src"
    src.write_text(path.read_text().replace("DEF plate(", "DEF lin("))
    src.with_suffix(".dat").write_text(path.with_suffix(".dat").read_text().replace("DEFDAT plate", "DEFDAT lin"))
    r = cli("check", src, "--robot", "kuka")
    assert r.code == 2 and "lin.src:3: read: a KRL program cannot be named 'lin': it is a KRL keyword" in r.err, r.err


def test_a_sub_program_without_end_fails(cli, tmp_path_factory, tmp_path):
    """Issue 28: End deleted from a MELFA sub-program (the split program's second file)."""
    path, _ = written(tmp_path_factory, "melfa", "--max-positions", "80")
    main = _copy(path, tmp_path)
    sub = sorted(f for f in tmp_path.glob("*.prg") if f != main)[0]
    lines = sub.read_text().splitlines()
    end = _nth(lines, r"^\d+ End$")
    sub.write_text("\n".join(lines[:end] + lines[end + 1:]) + "\n")
    r, _ = check(cli, main, "melfa")
    assert r.code == 1 and f"{sub.name}:{end}: the program has no End" in r.err, r.err
    assert check(cli, path, "melfa")[0].code == 0  # the program as written passes


def test_empty_and_cut_sub_programs_are_refused(cli, tmp_path_factory, tmp_path):
    """A module (KRL DEF … END) or a sub-program file (MELFA) that moves nothing, called from the
    main program, and files cut short (no END, no ENDDAT)."""
    for robot in ("kuka", "melfa"):
        path, _ = written(tmp_path_factory, robot, "--max-positions", "80")
        folder = tmp_path / robot
        folder.mkdir()
        main = _copy(path, folder)
        calls = [(i, ln) for i, ln in enumerate(main.read_text().splitlines())
                 if re.match(r"^\w+\( \)$|^\d+ CallP ", ln)]
        assert len(calls) >= 2
        call_line, call = calls[0]
        if robot == "kuka":
            sub = folder / (call.split("(")[0] + ".src")
            text = sub.read_text()
            kept = [ln for ln in text.splitlines() if not re.match(r"^(PTP|LIN|\$VEL|TRIGGER)", ln)]
            sub.write_text("\n".join(kept) + "\n")
            why = f"the called module {sub.name} has no PTP or LIN move (an empty sub-program)"
        else:
            sub = folder / (re.search(r'"(\w+)"', call).group(1) + ".prg")
            sub.write_text("")
            why = f"the called program {sub.name} has no Mov or Mvs move (an empty sub-program)"
        r = cli("check", main, "--robot", robot)
        assert r.code == 2 and f"{main.name}:{call_line + 1}: read: {why}" in r.err, r.err
        if robot == "kuka":  # the module cut before its END, then the data list before its ENDDAT
            sub.write_text(text.replace("\nEND\n", "\n"))
            r = cli("check", main, "--robot", robot)
            assert r.code == 2 and f"{sub.name}:" in r.err and "has no END (the file is cut short?)" in r.err, r.err
            sub.write_text(text)
            dat = sub.with_suffix(".dat")
            dat.write_text(dat.read_text().replace("ENDDAT\n", ""))
            r = cli("check", main, "--robot", robot)
            assert r.code == 2 and f"{dat.name}:" in r.err and "has no ENDDAT" in r.err, r.err


def test_old_programs_with_xhome_are_still_read(cli, tmp_path_factory, tmp_path):
    """Programs written before the home position had a name of its own (XSCANHOME) used XHOME."""
    robot = "kuka"
    path, report = written(tmp_path_factory, robot)
    cycle = report["cycle_time_s"]
    for suffix in (".src", ".dat"):
        text = path.with_suffix(suffix).read_text()
        assert "XSCANHOME" in text and "XHOME" not in text.replace("XSCANHOME", "")
        (tmp_path / ("old" + suffix)).write_text(text.replace("XSCANHOME", "XHOME").replace(" plate", " old"))
    r, rep = check(cli, tmp_path / "old.src", robot)
    assert r.code == 0, r.err
    assert rep["cycle_time_s"] == pytest.approx(cycle, rel=0.02)


def test_readers_refuse_fuzzed_programs_only_with_input_errors(tmp_path_factory):
    """600 random byte flips, truncations and line edits of written programs: each is read or
    refused with an InputError naming file:line — never another exception — and a few of the
    ones read are checked without error."""
    import random

    from postproc.emit.dialects import krl, melfa, rapid, tp
    from postproc.offline.check import check_program
    from postproc.robot.arm import load_robot

    rng = random.Random(13)
    sources = {}
    modules = {"melfa": melfa, "kuka": krl, "abb": rapid, "fanuc": tp}
    for robot in modules:
        path = written(tmp_path_factory, robot)[0]
        own = [path] + ([path.with_suffix(".dat")] if robot == "kuka" else [])
        sources[robot] = {f.name: f.read_bytes() for f in own}
    read, refused = [], 0
    for _ in range(600):
        robot = rng.choice(sorted(modules))
        files = dict(sources[robot])
        victim = rng.choice(sorted(files))
        data = bytearray(files[victim])
        kind = rng.randrange(4)
        i = rng.randrange(len(data))
        if kind == 0:
            data[i] = rng.randrange(256)
        elif kind == 1:
            data[i] ^= 1 << rng.randrange(8)
        elif kind == 2:
            del data[i:]
        else:
            data[i:i] = bytes([rng.choice(b"0123456789.-+eE,;:{}()'\"ABCXYZ_ $#&\x00\x1b")])
        files[victim] = bytes(data)
        texts = {k: v.decode("utf-8", errors="replace") for k, v in files.items()}
        main = STEM[robot] + MAIN[robot]
        texts = {main: texts.pop(main), **texts}
        try:
            parsed = modules[robot].parse(texts)
        except InputError as exc:
            refused += 1
            assert re.search(r"^\S+\.(prg|src|dat|mod|ls)(:\d+)?: read: ", str(exc)), str(exc)
            continue
        read.append((robot, parsed))
    assert refused > 300 and len(read) > 40
    robots = {r: load_robot(ROBOTS[r]) for r in ROBOTS}
    for robot, parsed in read[:6]:
        check_program(parsed, robots[robot], modules[robot])


def test_the_main_command_compares_orientations_only_when_asked(tmp_path_factory):
    """--compare-orientations plans the other orientation too, for the report alone: the
    program is byte for byte the same, and without the option no second plan is made."""
    path, plain = written(tmp_path_factory, "melfa")
    other, both = written(tmp_path_factory, "melfa", "--compare-orientations")
    assert "orientations" not in plain
    assert set(both["orientations"]) == {"visibility", "normal"}
    assert both["orientations"][both["orientation"]]["passes"] == both["passes"]
    assert other.read_bytes() == path.read_bytes()


@pytest.fixture(scope="module", params=["melfa", "kuka", "abb", "fanuc"])
def placed(request, tmp_path_factory):
    """test_surface.stl's program with its report and its cell (--save-cell)."""
    from postproc.cli import main

    robot = request.param
    folder = tmp_path_factory.mktemp(f"placed-{robot}")
    path = folder / (STEM[robot] + MAIN[robot])
    argv = [str(PART), "--robot", robot, "-o", str(path), "--report", str(folder / "plan.json"),
            "--save-cell", str(folder / "cell.toml"), "-q"]
    assert main(argv) == 0
    return robot, path, folder


def test_check_part_replays_the_coverage_the_report_gives(cli, placed):
    """Issue 28: `check --part --cell` simulates the digitizing of the program as written; on the
    program as generated it gives the report's coverage within 2 points (measured: equal to
    0.01 point on the examples and the shared parts)."""
    robot, path, folder = placed
    plan = json.loads((folder / "plan.json").read_text())
    r, rep = check(cli, path, robot, "--part", PART, "--cell", folder / "cell.toml",
                   "--plan-report", folder / "plan.json", "--min-coverage", "95")
    assert r.code == 0, r.err
    assert rep["coverage"] == pytest.approx(plan["coverage"], abs=0.02)
    assert rep["scan_passes"] == plan["passes"] and rep["plan_coverage"] == plan["coverage"]
    assert "digitized as written" in r.err and rep["coverage_of"].startswith("the surface")


def test_check_part_fails_a_pass_that_no_longer_scans(cli, placed, tmp_path):
    """A hand edit that drops a pass's switch-on: the program digitizes less than the plan says
    (more than 2 points), and less than --min-coverage; both name the plan's figure."""
    robot, path, folder = placed
    main = _copy(path, tmp_path)
    lines = main.read_text().splitlines()
    k = _nth(lines, r"M_Out\(1\)=1$|\$OUT\[1\]=TRUE$|TriggL p\d+, vScan, tScanOn,|DO\[1\]=ON ;$", 1)
    if robot == "melfa":
        lines[k] = lines[k].replace(" Wth M_Out(1)=1", "")
    elif robot == "abb":
        lines[k] = re.sub(r"TriggL (p\d+), vScan, tScanOn,", r"MoveL \1, vScan,", lines[k])
    elif robot == "fanuc":
        lines[k] = lines[k].replace(" TB 0.00sec,DO[1]=ON", "")
    else:
        del lines[k]
    main.write_text("\n".join(lines) + "\n")
    r, rep = check(cli, main, robot, "--part", PART, "--cell", folder / "cell.toml",
                   "--plan-report", folder / "plan.json", "--min-coverage", "95")
    assert r.code == 1, r.err
    assert rep["coverage"] < json.loads((folder / "plan.json").read_text())["coverage"] - 0.2
    assert "points below the 100.00 % of the plan" in r.err and "below --min-coverage 95 %" in r.err, r.err
    assert "a pass that does not scan" in r.err  # the pass's blended moves, named


def test_check_coverage_options_need_the_part(cli, placed, tmp_path):
    robot, path, folder = placed
    r = cli("check", path, "--robot", robot, "--plan-report", folder / "plan.json")
    assert r.code == 2 and "needs --part PART and --cell CELL" in r.err, r.err
    r = cli("check", path, "--robot", robot, "--part", PART, "--cell", folder / "cell.toml", "--min-coverage", "150")
    assert r.code == 2 and "--min-coverage 150 is outside 0..100" in r.err, r.err
    (tmp_path / "bad.json").write_text("{}")
    r = cli("check", path, "--robot", robot, "--part", PART, "--cell", folder / "cell.toml",
            "--plan-report", tmp_path / "bad.json")
    assert r.code == 2 and "the report has no coverage" in r.err, r.err
