"""Whole-part scanning: closed solids and scans planned in patches, one program."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from postproc.model import Mesh

from conftest import REPO, plane, write_stl

PARTS = REPO / "examples" / "parts"


@pytest.fixture(scope="module")
def block_job(block, tmp_path_factory):
    """The README's main command on the block, MELFA: (run, report, folder)."""
    from postproc.cli import main

    folder = tmp_path_factory.mktemp("job")
    argv = [str(block[0]), "--robot", "melfa", "-o", str(folder / "BLOCK.prg"), "--report",
            str(folder / "r.json"), "--trajectory", str(folder / "t.csv"), "-q"]
    code = main(argv)
    assert code == 0
    return json.loads((folder / "r.json").read_text()), folder


def _sides_area(block) -> float:
    """The block's area not facing the table (n·z > −0.2), mm²."""
    import trimesh

    mesh = trimesh.load(block[0])
    return float(mesh.area_faces[mesh.face_normals[:, 2] > -0.2].sum())


def test_block_is_planned_whole_in_patches(block, block_job):
    """Every side: the top, the boss, the pocket floor and the walls in patches, each with its
    view; the coverage of the three areas, and the area left by reason."""
    r, folder = block_job
    assert r["up"] == [0.0, 0.0, 1.0]
    assert r["coverage_of"].startswith("every face not facing the table")
    assert r["scannable_area_mm2"] == pytest.approx(_sides_area(block), rel=2e-3)
    assert r["sides_area_mm2"] == pytest.approx(r["scannable_area_mm2"], rel=2e-3)
    assert r["up_area_mm2"] == pytest.approx(block[1], rel=5e-3)
    assert block[1] < r["accessible_area_mm2"] < r["sides_area_mm2"]  # the holes' depths are not accessible
    planned = [p for p in r["patches"] if p["passes"] and not p.get("fill")]
    assert len(planned) >= 7, r["patches"]  # the top, the boss top, the pocket floor, four walls
    sideways = [p for p in planned if p["view"][2] > -0.8]  # a wall's beam leans
    assert len(sideways) >= 4
    for p in r["patches"]:
        assert set(p) >= {"faces", "area_mm2", "view", "passes", "e_lscm", "coverage"}
        assert np.linalg.norm(p["view"]) == pytest.approx(1.0, abs=1e-6) and p["view"][2] < 0.2
    assert sum(p["area_mm2"] for p in r["patches"] if not p.get("fill")) <= r["scannable_area_mm2"] * (1 + 1e-6)
    assert r["coverage_up"] >= 0.95 and r["coverage_accessible"] >= 0.85
    assert r["coverage_sides"] == pytest.approx(r["coverage"])
    missed = (1 - r["coverage"]) * r["scannable_area_mm2"]
    assert sum(r["uncovered_area_mm2"].values()) == pytest.approx(missed, abs=2.0)
    assert r["uncovered_area_mm2"]["not accessible"] > 0.5 * (r["sides_area_mm2"] - r["accessible_area_mm2"])


def test_block_replay_digitizes_what_the_report_says(block, block_job):
    """An independent forward replay of the trajectory (tests/replay.py): the reported coverage
    of the up-facing faces and of every face not facing the table is not above what the robot's
    own motion digitizes by more than 2 points, and within 3 of it."""
    from replay import replay

    r, folder = block_job
    got = replay(block[0], "mm", folder / "t.csv", folder / "r.json")
    assert got["up_area_mm2"] == pytest.approx(block[1], rel=2e-3)
    assert got["coverage"] >= 0.95
    assert r["coverage_up"] <= got["coverage"] + 0.02
    sides = replay(block[0], "mm", folder / "t.csv", folder / "r.json", cone=math.degrees(math.acos(-0.2)))
    assert sides["up_area_mm2"] == pytest.approx(r["sides_area_mm2"], rel=2e-3)
    assert sides["coverage"] >= 0.75
    assert abs(r["coverage_sides"] - sides["coverage"]) <= 0.03 and r["coverage_sides"] <= sides["coverage"] + 0.02


def test_block_program_and_trajectory_keep_the_limits(block_job, cli):
    from replay import read_trajectory

    from postproc.robot.arm import load_robot

    r, folder = block_job
    robot = load_robot("rv-7frl")
    _, q, scan = read_trajectory(folder / "t.csv")
    assert ((q >= robot.limits.lower - 1e-9) & (q <= robot.limits.upper + 1e-9)).all()
    assert scan.any() and (~scan).any()
    run = cli("check", folder / "BLOCK.prg", "--robot", "melfa")
    assert run.code == 0, run.err
    assert "ok" in run.err


def test_scanner_stays_off_the_block(block, block_job):
    """Replayed with Pinocchio FK: the scanner origin (60 mm behind the TCP) never comes nearer
    to the block than 25 mm — scanning the top it is 30 mm over the 30 mm boss, and the linking
    moves cross the boss at the clearance height (a joint-space crossing sags; it gets vias)."""
    import trimesh
    from replay import read_trajectory, tcp_poses

    r, folder = block_job
    pose = np.array(r["part_pose"])
    pose[:3, 3] *= 1e-3
    tool = np.array(r["tool_pose"])
    tool[:3, 3] *= 1e-3
    mesh = trimesh.load(block[0])
    mesh.apply_scale(1e-3)
    mesh.apply_transform(pose)
    _, q, _ = read_trajectory(folder / "t.csv")
    tcp = tcp_poses(REPO / "robots" / "rv-7frl" / "robot.urdf", q[::4], tool)
    origin = tcp[:, :3, 3] - 0.06 * tcp[:, :3, 2]
    distance = -trimesh.proximity.signed_distance(mesh, origin)  # positive outside
    assert distance.min() > 0.025


def test_scan_repairs_are_counted(cli, tmp_path):
    """A scan-like sheet with duplicated faces, a fin on a non-manifold edge and a speck of
    debris: each repair is one warning that counts it, and the plate is planned whole."""
    base = plane(width=0.2, height=0.15, n=41, m=31)
    v, f = base.vertices, base.faces
    a, b = f[100][[0, 2]]
    fin_tip = (v[a] + v[b]) / 2 + [0, 0, 0.01]
    speck = np.array([[0.5, 0.5, 0.0], [0.5005, 0.5, 0.0], [0.5, 0.5005, 0.0]])
    verts = np.vstack([v, fin_tip, speck])
    n = len(v)
    faces = np.vstack([f, f[:7], [[a, b, n]], [[n + 1, n + 2, n + 3]]])
    path = write_stl(Mesh(verts, faces), tmp_path / "scan.stl")
    run = cli("plan", path, "--report", tmp_path / "r.json", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    assert "dropped 7 duplicate faces" in run.err
    assert "1 non-manifold edges" in run.err and "dropped 1 faces" in run.err
    assert "ignored 1 small separate pieces" in run.err
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["surface_area_mm2"] == pytest.approx(200 * 150, rel=1e-6)


def test_overhang_is_scannable_but_occluded():
    """A plate with a lid on a post above it: the plate under the lid faces up (scannable)
    but no pass can be planned there (occluded); the rest of the plate is planned."""
    import manifold3d as m3d
    import trimesh

    from postproc.geometry.mesh import prepare
    from postproc.geometry.segment import segment

    part = (m3d.Manifold.cube((200.0, 150.0, 10.0)) + m3d.Manifold.cube((20.0, 20.0, 40.0)).translate((90.0, 65.0, 10.0))
            + m3d.Manifold.cube((80.0, 60.0, 5.0)).translate((60.0, 45.0, 50.0)))
    mm = part.to_mesh()
    v, f = trimesh.remesh.subdivide_to_size(np.asarray(mm.vert_properties)[:, :3], np.asarray(mm.tri_verts), 5.0)
    p = prepare(Mesh(np.asarray(v) * 1e-3, np.asarray(f, dtype=np.int64)))
    seg = segment(p, (0, 0, 1))
    centre = p.vertices[p.faces].mean(axis=1)
    under = seg.scannable & (centre[:, 2] < 0.011) & (np.abs(centre[:, 0] - 0.1) < 0.035) \
        & (np.abs(centre[:, 1] - 0.075) < 0.025)
    assert under.sum() > 50 and seg.occluded[under].all()
    assert not seg.occluded[seg.scannable & (centre[:, 2] > 0.05)].any()  # the lid's top is open
    assert len(seg.patches) >= 2


def test_split_by_normals_cuts_a_roof_at_its_ridge():
    from postproc.geometry.mesh import prepare
    from postproc.geometry.segment import split_by_normals

    n, m = 31, 21
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, m), indexing="ij")
    y = 0.2 * v - 0.1
    verts = np.stack([0.3 * u.ravel(), y.ravel(), 0.05 - np.abs(y.ravel()) * math.tan(math.radians(35))], 1)
    from conftest import grid_faces

    part = prepare(Mesh(verts, grid_faces(n, m)))
    pieces = split_by_normals(part, np.arange(len(part.faces)))
    assert len(pieces) == 2
    side = np.sign(part.vertices[part.faces].mean(axis=1)[:, 1])
    for piece in pieces:  # each piece one side of the ridge
        assert abs(side[piece].mean()) > 0.95


def test_tour_order_and_ways():
    """Four one-pass patches in a row, given out of order and one of them backwards: the tour
    visits them along the row, each entered at the end nearest the last one left."""
    from postproc.model import ScanPath
    from postproc.planning.ordering import order_patches, travel

    def one(x0: float) -> ScanPath:
        pos = np.stack([np.linspace(x0, x0 + 0.05, 11), np.zeros(11), np.zeros(11)], 1)
        return ScanPath(position=pos, laser_dir=np.tile([0, 1.0, 0], (11, 1)), beam_axis=np.tile([0, 0, -1.0], (11, 1)),
                        pass_index=np.zeros(11, dtype=np.int64), segment_index=np.zeros(11, dtype=np.int64),
                        strategy="isovscan", pass_interval=0.065, laser_width=0.077, standoff=0.06)
    paths = [one(0.3), one(0.0), one(0.1), one(0.2)]
    tour = order_patches(paths, np.array([0, 0, 1.0]))
    assert [k for k, _, _ in tour] in ([1, 2, 3, 0], [0, 3, 2, 1])
    done = [travel(paths[k], rev, back) for k, rev, back in tour]
    link = sum(np.linalg.norm(b.position[0] - a.position[-1]) for a, b in zip(done[:-1], done[1:]))
    assert link == pytest.approx(3 * 0.05, abs=1e-9)
    # travelling a boustrophedon backwards: the same points, the passes renumbered
    two = ScanPath(position=np.vstack([paths[0].position, paths[1].position[::-1]]),
                   laser_dir=np.vstack([paths[0].laser_dir] * 2), beam_axis=np.vstack([paths[0].beam_axis] * 2),
                   pass_index=np.r_[np.zeros(11), np.ones(11)].astype(np.int64), segment_index=np.zeros(22, dtype=np.int64),
                   strategy="isovscan", pass_interval=0.065, laser_width=0.077, standoff=0.06)
    back = travel(two, True, True)
    np.testing.assert_allclose(back.position, two.position[::-1])
    assert back.pass_index.tolist() == [0] * 11 + [1] * 11


def test_links_rise_to_the_clearance_between_patches():
    from postproc.model import ScanPath
    from postproc.planning.ordering import concatenate
    from postproc.robot.links import backoffs

    def one(z: float) -> ScanPath:
        pos = np.stack([np.linspace(0, 0.05, 11), np.zeros(11), np.full(11, z)], 1)
        return ScanPath(position=pos, laser_dir=np.tile([0, 1.0, 0], (11, 1)), beam_axis=np.tile([0, 0, -1.0], (11, 1)),
                        pass_index=np.zeros(11, dtype=np.int64), segment_index=np.zeros(11, dtype=np.int64),
                        strategy="isovscan", pass_interval=0.065, laser_width=0.077, standoff=0.06)
    path = concatenate([one(0.0), one(-0.04)], [0, 1])
    links = backoffs(path, np.array([0, 0, 1.0]), top=0.03, approach=0.05, clearance=0.05)
    # the scanner origin at the approach pose: 110 mm above the first patch (0.11 m), 70 mm
    # above the second; to stand 50 mm above the top (0.08 m) the first needs no rise, the
    # second (pocket) needs 0.08 − 0.07 = 0.01 m before and after it
    assert links[0].before == ((0.05, 0.0),) and links[0].after == ((0.05, 0.0),)
    assert links[1].before[0] == pytest.approx((0.05, 0.01)) and links[1].after[-1] == pytest.approx((0.05, 0.01))


def test_coverage_does_not_depend_on_the_mesh():
    """Area samples: one sheet meshed 4x finer reports the same coverage within 0.5 points,
    and a mesh whose every face is there twice the same as the mesh itself."""
    from postproc.pipeline import PlanSettings, plan_mesh, simulate_plan

    def sheet(n: int) -> Mesh:
        def fn(u, v):
            return np.stack([0.3 * u, 0.2 * v, 0.02 * np.sin(3 * u) * np.cos(2 * v)], 1)
        from conftest import grid_mesh

        return grid_mesh(fn, n=n, m=int(n * 2 / 3))
    settings = PlanSettings(pass_interval=0.085)  # gaps between the laser bands: coverage < 1
    cov = []
    for n in (61, 241):
        plan = plan_mesh(sheet(n), settings)
        cov.append(simulate_plan(plan)[1].coverage)
    assert cov[0] < 0.99 and abs(cov[0] - cov[1]) < 0.005
    base = sheet(61)
    twice = Mesh(base.vertices, np.vstack([base.faces, base.faces]))
    assert simulate_plan(plan_mesh(twice, settings))[1].coverage == pytest.approx(cov[0], abs=1e-9)


def _manifold_mesh(part) -> Mesh:
    m = part.to_mesh()
    return Mesh(np.asarray(m.vert_properties)[:, :3] * 1e-3, np.asarray(m.tri_verts, dtype=np.int64))


@pytest.mark.parametrize("shells", [False, True])
def test_passes_keep_the_scanner_out_of_a_tall_boss(shells):
    """A plate with a boss 150 mm tall (one solid, or the boss a separate closed box standing on
    the plate, faces on faces): no planned point puts the scanner origin inside the part, and
    the pass over the boss's foot is split round it."""
    import manifold3d as m3d
    import trimesh

    from postproc.pipeline import PlanSettings, plan_mesh

    plate = m3d.Manifold.cube((200.0, 160.0, 10.0))
    boss = m3d.Manifold.cube((30.0, 30.0, 150.0)).translate((85.0, 65.0, 10.0))
    if shells:
        a, b = _manifold_mesh(plate), _manifold_mesh(boss)
        mesh = Mesh(np.vstack([a.vertices, b.vertices]), np.vstack([a.faces, b.faces + len(a.vertices)]))
    else:
        mesh = _manifold_mesh(plate + boss)
    path = plan_mesh(mesh, PlanSettings()).path
    origin = path.position - path.standoff * path.beam_axis
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces)
    inside = tm.contains(origin) if not shells else \
        trimesh.Trimesh(*(lambda b: (b.vertices, b.faces))(_manifold_mesh(boss))).contains(origin)
    assert not inside.any(), (origin[inside][:3], path.pass_index[inside][:3], path.position[inside][:3])
    low = path.position[:, 2] < 0.011
    over_foot = low & (np.abs(path.position[:, 1] - 0.08) < 0.02) & (np.abs(path.position[:, 0] - 0.1) < 0.015)
    assert not over_foot.any()


def test_surface_under_an_overhang_is_left_alone(cli, tmp_path):
    """A table top 200 mm above a plate: the plate under it looks up but no scanner reaches it
    from above — occluded, and no pass goes there (the linking moves rise straight up)."""
    import manifold3d as m3d
    import trimesh

    part = (m3d.Manifold.cube((240.0, 240.0, 5.0)).translate((-20.0, -20.0, -5.0))
            + m3d.Manifold.cube((20.0, 20.0, 200.0)).translate((90.0, 90.0, 0.0))
            + m3d.Manifold.cube((200.0, 200.0, 10.0)).translate((0.0, 0.0, 200.0)))
    m = part.to_mesh()
    path = tmp_path / "table.stl"
    trimesh.Trimesh(np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts)).export(path)
    run = cli("plan", path, "--views", "up", "--up", "0,0,1", "-o", tmp_path / "p.csv", "--report",
              tmp_path / "r.json")  # as the file has it (turned over, the plate would face up)
    assert run.code == 0, run.err
    z = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 4]
    assert z.min() > 200 - 1e-6  # every pass from above on the table top
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["scannable_area_mm2"] > 200 * 200 + 20 * 40 * 2  # the plate's rim and under the top count


def test_clearance_ignores_debris_and_stray_vertices(tmp_path):
    """The part's top for the clearance height is its faces' top: a speck of debris far above
    (ignored as a separate piece) or an unused vertex changes nothing."""
    from postproc.pipeline import PlanSettings, plan_mesh, plan_robot

    box = _manifold_mesh(__import__("manifold3d").Manifold.cube((100.0, 80.0, 40.0)))
    speck = np.array([[0.05, 0.04, 0.6], [0.052, 0.04, 0.6], [0.05, 0.042, 0.6]])
    with_speck = Mesh(np.vstack([box.vertices, speck]), np.vstack([box.faces, [[len(box.vertices) + i for i in range(3)]]]))
    stray = Mesh(np.vstack([box.vertices, [[0.0, 0.0, 0.9]]]), box.faces)
    links = []
    for mesh in (box, with_speck, stray):
        rp = plan_robot(plan_mesh(mesh, PlanSettings(views="up")), "rv-7frl")
        links.append(rp.joints.links)
    assert links[0] == links[1] == links[2]


def test_a_pass_travelled_backwards_takes_its_segments_in_reverse():
    from postproc.model import ScanPath
    from postproc.planning.ordering import travel

    x = np.r_[np.linspace(0, 0.08, 5), np.linspace(0.12, 0.2, 5)]
    pos = np.stack([x, np.zeros(10), np.zeros(10)], 1)
    path = ScanPath(position=pos, laser_dir=np.tile([0, 1.0, 0], (10, 1)), beam_axis=np.tile([0, 0, -1.0], (10, 1)),
                    pass_index=np.zeros(10, dtype=np.int64), segment_index=np.r_[np.zeros(5), np.ones(5)].astype(np.int64),
                    strategy="isovscan", pass_interval=0.065, laser_width=0.077, standoff=0.06)
    back = travel(path, False, True)
    np.testing.assert_allclose(back.position[:, 0], x[::-1])
    assert back.segment_index.tolist() == [0] * 5 + [1] * 5


def test_an_open_sheet_is_turned_towards_up(cli, tmp_path):
    """A sheet wound away from +z is planned whole with --up 0,0,1 as it is without."""
    mesh = plane(n=21, m=21)
    f = write_stl(Mesh(mesh.vertices, mesh.faces[:, ::-1]), tmp_path / "down.stl")
    run = cli("plan", f, "--up", "0,0,1", "-o", tmp_path / "p.csv")
    assert run.code == 0, run.err
    data = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    assert (data[:, 10] < -0.99).all()  # looking down at it


def test_placement_takes_a_path_with_a_pass_number_missing():
    """A pass number with no point left (a whole-part plan drops some) is no constraint on the
    placement (it used to end in a numpy error)."""
    import dataclasses

    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.solve import plan_robot

    plan = plan_mesh(plane(), PlanSettings())
    p = plan.path
    assert p.n_passes >= 3
    keep = p.pass_index != 1
    gap = dataclasses.replace(p, position=p.position[keep], laser_dir=p.laser_dir[keep], beam_axis=p.beam_axis[keep],
                              pass_index=p.pass_index[keep], segment_index=p.segment_index[keep],
                              on_part=None if p.on_part is None else p.on_part[keep],
                              patch_index=None if p.patch_index is None else p.patch_index[keep])
    rp = plan_robot(dataclasses.replace(plan, path=gap), "rv-7frl")
    assert np.isfinite(rp.joints.q).all() and len(rp.joints.q) == int(keep.sum())


def test_fill_passes_are_extras_to_the_reach_remedies():
    """A fill pass out of reach is left out before any pass of a patch, and a plan that lost
    only fill passes is whole: the paper's plan is not solved again for it (issue 27: the
    tray's main command had gone from 5.8 to 13.6 s for one fill pass the arm does not reach)."""
    from types import SimpleNamespace

    from postproc.pipeline.remedies import _fill_passes, _only_fills_dropped

    patches = [SimpleNamespace(fill=False), SimpleNamespace(fill=True), SimpleNamespace(fill=False)]
    path = SimpleNamespace(pass_index=np.array([0, 0, 1, 1, 2, 3]), patch_index=np.array([0, 0, 0, 0, 1, 2]))
    plan = SimpleNamespace(path=path, patches=patches, dropped=None)
    assert _fill_passes(plan) == {2}
    assert not _only_fills_dropped(plan)
    plan.dropped = SimpleNamespace(position=np.zeros((2, 3)), patch_index=np.array([1, 1]))
    assert _only_fills_dropped(plan)
    plan.dropped = SimpleNamespace(position=np.zeros((2, 3)), patch_index=np.array([1, 2]))
    assert not _only_fills_dropped(plan)
