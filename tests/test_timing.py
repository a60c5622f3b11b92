"""Conditioning (B-splines), timing (TOPP-RA + ruckig) and the main command."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from postproc.motion.conditioning import Conditioning, condition
from postproc.pipeline import PlanSettings, plan_mesh, plan_timed, timing_report
from postproc.robot.arm import load_robot

from conftest import REPO, cylinder, plane

PARTS = REPO / "examples" / "parts"


@pytest.fixture(scope="module")
def timed_plate():
    plan = plan_mesh(plane(width=0.3, height=0.2, n=31, m=21, jitter=0.3), PlanSettings())
    return plan, plan_timed(plan, "melfa", conditioning=Conditioning(run_in=None), rate=1000.0)


def test_conditioning_keeps_within_tolerance_and_resamples_uniformly():
    plan = plan_mesh(cylinder(radius=0.3, length=0.4, angle=0.8, jitter=0.3), PlanSettings())
    tp = condition(plan.path, Conditioning(run_in=0.01))
    assert tp.deviation_position <= 0.05e-3
    # the reported deviation is the one reached (the raw orientation turns quickly where a
    # pass meets the outline, more than the 5 mm knots can follow within 0.5°)
    assert tp.deviation_angle < math.radians(3)
    p = tp.path
    assert set(np.unique(p.pass_index)) == set(np.unique(plan.path.pass_index))
    for r in p.runs():
        steps = np.linalg.norm(np.diff(p.position[r], axis=0), axis=1)
        assert steps.max() < 1.0e-3 * 1.001 and steps.min() > 0.99e-3
        scan = tp.scanning[r]
        assert not scan[0] and not scan[-1] and scan.sum() > 100  # run-in and run-out
        ext = np.linalg.norm(p.position[r][-1] - p.position[r][scan][-1])
        assert ext == pytest.approx(0.01, rel=0.15)
    # smoothed points stay on the cylinder
    radius = np.linalg.norm(p.position[tp.scanning][:, 1:], axis=1)
    assert np.abs(radius - 0.3).max() < 2e-4
    np.testing.assert_allclose(np.einsum("ij,ij->i", p.laser_dir, p.beam_axis), 0, atol=1e-12)


def test_conditioning_removes_noise_a_raw_fit_would_keep():
    mesh = plane(width=0.3, height=0.2, n=61, m=41)
    v = mesh.vertices.copy()
    v[:, 2] += np.random.default_rng(1).normal(0, 0.02e-3, len(v))  # 20 µm bumps: noisy normals
    from postproc.model import Mesh

    plan = plan_mesh(Mesh(v, mesh.faces), PlanSettings())
    raw = plan.path.beam_axis
    raw_turn = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", raw[1:], raw[:-1]), -1, 1)))
    tp = condition(plan.path, Conditioning(angle_tolerance=math.radians(1.0)))
    c = tp.path.beam_axis
    turn = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", c[1:], c[:-1]), -1, 1)))
    same = np.diff(tp.path.pass_index) == 0
    assert turn[same].max() < raw_turn.max()
    assert tp.deviation_angle <= math.radians(1.0)


def test_timed_plate_respects_limits_at_1khz(timed_plate):
    _, tp = timed_plate
    traj = tp.trajectory
    robot = load_robot("rv-7frl")
    assert np.diff(traj.t).max() == pytest.approx(1e-3, abs=1e-9)
    assert (np.abs(traj.qd) <= robot.limits.velocity * 1.01).all()
    assert (np.abs(traj.qdd) <= robot.limits.acceleration * 1.01).all()
    for m in traj.moves:  # jerk on the ruckig moves (away from their ends)
        if m.kind != "link":
            continue
        sel = (traj.t > m.start + 3e-3) & (traj.t < m.start + m.duration - 3e-3)
        if sel.any():
            assert (np.abs(traj.jerk[sel]) <= robot.limits.jerk * 1.01).all()
    # starts and ends at home, at rest
    np.testing.assert_allclose(traj.q[0], robot.home, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], robot.home, atol=1e-9)
    assert np.abs(traj.qd[[0, -1]]).max() < 1e-9


def test_tcp_speed_while_scanning_is_the_scan_speed(timed_plate):
    plan, tp = timed_plate
    traj = tp.trajectory
    v = tp.timing.scan_speed
    assert v == pytest.approx(plan.settings.scanner.frame_rate * plan.settings.scanner.line_pitch)
    inside = traj.scan.copy()
    inside[1:] &= traj.scan[:-1]
    inside[:-1] &= traj.scan[1:]  # not the edge samples (one-sided differences)
    speed = traj.tcp_speed[inside]
    assert not traj.slow
    assert np.abs(speed / v - 1).max() < 0.02
    # one scanner on/off pair per run, in time order
    ons = [e for e in traj.events if e[1]]
    assert len(ons) == len(traj.events) // 2 == plan.path.n_passes
    assert all(a[0] < b[0] for a, b in zip(traj.events, traj.events[1:]))


def test_cycle_time_is_close_to_its_lower_bound(timed_plate):
    _, tp = timed_plate
    traj = tp.trajectory
    assert traj.lower_bound <= traj.cycle_time <= 1.05 * traj.lower_bound
    r = timing_report(tp)
    assert r["cycle_time_s"] == pytest.approx(traj.cycle_time, abs=1e-3)
    assert len(r["joint_acc_limits"]) == 6 and max(r["peak_velocity_fraction"]) <= 1.01


def test_override_slows_the_linking_moves(timed_plate):
    plan, fast = timed_plate
    slow = plan_timed(plan, "melfa", conditioning=Conditioning(run_in=None), override=0.25)
    link = lambda tp: sum(m.duration for m in tp.trajectory.moves if m.kind == "link")  # noqa: E731
    assert link(slow) > 1.5 * link(fast)
    assert (np.abs(slow.trajectory.qd) <= load_robot("rv-7frl").limits.velocity * 0.25 * 1.01).all()


def test_main_command_writes_trajectory_and_report(cli, tmp_path):
    traj, rep = tmp_path / "traj.csv", tmp_path / "report.json"
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--trajectory", traj, "--report", rep)
    assert run.code == 0, run.err
    assert run.out.startswith("1 ' scanpost")  # the MELFA program on stdout
    assert "cycle" in run.err
    rows = list(csv.reader(io.StringIO(traj.read_text())))
    assert rows[0][:8] == ["t", "q1", "q2", "q3", "q4", "q5", "q6", "scan"]
    data = np.array(rows[1:], float)
    assert np.diff(data[:, 0]).max() == pytest.approx(1 / 250, abs=1e-6)
    assert set(np.unique(data[:, 7])) == {0.0, 1.0}
    r = json.loads(rep.read_text())
    for key in ("robot_model", "cycle_time_s", "cycle_time_lower_bound_s", "scan_speed_mm_s",
                "tool_pose", "part_pose", "joint_acc_limits", "peak_velocity_fraction",
                "peak_acceleration_fraction", "peak_jerk_fraction_linking_moves",
                "smoothing_deviation_mm", "smoothing_deviation_deg"):
        assert key in r, key
    assert r["cycle_time_s"] <= 1.05 * r["cycle_time_lower_bound_s"]
    assert data[-1, 0] == pytest.approx(r["cycle_time_s"], abs=1e-3)


def test_main_command_scan_speed_option(cli, tmp_path):
    rep = tmp_path / "r.json"
    run = cli(PARTS / "low_curvature.stl", "--robot", "kuka", "--scan-speed", "60", "--report", rep, "-q")
    assert run.code == 0, run.err
    r = json.loads(rep.read_text())
    assert r["scan_speed_mm_s"] == 60.0
    assert r["cycle_time_lower_bound_s"] < r["path_length_mm"] / 30.0


def test_bad_timing_options(cli, tmp_path):
    for argv in (["--override", "0"], ["--override", "150"], ["--scan-speed", "-1"], ["--rate", "0"]):
        run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--report", tmp_path / "r.json", *argv)
        assert run.code == 2 and run.out == "", argv
        assert not (tmp_path / "r.json").exists()
