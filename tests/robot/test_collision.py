"""Collision safety: the bodies, the conservative advancement, the planner's remedies (the
scanner leans away from a post, a crossing rises over it), the report and ``check``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from postproc.model import Mesh, Scanner, ScanPath
from postproc.robot.arm import load_robot
from postproc.robot.bodies import robot_bodies, tool_bodies
from postproc.robot.collision import Scene, check_samples
from postproc.robot.housing import housing_clear

from conftest import REPO, SHARED, plane

#: the issue's test part: a 250 × 180 × 10 mm plate, a post R 15 mm, 120 mm tall, at its middle
POST_AXIS = (125.0, 90.0)
TWO_BOX = """[scanner]
name = "two-box test scanner"
standoff_mm = 60.0
laser_width_mm = 77.0
distance_min_mm = 35.0
distance_max_mm = 79.0
fov_depth_mm = 115.0
overlap = 0.15
frame_rate_hz = 30.0
line_pitch_mm = 1.0

[[scanner.body]]
center_mm = [0.0, 0.0, -100.0]
size_mm = [70.0, 110.0, 200.0]

[[scanner.body]]
center_mm = [0.0, 70.0, -150.0]
size_mm = [40.0, 30.0, 80.0]
"""
TWO_BOX_BODY = [((0.0, 0.0, -0.100), (0.070, 0.110, 0.200)), ((0.0, 0.070, -0.150), (0.040, 0.030, 0.080))]


def post_plate():
    """The plate with its post (trimesh, mm)."""
    import manifold3d as m3d
    import trimesh

    part = m3d.Manifold.cube((250.0, 180.0, 10.0))
    part = part + m3d.Manifold.cylinder(120.0, 15.0, 15.0, 64).translate((*POST_AXIS, 10.0))
    mesh = part.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts))


@pytest.fixture(scope="module")
def post(tmp_path_factory):
    """(the plate with its post as STL, the two-box scanner TOML)."""
    folder = tmp_path_factory.mktemp("post")
    post_plate().export(folder / "post.stl")
    (folder / "two_box.toml").write_text(TWO_BOX)
    return folder / "post.stl", folder / "two_box.toml"


def test_every_shipped_robot_has_a_collision_model_clear_of_itself_at_home():
    for model in ("rv-7frl", "rv-4fr", "kr6-r900-sixx", "kr16-2", "irb120", "lrmate200id", "ur5e"):
        robot = load_robot(model)
        bodies = robot_bodies(robot)
        assert {b.link for b in bodies} >= {0, 1, 2, 3, 4, 5}, model
        assert all(b.radius > 0.01 for b in bodies)


def _inside(body, pts: np.ndarray) -> np.ndarray:
    """(n,) whether points (n, 3), in the body's link frame, are inside the body, within the
    0.2 mm that collision.yaml's numbers, rounded to 0.1 mm, may fall short by."""
    local = (pts - body.pose[:3, 3]) @ body.pose[:3, :3]
    if body.kind == "box":
        return (np.abs(local) <= 0.5 * np.asarray(body.dims) + 2e-4).all(axis=1)
    r, length = body.dims
    z = np.clip(local[:, 2], -0.5 * length, 0.5 * length)
    return np.hypot(np.hypot(local[:, 0], local[:, 1]), local[:, 2] - z) <= r + 2e-4


@pytest.mark.skipif(not (SHARED / "robot-reference").is_dir(), reason="../shared/robot-reference is not here")
@pytest.mark.parametrize("model", ["rv-7frl", "rv-4fr", "kr6-r900-sixx", "kr16-2", "irb120"])
def test_the_fitted_bodies_hold_the_whole_collision_mesh_not_only_its_vertices(model):
    """Points on the faces of each link's published collision mesh, not only its vertices (a
    cylinder's mesh has vertices at its ends only), are inside the link's bodies."""
    import sys

    import trimesh

    sys.path.insert(0, str(REPO / "robots"))
    import make_collision as mc

    folder, urdf, meshes = mc.MODELS[model]
    src = SHARED / "robot-reference" / folder
    ref = mc.link_frames(src / urdf, [m[1] for m in meshes], mc.BASES.get(model))
    robot = load_robot(model)
    ours = mc.link_frames(robot.folder / "robot.urdf", [m[2] for m in meshes])
    placed = mc.mesh_origins(src / urdf)
    bodies = robot_bodies(robot)
    names = ["base"] + [f"link_{i}" for i in range(1, 7)]
    for mesh_file, ref_link, our_link in meshes:
        mesh = trimesh.load(src / "collision" / mesh_file, force="mesh")
        pts, _ = trimesh.sample.sample_surface(mesh, 4000, seed=1)
        to_ours = np.linalg.solve(ours[our_link], ref[ref_link] @ placed.get(ref_link, np.eye(4)))
        pts = pts @ to_ours[:3, :3].T + to_ours[:3, 3]
        held = np.zeros(len(pts), dtype=bool)
        for b in bodies:
            if b.link == names.index(our_link):
                held |= _inside(b, pts)
        assert held.all(), f"{model} {our_link}: {int((~held).sum())} of {len(pts)} surface points outside"


@pytest.mark.parametrize("model", ["rv-7frl", "kr16-2", "irb120"])
def test_the_placement_proxy_holds_the_arm_bodies_corners(model):
    """The placement search's keep-out turns the corners of the upper arm's and the forearm's
    bodies' bounding boxes with joints 1, 2 and 3: at any joints they hold Pinocchio's FK of
    the bodies' corners (exactly where a box is square to its link; the lowest at most 50 mm
    below where one is turned), in the base frame."""
    import pinocchio as pin

    from postproc.pipeline.solve import _arm_corners, _body_corners

    robot = load_robot(model)
    opw = robot.opw
    upper, fore = _arm_corners(robot)
    assert len(upper) == 8 and len(fore) == 8
    data = robot.model.createData()
    for q in np.random.default_rng(1).uniform(-2.0, 2.0, (10, 6)):
        pin.framesForwardKinematics(robot.model, data, q)
        t = q * opw.sign + opw.offset
        elbow = (opw.a1 + opw.c2 * math.sin(t[1]), opw.c1 + opw.c2 * math.cos(t[1]))
        for link, pts, (jx, jz), turn in ((2, upper, (opw.a1, opw.c1), t[1]), (3, fore, elbow, t[1] + t[2])):
            frame = data.oMf[robot.model.getFrameId(f"link_{link}")].homogeneous
            true = np.vstack([_body_corners(b) @ frame[:3, :3].T + frame[:3, 3]
                              for b in robot_bodies(robot) if b.link == link])
            x = jx + pts[:, 1] * math.sin(turn) + pts[:, 0] * math.cos(turn)
            z = jz + pts[:, 1] * math.cos(turn) - pts[:, 0] * math.sin(turn)
            side = opw.b + pts[:, 2]
            c, s = math.cos(t[0]), math.sin(t[0])
            got = np.stack([c * x - s * side, s * x + c * side, z], -1)
            assert true[:, 2].min() - 0.05 <= got[:, 2].min() <= true[:, 2].min() + 1e-9, (link, q)
            # every true corner within the turned box the proxy's corners span
            axes = np.stack([got[4] - got[0], got[2] - got[0], got[1] - got[0]])  # across, along, sideways
            rel = (true - got[0]) @ axes.T / (axes * axes).sum(axis=1)
            assert (rel > -1e-9).all() and (rel < 1 + 1e-9).all(), (link, q)


def _plate_scene(robot, tool, part_pose, scanner=Scanner()):
    from postproc.robot.cell import translation

    mesh = plane(0.3, 0.2)
    v = mesh.vertices @ part_pose[:3, :3].T + part_pose[:3, 3]
    up = part_pose[:3, :3] @ np.array([0.0, 0.0, 1.0])
    bodies = robot_bodies(robot) + tool_bodies(tool @ translation(0, 0, -scanner.standoff), scanner)
    return Scene(robot, bodies, (v, mesh.faces), up, float((v @ up).min()))


def _down_at(robot, tool, point: np.ndarray) -> np.ndarray:
    """Joint values with the TCP at ``point`` (base frame), beam straight down."""
    from postproc.robot import opw

    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])
    target[:3, 3] = point
    q = opw.ik(robot.opw, (target @ np.linalg.inv(tool))[None])[0]
    ok = q[~np.isnan(q).any(axis=1)]
    inside = ok[((ok >= robot.limits.lower) & (ok <= robot.limits.upper)).all(axis=1)]
    return inside[np.argmin(np.abs(inside - robot.home).sum(axis=1))]  # the branch nearest home


@pytest.mark.parametrize("model", ["rv-7frl", "rv-4fr", "kr6-r900-sixx", "kr16-2", "irb120"])
def test_housing_over_a_plate_is_the_standoff_away(model):
    """Beam straight down over a plate: the housing's front face is at C0, d* = 60 mm above
    it, on every robot (the scanner rides on the flange, not on the last link's frame);
    nothing else of the arm comes nearer."""
    from postproc.robot.cell import default_mount, translation

    robot = load_robot(model)
    tool = default_mount(robot.dialect == "krl") @ translation(0, 0, 0.060)
    x0 = 0.55 * robot.reach  # in front of the arm, within its reach
    part_pose = translation(x0, -0.1, 0.25 * robot.reach)
    scene = _plate_scene(robot, tool, part_pose)
    z = part_pose[2, 3]
    q = np.stack([_down_at(robot, tool, np.array([x0 + x, 0.0, z])) for x in np.linspace(0.05, 0.15, 40)])
    found = check_samples(scene, q, 0.005)
    assert found.smallest.first == "scanner housing" and found.smallest.second in ("part", "table")
    # a lower bound within max(1 mm, 10 %) (every sample is as near here: a few are made exact)
    assert 0.9 * 0.060 - 1e-9 <= found.smallest.distance <= 0.060 + 2e-4
    assert scene.exact(q[found.smallest.index], "scanner housing", "part") == pytest.approx(0.060, abs=2e-4)
    assert not found.below
    assert found.evaluated < len(q)  # far from the part: samples skipped


def test_the_housing_bound_over_a_finely_meshed_sheet_is_within_the_tolerance():
    """Over a wavy 48k-face sheet (where the bound comes from the points spread over it, not
    from a BVH query) the housing's distance bound is below the exact distance and within
    max(1 mm, 10 %) of it, from 3 mm to 150 mm off."""
    from postproc.robot.cell import default_mount, translation
    from postproc.robot.collision import _transform

    from conftest import wavy

    robot = load_robot("rv-7frl")
    tool = default_mount(False) @ translation(0, 0, 0.060)
    mesh = wavy()
    part_pose = translation(0.45, -0.1, 0.2)
    v = mesh.vertices @ part_pose[:3, :3].T + part_pose[:3, 3]
    bodies = robot_bodies(robot) + tool_bodies(tool @ translation(0, 0, -0.060), Scanner())
    scene = Scene(robot, bodies, (v, mesh.faces), np.array([0.0, 0.0, 1.0]), float(v[:, 2].min()))
    k = [b.name for b in bodies].index("scanner housing")
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(40):
        x, y = 0.45 + rng.uniform(0.05, 0.25), -0.1 + rng.uniform(0.05, 0.15)
        z = 0.2 + rng.uniform(-0.03, 0.10)  # the TCP (C0 is 60 mm above it) over the waves (±24 mm)
        q = _down_at(robot, tool, np.array([x, y, z]))
        poses = scene.poses(q)
        exact = scene.exact(q, "scanner housing", "part")
        if not 0.003 <= exact <= 0.15:
            continue
        got = scene._to_part(k, poses[k], _transform(poses[k]))
        assert exact - max(1e-3, 0.1 * exact) <= got <= exact
        checked += 1
    assert checked >= 20


def test_the_cheap_bounds_of_the_bodies_hold_and_are_within_the_tolerance_on_a_large_cloud():
    """The bounds of the bodies' centres from the coarse-to-fine clouds (a cloud of more than
    ``CLOUD_DIRECT`` points) are below the exact distance to the part and within max(1 mm, 10 %)
    of a body's distance (its radius off), or the finest cloud's spread, from 5 mm to 0.4 m off."""
    import coal

    from postproc.robot.cell import translation
    from postproc.robot.collision import CLOUD_DIRECT

    from conftest import wavy

    robot = load_robot("rv-7frl")
    mesh = wavy()
    v = mesh.vertices + np.array([0.45, -0.1, 0.2])
    bodies = robot_bodies(robot) + tool_bodies(translation(0, 0, 0.1), Scanner())
    scene = Scene(robot, bodies, (v, mesh.faces), np.array([0.0, 0.0, 1.0]), float(v[:, 2].min()))
    assert scene.cloud.n > CLOUD_DIRECT and len(scene.levels) >= 3
    rng = np.random.default_rng(2)
    lo, hi = v.min(axis=0), v.max(axis=0)
    centres = rng.uniform(lo - 0.1, hi + 0.1, size=(60, 3))
    centres[:, 2] = hi[2] + rng.uniform(0.005, 0.4, size=60)
    dot, request = coal.Sphere(1e-9), coal.DistanceRequest()
    for radius in (0.0, 0.05):
        scene._radii = np.full(len(centres), radius)
        got = scene._centre_bounds(centres)
        for c, g in zip(centres, got):
            t = coal.Transform3s()
            t.setTranslation(c)
            exact = coal.distance(dot, t, scene.part, scene.identity, request, coal.DistanceResult())
            assert g <= exact + 1e-9
            assert g >= exact - max(1e-3, 0.1 * max(exact - radius, 0.0), scene.spread) - 1e-9


def test_conservative_advancement_does_not_step_over_a_thin_wall():
    """The scanner sweeps through a 0-thick wall standing on the plate: the check finds the
    contact though it evaluates few of the samples, and its smallest distance is the exact
    smallest over every sample."""
    from postproc.robot.cell import default_mount, translation

    robot = load_robot("rv-7frl")
    tool = default_mount(False) @ translation(0, 0, 0.060)
    wall = Mesh(vertices=np.array([[0.60, -0.3, 0.2], [0.60, 0.3, 0.2], [0.60, 0.3, 0.5], [0.60, -0.3, 0.5]]),
                faces=np.array([[0, 1, 2], [0, 2, 3]]))
    bodies = robot_bodies(robot) + tool_bodies(tool @ translation(0, 0, -0.060), Scanner())
    scene = Scene(robot, bodies, (wall.vertices, wall.faces), np.array([0.0, 0.0, 1.0]), 0.0)
    q = np.stack([_down_at(robot, tool, np.array([x, 0.0, 0.25])) for x in np.linspace(0.45, 0.75, 400)])
    found = check_samples(scene, q, 0.005)
    assert found.below and found.smallest.distance <= 0.0
    assert found.evaluated < len(q)
    # far from the wall the bound holds: compared with exact distances at every sample
    q_far = q[:120]
    got = check_samples(scene, q_far, 0.005)
    exact = min(scene.exact(qi, got.smallest.first, "part") for qi in q_far)
    assert got.smallest.distance >= exact - 1e-9
    assert got.smallest.distance <= exact + max(1e-3, 0.1 * exact)
    # asked only whether anything comes nearer than the clearance (the placement search): the
    # same samples found below it, with longer steps, each with a lower bound on its distance
    # (confirmed by a collision query, not made exact)
    yes_no = check_samples(scene, q, 0.005, smallest=False)
    assert [i for i, _ in yes_no.below] == [i for i, _ in found.below]
    for (i, c), (_, e) in zip(yes_no.below, found.below):
        assert c.distance <= e.distance + 1e-12 and c.distance < 0.005 and (c.first, c.second) == (e.first, e.second)
    assert yes_no.evaluated < found.evaluated
    # in groups (the placement's passes): a group found too near is passed over after its
    # first sample too near; the next group is checked again
    half = np.repeat([0, 1], [200, 200])
    grouped = check_samples(scene, q, 0.005, smallest=False, groups=half)
    hit = sorted({int(half[i]) for i, _ in yes_no.below})
    assert [int(half[i]) for i, _ in grouped.below] == hit  # one sample of each group too near
    assert grouped.below[0][0] == yes_no.below[0][0] and grouped.evaluated < yes_no.evaluated
    assert [i for i, _ in check_samples(scene, q_far, 0.005, smallest=False).below] == [i for i, _ in got.below]


def test_housing_check_holds_both_ways_round_an_asymmetric_housing():
    """The robot may turn the scanner half a turn about the beam: a housing box off to one side
    is checked on both sides."""
    def wall(y):  # a wall across world y = const
        return Mesh(vertices=np.array([[-0.05, y, 0.0], [0.05, y, 0.0], [0.05, y, 0.3], [-0.05, y, 0.3]]),
                    faces=np.array([[0, 1, 2], [0, 2, 3]]))
    # beam down, laser along world x: the scanner's y is world −y, so the box (scanner +y
    # 70 mm, 40 mm wide) is at world y −90..−50 mm, 90..130 mm up; turned, at +50..+90 mm
    side = (((0.0, 0.07, -0.05), (0.04, 0.04, 0.04)),)
    down, x = np.array([[0.0, 0.0, -1.0]]), np.array([[1.0, 0.0, 0.0]])
    near = wall(0.093)  # 3 mm from the turned box, 143 mm from the box as it is
    clear = housing_clear(near.vertices, near.faces, side, 0.060, 0.005)
    assert not clear(np.zeros((1, 3)), down, x) and not clear(np.zeros((1, 3)), down, -x)
    far = wall(0.2)
    clear = housing_clear(far.vertices, far.faces, side, 0.060, 0.005)
    assert clear(np.zeros((1, 3)), down, x) and clear(np.zeros((1, 3)), down, -x)


def test_a_crossing_beside_a_post_rises_for_the_housing():
    """Two runs of one patch, the straight crossing between them 40 mm beside the post: the
    scanner origin's line misses it, the housing (110 mm across) does not, so it rises."""
    from postproc.robot.links import backoffs

    tm = post_plate()
    part = Mesh(vertices=np.asarray(tm.vertices) * 1e-3, faces=np.asarray(tm.faces))
    y = POST_AXIS[1] * 1e-3 - 0.040
    pos = np.array([[0.02, y, 0.01], [0.06, y, 0.01], [0.20, y, 0.01], [0.24, y, 0.01]])
    n = len(pos)
    path = ScanPath(position=pos, laser_dir=np.tile([0.0, 1.0, 0.0], (n, 1)),
                    beam_axis=np.tile([0.0, 0.0, -1.0], (n, 1)), pass_index=np.zeros(n, np.int64),
                    segment_index=np.array([0, 0, 1, 1]), strategy="isovscan", pass_interval=0.065,
                    laser_width=0.077, standoff=0.060)
    up, top = np.array([0.0, 0.0, 1.0]), 0.130
    bare = backoffs(path, up, top, 0.05, 0.05, mesh=part)
    housed = backoffs(path, up, top, 0.05, 0.05, mesh=part, body=Scanner().body, keep=0.008)
    assert len(bare[0].after) == 1 and len(bare[1].before) == 1  # no rise for the origin alone
    assert len(housed[0].after) == 2 and housed[0].after[1][1] > 0.05  # rises for the housing


@pytest.fixture(scope="module")
def post_job(post, tmp_path_factory):
    """The main command on the plate with its post, two-box scanner, --view 0,0,1, MELFA:
    (exit code, stderr, folder with P.prg, r.json, t.csv, cell.toml)."""
    import contextlib
    import io

    from postproc.cli import main

    part, scanner = post
    folder = tmp_path_factory.mktemp("post_job")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main([str(part), "--robot", "melfa", "--view", "0,0,1", "--scanner", str(scanner), "--orientation", "normal",
                     "-o", str(folder / "P.prg"), "--report", str(folder / "r.json"),
                     "--trajectory", str(folder / "t.csv"), "--save-cell", str(folder / "cell.toml")])
    return code, err.getvalue(), folder


def test_the_scanner_leans_off_the_post_and_the_replay_keeps_it_clear(post, post_job):
    """The issue's check: the program is written, the replayed housing stays 1 mm and more from
    the part and above the table, the plate beyond 45 mm of the post's axis is 90 % digitized
    and more, and the reported smallest clearance is not above the replay's plus 1 mm."""
    from replay import housing_clearance, replay

    part, _ = post
    code, err, folder = post_job
    assert code == 0, err
    r = json.loads((folder / "r.json").read_text())
    h = housing_clearance(part, "mm", folder / "t.csv", folder / "r.json", TWO_BOX_BODY, 0.060, spacing=1e-3)
    assert h["min_mm"] is not None and h["min_mm"] >= 1.0 and h["table_mm"] >= 1.0
    assert r["min_clearance_mm"] <= h["min_mm"] + 1.0
    assert r["min_clearance_mm"] >= r["clearance_mm"] == 5.0
    assert r["uncovered_area_mm2"].get("collision", 0) > 0  # what no lean clears is left out

    def far(p):
        return np.hypot(p[:, 0] - POST_AXIS[0] * 1e-3, p[:, 1] - POST_AXIS[1] * 1e-3) > 0.045
    got = replay(part, "mm", folder / "t.csv", folder / "r.json", cone=30.0, where=far)
    assert got["coverage"] >= 0.90
    assert "clearance" in err


def test_check_passes_the_program_and_fails_a_position_moved_onto_the_post(post, post_job, tmp_path, cli):
    """``check`` with the saved cell: the program as written passes the collision check; with
    one scan position moved onto the post it exits 1 naming that position and the bodies."""
    import re
    import shutil

    part, scanner = post
    code, err, folder = post_job
    assert code == 0, err
    ok = cli("check", folder / "P.prg", "--robot", "melfa", "--part", part, "--cell", folder / "cell.toml",
             "--scanner", scanner, "--report", tmp_path / "ok.json")
    assert ok.code == 0, ok.err
    rep = json.loads((tmp_path / "ok.json").read_text())
    assert rep["min_clearance_mm"] >= 5.0 and "collisions" in ok.err
    # move a scan position (the middle of the Mvs positions) onto the post's axis
    pose = json.loads((folder / "r.json").read_text())["part_pose"]
    axis = np.array(pose)[:3, :3] @ np.array([*POST_AXIS, 10.0]) + np.array(pose)[:3, 3]
    text = (folder / "P.prg").read_text()
    names = re.findall(r"^\d+ Mvs (P\d+)", text, flags=re.M)
    name = names[len(names) // 2]
    line = re.search(rf"^{name}=\(([-\d.]+),([-\d.]+),", text, flags=re.M)
    edited = text.replace(line.group(0), f"{name}=({axis[0]:.3f},{axis[1]:.3f},")
    shutil.copy(folder / "P.prg", tmp_path / "P.prg")
    (tmp_path / "P.prg").write_text(edited)
    bad = cli("check", tmp_path / "P.prg", "--robot", "melfa", "--part", part, "--cell", folder / "cell.toml",
              "--scanner", scanner)
    assert bad.code == 1
    failed = [ln for ln in bad.err.splitlines() if "FAILED" in ln]
    assert any(f" {name} (" in ln and "penetrates the part" in ln for ln in failed), bad.err


def test_saved_cell_reproduces_the_placement(post, post_job, tmp_path, cli):
    """--save-cell writes the placement as place = "fixed": the same program from it."""
    part, scanner = post
    code, err, folder = post_job
    again = cli(part, "--robot", "melfa", "--view", "0,0,1", "--scanner", scanner, "--cell", folder / "cell.toml",
                "--orientation", "normal", "-o", tmp_path / "P.prg")
    assert again.code == 0, again.err
    assert "placed as the cell file says" in again.err or "cell" in again.err
    a = [ln for ln in (folder / "P.prg").read_text().splitlines() if ln.startswith("P")]
    b = [ln for ln in (tmp_path / "P.prg").read_text().splitlines() if ln.startswith("P")]
    assert a == b


def test_without_the_remedies_the_housing_would_hit_the_post(post):
    """The same plan with no housing to avoid: its points put the two-box housing into the post."""
    import dataclasses

    from postproc.config import load_scanner
    from postproc.geometry.mesh import load_mesh
    from postproc.pipeline import PlanSettings, plan_file

    part, scanner_file = post
    scanner = load_scanner(scanner_file)
    bare = plan_file(part, PlanSettings(scanner=dataclasses.replace(scanner, body=()), view=(0.0, 0.0, 1.0)))
    mesh = load_mesh(part)
    clear = housing_clear(mesh.vertices, mesh.faces, scanner.body, scanner.standoff, 0.0)
    assert not clear(bare.path.position, bare.path.beam_axis, bare.path.laser_dir).all()
    planned = plan_file(part, PlanSettings(scanner=scanner, view=(0.0, 0.0, 1.0)))
    assert clear(planned.path.position, planned.path.beam_axis, planned.path.laser_dir).all()
    leaned = np.degrees(np.arccos(np.clip(-planned.path.beam_axis[:, 2], -1, 1)))
    assert leaned.max() > 5.0  # leaning away is what keeps most of it


def test_a_scan_past_a_wall_leans_away_from_it(tmp_path):
    """A plate with a 100 mm wall along one long side: the passes beside it would put the
    housing into the wall; planned, the scanner leans away and stays clear, and most of the
    strip beside the wall is still scanned."""
    import dataclasses

    import manifold3d as m3d
    import trimesh

    from postproc.config import load_scanner
    from postproc.geometry.mesh import load_mesh
    from postproc.pipeline import PlanSettings, plan_file, simulate_plan

    part = m3d.Manifold.cube((250.0, 180.0, 10.0)) + m3d.Manifold.cube((250.0, 10.0, 100.0)).translate((0, 170.0, 10.0))
    mesh = part.to_mesh()
    path = tmp_path / "wall.stl"
    trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)).export(path)
    (tmp_path / "s.toml").write_text(TWO_BOX)
    scanner = load_scanner(tmp_path / "s.toml")
    view = (0.0, 0.0, 1.0)
    bare = plan_file(path, PlanSettings(scanner=dataclasses.replace(scanner, body=()), view=view, max_angle=0.5))
    m = load_mesh(path)
    clear = housing_clear(m.vertices, m.faces, scanner.body, scanner.standoff, 0.0)
    assert not clear(bare.path.position, bare.path.beam_axis, bare.path.laser_dir).all()
    plan = plan_file(path, PlanSettings(scanner=scanner, view=view, max_angle=0.5))
    assert clear(plan.path.position, plan.path.beam_axis, plan.path.laser_dir).all()
    _, sim = simulate_plan(plan)
    assert sim.coverage > 0.85


class _StillRobot:
    """A stub arm for stub scenes: the flange at the origin whatever the joints."""

    @staticmethod
    def fk_fast(q):
        return np.tile(np.eye(4), (len(q), 1, 1))


def test_every_pair_near_a_sample_is_made_exact():
    """At one sample pair A's bound is the lowest (4.2 mm, exact 5.1 mm) but pair B is the one
    below the 5 mm clearance (bound 4.4 mm, exact 4.5 mm): the check reports B."""
    from postproc.robot.bodies import Body
    from postproc.robot.collision import Contact

    exact = {("a", "part"): 0.0051, ("b", "part"): 0.0045}

    class Stub:
        robot = _StillRobot()
        bodies = [Body("a", 3, "box", (0.1, 0.1, 0.1), np.eye(4), np.zeros(3), 0.1),
                  Body("b", 4, "box", (0.1, 0.1, 0.1), np.eye(4), np.zeros(3), 0.1)]

        def distances(self, q, best=math.inf, clearance=0.0, index=-1):
            return (np.array([0.0042, 0.0044]), [Contact(0.0042, index, "a", "part"), Contact(0.0044, index, "b", "part")],
                    [np.eye(4), np.eye(4)])

        def reach(self, q, poses):
            return np.ones((2, 6))

        def exact(self, q, first, second):
            return exact[(first, second)]

        def nearer(self, q, first, second, than):
            return exact[(first, second)] < than

    found = check_samples(Stub(), np.zeros((1, 6)), 0.005)
    assert found.smallest.first == "b" and found.smallest.distance == pytest.approx(0.0045)
    assert [(i, c.first) for i, c in found.below] == [(0, "b")]


def test_a_near_miss_after_a_loose_bound_below_the_clearance_is_not_stepped_over():
    """A body closing in on the part from 5.2 to 4.8 mm by less than FINE (0.5 mm) over the
    samples, its bound 1 mm loose: the first bound (4.2 mm) is below the 5 mm clearance but
    its exact distance is not; the steps from there must follow the exact distance, so the
    samples nearer than 5 mm are found (they were stepped over)."""
    from postproc.robot.bodies import Body
    from postproc.robot.collision import Contact

    s = np.linspace(0.0, 1.0, 200)
    q = np.zeros((len(s), 6))
    q[:, 0] = s * 0.0004 / 1.1  # the body's displacement bound: 1.1 × |Δq| × reach (1 m)

    def exact_at(qi):
        return 0.0052 - 0.0004 * qi[0] / (0.0004 / 1.1)

    class Stub:
        robot = _StillRobot()
        bodies = [Body("a", 3, "box", (0.1, 0.1, 0.1), np.eye(4), np.zeros(3), 0.1)]

        def distances(self, qi, best=math.inf, clearance=0.0, index=-1):
            d = exact_at(qi) - 0.001
            return np.array([d]), [Contact(d, index, "a", "part")], [np.eye(4)]

        def reach(self, qi, poses):
            return np.ones((1, 6))

        def exact(self, qi, first, second):
            return exact_at(qi)

        def nearer(self, qi, first, second, than):
            return exact_at(qi) < than

    found = check_samples(Stub(), q, 0.005)
    assert found.below, "the samples below 5 mm were stepped over"
    assert all(exact_at(q[i]) < 0.005 for i, _ in found.below)
    assert found.smallest.distance < 0.005


def test_the_placement_checks_the_moves_through_each_runs_via_poses():
    """The placement search checks, besides every fifth point of the path, the straight joint
    moves from each run's first via pose (the descent, the approach) to its first point and
    from its last point to its last via pose (the retract, the rise): they stay in the run's
    arm configuration, which no later remedy changes. Each sampled move starts and ends on a
    via or the run's end, and the approach pose is the approach distance back along the beam."""
    from postproc.model import runs_of
    from postproc.motion.linking import run_vias
    from postproc.pipeline import PlanSettings, plan_mesh, plan_robot
    from postproc.pipeline.solve import VIA_SAMPLES, _via_moves

    rp = plan_robot(plan_mesh(plane(), PlanSettings()), "rv-7frl")
    jp, approach = rp.joints, rp.cell.motion.approach
    q, passes = _via_moves(rp.robot, jp, approach)
    runs = runs_of(jp.pass_index, jp.segment_index)
    moves = q.reshape(-1, VIA_SAMPLES, 6)
    assert len(q) == len(passes) and len(moves) >= 2 * len(runs)
    np.testing.assert_allclose(np.diff(moves, 2, axis=1), 0.0, atol=1e-12)  # straight in joint space
    for k, rows in enumerate(runs):
        before, after = run_vias(rp.robot, jp, rows, jp.links[k] if jp.links else None, approach)
        mine = moves[passes[::VIA_SAMPLES] == jp.pass_index[rows[0]]]
        ends = {tuple(np.round(m[0], 9)) for m in mine} | {tuple(np.round(m[-1], 9)) for m in mine}
        for v in [*before, *after]:
            assert tuple(np.round(v.q, 9)) in ends
        assert tuple(np.round(jp.q[rows[0]], 9)) in ends and tuple(np.round(jp.q[rows[-1]], 9)) in ends
        tcp = rp.robot.fk_fast(before[-1].q[None])[0] @ rp.tool  # the approach pose, in the base frame
        first = jp.tcp[rows[0]]  # base frame
        back = first[:3, 3] - tcp[:3, 3]
        assert np.linalg.norm(back) == pytest.approx(approach, abs=1e-4)
        assert np.dot(back / np.linalg.norm(back), first[:3, 2]) == pytest.approx(1.0, abs=1e-4)  # along the beam
