"""Whole-part jobs on the robot: the machined block on every shipped robot, Y-up and the
cell's up, the linking moves' clearance, a near miss planned again, and the paper's ski-mask
experiment end to end (apart from test_whole_part.py, whose main-command fixture is long, so
that ``pytest -n`` runs the two side by side)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import REPO, plane

PARTS = REPO / "examples" / "parts"


def test_linking_moves_rise_to_the_cell_clearance(block, cli, tmp_path):
    """With [motion] clearance_mm = 100 the scanner origin must be 100 mm above the boss top
    (190 mm) while crossing between patches: the approach poses (170 mm over the top, 150 mm
    over the pocket floor) are not high enough, so the program rises and comes down."""
    cell = tmp_path / "cell.toml"
    cell.write_text("[motion]\nclearance_mm = 100\n")
    run = cli(block[0], "--robot", "melfa", "--cell", cell, "--views", "up", "-q", "-o", tmp_path / "B.prg")
    assert run.code == 0, run.err
    text = (tmp_path / "B.prg").read_text()
    assert "up to the clearance height" in text and "down from the clearance height" in text


def test_path_csv_carries_the_patch(block, cli, tmp_path):
    run = cli("plan", block[0], "-o", tmp_path / "p.csv", "--report", tmp_path / "r.json")
    assert run.code == 0, run.err
    rows = (tmp_path / "p.csv").read_text().splitlines()
    assert rows[0].split(",")[-1] == "patch"
    data = np.array([row.split(",") for row in rows[1:]], float)
    r = json.loads((tmp_path / "r.json").read_text())
    with_passes = [i + 1 for i, p in enumerate(r["patches"]) if p["passes"]]
    assert sorted(set(data[:, -1].astype(int))) == with_passes
    tops = [i for i in with_passes if r["patches"][i - 1]["view"][2] < -0.95]  # scanned from straight above
    assert len(tops) >= 2  # the top and the boss top (the top's passes may digitize the pocket floor)
    for i in tops:  # a top's points at its own height (the pocket floor at 40 mm ...); walls span the part
        z = data[data[:, -1] == i, 4]
        assert np.ptp(z) < 30
    assert "patches" in run.err and "planned" in run.err


def test_y_up_part_and_the_cell_up(block, cli, tmp_path):
    """The same block exported Y-up (as many CAD systems do): --up 0,1,0, or the cell's
    [part] up, gives the same scannable area; +z up scans one of its sides instead."""
    import trimesh

    mesh = trimesh.load(block[0])
    mesh.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0]))  # z → y
    yup = tmp_path / "yup.stl"
    mesh.export(yup)
    run = cli("plan", yup, "--up", "0,1,0", "--views", "up", "--report", tmp_path / "a.json", "-o", tmp_path / "a.csv")
    assert run.code == 0, run.err
    assert json.loads((tmp_path / "a.json").read_text())["scannable_area_mm2"] == pytest.approx(block[1], rel=2e-3)
    # the cell's [part] up (a robot stage's option) on a small plate exported Y-up: the block's
    # IK would only take longer
    small = plane(width=0.12, height=0.08, n=7, m=5)
    plate = trimesh.Trimesh(small.vertices * 1e3, small.faces)
    plate.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0]))
    plate.export(tmp_path / "plate.stl")
    cell = tmp_path / "cell.toml"
    cell.write_text("[part]\nup = [0, 1, 0]\n")
    run = cli("ik", tmp_path / "plate.stl", "--robot", "melfa", "--cell", cell, "-o", tmp_path / "j.csv",
              "--report", tmp_path / "b.json")
    assert run.code == 0, run.err
    assert json.loads((tmp_path / "b.json").read_text())["up"] == [0.0, 1.0, 0.0]
    run = cli("plan", yup, "--views", "up", "--report", tmp_path / "c.json", "-o", tmp_path / "c.csv")
    side = json.loads((tmp_path / "c.json").read_text())["scannable_area_mm2"]
    assert abs(side - block[1]) > 0.2 * block[1]  # its side, chamfer, the boss's flank, ...


@pytest.mark.parametrize("model", ["rv-7frl", "rv-4fr", "kr6-r900-sixx", "kr16-2", "irb120"])
def test_block_places_on_every_shipped_robot(block, model, tmp_path, cli):
    robot = {"rv-7frl": "melfa", "rv-4fr": "melfa"}.get(model, "kuka" if model.startswith("kr") else "robodk")
    # the paper's orientation: this is about the placement (the whole-line orientation's
    # fallback to it when the robot cannot reach the turned beams is tested on its own)
    run = cli("ik", block[0], "--robot", robot, "--robot-model", model, "-o", tmp_path / "j.csv",
              "--report", tmp_path / "r.json", "--orientation", "normal", "--views", "up")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["placement"].startswith("placed automatically") and min(r["joint_limit_margin_deg"]) >= 2.0


@pytest.mark.parametrize("strategy", ["isovscan", "adaptive"])
def test_paper_ski_mask_runs_end_to_end_on_the_rv7frl(strategy, tmp_path, cli):
    """§3.5 of the paper: Lopt 18 mm, I3D 14.5 mm, on the Mitsubishi arm; the replayed
    trajectory digitizes at least 97 % of the mask."""
    from replay import replay

    run = cli(PARTS / "ski_mask.stl", "--robot", "melfa",
              "--laser-width", "18", "--pass-interval", "14.5", "--strategy", strategy, "-q",
              "--orientation", "normal",
              "-o", tmp_path / "SKI.prg", "--report", tmp_path / "r.json", "--trajectory", tmp_path / "t.csv")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    got = replay(PARTS / "ski_mask.stl", "mm", tmp_path / "t.csv", tmp_path / "r.json", cone=180.0,
                 laser_width=0.018)
    assert got["coverage"] >= 0.97 and r["coverage"] >= 0.97
    assert r["coverage"] <= got["coverage"] + 0.03


def test_whole_part_view_cone_is_below_a_right_angle(block, cli, tmp_path):
    run = cli("plan", block[0], "--max-angle", "120", "-o", tmp_path / "p.csv")
    assert run.code == 2 and "--max-angle" in run.err and "--view" in run.err and run.out == ""


def test_a_near_miss_while_scanning_plans_again_with_a_wider_margin(monkeypatch, caplog):
    """The timed trajectory comes too near the part while scanning (faked once here): the part
    is planned again with the housing 5 mm farther, and the second plan is what is solved."""
    import dataclasses

    import postproc.robot.collision as collision
    from postproc.pipeline import PlanSettings, plan_mesh, plan_timed
    from postproc.pipeline.timed import REPLAN_MARGIN

    mesh = plane(width=0.12, height=0.08, n=13, m=9)
    plan = plan_mesh(mesh, PlanSettings())
    real, calls, margins = collision.check_samples, [], []

    def once_too_near(scene, q, wanted, *args, **kw):
        got = real(scene, q, wanted, *args, **kw)
        if len(q) > 1000:  # the timed trajectory's check (the placement checks a few poses)
            calls.append(len(q))
        if len(calls) == 1 and len(q) > 1000:  # its nearest sample (scanning), faked 1 mm too near
            return dataclasses.replace(got, below=[(got.smallest.index, dataclasses.replace(
                got.smallest, distance=wanted - 1e-3))])
        return got

    import postproc.pipeline.timed as timed_module
    real_plan = timed_module.plan_mesh

    def recorded(m, s, *a, **kw):
        margins.append(s.margin)
        return real_plan(m, s, *a, **kw)

    monkeypatch.setattr(timed_module, "check_samples", once_too_near)  # where the timed stage uses them
    monkeypatch.setattr(timed_module, "plan_mesh", recorded)
    with caplog.at_level("INFO", logger="scanpost"):
        tp = plan_timed(plan, "rv-7frl")
    assert len(calls) == 2 and margins == [pytest.approx(plan.settings.margin + REPLAN_MARGIN)]
    assert "planning again with the housing 5 mm farther" in caplog.text
    assert tp.robot_plan.plan.settings.margin == pytest.approx(plan.settings.margin + REPLAN_MARGIN)
    assert not tp.clearance.below  # the second plan is clear


def test_a_remedy_is_tried_only_where_it_can_keep_the_bodies_apart():
    """Rising higher keeps linking moves off the part and the table, not the arm off its own
    base; a wider housing margin keeps the scanner and the wrist off the part, not the
    forearm: the others fail at once (a fin on the outline took 79 s to fail, now 28 s)."""
    from postproc.pipeline.timed import _near_obstacles, _scanner_near
    from postproc.robot.collision import Clearance, Contact

    def near(first, second):
        contact = Contact(0.001, 5, first, second)
        return Clearance(smallest=contact, below=[(5, contact)], evaluated=10)

    assert _near_obstacles(near("link_3", "table")) and _near_obstacles(near("scanner housing", "part"))
    assert not _near_obstacles(near("link_4", "base"))
    assert _scanner_near(near("scanner housing", "part")) and _scanner_near(near("link_6", "part"))
    assert not _scanner_near(near("link_4", "part"))
