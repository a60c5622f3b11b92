"""Digitizing simulator, coverage outputs and the adaptive strategy."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from postproc.model import Mesh
from postproc.pipeline import PlanSettings, plan_file, plan_mesh, plan_report, simulate_plan
from postproc.scanner.simulate import MISSED, ONCE, OVERLAP

from conftest import REPO, plane, sphere_cap

PARTS = REPO / "examples" / "parts"


def test_plate_is_fully_covered_with_the_planned_overlap():
    plan = plan_mesh(plane(width=0.3, height=0.2, n=121, m=81), PlanSettings())
    cov, m = simulate_plan(plan)
    assert m.coverage == pytest.approx(1.0, abs=1e-9)
    # 3 passes, 2 overlap bands (77 − 65.45) mm wide, measured at face resolution (2.5 mm)
    expected = 2 * (77 - 65.45) * 300 / (300 * 200)
    assert m.overlap_fraction == pytest.approx(expected, abs=0.03)
    assert m.overlap_width_mean_mm == pytest.approx(77 - 65.45, abs=3.0)
    assert set(np.unique(cov.klass)) <= {ONCE, OVERLAP}
    assert np.nanmax(cov.distance) == pytest.approx(0.060, abs=1e-6)  # at the standoff
    assert (cov.view_angle[cov.passes > 0] < math.radians(35)).all()
    # the plate's strips are Lopt wide: the overlap obtained is the one asked for
    assert m.effective_width_mm == pytest.approx(77.0, abs=1.5)
    assert m.overlap_obtained == pytest.approx(0.15, abs=0.02)
    assert plan.path.pass_interval == pytest.approx(0.077 * 0.85)  # the paper's interval kept


def test_the_overlap_obtained_is_between_passes_of_one_patch():
    """Passes of two patches are not neighbours: on the plate's three passes, with the last in a
    patch of its own, only the first two strips' overlap counts; with each pass in its own patch
    there is no overlap to measure (None, not 0)."""
    import dataclasses

    from postproc.scanner.simulate import overlap_obtained, overlap_widths, simulate

    plan = plan_mesh(plane(width=0.3, height=0.2, n=121, m=81), PlanSettings())
    path = plan.path
    cov = simulate(plan.mesh, plan.surface, path, plan.settings.scanner)
    every = overlap_widths(path, cov)
    split = dataclasses.replace(path, patch_index=(path.pass_index == 2).astype(np.int64))
    first = overlap_widths(split, cov)
    assert 0 < len(first) < len(every) and np.array_equal(first, every[:len(first)])
    assert overlap_obtained(split, cov) == pytest.approx(0.15, abs=0.02)
    alone = dataclasses.replace(path, patch_index=path.pass_index.copy())
    assert len(overlap_widths(alone, cov)) == 0 and overlap_obtained(alone, cov) is None


def test_view_angle_and_depth_limits_cut_the_laser_line():
    import dataclasses

    plan = plan_mesh(plane(width=0.3, height=0.2, n=61, m=41), PlanSettings())
    # the fan is ±32.7° wide at the standoff: with a 5° view-angle limit only its middle counts
    _, m = simulate_plan(plan, max_view_angle=math.radians(5))
    assert m.coverage < 0.5
    # the depth is measured along the beam axis: a zigzag over a roof sees its two halves
    # 60 ± x·tan 30° deep; a 59.9–62 mm range keeps only a strip along each pass
    n, m_ = 61, 41
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, m_), indexing="ij")
    y = 0.3 * v - 0.15
    verts = np.stack([0.4 * u.ravel(), y.ravel(), (-np.abs(y) * math.tan(math.radians(30))).ravel()], 1)
    from postproc.model import Mesh

    from conftest import grid_faces

    roof = Mesh(verts, grid_faces(n, m_))
    shallow = dataclasses.replace(plan.settings.scanner, distance_min=0.0599, distance_max=0.062)
    cov, m = simulate_plan(plan_mesh(roof, PlanSettings(scanner=shallow, strategy="zigzag")))
    assert m.coverage < 0.6 and (cov.klass == MISSED).any()
    cov, m = simulate_plan(plan_mesh(roof, PlanSettings(strategy="zigzag")))
    assert m.coverage > 0.95


def test_zigzag_misses_the_flanks_of_the_ski_mask():
    """Paper §3.5 (Lopt 18 mm, I3D 14.5 mm): constant orientation leaves the steep flanks."""
    import dataclasses

    from postproc.model import Scanner

    # the paper compares the paths alone: no housing (the zigzag's housing would meet the
    # mask's crest at 548 of its points, which the planner then leaves out)
    scanner = dataclasses.replace(Scanner(), laser_width=0.018, body=())
    out = {}
    for strategy in ("isovscan", "zigzag"):
        plan = plan_file(PARTS / "ski_mask.stl", PlanSettings(scanner=scanner, strategy=strategy,
                                                              pass_interval=0.0145))
        _, out[strategy] = simulate_plan(plan)
    assert out["isovscan"].coverage > 0.97
    assert out["zigzag"].coverage < 0.8
    assert out["zigzag"].overlap_width_std_mm > out["isovscan"].overlap_width_std_mm


@pytest.mark.parametrize("part", ["sphere cap", "high_curvature.stl"])
def test_adaptive_meets_the_spacing_and_coverage_target(part):
    """The issue's target: pass-spacing CV ≤ 1 % with coverage ≥ 99.5 %, where ISOvScan's
    spacing drifts (CV > 2 %); the mean spacing is I3D."""
    cv = {}
    for strategy in ("isovscan", "adaptive"):
        settings = PlanSettings(strategy=strategy)
        plan = plan_mesh(sphere_cap(radius=0.25, half_angle=0.6, n=101, m=101), settings) \
            if part == "sphere cap" else plan_file(PARTS / part, settings)
        report = plan_report(plan)
        cv[strategy] = report["pass_spacing_cv"]
        _, m = simulate_plan(plan)
        assert m.coverage >= (0.995 if strategy == "adaptive" else 0.99)
    assert cv["isovscan"] > 0.02 and cv["adaptive"] <= 0.01
    # the overscan past slanted pass ends: marked off the part, next to the end of a run
    off = ~plan.path.on_part
    assert off.any() and plan.path.on_part.sum() > 0.8 * len(off)
    ends = np.concatenate([plan.path.position[[r[0], r[-1]]] for r in plan.path.runs()])
    gap = np.linalg.norm(plan.path.position[off][:, None] - ends[None], axis=2).min(axis=1)
    assert gap.max() <= plan.path.laser_width + 1e-9
    assert report["pass_spacing_mean_mm"] == pytest.approx(report["pass_interval_mm"], rel=0.005)
    assert report["isovscan_pass_spacing_cv"] == pytest.approx(cv["isovscan"])


def _slotted_plate() -> Mesh:
    """A 300 × 200 mm plate with a slot 60 mm wide and 250 mm deep from one side."""
    base = plane(width=0.3, height=0.2, n=151, m=101)
    mid = base.vertices[base.faces].mean(axis=1)
    return Mesh(base.vertices, base.faces[~((mid[:, 0] > 0.05) & (np.abs(mid[:, 1] - 0.1) < 0.03))])


def _coarse_curved() -> Mesh:
    """A cylinder patch R 300 mm of 32 big triangles (CAD-like: edges of 100 mm and more)."""
    from conftest import cylinder

    return cylinder(radius=0.3, length=0.4, angle=0.8, n=5, m=5)


@pytest.mark.parametrize("width", [0.077, 0.020])
@pytest.mark.parametrize("part", ["slotted plate", "coarse cylinder"])
def test_adaptive_on_concave_outlines_and_coarse_meshes(part, width):
    """Passes beyond the end of a shorter pass carry on straight (the arms of a slotted plate
    are covered as ISOvScan covers them, and passes two apart never come closer than one
    interval); a mesh of a few big faces is refined so that the offset field is a distance."""
    import dataclasses

    from postproc.model import Scanner
    from postproc.planning.metrics import pass_spacing

    mesh = _slotted_plate() if part == "slotted plate" else _coarse_curved()
    scanner = dataclasses.replace(Scanner(), laser_width=width)
    cov = {}
    for strategy in ("isovscan", "adaptive"):
        plan = plan_mesh(mesh, PlanSettings(strategy=strategy, scanner=scanner))
        _, m = simulate_plan(plan)
        cov[strategy] = m.coverage
    assert cov["adaptive"] >= cov["isovscan"] - 0.005
    path, i3d = plan.path, plan.path.pass_interval
    for p in range(path.n_passes - 2):
        a, b = path.position[path.pass_index == p], path.position[path.pass_index == p + 2]
        assert np.linalg.norm(a[:, None] - b[None], axis=2).min() > 0.9 * i3d
    spacing = pass_spacing(path)
    assert spacing.cv < 0.01 and spacing.mean == pytest.approx(i3d, rel=0.01)


@pytest.mark.parametrize("height", [0.203, 0.21])
def test_adaptive_covers_the_strips_beyond_its_outer_passes(height):
    """A plate a little wider than whole intervals: the adaptive set is shifted half an interval
    or closed with a nearer pass, so no strip is left outside the laser bands."""
    import dataclasses

    from postproc.model import Scanner

    scanner = dataclasses.replace(Scanner(), laser_width=0.12)
    plan = plan_mesh(plane(width=0.3, height=height, n=121, m=81),
                     PlanSettings(strategy="adaptive", scanner=scanner))
    _, m = simulate_plan(plan)
    assert m.coverage > 0.995
    ys = plan.path.position[plan.path.on_part, 1]
    assert ys.min() <= 0.06 + 1e-6 and ys.max() >= height - 0.06 - 1e-6  # bands reach both edges


def test_simulate_command_outputs(cli, tmp_path):
    import trimesh

    rep, ply, png = tmp_path / "sim.json", tmp_path / "cov.ply", tmp_path / "fig.png"
    run = cli("simulate", PARTS / "closed_part.stl", "--view", "0,0,1", "--report", rep,
              "--coverage-mesh", ply, "--figure", png)
    assert run.code == 0, run.err
    assert run.out == "" and "coverage" in run.err
    r = json.loads(rep.read_text())
    for key in ("coverage", "overlap_fraction", "overlap_width_mean_mm", "overlap_width_std_mm",
                "pass_spacing_mean_mm", "pass_spacing_cv", "path_length_mm", "e_lscm"):
        assert key in r, key
    assert r["coverage"] > 0.99
    mesh = trimesh.load(ply, process=False)
    colours = np.asarray(mesh.visual.face_colors)[:, :3]
    assert len(mesh.faces) == 24800
    assert {tuple(c) for c in colours} >= {(40, 170, 60), (170, 170, 170)}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(png.read_bytes()[16:20], "big") == 3 * 6 * 110  # three panels: the noise map too
    run = cli("simulate", PARTS / "closed_part.stl", "--view", "0,0,1", "--figure", tmp_path / "f.jpg")
    assert run.code == 2 and ".png" in run.err


def test_simulate_reports_both_orientations_and_the_overlap_obtained(cli, tmp_path):
    """The half tube: the paper's two passes overlap less than asked for, the whole-line
    plan's three at least as much; both side by side in the report and the summary."""
    rep = tmp_path / "sim.json"
    run = cli("simulate", PARTS / "half_tube.stl", "--report", rep)
    assert run.code == 0, run.err
    r = json.loads(rep.read_text())
    both = r["orientations"]
    assert both["normal"]["passes"] == 2 and both["normal"]["overlap_obtained"] < 0.12
    assert both["visibility"]["passes"] == 3 and both["visibility"]["overlap_obtained"] >= 0.15
    assert both["normal"]["pass_interval_mm"] == pytest.approx(65.45)
    assert r["overlap_obtained"] == both["visibility"]["overlap_obtained"]
    assert r["standoff_range_mm"][0] >= 35.0 and r["standoff_range_mm"][1] <= 79.0
    assert "overlap " in run.err and "obtained (asked 15 %)" in run.err and "oriented" in run.err


def test_samples_do_not_grow_with_the_face_count_and_small_faces_share_them():
    """The same plate meshed 4 and 100 times finer than the sample spacing: as many samples
    (within 30 %), their weights sum to the area, a face carried by another lies within a
    couple of sample spacings of it and faces the same way, and the plate is digitized the
    same (within 0.1 %)."""
    from postproc.geometry.mesh import prepare, select_surface
    from postproc.scanner.simulate import sample_spacing, sample_surface, simulate

    counts, coverage = [], []
    for n in (101, 501):  # faces of 9 mm² and 0.24 mm²; a sample stands for about 1 mm²
        mesh = plane(width=0.3, height=0.2, n=n, m=(2 * n) // 3)
        surface = select_surface(prepare(mesh))
        spacing = sample_spacing(surface)
        s = sample_surface(surface, spacing)
        counts.append(len(s.points))
        assert s.weight.sum() == pytest.approx(surface.area, rel=1e-9)
        carried = np.flatnonzero(s.carrier != np.arange(len(surface.faces)))
        centre = surface.vertices[surface.faces].mean(axis=1)
        if n == 501:
            assert len(carried) > 0.5 * len(surface.faces)
            gap = np.linalg.norm(centre[carried] - centre[s.carrier[carried]], axis=1)
            assert gap.max() < 2 * spacing
            assert (np.einsum("ij,ij->i", surface.normals[carried], surface.normals[s.carrier[carried]]) > 0).all()
        plan = plan_mesh(mesh, PlanSettings())
        cov = simulate(plan.solid, plan.surface, plan.path, plan.settings.scanner)
        coverage.append(cov.area(cov.sample_passes > 0) / plan.surface.area)
        assert cov.klass.shape == (len(plan.surface.faces),)
    assert counts[1] == pytest.approx(counts[0], rel=0.3)
    assert coverage[1] == pytest.approx(coverage[0], abs=1e-3)
