"""Closed-form kinematics of ortho-parallel arms with a spherical wrist (OPW).

The parametrisation is the one of Brandstötter, Angerer and Hofbaur, "An analytical solution
of the inverse kinematics problem of industrial serial manipulators with an ortho-parallel
basis and a spherical wrist" (2014): lengths a1, a2, b, c1, c2, c3, c4 and, per joint, a sign
and an offset relating the robot's joint value q to the model angle θ = sign·q + offset.
In the model's zero pose the arm stands upright: axis 1 is +z, axes 2 and 3 are +y, the
wrist centre is at (a1 + a2, b, c1 + c2 + c3) and the end frame is the base frame lifted by
c4. A constant transform ``tool`` takes the model's end frame to the robot's flange frame.

``derive`` reads the parameters off the joint axes of a robot in its zero pose; ``fk`` and
``ik`` are vectorised over poses. The code is written from the geometry, not ported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: branches returned by :func:`ik`: index = 4·shoulder + 2·elbow + wrist, each bit 0 or 1
N_BRANCHES = 8


@dataclass(frozen=True)
class OPWParams:
    """OPW lengths (m), per-joint sign (±1) and offset (rad), and the end→flange transform."""

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    sign: np.ndarray
    offset: np.ndarray
    tool: np.ndarray

    @property
    def reach(self) -> float:
        """Distance from axis 1 to the wrist centre with the arm stretched, m."""
        return abs(self.a1) + self.c2 + float(np.hypot(self.a2, self.c3))


class NotOPW(ValueError):
    """The kinematic chain is not ortho-parallel with a spherical wrist."""


def _rz(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    z, o = np.zeros_like(t), np.ones_like(t)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _ry(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    z, o = np.zeros_like(t), np.ones_like(t)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _closest_point(p1, u1, p2, u2) -> tuple[np.ndarray, float]:
    """Midpoint of the shortest segment between two lines, and its length."""
    w = p1 - p2
    b = u1 @ u2
    den = 1.0 - b * b
    if den < 1e-12:
        raise NotOPW("wrist axes 4 and 5 are parallel")
    t1 = (b * (u2 @ w) - (u1 @ w)) / den
    t2 = ((u2 @ w) - b * (u1 @ w)) / den
    a, c = p1 + t1 * u1, p2 + t2 * u2
    return 0.5 * (a + c), float(np.linalg.norm(a - c))


def derive(axes: np.ndarray, points: np.ndarray, flange: np.ndarray, tol: float = 1e-9) -> OPWParams:
    """OPW parameters of a 6R arm from its zero pose.

    axes: (6, 3) unit joint axes in the base frame at q = 0 (the direction of positive q).
    points: (6, 3) a point on each axis (the joint origins), m.
    flange: (4, 4) the flange pose at q = 0.
    Raises NotOPW when the geometry does not fit (the caller then verifies with FK anyway).
    """
    u = np.asarray(axes, float)
    p = np.asarray(points, float)
    ez = np.array([0.0, 0.0, 1.0])
    if abs(abs(u[0] @ ez) - 1) > tol or np.linalg.norm(p[0, :2]) > tol:
        raise NotOPW("axis 1 is not the base z axis")
    s1 = np.sign(u[0] @ ez)
    if abs(u[1] @ ez) > tol or abs(abs(u[1] @ u[2]) - 1) > tol:
        raise NotOPW("axes 2 and 3 are not parallel and horizontal")
    d = u[1]
    o1 = float(np.arctan2(-d[0], d[1]))  # Rz(o1)·e_y = axis 2
    arm = _rz(np.array(o1))
    P2, P3 = arm.T @ p[1], arm.T @ p[2]
    a1, c1 = float(P2[0]), float(P2[2])
    v = P3 - P2
    c2 = float(np.hypot(v[0], v[2]))
    o2 = float(np.arctan2(v[0], v[2]))
    s3 = np.sign(u[2] @ u[1])

    wc, gap = _closest_point(p[3], u[3], p[4], u[4])
    if gap > tol or np.linalg.norm(np.cross(wc - p[5], u[5])) > tol:
        raise NotOPW("the wrist axes do not meet in one point")
    W = arm.T @ wc
    b = float(W[1])
    f = arm.T @ u[3]
    if abs(f[1]) > tol:
        raise NotOPW("axis 4 is not in the arm plane")
    fv = W - P3
    f = f * np.sign(f @ fv) if abs(f @ fv) > tol else f
    s4 = np.sign((arm.T @ u[3]) @ f)
    beta = float(np.arctan2(f[0], f[2]))
    o3 = beta - o2
    fore = _ry(np.array(beta)).T @ np.array([fv[0], 0.0, fv[2]])
    a2, c3 = float(fore[0]), float(fore[2])

    frame = arm @ _ry(np.array(beta))
    u5 = frame.T @ u[4]
    if abs(u5[2]) > tol:
        raise NotOPW("axis 5 is not perpendicular to axis 4")
    o4 = float(np.arctan2(-u5[0], u5[1]))
    s5 = 1.0
    if abs(o4) > np.pi / 2 + 1e-9:
        o4 = float(np.arctan2(u5[0], -u5[1]))
        s5 = -1.0
    frame = frame @ _rz(np.array(o4))
    u6 = frame.T @ u[5]
    reach6 = (flange[:3, 3] - wc) @ u[5]
    s6 = np.sign(reach6) if abs(reach6) > tol else np.sign(u6[2]) or 1.0
    o5 = float(np.arctan2(s6 * u6[0], s6 * u6[2]))
    c4 = float(abs(reach6))
    if abs(u6[1]) > tol:
        raise NotOPW("axis 6 is not perpendicular to axis 5")

    sign = np.array([s1, 1.0, s3, s4, s5, s6])
    offset = np.array([o1, o2, o3, o4, o5, 0.0])
    params = OPWParams(a1, a2, b, c1, c2, c3, c4, sign, offset, np.eye(4))
    end0 = fk(params, np.zeros((1, 6)))[0]
    tool = np.linalg.solve(end0, flange)
    return OPWParams(a1, a2, b, c1, c2, c3, c4, sign, offset, tool)


def fk(params: OPWParams, q: np.ndarray) -> np.ndarray:
    """Flange poses (N, 4, 4) for joint values q (N, 6), rad → m."""
    q = np.atleast_2d(np.asarray(q, float))
    t = q * params.sign + params.offset
    k = np.hypot(params.a2, params.c3)
    psi3 = np.arctan2(params.a2, params.c3)
    x1 = params.a1 + params.c2 * np.sin(t[:, 1]) + k * np.sin(t[:, 1] + t[:, 2] + psi3)
    z1 = params.c1 + params.c2 * np.cos(t[:, 1]) + k * np.cos(t[:, 1] + t[:, 2] + psi3)
    c1, s1 = np.cos(t[:, 0]), np.sin(t[:, 0])
    wc = np.stack([c1 * x1 - s1 * params.b, s1 * x1 + c1 * params.b, z1], -1)
    rot = _rz(t[:, 0]) @ _ry(t[:, 1] + t[:, 2]) @ _rz(t[:, 3]) @ _ry(t[:, 4]) @ _rz(t[:, 5])
    out = np.zeros((len(q), 4, 4))
    out[:, :3, :3] = rot
    out[:, :3, 3] = wc + params.c4 * rot[:, :, 2]
    out[:, 3, 3] = 1.0
    return out @ params.tool


def ik(params: OPWParams, poses: np.ndarray) -> np.ndarray:
    """All 8 closed-form solutions (N, 8, 6) for flange poses (N, 4, 4), joint values in
    (−π, π]; NaN rows where a branch does not reach the pose. Limits are not applied.

    Branch index 4·shoulder + 2·elbow + wrist: shoulder 0 has the wrist centre in front of
    axis 1 in the arm plane, elbow 0 the positive elbow angle, wrist 0 sin θ5 ≥ 0.
    """
    poses = np.asarray(poses, float).reshape(-1, 4, 4)
    end = poses @ np.linalg.inv(params.tool)
    rot, pos = end[:, :3, :3], end[:, :3, 3]
    wc = pos - params.c4 * rot[:, :, 2]
    n = len(poses)
    k = np.hypot(params.a2, params.c3)
    psi3 = np.arctan2(params.a2, params.c3)
    theta = np.empty((n, 2, 2, 2, 6))
    rows = rot[:, 0, :], rot[:, 1, :], rot[:, 2, :]  # (N, 3) each
    with np.errstate(invalid="ignore"):
        r = np.sqrt(wc[:, 0] ** 2 + wc[:, 1] ** 2 - params.b ** 2)
        phi = np.arctan2(wc[:, 1], wc[:, 0])
        Z = wc[:, 2] - params.c1
        for sh, x1 in enumerate((r, -r)):
            t1 = phi - np.arctan2(params.b, x1)
            c1, s1 = np.cos(t1)[:, None], np.sin(t1)[:, None]
            # rows of Rz(−θ1)·R
            a0, a1_, a2_ = c1 * rows[0] + s1 * rows[1], c1 * rows[1] - s1 * rows[0], rows[2]
            X = x1 - params.a1
            cos_g = (X * X + Z * Z - params.c2 ** 2 - k * k) / (2 * params.c2 * k)
            cos_g = np.where(np.abs(cos_g) <= 1 + 1e-12, np.clip(cos_g, -1, 1), np.nan)
            g0 = np.arccos(cos_g)
            for el, g in enumerate((g0, -g0)):
                t2 = np.arctan2(X, Z) - np.arctan2(k * np.sin(g), params.c2 + k * np.cos(g))
                t3 = g - psi3
                c23, s23 = np.cos(t2 + t3)[:, None], np.sin(t2 + t3)[:, None]
                # M = Ry(−θ23)·Rz(−θ1)·R = Rz(θ4)·Ry(θ5)·Rz(θ6)
                m0 = c23 * a0 - s23 * a2_
                m1 = a1_
                m2 = s23 * a0 + c23 * a2_
                sin5 = np.hypot(m0[:, 2], m1[:, 2])
                t5 = np.arctan2(sin5, m2[:, 2])
                t4 = np.arctan2(m1[:, 2], m0[:, 2])
                t6 = np.arctan2(m2[:, 1], -m2[:, 0])
                singular = sin5 < 1e-12  # θ4 and θ6 turn together: put it all on θ6
                if singular.any():
                    t4 = np.where(singular, 0.0, t4)
                    t6 = np.where(singular, np.arctan2(m1[:, 0], m0[:, 0]), t6)
                # the other wrist: (θ4 + π, −θ5, θ6 + π) gives the same M
                for wr, (d4, s5, d6) in enumerate(((0.0, 1.0, 0.0), (np.pi, -1.0, np.pi))):
                    out = theta[:, sh, el, wr]
                    out[:, 0], out[:, 1], out[:, 2] = t1, t2, t3
                    out[:, 3], out[:, 4], out[:, 5] = t4 + d4, s5 * t5, t6 + d6
    q = wrap((theta.reshape(n, N_BRANCHES, 6) - params.offset) * params.sign)
    return np.where(np.isnan(q).any(-1, keepdims=True), np.nan, q)


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles into (−π, π]."""
    out = a - 2 * np.pi * np.rint(a / (2 * np.pi))
    return np.where(out <= -np.pi, out + 2 * np.pi, out)
