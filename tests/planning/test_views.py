"""View planning (postproc/planning/views.py): accessibility, the views chosen, the patches,
the coverage of every side, and a second set-up."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from postproc.model import Mesh, Scanner

from conftest import write_stl


def _box(size=(0.1, 0.08, 0.05)) -> Mesh:
    import manifold3d as m3d

    m = m3d.Manifold.cube(tuple(1e3 * x for x in size)).to_mesh()
    return Mesh(np.asarray(m.vert_properties, float)[:, :3] * 1e-3, np.asarray(m.tri_verts, np.int64), "box.stl")


def _prepared(mesh: Mesh):
    from postproc.geometry.mesh import prepare

    part = prepare(mesh)
    return part, Mesh(part.vertices, part.faces, mesh.source)


def _tube(angle_deg: float = 200.0, radius: float = 0.04, length: float = 0.2) -> Mesh:
    """The outside of an open tube wrapping ``angle_deg`` about y, resting on its lowest edges."""
    from conftest import grid_faces

    half = math.radians(angle_deg) / 2
    a, y = np.meshgrid(np.linspace(-half, half, 73), np.linspace(-length / 2, length / 2, 41))
    v = np.stack([radius * np.sin(a).ravel(), y.ravel(), radius * (np.cos(a).ravel() - math.cos(half))], 1)
    return Mesh(v, grid_faces(41, 73), "tube.stl")


def test_fibonacci_directions_are_unit_and_spread():
    from postproc.planning.views import fibonacci

    d = fibonacci(500)
    assert d.shape == (500, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    assert np.linalg.norm(d.mean(axis=0)) < 0.01  # evenly spread: no side favoured
    # every direction has a neighbour within ~10° and none closer than ~5°
    near = np.sort(d @ d.T, axis=1)[:, -2]
    assert np.degrees(np.arccos(near)).max() < 11 and np.degrees(np.arccos(near)).min() > 4


def test_housing_low_matches_the_box_by_hand():
    """The Zephyr II's housing (70 × 110 × 90 mm behind C0, x along the laser line): seen from
    straight above, its lowest point is C0, the standoff (60 mm) above the driven point; from
    the side, the laser line vertical, it reaches 35 mm below the driven point."""
    from postproc.planning.views import housing_low

    up = np.array([0.0, 0.0, 1.0])
    low = housing_low(Scanner(), np.array([[0, 0, 1.0], [1.0, 0, 0]]), up)
    np.testing.assert_allclose(low, [0.060, -0.035], atol=1e-12)
    lean = math.radians(40.0)  # leaned 40° from horizontal: C0 higher, the box turned with it
    v = np.array([[math.cos(lean), 0.0, math.sin(lean)]])
    want = 0.060 * math.sin(lean) - 0.035 * math.cos(lean)
    assert housing_low(Scanner(), v, up)[0] == pytest.approx(want, abs=1e-12)


def test_quality_is_one_near_the_normal_and_falls_to_the_floor():
    from postproc.planning.views import PLAN_ANGLE, QUALITY_ANGLE, QUALITY_FLOOR, quality

    c = np.cos([0.0, QUALITY_ANGLE, PLAN_ANGLE, math.radians(80.0)])
    np.testing.assert_allclose(quality(c), [1.0, 1.0, QUALITY_FLOOR, QUALITY_FLOOR])


def test_box_gets_a_view_for_its_top_and_each_wall():
    """A 100 × 80 × 50 mm box: every face but the bottom is a side, all of it accessible; the
    views are up and one for each wall, each wall's leaning over the table no more than needed
    to keep the housing above it, and each face goes to the view nearest its normal."""
    from postproc.planning.views import choose_views

    part, solid = _prepared(_box())
    up = np.array([0.0, 0.0, 1.0])
    v = choose_views(part, solid, up, Scanner(), keep=0.008)
    a = part.areas
    assert a[v.sides].sum() == pytest.approx(0.1 * 0.08 + 2 * (0.1 + 0.08) * 0.05, rel=1e-9)
    assert v.accessible[v.sides].all() and not v.sides[part.normals @ up < -0.9].any()
    assert v.directions[0] @ up == pytest.approx(1.0)
    assert len(v.directions) == 5  # the top and four walls, nothing more worth a view
    for n in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]):  # each wall: one view sees it within 50°
        wall = part.normals @ np.asarray(n, float) > 0.99
        views = set(v.label[wall].tolist())
        assert len(views) == 1 and -1 not in views
        d = v.directions[views.pop()]
        assert d @ np.asarray(n, float) > math.cos(math.radians(50.0)) and d @ up > 0.0
    top = part.normals @ up > 0.99
    assert set(v.label[top].tolist()) == {0}


def test_a_deep_slot_is_not_accessible_its_rim_is():
    """A 10 mm wide, 120 mm deep slot in a block: its walls' depths see no direction within
    60° of their normal free for 100 mm; the block's top is accessible."""
    import manifold3d as m3d

    from postproc.planning.views import accessible

    body = m3d.Manifold.cube((100.0, 60.0, 130.0)) - m3d.Manifold.cube((10.0, 80.0, 121.0)).translate((45.0, -10.0, 10.0))
    m = body.to_mesh()
    mesh = Mesh(np.asarray(m.vert_properties, float)[:, :3] * 1e-3, np.asarray(m.tri_verts, np.int64))
    _, solid = _prepared(mesh)
    up = np.array([0.0, 0.0, 1.0])
    pts = np.array([[0.045, 0.03, 0.03], [0.055, 0.03, 0.03], [0.02, 0.03, 0.13], [0.045, 0.03, 0.128]])
    nrm = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    got = accessible(solid, pts, nrm, up, 0.0, 0.2)
    assert got.tolist() == [False, False, True, True]  # the depths no, the top and the rim yes


def test_an_open_tube_past_180_degrees_is_scanned_on_its_flanks(cli, tmp_path):
    """An open half tube wrapping 200°, R 40: every side of it is accessible, the flanks get
    views of their own, and the passes digitize 97 % of its whole surface (simulated)."""
    f = write_stl(_tube(), tmp_path / "tube.stl")
    run = cli("simulate", f, "--up", "0,0,1", "--report", tmp_path / "r.json")  # the arch as its file has it
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["coverage_of"].startswith("every face not facing the table")
    assert r["sides_area_mm2"] == pytest.approx(r["surface_area_mm2"], rel=1e-6)  # nothing faces the table
    assert r["accessible_area_mm2"] == pytest.approx(r["sides_area_mm2"], rel=1e-3)
    assert r["coverage"] >= 0.97 and r["coverage_up"] >= 0.97
    beams = [p["view"] for p in r["patches"] if p["passes"]]
    assert min(b[2] for b in beams) < -0.9 and sum(abs(b[0]) > 0.5 for b in beams) >= 2  # the top and both flanks
    up = cli("simulate", f, "--up", "0,0,1", "--views", "up", "--report", tmp_path / "u.json")
    assert up.code == 0, up.err
    u = json.loads((tmp_path / "u.json").read_text())
    assert u["coverage_sides"] < r["coverage_sides"] - 0.1  # from above only, the flanks are missed


def test_views_skip_the_faces_an_earlier_setup_digitized():
    from postproc.planning.views import choose_views

    part, solid = _prepared(_box())
    up = np.array([0.0, 0.0, 1.0])
    skip = part.normals @ up > 0.99  # the top, digitized already
    v = choose_views(part, solid, up, Scanner(), keep=0.008, skip=skip)
    assert (v.label[skip] == -1).all() and (v.label[v.sides & ~skip] >= 0).all()
    assert all(d @ up < 0.99 for d in v.directions)  # no view for the top alone


def test_second_setup_turns_the_box_over_and_merges_the_coverage(cli, tmp_path):
    """--setups 2 on a box: the second set-up turns it over (its bottom is what the first
    leaves), writes a program named by MELFA's rules and a trajectory beside the first's, and the
    two set-ups together digitize more of the whole part than the first alone."""
    f = write_stl(_box((0.12, 0.08, 0.04)), tmp_path / "box.stl")
    run = cli(f, "--robot", "melfa", "-o", tmp_path / "BOX.prg", "--report", tmp_path / "r.json",
              "--trajectory", tmp_path / "t.csv", "--setups", "2", "--views", "up", "-q")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert [s["setup"] for s in r["setups"]] == [1, 2]
    one, two = r["setups"]
    assert two["up"] == pytest.approx([0.0, 0.0, -1.0])
    assert one["program_files"] == [str(tmp_path / "BOX.prg")] and two["program_files"] == [str(tmp_path / "BOXS2.prg")]
    assert two["trajectory"] == str(tmp_path / "t_setup2.csv") and (tmp_path / "t_setup2.csv").exists()
    assert (tmp_path / "BOXS2.prg").read_text().count("M_Out") >= 2
    assert set(two) >= {"robot_model", "part_pose", "tool_pose", "trajectory", "program_files"}
    first, both = r["coverage_whole_by_setup"][0], r["coverage_whole"]
    assert both >= first + 0.15  # the bottom (a quarter of the area) and more
    run = cli("check", tmp_path / "BOXS2.prg", "--robot", "melfa")
    assert run.code == 0, run.err
    bad = cli(f, "--robot", "melfa", "--setups", "2")
    assert bad.code == 2 and "-o" in bad.err and bad.out == ""


def test_a_bar_standing_on_its_end_is_laid_flat_with_up_auto(cli, tmp_path):
    """A 40 × 20 × 200 mm bar standing on its end in its file, which it would not rest on: --up
    auto (the default) lays it on a stable side (its long faces up and down), and says so;
    with --up 0,0,1 the file's +z stays up."""
    import trimesh

    bar = trimesh.creation.box((0.04, 0.02, 0.2))
    bar.apply_translation((0, 0, 0.1))
    f = write_stl(Mesh(np.asarray(bar.vertices), np.asarray(bar.faces, np.int64)), tmp_path / "bar.stl")
    run = cli("plan", f, "--up", "auto", "--report", tmp_path / "a.json", "-o", tmp_path / "a.csv")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "a.json").read_text())
    # on a long face: the 20 × 200 mm one (the table hides the least; the 40 × 200 mm one is as stable)
    assert abs(r["up"][2]) < 1e-6 and abs(r["up"][0]) == pytest.approx(1.0)
    assert r["rest"]["why"].startswith("laid on its stable pose") and "rests" in run.err
    assert r["scannable_area_mm2"] == pytest.approx(2 * (40 * 200 + 40 * 20 + 20 * 200) - 20 * 200, rel=1e-6)
    assert "it would not rest on a table" in r["rest"]["why"]
    run = cli("plan", f, "--report", tmp_path / "d.json", "-o", tmp_path / "d.csv")
    assert run.code == 0, run.err
    assert json.loads((tmp_path / "d.json").read_text())["up"] == r["up"]  # the default
    run = cli("plan", f, "--up", "0,0,1", "--report", tmp_path / "b.json", "-o", tmp_path / "b.csv")
    assert run.code == 0, run.err
    r = json.loads((tmp_path / "b.json").read_text())
    assert r["up"] == [0.0, 0.0, 1.0] and r["rest"]["why"].startswith("as given")


def test_a_plan_of_every_side_that_fails_on_the_robot_is_planned_from_above(monkeypatch, caplog):
    """plan_timed: where the plan of every side fails a check on the robot, the plan of the
    faces within the view cone of up is timed instead, with a warning; a plan from above that
    fails is not planned again."""
    import postproc.pipeline.timed as robot
    from postproc.errors import CheckError
    from postproc.pipeline import PlanSettings, plan_mesh

    plan = plan_mesh(_box(), PlanSettings())
    seen = []

    def fake(p, *args, **kw):
        seen.append(p.settings.views)
        if p.settings.views == "all":
            raise CheckError("no placement lets the robot reach pass 3", stage="placement")
        return "timed"

    monkeypatch.setattr(robot, "_plan_timed", fake)
    with caplog.at_level("WARNING", logger="scanpost"):
        assert robot.plan_timed(plan, "rv-7frl") == "timed"
    assert seen == ["all", "up"] and "only the faces within 60° of up are scanned" in caplog.text
    up = plan_mesh(_box(), PlanSettings(views="up"))
    monkeypatch.setattr(robot, "_plan_timed", lambda p, *a, **k: (_ for _ in ()).throw(CheckError("x")))
    with pytest.raises(CheckError):
        robot.plan_timed(up, "rv-7frl")


def _fake_link_collision(monkeypatch, times: int) -> list:
    """Fake the arm near itself (the link_4 2 mm from the base) on the linking move into pass 2
    of the first ``times`` trajectories checked in full; the list of their checks' lengths."""
    import dataclasses

    import postproc.pipeline.timed as timed
    from postproc.robot.collision import Contact

    real_sampled, real_check = timed.sampled, timed.check_samples
    trajs, checks = [], []

    def recorded(traj, *a, **kw):
        trajs.append(real_sampled(traj, *a, **kw))
        return trajs[-1]

    def faked(scene, q, wanted, *a, **kw):
        got = real_check(scene, q, wanted, *a, **kw)
        if len(q) < 1000:  # the placement's checks
            return got
        checks.append(len(q))
        if len(checks) > times:
            return got
        traj = trajs[-1]
        link = next(m for m in traj.moves if m.kind == "link" and m.pass_no == 2)
        i = int(np.searchsorted(traj.t, link.start + 0.5 * link.duration))
        return dataclasses.replace(got, below=[(i, Contact(0.002, i, "link_4", "base"))])

    monkeypatch.setattr(timed, "sampled", recorded)  # where the timed stage uses them
    monkeypatch.setattr(timed, "check_samples", faked)
    return checks


def test_a_pass_still_too_near_after_the_remedies_is_left_out_and_named(monkeypatch, caplog):
    """timed_plan: where a plan of every side still comes too near on the robot after the
    remedies (here the arm near itself on the linking move into pass 2, faked on the first
    trajectory and again on the one whose crossing into pass 2 goes through home), that pass is
    left out, named with its patch, kept as lost to a collision, and the rest is timed from the
    same placement; the passes of other patches stay."""
    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.timed import timed_plan

    plan = plan_mesh(_box(), PlanSettings())
    checks = _fake_link_collision(monkeypatch, 2)
    with caplog.at_level("WARNING", logger="scanpost"):
        tp = timed_plan(plan, "rv-7frl")
    solved = tp.robot_plan.plan
    assert len(checks) == 3 and not tp.clearance.below
    assert solved.path.n_passes == plan.path.n_passes - 1
    assert solved.collided is not None and solved.collided.n_passes == 1
    kept = solved.collided.position
    np.testing.assert_allclose(kept, plan.path.position[plan.path.pass_index == 1])
    assert "leaving pass 2 of" in caplog.text and "the link_4 comes within 2.0 mm of the base" in caplog.text
    assert "patch " in caplog.text  # the patch that loses it, with its area


def test_a_crossing_too_near_goes_through_home_and_keeps_its_pass(monkeypatch, caplog):
    """timed_plan: where a linking move into pass 2 comes too near (faked on the first
    trajectory only), the crossing before it goes through home, the trajectory is timed and
    checked again, and no pass is left out."""
    from postproc.model import runs_of
    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.timed import timed_plan

    plan = plan_mesh(_box(), PlanSettings())
    checks = _fake_link_collision(monkeypatch, 1)
    with caplog.at_level("INFO", logger="scanpost"):
        tp = timed_plan(plan, "rv-7frl")
    joints = tp.robot_plan.joints
    runs = runs_of(joints.pass_index, joints.segment_index)
    assert len(checks) == 2 and not tp.clearance.below
    assert tp.robot_plan.plan.path.n_passes == plan.path.n_passes
    assert [int(joints.pass_index[runs[k][0]]) for k in joints.parked] == [1]  # pass 2's first run
    assert "go through home" in caplog.text and "leaving pass" not in caplog.text
    # the crossing into pass 2 passes home: a sample of the trajectory at the home joints
    link = [m for m in tp.trajectory.moves if m.kind == "link" and m.pass_no == 2]
    home_hit = np.abs(tp.trajectory.q - joints.home).max(axis=1) < 1e-6
    assert home_hit[(tp.trajectory.t > link[0].start) & (tp.trajectory.t < link[-1].start + link[-1].duration)].any()


def test_the_resting_pose_of_an_open_tube_is_chosen_without_hanging():
    """trimesh draws the centre of mass again until it falls inside the convex hull — for
    ever where the mesh's own is outside it (an open tube is no solid: its centre of mass
    is meaningless); the hull's centre is taken there. The tube lies on its side as its
    file has it (none of its 21 sides is 5 % probable, nor an end)."""
    import signal

    from postproc.planning.views import choose_rest

    from conftest import cylinder

    part, mesh = _prepared(cylinder(radius=0.04, length=0.2, angle=2 * np.pi, n=21, m=65))
    signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(TimeoutError("choose_rest hangs")))
    signal.alarm(60)
    try:
        up, why, _ = choose_rest(part, mesh)
    finally:
        signal.alarm(0)
    np.testing.assert_allclose(up, [0.0, 0.0, 1.0])
    assert "as the file has it" in why


def test_passes_are_left_out_to_a_collision_only_in_the_last_plan_tried(monkeypatch):
    """_plan_timed: the whole-line orientation's plan is tried without leaving passes out to
    a collision; where it collides, the paper's orientation's plan is tried, and it may leave
    them out; where that digitizes 5 % of the surface less than the whole-line plan would, the
    whole-line plan is tried again leaving them out, and kept where it digitizes more; where
    there is no paper's plan, the same plan is tried again so. A failure that is no collision
    is not retried so."""
    from types import SimpleNamespace

    import postproc.pipeline.timed as timed
    from postproc.errors import CheckError
    from postproc.pipeline import PlanSettings, plan_mesh

    plan = plan_mesh(_box(), PlanSettings())
    paper = plan_mesh(_box(), PlanSettings(orientation="normal"))
    area = plan.surface.area
    calls, digitized = [], {}

    def result(p):
        name = "paper" if p is paper else "plan"
        return SimpleNamespace(robot_plan=SimpleNamespace(plan=SimpleNamespace(path=(name, len(calls)))))

    def fake(p, *args, defer=False, **kw):
        calls.append((p, defer))
        if len(calls) == 1:
            err = CheckError("the link_4 comes within 4.5 mm of the link_1", stage=stage)
            if resumable:  # where it failed, the rounds before kept: goes on from there
                err.resume = lambda: (calls.append((p, "resumed")), result(p))[1]
            raise err
        return result(p)

    def area_of(path):
        return digitized["planned" if path is plan.path else path]

    monkeypatch.setattr(timed, "timed_plan", fake)
    monkeypatch.setattr(timed, "digitized", lambda m, s, paths, sc: (np.array([area_of(p) for p in paths]), None))
    stage = "collision"
    for resumable in (False, True):
        again = (plan, "resumed" if resumable else False)  # the whole-line plan, leaving passes out
        for whole, left_out, want in ((0.9, 0.0, [(paper, False)]),  # the paper's digitizes as much: kept
                                      (1.0, 0.97, [(paper, False), again])):  # far less: the other kept
            calls.clear()
            digitized.update({("paper", 2): 0.9 * area, "planned": whole * area, ("plan", 3): left_out * area})
            monkeypatch.setattr(timed, "paper_plan", lambda p: paper)
            got = timed._plan_timed(plan, "rv-7frl")
            assert calls == [(plan, True)] + want
            assert got.robot_plan.plan.path == ("paper" if want[-1][0] is paper else "plan", len(calls))
        calls.clear()
        monkeypatch.setattr(timed, "paper_plan", lambda p: None)
        timed._plan_timed(plan, "rv-7frl")
        assert calls == [(plan, True), again]
    calls.clear()
    stage, resumable = "placement", False
    with pytest.raises(CheckError):
        timed._plan_timed(plan, "rv-7frl")
    assert calls == [(plan, True)]


def test_a_patch_margin_widens_only_that_patch_and_the_table_margin_only_the_views():
    """PlanSettings.patch_margins: the planner keeps the housing farther from the part in the
    patches named (their index in the segmentation's order) and plans the others as before;
    table_margin (not margin) is how far the views keep the housing above the table."""
    import postproc.pipeline.stages as stages
    import postproc.pipeline.whole as whole  # where segment_views is used
    from postproc.errors import InputError
    from postproc.pipeline import PlanSettings, plan_mesh

    used, real = [], stages.housing_check

    def recorded(mesh, up, settings):
        used.append(settings.margin)
        return real(mesh, up, settings)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(stages, "housing_check", recorded)
        base = plan_mesh(_box(), PlanSettings())
        n_base = len(used)
        wide = plan_mesh(_box(), PlanSettings(patch_margins=((1, 0.02),)))
    assert set(used[:n_base]) == {stages.PLAN_MARGIN}
    assert sorted(used[n_base:]).count(0.02) == 1  # patch 2's plan alone, fills at the plan's own margin
    segs = [p.segment for p in base.patches if p.passes and not p.fill]
    assert sorted(segs) == list(range(len(segs)))  # each planned patch knows its segment
    for a, b in zip(base.patches, wide.patches):  # the same patches, in the same order
        assert a.segment == b.segment and a.surface.area == b.surface.area
    same = [k for k, p in enumerate(base.patches) if p.segment not in (None, 1)]
    for k in same:  # the other patches' passes are the same points
        pa, pb = base.path.patch_index == k, wide.path.patch_index == k
        np.testing.assert_array_equal(base.path.position[pa], wide.path.position[pb])
    assert PlanSettings(patch_margins=((1, 0.02),)).for_patch(1).margin == 0.02
    assert PlanSettings(patch_margins=((1, 0.02),)).for_patch(0).margin == stages.PLAN_MARGIN
    for bad in (dict(patch_margins=((0, 0.2),)), dict(table_margin=-0.001)):
        with pytest.raises(InputError, match="margin"):
            PlanSettings(**bad).validate()
    keeps = []
    with pytest.MonkeyPatch.context() as mp:
        real_views = whole.segment_views
        mp.setattr(whole, "segment_views", lambda *a, **kw: keeps.append(a[4]) or real_views(*a, **kw))
        plan_mesh(_box(), PlanSettings(margin=0.01, table_margin=0.004))
    assert keeps == [pytest.approx(0.005 + 0.004)]


def test_a_replan_keeps_the_housing_farther_from_what_it_came_too_near():
    """timed._wider: the scanner too near the part while scanning pass k widens the margin of
    the patch that pass belongs to only; too near the table, the table margin; on a fill pass
    or near the arm, the margin everywhere."""
    from types import SimpleNamespace as NS

    import postproc.pipeline.timed as timed
    from postproc.pipeline import PlanSettings
    from postproc.robot.collision import Contact

    # three passes: pass 1 in patch 0 (segment 4), pass 2 in patch 1 (segment 2), pass 3 a fill
    path = NS(pass_index=np.array([0, 0, 1, 1, 2]), patch_index=np.array([0, 0, 1, 1, 2]))
    plan = NS(path=path, patches=[NS(segment=4), NS(segment=2), NS(segment=None)])
    moves = [NS(kind="scan", pass_no=k + 1, start=float(k), duration=1.0) for k in range(3)]
    traj = NS(t=np.array([0.5, 1.5, 2.5]), moves=moves)
    s = PlanSettings()
    m = timed.REPLAN_MARGIN

    def near(*which):
        return NS(below=[(i, Contact(0.002, i, "scanner housing", second)) for i, second in which])

    got, what = timed._wider(s, plan, near((1, "part")), traj)
    assert got.margin == s.margin and dict(got.patch_margins) == {2: pytest.approx(s.margin + m)}
    assert got.table_margin == s.table_margin and what == "the part in patch 2"
    again, _ = timed._wider(got, plan, near((1, "part"), (0, "part")), traj)
    assert dict(again.patch_margins) == {2: pytest.approx(s.margin + 2 * m), 4: pytest.approx(s.margin + m)}
    got, what = timed._wider(s, plan, near((0, "table")), traj)
    assert (got.margin, got.patch_margins) == (s.margin, ()) and got.table_margin == pytest.approx(s.table_margin + m)
    assert what == "the table"
    got, what = timed._wider(s, plan, near((1, "part"), (0, "table")), traj)  # the patches may be others then
    assert got.margin == pytest.approx(s.margin + m) and got.table_margin == pytest.approx(s.table_margin + m)
    assert what == "the part and the table"
    for fill in (near((2, "part")), near((0, "link_1"))):
        got, what = timed._wider(s, plan, fill, traj)
        assert got.margin == pytest.approx(s.margin + m) and what == "the part"
