"""ISOvScan and zigzag passes on analytic surfaces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from postproc.geometry.flatten import flatten
from postproc.geometry.mesh import select_surface
from postproc.model import Mesh, Scanner
from postproc.planning.lines import long_axis_frame
from postproc.planning.metrics import pass_spacing, scan_length
from postproc.planning.passes import isovscan, zigzag

from conftest import cylinder, grid_faces, plane, sphere_cap

ZEPHYR = Scanner()
I3D = ZEPHYR.laser_width * (1 - ZEPHYR.overlap)


def plan_iso(mesh, scanner=ZEPHYR, i3d=I3D):
    surf = select_surface(mesh)
    return surf, isovscan(surf, flatten(surf), scanner, i3d)


def tangents(path):
    """(N, 3) unit travel direction (central differences inside each run)."""
    t = np.zeros_like(path.position)
    for r in path.runs():
        t[r] = np.gradient(path.position[r], axis=0)
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def test_plane_beam_axis_is_the_normal_and_frame_is_orthogonal():
    _, path = plan_iso(plane(tilt=0.5, jitter=0.3))
    normal = np.array([0.0, -math.sin(0.5), math.cos(0.5)])
    np.testing.assert_allclose(path.beam_axis, np.tile(-normal, (len(path.beam_axis), 1)), atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", path.laser_dir, path.beam_axis), 0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", path.laser_dir, tangents(path)), 0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(path.laser_dir, axis=1), 1, atol=1e-12)


def test_plane_passes_run_along_the_long_side_and_cover_it():
    _, path = plan_iso(plane(width=0.3, height=0.2))
    # passes along x (the 300 mm side): every run has constant y
    for r in path.runs():
        assert np.ptp(path.position[r, 1]) < 1e-9
        assert np.ptp(path.position[r, 0]) == pytest.approx(0.3)
    ys = sorted({round(float(path.position[r[0], 1]), 9) for r in path.runs()})
    # 200 mm: 3 passes 65.45 mm apart, centred; the laser bands cover the whole height
    assert np.diff(ys) == pytest.approx([I3D, I3D], rel=1e-7)
    assert ys[0] - ZEPHYR.laser_width / 2 <= 1e-9 and ys[-1] + ZEPHYR.laser_width / 2 >= 0.2 - 1e-9
    assert ys[0] == pytest.approx(0.2 - ys[-1], rel=1e-7)


def test_boustrophedon_order():
    _, path = plan_iso(plane(width=0.3, height=0.2))
    dirs = [np.sign(path.position[r[-1], 0] - path.position[r[0], 0]) for r in path.runs()]
    assert dirs == [1, -1, 1]
    assert list(np.unique(path.pass_index)) == [0, 1, 2]


def test_developable_cylinder_pass_spacing_equals_i3d():
    radius = 0.3
    surf, path = plan_iso(cylinder(radius=radius, length=0.5, angle=1.0, n=101, m=61))
    assert path.n_passes >= 3
    # geodesic spacing on the cylinder: r · Δθ between the passes (each pass has constant θ)
    theta = np.arctan2(path.position[:, 1], path.position[:, 2])
    per_pass = np.array([theta[path.pass_index == p].mean() for p in range(path.n_passes)])
    for p in range(path.n_passes):
        assert np.ptp(theta[path.pass_index == p]) < 1e-7
    np.testing.assert_allclose(np.diff(per_pass) * radius, I3D, rtol=5e-3)
    # the 3D (chord) distance measured by metrics, against the analytic chord
    spacing = pass_spacing(path)
    chord = 2 * radius * math.sin(I3D / radius / 2)
    assert spacing.mean == pytest.approx(chord, rel=5e-3)
    assert spacing.cv < 5e-3


def test_cylinder_beam_axis_is_radial_on_inner_passes():
    radius = 0.3
    _, path = plan_iso(cylinder(radius=radius, length=0.5, angle=1.0, n=101, m=61))
    radial = path.position.copy()
    radial[:, 0] = 0
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    inner = (path.pass_index > 0) & (path.pass_index < path.n_passes - 1)
    cos = -np.einsum("ij,ij->i", path.beam_axis[inner], radial[inner])
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.5


def test_sphere_cap_frames_are_orthonormal_and_close_to_the_normal():
    radius = 0.25
    _, path = plan_iso(sphere_cap(radius=radius, half_angle=0.6, n=61, m=61))
    np.testing.assert_allclose(np.einsum("ij,ij->i", path.laser_dir, path.beam_axis), 0, atol=1e-12)
    outward = path.position / np.linalg.norm(path.position, axis=1, keepdims=True)
    cos = -np.einsum("ij,ij->i", path.beam_axis, outward)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 12  # mean normal over ±38 mm
    perp = np.abs(np.einsum("ij,ij->i", path.laser_dir, tangents(path)))
    assert np.degrees(np.arcsin(np.clip(perp, 0, 1))).max() < 3
    # driven points lie on the mesh (within the chord sag of its edges)
    assert np.abs(np.linalg.norm(path.position, axis=1) - radius).max() < 1e-4


def test_hole_splits_a_pass_into_segments_that_avoid_it():
    n = 61
    base = plane(width=0.3, height=0.2, n=n, m=41)
    centre = np.array([0.15, 0.1])
    faces = base.faces
    mid = base.vertices[faces].mean(axis=1)[:, :2]
    keep = np.linalg.norm(mid - centre, axis=1) > 0.04
    mesh = Mesh(base.vertices, faces[keep])
    surf, path = plan_iso(mesh)
    assert surf.boundary_loops == 2
    middle = [r for r in path.runs() if abs(path.position[r[0], 1] - 0.1) < 1e-9]
    assert len(middle) == 2  # the centre pass crosses the hole
    assert [path.segment_index[r[0]] for r in middle] == [0, 1]
    inside = np.linalg.norm(path.position[:, :2] - centre, axis=1) < 0.04 - 0.006
    assert not inside.any()


def test_gaps_up_to_the_bridge_length_are_scanned_across():
    """The planner (not the bare strategy) scans straight across a hole narrower than the
    bridge length: one segment, points on the straight line over the hole, frames continuous;
    with --bridge 0 the pass is split as the paper's method splits it."""
    from postproc.pipeline import PlanSettings, plan_mesh

    n = 61
    base = plane(width=0.3, height=0.2, n=n, m=41)
    centre = np.array([0.15, 0.1])
    mid = base.vertices[base.faces].mean(axis=1)[:, :2]
    mesh = Mesh(base.vertices, base.faces[np.linalg.norm(mid - centre, axis=1) > 0.04])
    bridged = plan_mesh(mesh, PlanSettings()).path
    split = plan_mesh(mesh, PlanSettings(bridge=0.0)).path
    assert split.segment_index.max() == 1 and bridged.segment_index.max() == 0
    centre_pass = bridged.pass_index == bridged.pass_index[np.argmin(np.abs(bridged.position[:, 1] - 0.1))]
    over = np.linalg.norm(bridged.position[:, :2] - centre, axis=1) < 0.03
    assert over.sum() > 20 and centre_pass[over].all()  # points over the hole, in the centre pass
    np.testing.assert_allclose(bridged.position[over, 1], 0.1, atol=1e-9)
    np.testing.assert_allclose(bridged.beam_axis[over] @ np.array([0, 0, -1.0]), 1.0, atol=1e-9)
    steps = np.linalg.norm(np.diff(bridged.position[centre_pass], axis=0), axis=1)
    assert steps.max() <= 0.0065  # no jump over the hole: the path runs on in small steps
    # a gap longer than the bridge is not crossed
    assert plan_mesh(mesh, PlanSettings(bridge=0.05)).path.segment_index.max() == 1
    far = np.linalg.norm(bridged.position[:, :2] - centre, axis=1) > 0.048  # beyond the jagged rim
    assert not bridged.on_part[over].any() and bridged.on_part[far].all()
    # nor one where the scanner would come down onto the part: a smaller plate over the hole
    # (a separate piece, left out of the one patch by --view) 30 mm up is nearer to the scanner
    # than the near end of its field of view (35 mm, at 60 − 30 mm); 10 mm up it is not
    lid = plane(width=0.1, height=0.1, n=11, m=11)
    for height, segments in ((0.03, 2), (0.01, 1)):
        lid_v = lid.vertices + np.array([0.1, 0.05, height])
        boss = Mesh(np.vstack([mesh.vertices, lid_v]), np.vstack([mesh.faces, lid.faces + len(mesh.vertices)]))
        assert plan_mesh(boss, PlanSettings(view=(0, 0, 1))).path.segment_index.max() == segments - 1


def test_pass_interval_and_laser_width_change_the_pass_count():
    surf = select_surface(plane(width=0.3, height=0.2))
    flat = flatten(surf)
    few = isovscan(surf, flat, ZEPHYR, I3D)
    many = isovscan(surf, flat, ZEPHYR, 0.03)
    assert many.n_passes > few.n_passes
    assert scan_length(many) > scan_length(few)


def test_long_axis_frame_of_a_rotated_rectangle():
    ang = 0.3
    rect = np.array([[0, 0], [3, 0], [3, 1], [0, 1]], float)
    rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    pts = rect @ rot.T
    frame = long_axis_frame(pts)
    np.testing.assert_allclose(np.abs(frame[0] @ rot[:, 0]), 1, atol=1e-12)


def test_zigzag_constant_orientation_and_step():
    # a roof: two planes at ±30° — mean normal +z, θ̄ = 30°, step I3D·cos 30°
    n, m = 61, 41
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, m), indexing="ij")
    y = 0.3 * v - 0.15
    z = -np.abs(y) * math.tan(math.radians(30))
    verts = np.stack([0.4 * u.ravel(), y.ravel(), z.ravel()], 1)
    mesh = Mesh(verts, grid_faces(n, m))
    surf = select_surface(mesh)
    path = zigzag(surf, ZEPHYR, I3D)
    np.testing.assert_allclose(path.beam_axis, np.tile([0, 0, -1.0], (len(path.beam_axis), 1)), atol=1e-9)
    assert np.ptp(path.laser_dir, axis=0).max() < 1e-12
    ys = sorted({round(float(path.position[r[0], 1]), 9) for r in path.runs()})
    np.testing.assert_allclose(np.diff(ys), I3D * math.cos(math.radians(30)), rtol=1e-7)


def test_zigzag_on_cylinder_is_longer_than_isovscan():
    mesh = cylinder(radius=0.2, length=0.4, angle=1.6, n=81, m=81)
    surf = select_surface(mesh)
    iso = isovscan(surf, flatten(surf), ZEPHYR, I3D)
    zig = zigzag(surf, ZEPHYR, I3D)
    assert zig.n_passes >= iso.n_passes
    # constant orientation: all beam axes equal; ISOvScan follows the normal
    assert np.ptp(zig.beam_axis, axis=0).max() < 1e-12
    assert np.ptp(iso.beam_axis, axis=0).max() > 0.5


def test_view_turns_an_open_surface_wound_away_from_the_scanner():
    flipped = plane()
    flipped = Mesh(flipped.vertices, flipped.faces[:, ::-1])  # normals −z
    as_wound = select_surface(flipped)
    np.testing.assert_allclose(as_wound.mean_normal, [0, 0, -1], atol=1e-12)
    viewed = select_surface(flipped, view=(0, 0, 1))
    np.testing.assert_allclose(viewed.mean_normal, [0, 0, 1], atol=1e-12)
    path = isovscan(viewed, flatten(viewed), ZEPHYR, I3D)
    np.testing.assert_allclose(path.beam_axis[:, 2], -1, atol=1e-12)  # scanner above, looking down
    np.testing.assert_allclose(path.scanner_origin[:, 2], ZEPHYR.standoff, atol=1e-12)
