"""Fill passes (postproc/planning/fill.py): the strip left at the foot of a wall."""

from __future__ import annotations

import math

import numpy as np

from postproc.model import Scanner


def _wall_foot():
    """A 100 × 80 × 50 mm box on the table (top of the table at z = 0) and the samples of a strip
    10 mm high at the foot of its +x wall: (box vertices, faces, samples (n, 3), normals)."""
    import manifold3d as m3d

    m = m3d.Manifold.cube((100.0, 80.0, 50.0)).to_mesh()
    v, f = np.asarray(m.vert_properties, float)[:, :3] * 1e-3, np.asarray(m.tri_verts, np.int64)
    y, z = np.meshgrid(np.linspace(0.01, 0.07, 61), np.linspace(0.0005, 0.0095, 10))
    pts = np.stack([np.full(y.size, 0.1), y.ravel(), z.ravel()], 1)
    return v, f, pts, np.tile([1.0, 0, 0], (len(pts), 1))


def test_a_fill_pass_at_the_foot_of_a_wall_leans_to_keep_the_housing_above_the_table():
    from postproc.planning.fill import LEANS, groups, plan_fills
    from postproc.robot.housing import housing_clear, with_table

    v, f, pts, nrm = _wall_foot()
    scanner = Scanner()  # the Zephyr II of the shipped scanner file
    up = np.array([0.0, 0, 1])
    housing = housing_clear(*with_table(v, f, up), scanner.body, scanner.standoff, 0.005)

    def clear(points, beam, laser):
        return housing(points, beam, laser)

    found = groups(pts, nrm, np.full(len(pts), 1e-6), np.ones(len(pts), bool), 1e-3, 1e-6)
    assert len(found) == 1
    assert plan_fills(pts, found, scanner, 0.06, clear, "isovscan") == []  # along the normal: below the table
    (path, members), = plan_fills(pts, found, scanner, 0.06, clear, "isovscan", up=up)
    view = -path.beam_axis[0]
    lean = math.degrees(math.asin(view @ up))
    assert 5 < lean <= math.degrees(LEANS[-1]) + 1e-9  # leaned up, within the view angle of the wall
    assert abs(view @ [0, 1.0, 0]) < 1e-9  # about the pass's line (along the wall)
    assert np.allclose(np.einsum("ij,ij->i", path.laser_dir, path.beam_axis), 0)
    assert clear(path.position, path.beam_axis, path.laser_dir).all()
    span = np.ptp(path.position[:, 1])
    assert span > 0.055  # the whole strip


def test_a_pass_follows_the_foot_of_a_round_wall():
    """Samples on a strip 10 mm high at the foot of a cylinder R 40 mm, over 150° of it: the
    following line keeps to the wall (its points at the radius, normals radial), the whole arc."""
    from postproc.planning.fill import _spine

    a, z = np.meshgrid(np.radians(np.linspace(-75, 75, 106)), np.linspace(0.0005, 0.0095, 10))
    pts = np.stack([0.04 * np.cos(a.ravel()), 0.04 * np.sin(a.ravel()), z.ravel()], 1)
    nrm = pts * [1, 1, 0] / 0.04
    pos, n, d = _spine(pts, nrm, 1e-3, 1e-3, 0.0077)
    r = np.hypot(pos[:, 0], pos[:, 1])
    assert np.abs(r - 0.04).max() < 1.5e-3  # on the wall (the centroids sag inside it a little)
    assert np.abs(pos[:, 2] - 0.005).max() < 2e-3  # along the strip's middle
    span = np.degrees(np.ptp(np.arctan2(pos[:, 1], pos[:, 0])))
    assert span > 140
    radial = pos * [1, 1, 0] / r[:, None]
    inside = np.abs(np.degrees(np.arctan2(pos[:, 1], pos[:, 0]))) < 65  # not the ends, run on straight
    assert np.einsum("ij,ij->i", n, radial)[inside].min() > 0.99
    assert np.abs(np.einsum("ij,ij->i", d, n)).max() < 1e-9
    assert np.allclose(np.linalg.norm(np.diff(pos, axis=0), axis=1), 1e-3, rtol=0.2)  # about a step apart
