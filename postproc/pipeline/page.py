"""What the scan report page shows, computed: the part as displayed (simplified above
``DISPLAY_FACES``, coloured by coverage and by the reason of what was missed), the robot's
links, housing and beam at the replay's frames (forward kinematics), the pose of the
smallest clearance with the two bodies' nearest points, and the cycle time by what the robot
does. :mod:`postproc.report.page` draws them; :func:`scan_page` does both.
"""

from __future__ import annotations

import numpy as np

from ..geometry.simplify import simplified
from ..report.page import FRAMES, ClosestPose, PageData, PartView, RobotReplay, render_page
from ..robot.bodies import tool_bodies
from ..robot.cell import translation
from .solve import collision_scene

# scipy and pinocchio are imported where used: heavy to load, and `import postproc` stays fast

#: a part with more faces than this is shown simplified to this many (said on the page)
DISPLAY_FACES = 60_000


def scan_page(plan, cov, report: dict, path=None, scanning: np.ndarray | None = None, tp=None) -> str:
    """The page's HTML text (no I/O; the same inputs give the same bytes).

    plan: the :class:`~postproc.pipeline.stages.Plan`; cov: its simulated
    :class:`~postproc.scanner.simulate.Coverage`; report: the job's report dict (figures for the
    table). path, scanning: the path drawn and where the laser is on (default: the plan's path,
    on throughout). tp: the :class:`~postproc.pipeline.timed.TimedPlan` of the main job (the
    robot replay and the time plots), or None (``scanpost simulate``: no robot).
    """
    return render_page(page_data(plan, cov, path, scanning, tp), report)


def page_data(plan, cov, path=None, scanning: np.ndarray | None = None, tp=None) -> PageData:
    """The page's geometry and figures (arguments as :func:`scan_page`'s)."""
    to_world = np.eye(4) if tp is None else np.asarray(tp.robot_plan.joints.part_pose, float)
    part = part_view(plan, cov, to_world)
    path = plan.path if path is None else path
    if tp is None:
        return PageData(part=part, path=path, scanning=scanning, to_world=to_world)
    return PageData(part=part, path=path, scanning=scanning, to_world=to_world, trajectory=tp.trajectory,
                    limits=tp.robot_plan.robot.limits, scan_speed=tp.timing.scan_speed,
                    cycle=cycle_breakdown(tp.trajectory), robot=robot_replay(tp))


def part_view(plan, cov, to_world: np.ndarray) -> PartView:
    """The part as shown, in the page's frame (``to_world`` (4, 4) from the part's)."""
    mesh, surface = plan.mesh, plan.surface
    n = len(mesh.faces)
    klass = np.full(n, 3, dtype=np.int64)
    klass[surface.face_ids] = cov.klass
    noise = np.full(n, np.nan)
    noise[surface.face_ids] = cov.face_noise
    patch = np.full(n, -1, dtype=np.int64)
    for i, p in enumerate(plan.patches):
        if p.passes and not p.fill:
            patch[p.surface.face_ids] = i
    reasons, reason = _missed_reasons(plan, cov, n)
    v, f = mesh.vertices, mesh.faces
    if n > DISPLAY_FACES:
        from scipy.spatial import cKDTree

        v, f = simplified(mesh.vertices, mesh.faces, DISPLAY_FACES)
        _, near = cKDTree(mesh.vertices[mesh.faces].mean(axis=1)).query(v[f].mean(axis=1), k=8)
        agree = np.einsum("nkj,nj->nk", _face_normals(mesh.vertices, mesh.faces)[near], _face_normals(v, f)) > 0
        nearest = np.where(agree.any(axis=1), near[np.arange(len(near)), agree.argmax(axis=1)], near[:, 0])
        klass, noise, patch = klass[nearest], noise[nearest], patch[nearest]
        reason = None if reason is None else reason[nearest]
    v = v @ to_world[:3, :3].T + to_world[:3, 3]
    return PartView(vertices=v, faces=f, klass=klass, noise=noise, patch=patch, reasons=tuple(reasons),
                    reason=reason, faces_planned=n, faces_read=max(mesh.faces_read, n), patches=len(plan.patches))


def _missed_reasons(plan, cov, n_mesh: int) -> tuple[list[str], np.ndarray | None]:
    """(the reasons, (F,) per face of the mesh the index of the reason of most of its missed
    area) from ``cov.why``; None where the coverage has no reasons."""
    why = getattr(cov, "why", None)
    if why is None:
        return [], None
    missed = why != ""
    reasons = sorted(set(why[missed].tolist()))
    if not reasons:
        return [], None
    code = np.array([reasons.index(w) if w else -1 for w in why.tolist()])
    face = plan.surface.face_ids[cov.samples.face]
    weight = np.zeros((n_mesh, len(reasons)))
    np.add.at(weight, (face[missed], code[missed]), cov.samples.weight[missed])
    return reasons, np.argmax(weight, axis=1)


def _face_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(F, 3) area-weighted normals of the faces f of v."""
    return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])


def _box_edges(pose: np.ndarray, size) -> np.ndarray:
    """(12, 2, 3) the edges of a box (centre pose (4, 4), sizes (3,), m)."""
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    w = (corners * np.asarray(size)) @ pose[:3, :3].T + pose[:3, 3]
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return np.stack([w[[a, b]] for a, b in pairs])


class _Kinematics:
    """Forward kinematics of the robot's links, the scanner housing and the beam at joint values."""

    def __init__(self, tp) -> None:
        rp = tp.robot_plan
        scanner = rp.plan.settings.scanner
        self.tool = rp.tool
        self.to_scanner = rp.tool @ translation(0.0, 0.0, -scanner.standoff)  # flange → scanner origin
        self.boxes = [(b.pose, b.dims) for b in tool_bodies(self.to_scanner, scanner) if b.kind == "box"]
        self.model = rp.robot.model
        self.data = self.model.createData()
        self.flange = self.model.getFrameId("flange")

    def at(self, q: np.ndarray, laser_on: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(the arm's polyline (9, 3): base, joints, flange, scanner origin; the housing's edges
        (E, 2, 3); the beam (2, 3), from the scanner origin to the TCP, or a point where the
        laser is off), m, base frame."""
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        pin.updateFramePlacements(self.model, self.data)
        joints = [np.zeros(3)] + [self.data.oMi[j].translation.copy() for j in range(1, 7)]
        flange = self.data.oMf[self.flange].homogeneous
        c0 = (flange @ self.to_scanner)[:3, 3]
        tcp = (flange @ self.tool)[:3, 3]
        arm = np.array(joints + [flange[:3, 3], c0])
        edges = [_box_edges(flange @ pose, size) for pose, size in self.boxes]
        edges = np.concatenate(edges) if edges else np.zeros((0, 2, 3))
        beam = np.stack([c0, tcp]) if laser_on else np.stack([c0, c0])
        return arm, edges, beam


def robot_replay(tp) -> RobotReplay:
    """The robot at ``FRAMES`` times spread over the cycle, and at its smallest clearance."""
    traj = tp.trajectory
    kin = _Kinematics(tp)
    index = np.unique(np.searchsorted(traj.t, np.linspace(0.0, traj.t[-1], FRAMES)).clip(0, len(traj.t) - 1))
    arm, edges, beam = zip(*(kin.at(traj.q[i], bool(traj.scan[i])) for i in index))
    closest = None
    if tp.clearance is not None:
        c = tp.clearance.smallest
        q = traj.q[c.index]
        exact, p1, p2 = collision_scene(tp.robot_plan).nearest_points(q, c.first, c.second)
        closest = ClosestPose(t=float(traj.t[c.index]), arm=kin.at(q, bool(traj.scan[c.index]))[0],
                              first=c.first, second=c.second, distance=float(exact), bound=float(c.distance),
                              points=np.stack([p1, p2]))
    return RobotReplay(t=traj.t[index], arm=np.stack(arm), housing=np.stack(edges), beam=np.stack(beam),
                       closest=closest)


def cycle_breakdown(traj) -> dict[str, float]:
    """The cycle time by what the robot does, s: scanning (laser on), run-in and run-out (the
    rest of the scanning moves), linking (the moves between two runs), approach and return
    (the moves before the first run and after the last: from and to home)."""
    out = {"scanning": 0.0, "run-in and run-out": 0.0, "linking": 0.0, "approach and return": 0.0}
    scans = [i for i, m in enumerate(traj.moves) if m.kind == "scan"]
    for i, m in enumerate(traj.moves):
        if m.kind == "scan":
            on = m.duration if m.scan_window is None else m.scan_window[1] - m.scan_window[0]
            out["scanning"] += on
            out["run-in and run-out"] += m.duration - on
        elif not scans or i < scans[0] or i > scans[-1]:
            out["approach and return"] += m.duration
        else:
            out["linking"] += m.duration
    return out
