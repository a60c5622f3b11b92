"""An independent replay of a timed trajectory: what the laser digitizes when the robot runs it.

Written apart from ``postproc.scanner.simulate`` on purpose (the tests compare the two): it
reads only the files the main command writes — the trajectory CSV (t, q1..q6, scan) and the
report (robot model, part pose, tool pose in mm) — moves the robot with Pinocchio's forward
kinematics of the robot's URDF, and casts the laser fan forward at every sample where the
scan output is on: rays in the plane of the tool's z (the beam) and x (the laser line) from the
fan's apex (the report's ``scanner_model.fan_apex_mm`` behind the scanner origin C0, itself
``standoff`` behind the TCP), ``laser_width`` wide at the standoff, kept where they hit the
part first, inside the distance range along the beam (from C0), within the view angle, and
where a camera of the report's ``scanner_model.cameras_mm`` (tool frame, from C0) sees the
hit unblocked, the face turned to it by at most ``camera_max_angle_deg`` (a report without a
scanner model: the apex at C0, no camera). The part's up-facing faces (normals within
``cone`` of up) are covered with area samples; a sample is digitized when a kept hit lands
within ``radius`` of it.

    python tests/replay.py PART --units U --trajectory traj.csv --report report.json [--up X,Y,Z]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}


def read_trajectory(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (K,), q (K, 6), scan (K,) bool) from the main command's trajectory CSV."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], np.array(rows[1:], dtype=float)
    col = {name: i for i, name in enumerate(head)}
    q = body[:, [col[f"q{j}"] for j in range(1, 7)]]
    return body[:, col["t"]], q, body[:, col["scan"]] > 0.5


def tcp_poses(urdf: Path, q: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """(K, 4, 4) TCP poses in the base frame: Pinocchio FK of the frame 'flange' · tool."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    fid = model.getFrameId("flange")
    out = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        pin.framesForwardKinematics(model, data, qi)
        out[i] = data.oMf[fid].homogeneous @ tool
    return out


def area_samples(vertices: np.ndarray, faces: np.ndarray, spacing: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """Random area-uniform points (n, 3) on the faces, about one per spacing², with their
    face index."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    n = max(1, int(area.sum() / spacing ** 2))
    face = rng.choice(len(faces), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    pts = a[face] + u[:, None] * (b[face] - a[face]) + v[:, None] * (c[face] - a[face])
    return pts, face


def gmsh_mesh(part: Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) m, faces (F, 3)) of a STEP or IGES file as gmsh meshes it by itself:
    its default sizes, refined by curvature (20 elements a full turn) where it can, at most 2 mm."""
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(part))
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2.0)
        try:
            gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 20)
            gmsh.model.mesh.generate(2)
        except Exception:  # a periodic face it cannot mesh so: its plain sizes then
            gmsh.model.mesh.clear()
            gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
            gmsh.model.mesh.generate(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        types, _, nodes = gmsh.model.mesh.getElements(2)
        tri = np.asarray(nodes[list(types).index(2)], np.int64).reshape(-1, 3)
        index = np.zeros(int(np.max(tags)) + 1, np.int64)
        index[np.asarray(tags, np.int64)] = np.arange(len(tags))
        return np.asarray(xyz, float).reshape(-1, 3) * 1e-3, index[tri]
    finally:
        gmsh.finalize()


def load_run(part: Path, units: str, report: Path):
    """(report dict, part vertices (V, 3) m in its frame, faces (F, 3), part pose (4, 4) m,
    tool (4, 4) m, vertices in the robot base frame) of a main-command run."""
    import trimesh

    rep = json.loads(Path(report).read_text())
    if Path(part).suffix.lower() in (".step", ".stp", ".iges", ".igs"):
        verts, faces = gmsh_mesh(part)
    else:
        mesh = trimesh.load(str(part), force="mesh", process=False)
        verts = np.asarray(mesh.vertices, float) * UNITS[units]
        faces = np.asarray(mesh.faces, np.int64)
    part_pose = np.array(rep["part_pose"], float)
    part_pose[:3, 3] *= 1e-3
    tool = np.array(rep["tool_pose"], float)
    tool[:3, 3] *= 1e-3
    return rep, verts, faces, part_pose, tool, verts @ part_pose[:3, :3].T + part_pose[:3, 3]


def replay(part: Path, units: str, trajectory: Path, report: Path, up=(0.0, 0.0, 1.0),
           cone: float = 60.0, laser_width: float = 0.077, standoff: float = 0.060,
           distance: tuple[float, float] = (0.035, 0.079), view: float = 60.0,
           rays: int = 121, radius: float = 0.6e-3, spacing: float = 1.0e-3, where=None) -> dict:
    """Replay and return {"coverage": share of the up-facing area digitized, "up_area_mm2",
    "samples", "frames", "digitized": (samples,) bool} (lengths in m in the arguments). where: (points (n, 3), part frame,
    m) → bool, the up-facing area to count (default all)."""
    import trimesh
    from scipy.spatial import cKDTree
    from trimesh.ray.ray_triangle import RayMeshIntersector

    rep, verts, faces, part_pose, tool, world = load_run(part, units, report)
    t, q, scan = read_trajectory(trajectory)
    urdf = REPO / "robots" / rep["robot_model"] / "robot.urdf"
    poses = tcp_poses(urdf, q[scan], tool)
    # up-facing faces (part frame), sampled
    n = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
    u = np.asarray(up, float) / np.linalg.norm(up)
    upward = np.flatnonzero(n @ u >= math.cos(math.radians(cone)))
    rng = np.random.default_rng(1)
    pts, _ = area_samples(world, faces[upward], spacing, rng)
    if where is not None:
        pts = pts[where((pts - part_pose[:3, 3]) @ part_pose[:3, :3])]
    # the fan, forward from its apex
    model = rep.get("scanner_model") or {}
    apex = 1e-3 * float(model.get("fan_apex_mm", 0.0))
    cameras = [1e-3 * np.asarray(c, float) for c in model.get("cameras_mm", [])]
    cos_cam = math.cos(math.radians(float(model.get("camera_max_angle_deg", 90.0))))
    half = math.atan(0.5 * laser_width / (standoff + apex))
    phi = np.linspace(-half, half, rays)
    z, x = poses[:, :3, 2], poses[:, :3, 0]
    y = np.cross(z, x)
    c0 = poses[:, :3, 3] - standoff * z
    dirs = (np.cos(phi)[None, :, None] * z[:, None] + np.sin(phi)[None, :, None] * x[:, None]).reshape(-1, 3)
    origins = np.repeat(c0 - apex * z, rays, axis=0)
    start = np.repeat(c0, rays, axis=0)
    axis = np.repeat(z, rays, axis=0)
    side = np.repeat(y, rays, axis=0)
    tm = trimesh.Trimesh(world, faces, process=False)
    hits = []
    caster = RayMeshIntersector(tm)
    try:
        from trimesh.ray.ray_pyembree import RayMeshIntersector as Fast

        caster = Fast(tm)
    except Exception:
        pass
    face_n = np.cross(world[faces[:, 1]] - world[faces[:, 0]], world[faces[:, 2]] - world[faces[:, 0]])
    face_n /= np.linalg.norm(face_n, axis=1, keepdims=True) + 1e-300
    for a in range(0, len(dirs), 400_000):
        o, d, ax = origins[a:a + 400_000], dirs[a:a + 400_000], axis[a:a + 400_000]
        loc, ray, tri = caster.intersects_location(o, d, multiple_hits=False)
        depth = np.einsum("ij,ij->i", loc - start[a:a + 400_000][ray], ax[ray])
        cosv = -np.einsum("ij,ij->i", d[ray], face_n[tri])
        ok = (depth >= distance[0]) & (depth <= distance[1]) & (cosv >= math.cos(math.radians(view)))
        if cameras:  # a camera must see the lit point
            k = np.flatnonzero(ok)
            seen = np.zeros(len(k), dtype=bool)
            for cam in cameras:
                pos = (start[a:a + 400_000][ray[k]] + cam[1] * side[a:a + 400_000][ray[k]]
                       + cam[2] * ax[ray[k]])
                sight = loc[k] - pos
                dist = np.linalg.norm(sight, axis=1)
                sight /= dist[:, None]
                turned = -np.einsum("ij,ij->i", sight, face_n[tri[k]]) >= cos_cam
                t_loc, t_ray, _ = caster.intersects_location(pos[turned], sight[turned], multiple_hits=False)
                first = np.full(int(turned.sum()), np.inf)
                first[t_ray] = np.einsum("ij,ij->i", t_loc - pos[turned][t_ray], sight[turned][t_ray])
                seen[np.flatnonzero(turned)[first >= dist[turned] - 2e-4]] = True
            ok[k[~seen]] = False
        hits.append(loc[ok])
    hits = np.vstack(hits) if hits else np.zeros((0, 3))
    got = np.zeros(len(pts), dtype=bool)
    if len(hits):
        d, _ = cKDTree(hits).query(pts, distance_upper_bound=radius)
        got = np.isfinite(d)
    area = 0.5 * np.linalg.norm(np.cross(world[faces[upward, 1]] - world[faces[upward, 0]],
                                         world[faces[upward, 2]] - world[faces[upward, 0]]), axis=1).sum()
    return {"coverage": float(got.mean()), "up_area_mm2": float(area * 1e6), "samples": int(len(pts)),
            "frames": int(len(poses)), "digitized": got}


def housing_clearance(part: Path, units: str, trajectory: Path, report: Path, body, standoff: float,
                      up=(0.0, 0.0, 1.0), spacing: float = 0.5e-3, near: float = 0.02) -> dict:
    """The scanner housing's distance to the part along the whole trajectory: ``body`` boxes
    ((centre (3,), size (3,)), m) in the scanner frame (origin ``standoff`` behind the TCP on
    its z, x its x), placed by Pinocchio FK at every sample; the distance is the smallest
    signed distance of the boxes at the part's area samples (``spacing`` apart) and its
    vertices (negative inside a box). Returns {"min_mm" (or None where the housing never came
    within ``near``), "at_s", "table_mm": the lowest box corner's height above the part's
    lowest point along up}."""
    from scipy.spatial import cKDTree

    rep, verts, faces, part_pose, tool, world = load_run(part, units, report)
    pts, _ = area_samples(world, faces, spacing, np.random.default_rng(2))
    pts = np.vstack([pts, world])
    tree = cKDTree(pts)
    t, q, _ = read_trajectory(trajectory)
    poses = tcp_poses(REPO / "robots" / rep["robot_model"] / "robot.urdf", q, tool)
    u = part_pose[:3, :3] @ (np.asarray(up, float) / np.linalg.norm(up))
    floor = float((world @ u).min())
    best, at, table = math.inf, None, math.inf
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    for k, T in enumerate(poses):
        R, c0 = T[:3, :3], T[:3, 3] - standoff * T[:3, 2]
        for centre, size in body:
            half = 0.5 * np.asarray(size, float)
            c = c0 + R @ np.asarray(centre, float)
            table = min(table, float((((signs * half) @ R.T + c) @ u).min()) - floor)
            idx = tree.query_ball_point(c, float(np.linalg.norm(half)) + near)
            if not idx:
                continue
            local = np.abs((pts[idx] - c) @ R) - half
            sdf = np.linalg.norm(np.maximum(local, 0.0), axis=1) + np.minimum(local.max(axis=1), 0.0)
            d = float(sdf.min())
            if d < best:
                best, at = d, float(t[k])
    return {"min_mm": None if at is None else best * 1e3, "at_s": at, "table_mm": table * 1e3}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part")
    p.add_argument("--units", default="mm")
    p.add_argument("--trajectory", required=True)
    p.add_argument("--report", required=True)
    p.add_argument("--up", default="0,0,1")
    p.add_argument("--laser-width", type=float, default=77.0)
    args = p.parse_args(argv)
    up = tuple(float(v) for v in args.up.split(","))
    got = replay(Path(args.part), args.units, Path(args.trajectory), Path(args.report), up,
                 laser_width=args.laser_width * 1e-3)
    got.pop("digitized")
    print(json.dumps(got))
    return 0


if __name__ == "__main__":
    sys.exit(main())
