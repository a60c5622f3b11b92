"""LSCM flattening: analytic cases, an independent dense solve of the paper's equations, libigl."""

from __future__ import annotations

import numpy as np
import pytest

from postproc.geometry.flatten import conformal_energy, far_boundary_pair, flatten, lscm
from postproc.geometry.mesh import select_surface
from postproc.model import Mesh

from conftest import cylinder, grid_mesh, plane, sphere_cap


def corner_angles(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) interior angles of each face, for 2D or 3D points."""
    out = []
    for i in range(3):
        a, b, c = points[faces[:, i]], points[faces[:, (i + 1) % 3]], points[faces[:, (i + 2) % 3]]
        u, v = b - a, c - a
        cos = np.einsum("ij,ij->i", u, v) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
        out.append(np.arccos(np.clip(cos, -1, 1)))
    return np.stack(out, 1)


def reference_lscm(vertices, faces, pinned, pinned_uv):
    """Dense least squares of paper eq. 7–9 in the real (u, v) unknowns: Σ A ‖M v − R90 M u‖²."""
    n = len(vertices)
    rows = []
    for f in faces:
        p = vertices[f]
        ex = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
        nrm = np.cross(p[1] - p[0], p[2] - p[0])
        area = 0.5 * np.linalg.norm(nrm)
        ey = np.cross(nrm / np.linalg.norm(nrm), ex)
        x, y = (p - p[0]) @ ex, (p - p[0]) @ ey
        m = np.array([[y[1] - y[2], y[2] - y[0], y[0] - y[1]],
                      [x[2] - x[1], x[0] - x[2], x[1] - x[0]]]) / (2 * area)
        r90 = np.array([[0.0, -1.0], [1.0, 0.0]])
        block = np.zeros((2, 2 * n))
        block[:, f] = -r90 @ m          # u coefficients
        block[:, n + f] = m             # v coefficients
        rows.append(np.sqrt(area) * block)
    a = np.vstack(rows)
    fixed = np.concatenate([pinned, n + pinned])
    values = np.concatenate([pinned_uv[:, 0], pinned_uv[:, 1]])
    free = np.setdiff1d(np.arange(2 * n), fixed)
    sol = np.zeros(2 * n)
    sol[fixed] = values
    sol[free] = np.linalg.lstsq(a[:, free], -a[:, fixed] @ values, rcond=None)[0]
    uv = np.stack([sol[:n], sol[n:]], 1)
    return uv, float(np.sum((a @ sol) ** 2))


def test_plane_flattening_is_a_similarity():
    mesh = plane(tilt=0.7, n=21, m=15, jitter=0.4)
    surf = select_surface(mesh)
    flat = flatten(surf)
    uv3 = np.c_[flat.uv, np.zeros(len(flat.uv))]
    np.testing.assert_allclose(corner_angles(uv3, surf.faces), corner_angles(surf.vertices, surf.faces),
                               atol=1e-9)
    assert flat.e_lscm < 1e-9
    assert flat.energy < 1e-18
    assert flat.flipped_faces == 0
    # pinned at their 3D distance: unit scale
    assert flat.k == pytest.approx(1.0, abs=1e-9)


def test_developable_cylinder_has_tiny_lscm_error():
    surf = select_surface(cylinder(n=81, m=41))
    flat = flatten(surf)
    assert flat.e_lscm < 1e-3
    assert flat.flipped_faces == 0


def test_sphere_cap_error_is_measurable_and_positive():
    flat = flatten(select_surface(sphere_cap(n=31, m=31)))
    assert 1e-3 < flat.e_lscm < 0.2  # a sphere cannot be flattened without scale change


def test_energy_matches_independent_dense_solve():
    mesh = grid_mesh(lambda u, v: np.stack([0.2 * u, 0.15 * v, 0.03 * np.sin(5 * u) * np.cos(4 * v)], 1),
                     n=14, m=11, jitter=0.3, seed=3)
    surf = select_surface(mesh)
    pins = far_boundary_pair(surf.vertices, surf.faces)
    pinned_uv = np.array([[0.0, 0.0], [np.linalg.norm(surf.vertices[pins[1]] - surf.vertices[pins[0]]), 0.0]])
    uv = lscm(surf.vertices, surf.faces, pins, pinned_uv)
    ref_uv, ref_energy = reference_lscm(surf.vertices, surf.faces, pins, pinned_uv)
    energy = conformal_energy(surf.vertices, surf.faces, uv)
    assert energy == pytest.approx(ref_energy, rel=1e-2)
    assert energy == pytest.approx(ref_energy, rel=1e-8)  # same optimum, to round-off
    np.testing.assert_allclose(uv, ref_uv, atol=1e-10)


def test_energy_matches_libigl():
    igl = pytest.importorskip("igl")
    surf = select_surface(sphere_cap(n=41, m=41, jitter=0.3))
    pins = far_boundary_pair(surf.vertices, surf.faces)
    uv = lscm(surf.vertices, surf.faces, pins)
    result = igl.lscm(surf.vertices, surf.faces, pins, uv[pins])
    uv_igl = result[0] if isinstance(result, tuple) else result
    e_ours = conformal_energy(surf.vertices, surf.faces, uv)
    e_igl = conformal_energy(surf.vertices, surf.faces, np.asarray(uv_igl))
    assert e_ours == pytest.approx(e_igl, rel=1e-2)
    assert e_ours <= e_igl * (1 + 1e-9)
    np.testing.assert_allclose(uv, uv_igl, atol=1e-8)


def test_scale_invariance_of_k_and_error():
    cap = sphere_cap(n=21, m=21)
    base = select_surface(cap)
    big = select_surface(Mesh(vertices=cap.vertices * 3.0, faces=cap.faces))
    a, b = flatten(base), flatten(big)
    assert a.k == pytest.approx(b.k, rel=1e-9)
    assert a.e_lscm == pytest.approx(b.e_lscm, rel=1e-7)
    np.testing.assert_allclose(b.uv, 3.0 * a.uv, atol=1e-9)


def test_face_scale_definition():
    """k_j = sqrt(A_T / a_t) face by face, k their mean, e_LSCM the mean relative deviation."""
    surf = select_surface(sphere_cap(n=11, m=11))
    flat = flatten(surf)
    uv = flat.uv[surf.faces]
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    a2 = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    kj = np.sqrt(surf.areas / a2)
    np.testing.assert_allclose(flat.face_scale, kj, rtol=1e-12)
    assert flat.k == pytest.approx(kj.mean())
    assert flat.e_lscm == pytest.approx(np.mean(np.abs(kj - kj.mean())) / kj.mean())


def test_the_nested_dissection_order_gives_the_same_map(monkeypatch):
    """Large systems are solved in a nested-dissection order: a permutation of the unknowns
    that gives the same map as SuperLU's own order."""
    import postproc.geometry.flatten as flat

    mesh = sphere_cap(radius=0.25, n=41)
    pins = far_boundary_pair(mesh.vertices, mesh.faces)
    want = lscm(mesh.vertices, mesh.faces, pins)  # a small mesh: minimum degree
    edges = mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    order = flat.dissection_order(mesh.vertices, edges)
    assert np.array_equal(np.sort(order), np.arange(len(mesh.vertices)))
    monkeypatch.setattr(flat, "DISSECTION_ABOVE", 0)
    got = lscm(mesh.vertices, mesh.faces, pins)
    np.testing.assert_allclose(got, want, atol=1e-9)
    e_got, e_want = (conformal_energy(mesh.vertices, mesh.faces, uv) for uv in (got, want))
    assert abs(e_got - e_want) <= 1e-9 * e_want
