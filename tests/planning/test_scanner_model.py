"""The scanner model (fan, camera, noise) in the scanner file and in the simulator, and the
whole-line orientation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from postproc.config import load_scanner
from postproc.errors import InputError
from postproc.model import Mesh, Scanner, ScanPath, Surface
from postproc.scanner.simulate import CAMERA, coverage_metrics, simulate

from conftest import REPO, grid_faces, plane


def _write(tmp_path, body: str):
    f = tmp_path / "s.toml"
    f.write_text("[scanner]\n" + body)
    return f


def test_the_zephyr_model_meets_the_papers_facts():
    s = Scanner()
    assert s.line_width(s.standoff) == pytest.approx(0.077)
    assert s.line_width(0.0) == pytest.approx(0.0385)  # not a point at the top of the field of view
    # paper §4.1: the noise is 0.015 mm at both ends of the admissible range, least at d*
    assert s.noise(0.035, 0.0) == pytest.approx(15e-6) and s.noise(0.079, 0.0) == pytest.approx(15e-6)
    d = np.linspace(0.0, 0.115, 1151)
    assert d[np.argmin(s.noise(d, 0.0))] == pytest.approx(0.060)
    assert (s.noise(d[(d > 0.035) & (d < 0.079)], 0.0) < 15e-6).all()
    assert s.noise(0.060, math.radians(60)) > s.noise(0.060, 0.0)
    (y, z), = s.camera_offsets()
    assert (y, z) == pytest.approx((0.045, 0.060 - 0.045 / math.tan(math.radians(30))))


def test_fan_from_widths_in_the_file(tmp_path):
    s = load_scanner(_write(tmp_path, "laser_width_near_mm = 38.5\n"))
    assert s.fan_apex == pytest.approx(0.060)
    s = load_scanner(_write(tmp_path, "laser_width_far_mm = 112.2916666667\n"))
    assert s.fan_apex == pytest.approx(0.060)
    s = load_scanner(_write(tmp_path, "laser_width_near_mm = 38.5\nlaser_width_far_mm = 112.3\n"))
    assert s.fan_apex == pytest.approx(0.060)
    for body, words in [("laser_width_near_mm = 80\n", "less than the laser width"),
                        ("laser_width_near_mm = 38.5\nlaser_width_far_mm = 150\n", "one straight fan"),
                        ("laser_width_far_mm = 70\n", "more than the laser width"),
                        ("camera_side = \"left\"\n", "camera_side"),
                        ("camera_angle_deg = 85\n", "camera_angle"),
                        ("noise_distance_mm = [0, 50, 40]\nnoise_mm = [0.02, 0.01, 0.02]\n", "increasing"),
                        ("noise_mm = [0.02, 0.01]\n", "as many values"),
                        ("noise_factor = [1, -1, 2, 2, 2, 2]\n", "noise_factor"),
                        ("noise_mm = \"0.01\"\n", "list of 2 to 1000 numbers")]:
        with pytest.raises(InputError, match=words):
            load_scanner(_write(tmp_path, body))


def _surface(mesh: Mesh, keep: np.ndarray) -> Surface:
    v, f = mesh.vertices, mesh.faces[keep]
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    return Surface(vertices=v, faces=f, normals=n / np.linalg.norm(n, axis=1, keepdims=True),
                   areas=0.5 * np.linalg.norm(n, axis=1), boundary_loops=1, face_ids=np.flatnonzero(keep),
                   source="test")


def _floor_and_wall(height: float) -> tuple[Mesh, Surface]:
    """A floor 200 × 120 mm (z = 0) and, across it at x = −20 mm, a wall ``height`` high (its
    face towards −x): the floor is the scanned surface."""
    n, m = 81, 49
    u, v = np.meshgrid(np.linspace(-0.1, 0.1, n), np.linspace(-0.06, 0.06, m), indexing="ij")
    floor = np.stack([u.ravel(), v.ravel(), 0 * u.ravel()], 1)
    wy, wz = np.meshgrid(np.linspace(-0.06, 0.06, 2), np.linspace(0.0, height, 2), indexing="ij")
    wall = np.stack([np.full(4, -0.02), wy.ravel(), wz.ravel()], 1)
    faces = np.vstack([grid_faces(n, m), grid_faces(2, 2)[:, ::-1] + len(floor)])
    mesh = Mesh(np.vstack([floor, wall]), faces)
    return mesh, _surface(mesh, np.arange(len(faces)) < len(grid_faces(n, m)))


def _pass(x0: float, x1: float) -> ScanPath:
    """One pass along x over the floor, the laser line along y, the beam straight down."""
    x = np.linspace(x0, x1, 41)
    k = len(x)
    return ScanPath(position=np.stack([x, 0 * x, 0 * x], 1), laser_dir=np.tile([0.0, 1.0, 0.0], (k, 1)),
                    beam_axis=np.tile([0.0, 0.0, -1.0], (k, 1)), pass_index=np.zeros(k, np.int64),
                    segment_index=np.zeros(k, np.int64), strategy="isovscan", pass_interval=0.065,
                    laser_width=0.077, standoff=0.060)


def test_the_camera_must_see_the_lit_point():
    # the scanner's y is VC × VL = +x: its camera is 45 mm ahead of the laser plane in x, on
    # the wall's side; a 75 mm wall between them hides the floor behind it from the camera
    mesh, surface = _floor_and_wall(0.075)
    path = _pass(-0.062, -0.045)
    seen = {}
    for side in ("+y", "-y", "both"):
        cov = simulate(mesh, surface, path, dataclasses.replace(Scanner(), camera_side=side))
        seen[side] = coverage_metrics(surface, path, cov)["coverage"]
        if side == "+y":
            assert (cov.reason == CAMERA).sum() > 0.9 * (cov.reason != 1).sum()  # all but the not swept
    assert seen["+y"] < 0.01 < seen["-y"] == pytest.approx(seen["both"])
    # no wall: the floor is seen from either side alike
    mesh, surface = _floor_and_wall(0.001)
    a, b = (coverage_metrics(surface, path, simulate(mesh, surface, path, dataclasses.replace(
        Scanner(), camera_side=s)))["coverage"] for s in ("+y", "-y"))
    assert a == pytest.approx(b, abs=1e-3) and a > 0.05


def test_quality_coverage_follows_the_noise_table():
    plan_mesh_ = plane(width=0.3, height=0.2, n=61, m=41)
    from postproc.pipeline import PlanSettings, plan_mesh, simulate_plan

    plan = plan_mesh(plan_mesh_, PlanSettings())
    _, m = simulate_plan(plan)
    assert m.coverage == pytest.approx(1.0) and m.quality_coverage == pytest.approx(1.0)
    # a noisier scanner: 0.02 mm everywhere in range → nothing within the 0.015 mm threshold
    noisy = dataclasses.replace(Scanner(), noise_sigma=(20e-6,) * 9)
    plan = plan_mesh(plan_mesh_, PlanSettings(scanner=noisy))
    cov, m = simulate_plan(plan)
    assert m.coverage == pytest.approx(1.0) and m.quality_coverage == 0.0
    assert np.nanmin(cov.noise) >= 20e-6 and np.isfinite(cov.face_noise).all()


def test_coverage_does_not_drift_with_the_mesh():
    """One path, the same curved sheet meshed 4×, 16× and 64× finer: coverage within 0.5 points."""
    from postproc.pipeline import PlanSettings, plan_mesh, simulate_plan

    def sheet(n: int) -> Mesh:
        m = int(n * 2 / 3)
        u, v = np.meshgrid(np.linspace(-0.15, 0.15, n), np.linspace(-0.1, 0.1, m), indexing="ij")
        z = 0.015 * np.cos(math.pi * u / 0.4) * np.cos(math.pi * v / 0.3) + 0.006 * np.sin(u / 0.06)
        return Mesh(np.stack([u.ravel(), v.ravel(), z.ravel()], 1), grid_faces(n, m))

    plan = plan_mesh(sheet(31), PlanSettings(orientation="normal"))
    got = []
    for n in (31, 61, 121, 241):
        other = plan_mesh(sheet(n), PlanSettings(orientation="normal"))
        got.append(simulate_plan(dataclasses.replace(other, path=plan.path))[1].coverage)
    assert max(got) - min(got) < 0.005, got


def _corrugated(n: int = 241) -> Mesh:
    """A sheet 240 × 200 mm with 40 mm waves, 62° flanks (z = A sin(2πx/40))."""
    a = math.tan(math.radians(62)) * 0.040 / (2 * math.pi)
    u, v = np.meshgrid(np.linspace(-0.12, 0.12, n), np.linspace(-0.1, 0.1, 51), indexing="ij")
    return Mesh(np.stack([u.ravel(), v.ravel(), (a * np.sin(2 * math.pi * u / 0.040)).ravel()], 1),
                grid_faces(n, 51))


def test_whole_line_orientation_sees_more_of_the_line():
    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.stages import fov_clear
    from postproc.planning.orientation import orient

    # a flat plate: the paper's orientation already sees the whole line, nothing turns
    plate = plan_mesh(plane(width=0.3, height=0.2, n=61, m=41), PlanSettings(orientation="normal"))
    o = orient(plate.path, plate.solid, Scanner(), clear=fov_clear(plate.solid, Scanner()))
    # (the footprint's bins where the line meets the outline count a little short)
    assert o.seen_normal > 0.95 and o.tilted_passes == 0
    assert np.allclose(o.path.beam_axis, plate.path.beam_axis)
    # the corrugated sheet: the beam along the normal misses much of the line's footprint
    plan = plan_mesh(_corrugated(), PlanSettings(orientation="normal"))
    o = orient(plan.path, plan.solid, Scanner(), clear=fov_clear(plan.solid, Scanner()))
    assert o.seen > o.seen_normal + 0.05
    assert o.tilted_passes == 0 and len(o.path.position) == len(plan.path.position)
    tilt = np.arccos(np.clip(np.einsum("ij,ij->i", o.path.beam_axis, plan.path.beam_axis), -1, 1))
    assert tilt.max() > math.radians(7)
    # each tilt changes by at most 1.5°/mm along a run, the standoff by 0.5 mm/mm
    step = np.linalg.norm(np.diff(plan.path.position, axis=0), axis=1)
    key = o.path.pass_index * 1000 + o.path.segment_index
    same = key[1:] == key[:-1]
    assert (np.abs(np.diff(tilt))[same] <= math.sqrt(2) * math.radians(1.5) * step[same] * 1e3 + 1e-6).all()
    moved = np.einsum("ij,ij->i", plan.path.position - o.path.position, plan.path.beam_axis)
    assert np.allclose(plan.path.position - o.path.position, moved[:, None] * plan.path.beam_axis)
    assert (np.abs(np.diff(moved))[same] <= 0.5 * step[same] + 1e-9).all() and np.abs(moved).max() <= 0.01 + 1e-9
    # passes along the crests (across the flattened outline's long side): one flank each way,
    # so each pass is run twice, tilted one way and the other, and both flanks are seen
    from postproc.planning.passes import isovscan

    along = isovscan(plan.surface, plan.flattening, Scanner(), plan.settings.interval, across=True)
    o = orient(along, plan.solid, Scanner(), clear=fov_clear(plan.solid, Scanner()))
    assert o.tilted_passes == along.n_passes and o.path.n_passes == 2 * along.n_passes
    assert o.seen > 0.9 > 0.7 > o.seen_normal


def _step(drop: float = 0.025) -> Mesh:
    """A plateau (z = 0, y < 0) and a floor ``drop`` (m) lower (y > 0), a wall between,
    200 mm along x, faces up."""
    prof = np.array([[-0.1, 0.0], [-0.05, 0.0], [-0.02, 0.0], [0.0, 0.0], [0.0, -drop], [0.02, -drop],
                     [0.05, -drop], [0.1, -drop]])
    x = np.linspace(-0.1, 0.1, 41)
    v = np.array([[xi, y, z] for xi in x for y, z in prof])
    m = len(prof)
    faces = []
    for i in range(len(x) - 1):
        for j in range(m - 1):
            a, b, c, d = i * m + j, (i + 1) * m + j, (i + 1) * m + j + 1, i * m + j + 1
            faces += [(a, d, b), (b, d, c)]
    faces = np.array(faces)
    n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    if n[:, 2].sum() < 0:
        faces = faces[:, ::-1]
    return Mesh(v, faces)


def test_whole_line_orientation_moves_the_scanner_within_the_range(monkeypatch):
    """Over a 25 mm step the line at the standoff (60 mm) reaches the floor at 85 mm, beyond
    the range (79 mm): the scanner comes nearer, and sees more of its line (the tilts held at
    the paper's orientation, to see the standoff alone)."""
    import postproc.planning.orientation as orientation
    from postproc.pipeline.stages import fov_clear

    monkeypatch.setattr(orientation, "IN_PLANE", np.zeros(1))
    monkeypatch.setattr(orientation, "PITCH", np.zeros(1))
    mesh = _step()
    n = 61
    x = np.linspace(-0.06, 0.06, n)
    path = ScanPath(position=np.stack([x, np.full(n, -0.004), np.zeros(n)], 1),
                    laser_dir=np.tile([0.0, 1.0, 0.0], (n, 1)), beam_axis=np.tile([0.0, 0.0, -1.0], (n, 1)),
                    pass_index=np.zeros(n, np.int64), segment_index=np.zeros(n, np.int64), strategy="isovscan",
                    pass_interval=0.065, laser_width=0.077, standoff=0.060)
    sc = Scanner()
    o = orientation.orient(path, mesh, sc, clear=fov_clear(mesh, sc))
    moved = np.einsum("ij,ij->i", path.position - o.path.position, path.beam_axis)
    assert moved.min() < -0.004 and o.depth_max >= 0.004  # nearer the part
    monkeypatch.setattr(orientation, "DEPTHS", np.zeros(1))
    fixed = orientation.orient(path, mesh, sc, clear=fov_clear(mesh, sc))
    assert fixed.depth_max == 0.0 and np.allclose(fixed.path.position, path.position)
    assert o.seen > fixed.seen + 0.05
    # a run shorter than the station step has one station, and moves as a whole
    short = dataclasses.replace(path, **{k: getattr(path, k)[:3] for k in
                                         ("position", "laser_dir", "beam_axis", "pass_index", "segment_index")})
    one = orientation.orient(short, mesh, sc, clear=fov_clear(mesh, sc))
    assert one.stations == 1 and np.isfinite(one.path.position).all()
    # the simulator agrees
    surface = _surface(mesh, np.ones(len(mesh.faces), dtype=bool))
    got = [float(c.samples.weight[c.sample_passes > 0].sum())
           for c in (simulate(mesh, surface, p, sc) for p in (o.path, fixed.path))]
    assert got[0] > got[1] + 0.05 * 0.02 * 0.077


def test_the_interval_follows_the_width_the_strips_digitize():
    """A half tube R 40 mm: its two passes at the paper's interval overlap 9 %, not the 15 %
    asked for (the line falls off the convex surface); narrowed, two passes would leave its
    flanks: three passes, overlapping 15 % or more. The paper's orientation keeps the paper's
    interval; an interval given is kept."""
    from postproc.pipeline import PlanSettings, plan_file, plan_mesh, simulate_plan
    from postproc.pipeline.stages import corrected_intervals

    paper = plan_file(REPO / "examples" / "parts" / "half_tube.stl", PlanSettings(orientation="normal"))
    mesh = paper.mesh
    plan = plan_mesh(mesh, PlanSettings())
    m0, m = simulate_plan(paper)[1], simulate_plan(plan)[1]
    assert paper.path.n_passes == 2 and paper.path.pass_interval == pytest.approx(0.06545)
    assert m0.overlap_obtained < 0.12
    assert plan.path.n_passes == 3 and plan.path.pass_interval < 0.06545 * 0.95
    assert m.overlap_obtained >= 0.15 and m.coverage >= m0.coverage - 1e-3
    given = plan_mesh(mesh, PlanSettings(pass_interval=0.06545))
    assert given.path.n_passes == 2 and given.path.pass_interval == 0.06545
    # the rule alone: narrower only, by 3 % at least, to half at most; then a pass more, then halfway
    assert corrected_intervals(0.06545, 0.15, 0.15) == []
    assert corrected_intervals(0.06545, 0.15, 0.3) == []  # never wider
    w = 0.06545 / (1 - 0.09)
    np.testing.assert_allclose(corrected_intervals(0.06545, 0.15, 0.09),
                               [(0.85 * w, w), (0.85 * w, 0.15 * w), (0.5 * (0.06545 + 0.85 * w), w)])
    assert corrected_intervals(0.06545, 0.15, 0.0)[0][0] == pytest.approx(0.85 * 0.06545)
    assert corrected_intervals(0.06545, 0.9, 0.0)[0][0] == pytest.approx(0.5 * 0.06545)
    assert corrected_intervals(0.06545, 0.15, None) == corrected_intervals(0.06545, 0.15, 1.0) == []


def test_orientation_setting_is_checked():
    from postproc.pipeline import PlanSettings

    with pytest.raises(InputError, match="orientation"):
        PlanSettings(orientation="sideways").validate()


def test_the_papers_orientation_is_solved_where_the_robot_cannot_reach_the_turned_one(monkeypatch):
    """solve_oriented: a whole-line plan no placement reaches falls back to the paper's."""
    import postproc.pipeline.remedies as remedies
    from postproc.pipeline import PlanSettings, plan_mesh, solve_oriented
    from postproc.robot.placement import PlacementError

    plan = plan_mesh(_corrugated(), PlanSettings())
    assert plan.path.n_passes > 3  # turned, and passes run twice
    calls = []

    def fake(p, robot_model, cell=None, to_path=None, timings=None, warn=True):
        calls.append(p.settings.orientation)
        if p.settings.orientation == "visibility":
            raise PlacementError("no placement reaches the turned beams", stage="placement")
        return p, None, "solved"

    monkeypatch.setattr(remedies, "solve_reachable", fake)
    solved, _, rp = solve_oriented(plan, "rv-7frl")
    assert calls == ["visibility", "normal"] and rp == "solved"
    assert solved.settings.orientation == "normal" and solved.path.n_passes == 3
    # the paper's plan is not tried where the turned one is reached whole
    calls.clear()
    monkeypatch.setattr(remedies, "solve_reachable", lambda p, *a, **k: (calls.append(1), (p, None, "ok"))[1])
    assert solve_oriented(plan, "rv-7frl")[0] is plan and calls == [1]


def test_a_run_checked_only_where_it_goes_is_the_run_checked_everywhere():
    """The orientation checks where the scanner may be only at the candidates a run takes
    (``_pick``); on random scores and rooms it chooses what checking every candidate first
    chooses, and checks fewer."""
    from postproc.planning.orientation import _pick, _Room, _viterbi

    rng = np.random.default_rng(7)
    grid = [(0.0, 0.0, float(c)) for c in range(63)]  # candidate c: the scanner c m farther
    for trial in range(40):
        e = int(rng.integers(1, 30))
        free = rng.random((e, 63)) > rng.uniform(0.1, 0.9)  # where the scanner may be
        asked = []

        def clear(points, beam, free=free, asked=asked):  # station e sits at x = e: (e, 0, c) is (e, c)
            asked.append(len(points))
            return free[np.rint(points[:, 0]).astype(int), np.rint(points[:, 2]).astype(int)]
        room = _Room(np.c_[np.arange(e), np.zeros((e, 2))].astype(float), np.tile([0.0, 0.0, -1.0], (e, 1)),
                     np.tile([1.0, 0.0, 0.0], (e, 1)), grid, np.ones((e, 63), dtype=bool), clear, None)
        got = rng.random((e, 63))
        cost = 0.05 * rng.random(63)[None, :]
        lazy = _pick(got, cost, room, np.arange(e), bad=5.0)
        assert np.array_equal(lazy, _viterbi(np.where(free, got, -5.0) - cost)), trial
        assert (room.state[np.arange(e), lazy] >= 0).all()  # every candidate taken was checked
        assert sum(asked) < free.size
