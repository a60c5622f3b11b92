"""IK over a path: TCP frames, one configuration per pass, checks, placement, the cell file."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from postproc.errors import CheckError, InputError
from postproc.geometry.flatten import flatten
from postproc.geometry.mesh import select_surface
from postproc.model import Scanner
from postproc.planning.passes import isovscan
from postproc.robot.arm import load_robot
from postproc.robot.branches import _plan_pass, solve_path, tcp_poses
from postproc.robot.cell import Motion, default_mount, load_cell, pose, translation
from postproc.robot.opw import wrap
from postproc.robot.placement import place_part

from conftest import REPO, plane

ZEPHYR = Scanner()


@pytest.fixture(scope="module")
def plate_path():
    surf = select_surface(plane(width=0.3, height=0.2, n=31, m=21))
    return isovscan(surf, flatten(surf), ZEPHYR, 0.06545)


def tool_for(robot):
    return default_mount(robot.dialect == "krl") @ translation(0, 0, ZEPHYR.standoff)


def in_front(robot, x=0.55, z=None):
    """The plate 0.55·reach in front of the robot, scanned side up, centred on y = 0."""
    z = robot.opw.c1 - 0.25 * robot.reach if z is None else z
    return pose((x * robot.reach - 0.15, -0.1, z), (0, 0, 0))


def test_tcp_frames_are_right_handed_with_z_on_the_beam(plate_path):
    part = pose((0.5, 0.1, 0.2), (0.1, 0.2, 0.3))
    for flipped in (False, True):
        t = tcp_poses(plate_path, part, flipped)
        r = t[:, :3, :3]
        np.testing.assert_allclose(r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(r), 1, atol=1e-12)
        np.testing.assert_allclose(r[:, :, 2], plate_path.beam_axis @ part[:3, :3].T, atol=1e-12)
        sign = -1 if flipped else 1
        np.testing.assert_allclose(r[:, :, 0], sign * plate_path.laser_dir @ part[:3, :3].T, atol=1e-12)


@pytest.mark.parametrize("model", ["rv-7frl", "kr6-r900-sixx", "irb120", "kr16-2", "rv-4fr"])
def test_solved_joints_reproduce_the_tcp_poses(plate_path, model):
    robot = load_robot(model)
    tool = tool_for(robot)
    placement, jp = place_part(robot, plate_path, tool)
    np.testing.assert_allclose(robot.fk(jp.q) @ tool, jp.tcp, atol=1e-9)
    motion = Motion()
    assert (jp.limit_margin >= motion.joint_margin - 1e-12).all()
    assert (jp.wrist >= motion.singularity).all()
    for p in np.unique(jp.pass_index):
        rows = jp.pass_index == p
        assert len(set(jp.config[rows])) == 1 and len(set(jp.flipped[rows])) == 1
        assert np.abs(np.diff(jp.q[rows], axis=0)).max() <= motion.max_joint_step
    assert placement.feasible >= 1 and "from the joint limits" in placement.description


def test_a_start_placement_is_taken_where_it_reaches_every_pass_else_searched_past(plate_path):
    """Planning again, the job places the part where it was first: that placement is taken
    after one score and one solve; one that reaches nothing is searched past, to the same
    placement as without it."""
    robot = load_robot("rv-7frl")
    tool = tool_for(robot)
    first, jp = place_part(robot, plate_path, tool)
    assert first.u is not None and first.tried > 100
    again, jp2 = place_part(robot, plate_path, tool, start=first.u)
    assert again.tried == 1 and np.array_equal(again.part_pose, first.part_pose)
    np.testing.assert_array_equal(jp2.q, jp.q)
    past, _ = place_part(robot, plate_path, tool, start=np.array([5.0, 0.0, 0.0]))  # 5 m out: reaches nothing
    assert past.tried == first.tried and np.array_equal(past.part_pose, first.part_pose)


def test_a_failed_search_says_where_it_came_nearest_and_the_next_try_starts_there(plate_path):
    """A search that fails (here every placement it solves collides on pass 1) carries the
    placement that failed on the fewest passes; the remedies' next try (pass 1 left out)
    starts there, and takes it after one score and one solve. Where the collision check says
    which points collide, the failure carries the rows clear there (the pieces kept)."""
    from postproc.robot.placement import PlacementError, _Scorer

    robot = load_robot("rv-7frl")
    tool = tool_for(robot)

    def collides(part_pose, jp):
        return PlacementError("the scanner housing would hit the part (pass 1)", unreachable=(0,), stage="placement")
    with pytest.raises(PlacementError) as err:
        place_part(robot, plate_path, tool, collides=collides)
    assert err.value.unreachable == (0,) and err.value.placed is not None and err.value.placed.shape == (3,)
    again, _ = place_part(robot, plate_path, tool, start=err.value.placed)
    assert again.tried == 1 and np.array_equal(again.u, err.value.placed)
    assert err.value.reached is None  # nothing says which of pass 1's points collide

    asked = []

    def clear_rows(part_pose, jp, passes):  # pass 1's first half collides
        asked.append((part_pose, passes))
        rows = np.flatnonzero(jp.pass_index == 0)
        out = np.ones(len(jp.q), bool)
        out[rows[:len(rows) // 2]] = False
        return out
    collides.clear_rows = clear_rows
    with pytest.raises(PlacementError) as err:
        place_part(robot, plate_path, tool, collides=collides)
    (pose_asked, passes), = asked
    first = plate_path.pass_index == 0
    assert passes == (0,) and err.value.reached[~first].all() and 0 < err.value.reached[first].sum() < first.sum()
    fine = _Scorer(robot, plate_path, tool, Motion(), None, np.array([0.0, 0.0, 1.0]))
    assert np.allclose(pose_asked, fine.placed(err.value.placed))  # where the collisions were found


def test_explicit_unreachable_placement_names_the_first_pass_and_point(plate_path):
    robot = load_robot("rv-7frl")
    far = pose((3.0, 0, 0.2), (0, 0, 0))
    with pytest.raises(CheckError) as err:
        solve_path(robot, plate_path, far, tool_for(robot))
    assert err.value.pass_index == 1 and err.value.point_index == 1
    assert "out of reach" in str(err.value) and "pass 1, point 1" in str(err.value)
    assert err.value.exit_code == 1


@pytest.mark.parametrize("motion,words", [
    (Motion(joint_margin=math.radians(120)), ["beyond its limits", "joint "]),
    (Motion(singularity=math.radians(89.9)), ["joint 5", "wrist singularity"]),
    (Motion(max_joint_step=math.radians(0.001)), ["jumps", "between neighbouring points"]),
])
def test_failed_checks_name_pass_point_and_joint(plate_path, motion, words):
    robot = load_robot("rv-7frl")
    with pytest.raises(CheckError) as err:
        solve_path(robot, plate_path, in_front(robot), tool_for(robot), motion)
    text = str(err.value)
    assert "ik: pass " in text and "point " in text
    for w in words:
        assert w in text


def test_multi_turn_unwrapping_of_joint_6():
    robot = load_robot("rv-7frl")
    n = 61
    j6 = np.radians(np.linspace(150, 210, n))  # crosses ±180° where the IK wraps
    q = np.tile(np.radians([0, 20, 90, 0, 60, 0]), (n, 1))
    q[:, 5] = j6
    flange = robot.fk_fast(q)
    res = _plan_pass(robot, wrap(q), Motion(), np.arange(n), flange)
    assert not hasattr(res, "message"), res
    steps = np.abs(np.diff(res.q[:, 5]))
    assert steps.max() < math.radians(1.01)
    assert math.degrees(np.ptp(res.q[:, 5])) == pytest.approx(60, abs=1e-6)
    np.testing.assert_allclose(np.mod(res.q[:, 5] - j6, 2 * math.pi), 0, atol=1e-9)


def test_laser_flip_is_used_when_it_avoids_a_joint_limit(plate_path, tmp_path):
    """Narrow J6 (and J5) so that only the scanner turned 180° about its beam axis fits."""
    import shutil

    robot = load_robot("rv-7frl")
    tool, part = tool_for(robot), in_front(robot)
    plain = solve_path(robot, plate_path, part, tool, Motion(flip_laser=False))
    centre = math.degrees(float(wrap(np.array(plain.q[:, 5].mean() + math.pi))))
    folder = tmp_path / "rv-7frl-narrow"
    shutil.copytree(robot.folder, folder)
    urdf = (folder / "robot.urdf").read_text()
    old = '<limit lower="-6.283185" upper="6.283185"'
    assert old in urdf
    lo, hi = math.radians(centre - 70), math.radians(centre + 70)
    (folder / "robot.urdf").write_text(urdf.replace(old, f'<limit lower="{lo}" upper="{hi}"'))
    # and keep J5 on the plain solution's side, so the other wrist cannot turn J6 instead
    j5 = '<limit lower="-2.094395" upper="2.094395"'
    assert j5 in urdf and (plain.q[:, 4] > 0).all()
    text = (folder / "robot.urdf").read_text().replace(j5, '<limit lower="0.0" upper="2.094395"')
    (folder / "robot.urdf").write_text(text)
    limits = (folder / "limits.yaml").read_text()
    (folder / "limits.yaml").write_text(limits.replace("home_deg: [0, 0, 90, 0, 90, 0]",
                                                       f"home_deg: [0, 0, 90, 0, 90, {centre:.3f}]"))
    narrow = load_robot(folder)
    with pytest.raises(CheckError, match="joint 6"):
        solve_path(narrow, plate_path, part, tool, Motion(flip_laser=False))
    flipped = solve_path(narrow, plate_path, part, tool, Motion(flip_laser=True))
    assert flipped.flipped.all()
    # a scanner with one camera keeps the planned side where it can; here it cannot
    assert solve_path(narrow, plate_path, part, tool, Motion(flip_laser=True), keep_side=True).flipped.all()
    np.testing.assert_allclose(narrow.fk(flipped.q) @ tool, flipped.tcp, atol=1e-9)
    np.testing.assert_allclose(flipped.tcp[:, :3, 0], -plain.tcp[:, :3, 0], atol=1e-12)


def test_cell_file(tmp_path):
    f = tmp_path / "cell.toml"
    f.write_text("""
[robot]
model = "rv-4fr"
base_xyz_mm = [100, 0, 0]
home_deg = [0, 0, 90, 0, 90, 0]
[part]
place = "fixed"
xyz_mm = [400, 0, 100]
rpy_deg = [0, 0, 90]
[scanner]
mount_xyz_mm = [0, 0, 120]
[motion]
approach_mm = 30
max_joint_step_deg = 5
flip_laser = false
""")
    cell = load_cell(f)
    assert cell.robot_model == "rv-4fr"
    np.testing.assert_allclose(cell.part_in_base()[:3, 3], [0.3, 0, 0.1])
    np.testing.assert_allclose(cell.part_in_base()[:3, :3], pose((0, 0, 0), (0, 0, math.pi / 2))[:3, :3], atol=1e-12)
    np.testing.assert_allclose(cell.mount[:3, 3], [0, 0, 0.12])
    assert cell.motion.approach == pytest.approx(0.03) and not cell.motion.flip_laser
    assert cell.motion.max_joint_step == pytest.approx(math.radians(5))
    np.testing.assert_allclose(cell.home, np.radians([0, 0, 90, 0, 90, 0]))


@pytest.mark.parametrize("text,words", [
    ("[robots]\nmodel='x'\n", "unknown section [robots]"),
    ("[part]\nplace='fixed'\n", "needs xyz_mm"),
    ("[part]\nplace='auto'\nxyz=[1,2,3]\n", "unknown key 'xyz'"),
    ("[robot]\nbase_xyz_mm=[1,2]\n", "list of 3 numbers"),
    ("[motion]\napproach_mm=-5\n", "from 0 to 1000 mm, not -5"),
    ("[part\n", "not valid TOML"),
])
def test_bad_cell_files(tmp_path, text, words):
    f = tmp_path / "cell.toml"
    f.write_text(text)
    with pytest.raises(InputError, match="cell") as err:
        load_cell(f)
    assert words in str(err.value) and "cell.toml" in str(err.value)


def test_default_mount_follows_the_tool_axis():
    kuka = default_mount(True)
    np.testing.assert_allclose(kuka[:3, 2], [1, 0, 0], atol=1e-12)  # beam along KUKA flange x
    np.testing.assert_allclose(kuka[:3, 3], [0.1, 0, 0])
    np.testing.assert_allclose(default_mount(False)[:3, 2], [0, 0, 1])


def test_every_example_part_is_placed_for_the_default_robots():
    from postproc.pipeline import PlanSettings, plan_file, solve_reachable

    for part in ("test_surface", "ski_mask", "low_curvature", "high_curvature"):
        plan = plan_file(REPO / "examples" / "parts" / f"{part}.stl", PlanSettings(orientation="normal"))
        for robot in ("melfa", "kuka"):
            solved, _, rp = solve_reachable(plan, robot)
            assert rp.joints.q.shape == (len(solved.path.position), 6)
            assert solved.path.n_passes == plan.path.n_passes  # tilted if need be, nothing dropped


def test_approach_pose_out_of_reach_is_caught_in_the_ik_stage(plate_path):
    robot = load_robot("rv-7frl")
    with pytest.raises(CheckError, match="approach, retract") as err:
        solve_path(robot, plate_path, in_front(robot), tool_for(robot), Motion(approach=2.0))
    assert err.value.pass_index == 1 and err.value.point_index == 1


def test_a_one_camera_scanner_runs_every_pass_as_planned_where_it_can(plate_path):
    """keep_side: with the laser's 180° turn free to choose, no pass that runs as planned is
    turned (the camera stays on its planned side), and the placement search holds to it."""
    robot = load_robot("rv-7frl")
    tool, part = tool_for(robot), in_front(robot)
    both = solve_path(robot, plate_path, part, tool, Motion(flip_laser=True))
    kept = solve_path(robot, plate_path, part, tool, Motion(flip_laser=True), keep_side=True)
    assert not kept.flipped.any()
    np.testing.assert_allclose(robot.fk(kept.q) @ tool, kept.tcp, atol=1e-9)
    np.testing.assert_allclose(kept.tcp[:, :3, 0], plate_path.laser_dir @ part[:3, :3].T, atol=1e-12)
    assert both.q.shape == kept.q.shape
    _, placed = place_part(robot, plate_path, tool, keep_side=True)
    assert not placed.flipped.any()


def test_the_search_scores_each_pass_as_it_would_alone(plate_path):
    """The scores, vectorised over passes, are each pass's own: a path of one pass scores as
    that pass's column of the whole path's, on the full and on a thinned sample."""
    import dataclasses

    from postproc.robot.placement import SAMPLE_STEP, _Scorer, coarse_step

    robot = load_robot("rv-7frl")
    tool = tool_for(robot)
    up = np.array([0.0, 0.0, 1.0])
    us = np.array([[0.55 * robot.reach, 0.3, 0.0], [0.4 * robot.reach, 0.2, 1.0], [0.9, 0.9, -2.0],
                   [0.7 * robot.reach, 0.5, 2.5]])
    for step in (SAMPLE_STEP, 0.04):
        whole = _Scorer(robot, plate_path, tool, Motion(), None, up, step=step).scores(us)
        assert np.isfinite(whole).all() and (whole > 0).any() and (whole < 0).any()
        for p in range(plate_path.n_passes):
            rows = plate_path.pass_index == p
            one = dataclasses.replace(plate_path, position=plate_path.position[rows],
                                      laser_dir=plate_path.laser_dir[rows], beam_axis=plate_path.beam_axis[rows],
                                      pass_index=np.zeros(int(rows.sum()), dtype=np.int64),
                                      segment_index=plate_path.segment_index[rows], on_part=None, patch_index=None)
            centre = _Scorer(robot, plate_path, tool, Motion(), None, up).centre  # the same placements
            alone = _Scorer(robot, one, tool, Motion(), None, up, step=step, centre=centre)
            np.testing.assert_allclose(alone.scores(us)[:, 0], whole[:, p], atol=1e-12)
    assert coarse_step(plate_path) == SAMPLE_STEP  # a short path: searched on its full sample
    long = dataclasses.replace(plate_path, position=plate_path.position * 8.0)
    assert coarse_step(long) > SAMPLE_STEP


def test_the_screen_on_the_runs_ends_rejects_no_placement_the_full_sample_reaches(plate_path):
    """The search's first look at a placement, on the runs' ends alone: every placement that
    reaches every pass on the full sample reaches them on its ends too, at scores no lower;
    so screening first loses no feasible placement. It is far fewer samples."""
    from postproc.robot.placement import _Scorer
    from postproc.robot.sobol import sobol3

    robot = load_robot("rv-7frl")
    tool = tool_for(robot)
    up = np.array([0.0, 0.0, 1.0])
    lower = np.array([0.1 * robot.reach, robot.closed.shoulder - robot.reach, -np.pi])
    upper = np.array([1.1 * robot.reach, robot.closed.shoulder + 0.5 * robot.reach, np.pi])
    us = lower + sobol3(0, 256) * (upper - lower)
    full = _Scorer(robot, plate_path, tool, Motion(), None, up)
    ends = _Scorer(robot, plate_path, tool, Motion(), None, up, ends=True)
    assert ends.n_points < full.n_points / 4
    a, b = full.scores(us), ends.scores(us)
    feasible = a.min(axis=1) > 0
    assert 0 < feasible.sum() < (b.min(axis=1) > 0).sum() < len(us)  # the screen passes more, not all
    assert (b.min(axis=1)[feasible] > 0).all()
    assert (b[feasible] >= a[feasible] - 1e-12).all()

def test_the_screen_changes_no_outcome_where_few_placements_reach_the_path(plate_path, monkeypatch):
    """The plate 3× larger on the small arm: no placement reaches every pass, so the local
    searches start from placements that do not, and the failure names passes. Those are
    ranked as without the screen: the same placements tried, the same passes named."""
    import dataclasses

    import postproc.robot.placement as placement

    robot = load_robot("rv-4fr")
    init = placement._Scorer.__init__

    def outcome(path, screen: bool):
        monkeypatch.setattr(placement._Scorer, "__init__",
                            lambda self, *a, ends=False, **k: init(self, *a, ends=ends and screen, **k))
        try:
            found, _ = place_part(robot, path, tool_for(robot))
            return np.round(found.u, 9).tolist(), found.tried, found.feasible
        except placement.PlacementError as exc:
            return exc.unreachable, str(exc)

    big = dataclasses.replace(plate_path, position=plate_path.position * 3.0)
    screened = outcome(big, True)
    assert screened[0] and "no placement reaches every pass at once" in screened[1]  # passes named
    assert screened == outcome(big, False)


def test_a_part_beyond_reach_from_any_placement_fails_at_once_saying_so(plate_path):
    """The plate 15× larger: no pass is within reach of any placement; the search says so
    (``nothing``: no remedy of the path is tried) after its first round."""
    import dataclasses

    from postproc.robot.placement import GLOBAL_POINTS, PlacementError

    robot = load_robot("rv-4fr")
    huge = dataclasses.replace(plate_path, position=plate_path.position * 15.0)
    with pytest.raises(PlacementError, match="beyond this robot's reach") as info:
        place_part(robot, huge, tool_for(robot))
    assert info.value.nothing and set(info.value.unreachable) == set(range(huge.n_passes))
    tried = int(re.search(r"\((\d+) placements tried\)", str(info.value)).group(1))
    assert tried < 2 * GLOBAL_POINTS  # no second, denser round


def test_a_part_partly_beyond_reach_names_the_passes_of_the_placement_reaching_most():
    """A plate 0.9 m long on the small arm: no placement reaches its five passes. The failure
    names the passes left out where the most are reached (there, every other pass is reached:
    leaving those out, that placement is taken at once), not those of the placement whose
    worst pass is least out of reach (which reached one pass of five). No placement of the
    first round came within a quarter of the passes: no second, denser round."""
    from postproc.robot.placement import GLOBAL_POINTS, PlacementError, _Scorer

    robot = load_robot("rv-4fr")
    surf = select_surface(plane(width=0.3, height=0.9, n=31, m=31))
    path = isovscan(surf, flatten(surf), ZEPHYR, 0.06545)
    assert path.n_passes == 5
    with pytest.raises(PlacementError, match="no placement reaches every pass at once") as info:
        place_part(robot, path, tool_for(robot))
    exc = info.value
    fine = _Scorer(robot, path, tool_for(robot), Motion(), None, np.array([0.0, 0.0, 1.0]))
    reached = fine.scores(exc.placed[None])[0] > 0
    assert sorted(exc.unreachable) == np.flatnonzero(~reached).tolist()
    assert reached.sum() >= 3
    tried = int(re.search(r"the best of (\d+) tried", str(exc)).group(1))
    assert tried < 2 * GLOBAL_POINTS


def test_the_placement_search_sobol_points_are_scipys():
    """The placement search draws scipy's unscrambled Sobol points without importing
    scipy.stats: the same points, continued across draws."""
    from scipy.stats import qmc

    from postproc.robot.sobol import sobol3

    ref = qmc.Sobol(3, scramble=False)
    first, then = ref.random(512), ref.random(2048)
    np.testing.assert_array_equal(sobol3(0, 512), first)
    np.testing.assert_array_equal(sobol3(512, 2048), then)


def test_the_global_search_stops_once_enough_placements_reach_every_pass(monkeypatch):
    """A 500 × 350 mm plate on two robots: many placements reach it, so the global round
    stops after its first chunks of Sobol points (fewer placements scored), and the local
    searches from the best of those find a placement as good as the whole round's (its worst
    margin, below the local search's 45° cap here, within 1°)."""
    import postproc.robot.placement as placement

    surf = select_surface(plane(width=0.5, height=0.35, n=31, m=21))
    path = isovscan(surf, flatten(surf), ZEPHYR, 0.06545)

    def worst(jp):
        return min(float(jp.limit_margin.min()), float(jp.wrist.min()))

    for model in ("rv-7frl", "kr6-r900-sixx"):
        robot = load_robot(model)
        tool = tool_for(robot)
        monkeypatch.setattr(placement, "FEASIBLE_ENOUGH", 32)
        early, jp = place_part(robot, path, tool)
        monkeypatch.setattr(placement, "FEASIBLE_ENOUGH", 10**9)  # every Sobol point of the round
        whole, jp_whole = place_part(robot, path, tool)
        assert early.tried <= whole.tried - placement.GLOBAL_CHUNK, model
        assert worst(jp_whole) < placement.LOCAL_CAP, model  # the comparison means something
        assert worst(jp) >= worst(jp_whole) - math.radians(1.0), model


def test_a_pass_partly_out_of_reach_keeps_the_pieces_the_robot_reaches():
    """The 0.9 m plate on the small arm: at the placement the failure names, each pass it
    leaves out is partly within reach. The pieces it says the robot reaches there solve on
    their own (one configuration each, within the limits, the via poses too), and they are a
    good share of those passes; rows of the other passes are all kept."""
    import dataclasses

    from postproc.robot.placement import PlacementError, _Scorer
    from postproc.robot.reach import PIECE_MIN

    robot = load_robot("rv-4fr")
    surf = select_surface(plane(width=0.3, height=0.9, n=31, m=31))
    path = isovscan(surf, flatten(surf), ZEPHYR, 0.06545)
    with pytest.raises(PlacementError) as info:
        place_part(robot, path, tool_for(robot))
    exc = info.value
    named = np.isin(path.pass_index, exc.unreachable)
    assert exc.reached is not None and exc.reached[~named].all()
    kept = exc.reached & named
    assert 0.3 * named.sum() < kept.sum() < named.sum()
    rows = np.flatnonzero(exc.reached)
    pas = path.pass_index[rows]
    count = np.cumsum(np.r_[True, (np.diff(pas) != 0) | (np.diff(rows) != 1)]) - 1  # a piece per gap
    pieces = dataclasses.replace(
        path, position=path.position[rows], laser_dir=path.laser_dir[rows], beam_axis=path.beam_axis[rows],
        pass_index=pas, segment_index=count - count[np.searchsorted(pas, pas)])
    for p in exc.unreachable:  # each piece at least PIECE_MIN long
        for s in np.unique(pieces.segment_index[pieces.pass_index == p]):
            pts = pieces.position[(pieces.pass_index == p) & (pieces.segment_index == s)]
            assert np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() >= PIECE_MIN - 1e-9
    fine = _Scorer(robot, path, tool_for(robot), Motion(), None, np.array([0.0, 0.0, 1.0]))
    for p in exc.unreachable:  # each pass's pieces alone (the crossings between passes are the solver's)
        one = pieces.pass_index == p
        alone = dataclasses.replace(pieces, position=pieces.position[one], laser_dir=pieces.laser_dir[one],
                                    beam_axis=pieces.beam_axis[one], pass_index=np.zeros(one.sum(), np.int64),
                                    segment_index=pieces.segment_index[one])
        jp = solve_path(robot, alone, fine.placed(exc.placed), tool_for(robot), Motion())
        assert np.isfinite(jp.q).all()


def test_an_arm_without_a_closed_form_ik_is_placed_on_the_grid(plate_path):
    """The UR-like test arm (numeric IK only): the plate is placed at one of the grid's
    positions, and the joints there reproduce the TCP poses."""
    robot = load_robot(REPO / "tests" / "data" / "ur_like")
    assert robot.closed is None
    tool = tool_for(robot)
    placement, jp = place_part(robot, plate_path, tool)
    assert 1 <= placement.feasible <= placement.tried <= 40 and "turned" in placement.description
    np.testing.assert_allclose(robot.fk(jp.q) @ tool, tcp_poses(plate_path, placement.part_pose), atol=1e-6)
