"""Conditioning (B-splines), timing (TOPP-RA + ruckig) and the main command."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from postproc.motion.conditioning import Conditioning, condition
from postproc.pipeline import PlanSettings, plan_mesh, plan_timed, timing_figures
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


def differenced_jerk(t: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """(K - 1, 6) jerk by forward differences of the sampled acceleration (not the code's own)."""
    return np.diff(qdd, axis=0) / np.diff(t)[:, None]


def test_timed_plate_respects_limits_at_1khz(timed_plate):
    _, tp = timed_plate
    traj = tp.trajectory
    robot = load_robot("rv-7frl")
    assert np.diff(traj.t).max() == pytest.approx(1e-3, abs=1e-9)
    assert (np.abs(traj.qd) <= robot.limits.velocity * 1.01).all()
    assert (np.abs(traj.qdd) <= robot.limits.acceleration * 1.01).all()
    # the jerk everywhere, linking moves and scanning runs, their seams included
    assert (np.abs(differenced_jerk(traj.t, traj.qdd)) <= robot.limits.jerk * 1.01).all()
    assert (np.abs(traj.jerk) <= robot.limits.jerk * 1.01).all()
    # starts and ends at home, at rest
    np.testing.assert_allclose(traj.q[0], robot.home, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], robot.home, atol=1e-9)
    assert np.abs(traj.qd[[0, -1]]).max() < 1e-9


def test_run_in_and_run_out_are_jerk_limited_at_any_sample_rate(timed_plate):
    """A step in acceleration (TOPP-RA's constant-acceleration pieces: the run-in starting
    at full acceleration) reads as a jerk that grows with the sample rate: sampled at 10 kHz
    the old timing's run-ins read 10 times what they read at 1 kHz. A jerk-limited run holds
    the limit at every rate (differences of a continuous acceleration never exceed its
    slope's bound)."""
    _, tp = timed_plate
    traj = tp.trajectory
    jmax = load_robot("rv-7frl").limits.jerk
    scans = [m for m in traj.moves if m.kind == "scan"]
    assert scans
    for m in scans:
        on, off = m.scan_window
        assert 0 < on < off < m.duration
        for rate in (1000.0, 10000.0):
            for a, b in ((0.0, on), (off, m.duration)):  # run-in, run-out
                t = np.linspace(a, b, max(3, int((b - a) * rate) + 1))
                _, qd, qdd = m.evaluate(t)
                assert (np.abs(differenced_jerk(t, qdd)) <= jmax * 1.01).all(), (m.pass_no, rate, a)
                if a == 0.0:  # from rest, at zero acceleration: no step at the seam with the link
                    assert np.abs(qd[0]).max() < 1e-12 and np.abs(qdd[0]).max() < 1e-9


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
    assert np.abs(speed / v - 1).max() < 1e-3  # constant: the run-in's ramp is over when the laser starts
    # one scanner on/off pair per run, in time order
    ons = [e for e in traj.events if e[1]]
    assert len(ons) == len(traj.events) // 2 == plan.path.n_passes
    assert all(a[0] < b[0] for a, b in zip(traj.events, traj.events[1:]))


def test_cycle_time_is_close_to_its_lower_bound(timed_plate):
    _, tp = timed_plate
    traj = tp.trajectory
    assert traj.lower_bound <= traj.cycle_time <= 1.05 * traj.lower_bound
    r = timing_figures(tp).to_dict()
    assert r["cycle_time_s"] == pytest.approx(traj.cycle_time, abs=1e-3)
    assert len(r["joint_acc_limits"]) == 6 and max(r["peak_velocity_fraction"]) <= 1.01


def test_override_slows_the_linking_moves(timed_plate):
    plan, fast = timed_plate
    slow = plan_timed(plan, "melfa", conditioning=Conditioning(run_in=None), override=0.25, rate=1000.0)
    link = lambda tp: sum(m.duration for m in tp.trajectory.moves if m.kind == "link")  # noqa: E731
    assert link(slow) > 1.5 * link(fast)
    lim, traj = load_robot("rv-7frl").limits, slow.trajectory
    assert (np.abs(traj.qd) <= lim.velocity * 0.25 * 1.01).all()
    # the override scales the jerk limits too (the old timing's run-ins: 3.1 times the limit)
    assert (np.abs(differenced_jerk(traj.t, traj.qdd)) <= lim.jerk * 0.25 * 1.01).all()
    r = timing_figures(slow).to_dict()
    assert r["joint_jerk_limits"] == pytest.approx(lim.jerk * 0.25, rel=1e-6)
    assert max(r["peak_jerk_fraction"]) <= 1.01


def test_where_the_limits_do_not_allow_the_scan_speed_the_run_slows_within_them(timed_plate):
    """Ten times the scan speed at a twentieth of the limits: the joint limits cannot hold the
    scan speed everywhere (at a tenth they may, where the placement keeps the wrist far from
    its singularity); the run slows there (reported) and keeps velocity, acceleration and jerk
    within the limits, and never goes faster than the scan speed."""
    plan, _ = timed_plate
    tp = plan_timed(plan, "melfa", conditioning=Conditioning(run_in=None), scan_speed=0.3,
                    override=0.05, rate=1000.0)
    traj, lim = tp.trajectory, load_robot("rv-7frl").limits
    assert traj.slow
    assert (np.abs(traj.qd) <= lim.velocity * 0.05 * 1.01).all()
    assert (np.abs(traj.qdd) <= lim.acceleration * 0.05 * 1.01).all()
    assert (np.abs(differenced_jerk(traj.t, traj.qdd)) <= lim.jerk * 0.05 * 1.01).all()
    in_runs = np.zeros(len(traj.t), dtype=bool)
    for m in traj.moves:
        if m.kind == "scan":
            in_runs |= (traj.t > m.start) & (traj.t < m.start + m.duration)
    assert traj.tcp_speed[in_runs].max() <= 0.3 * 1.005
    assert traj.lower_bound < traj.cycle_time


def test_jerk_limited_law_of_a_synthetic_run():
    """A path whose joint 4 turns fast in the middle (|q′| 20 rad/m: the joint velocity limit
    allows 50 mm/s there) at a scan speed of 100 mm/s: rest to rest over the whole length, at
    the scan speed exactly before and after the turn, slower through it, within the limits at
    10 kHz."""
    from scipy.special import erf

    from postproc.motion.profile import time_scan_run

    s = np.linspace(0.0, 0.3, 301)
    q = np.zeros((len(s), 6))
    q[:, 0] = 2.0 * s
    q[:, 3] = 20.0 * 0.02 * math.sqrt(math.pi) / 2 * erf((s - 0.15) / 0.02)  # q4′ = 20 exp(-((s - 0.15)/0.02)²)
    vmax, amax, jmax = np.full(6, 1.0), np.full(6, 10.0), np.full(6, 100.0)
    run, t_grid = time_scan_run(q, s, vmax, amax, jmax, 0.1)
    assert t_grid[0] == 0.0 and t_grid[-1] == pytest.approx(run.duration)
    t = np.linspace(0.0, run.duration, int(run.duration * 10000) + 1)
    sv, sd, sdd, _ = run.law(t)
    assert sv[0] == 0.0 and sv[-1] == pytest.approx(0.3, abs=1e-9)
    assert abs(sd[0]) + abs(sd[-1]) + abs(sdd[0]) + abs(sdd[-1]) < 1e-9
    assert (sd <= 0.1 * (1 + 1e-9)).all() and (np.diff(sv) >= -1e-15).all()
    before, after, turn = (sv > 0.02) & (sv < 0.06), (sv > 0.24) & (sv < 0.28), np.abs(sv - 0.15) < 5e-4
    assert np.abs(sd[before | after] - 0.1).max() < 1e-9
    assert sd[turn].max() <= 0.05 * 1.01
    q_t, qd, qdd = run.evaluate(t)
    np.testing.assert_allclose(q_t[[0, -1]], q[[0, -1]], atol=1e-9)
    assert (np.abs(qd) <= vmax * 1.01).all() and (np.abs(qdd) <= amax * 1.01).all()
    assert (np.abs(differenced_jerk(t, qdd)) <= jmax * 1.01).all()
    assert (np.abs(run.jerk(t)) <= jmax * 1.01).all()
    assert np.abs(run.jerk(t)).max() > 0.5 * jmax[0]  # the bound is used, not just held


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
                "peak_acceleration_fraction", "peak_jerk_fraction", "peak_jerk_deg_s3",
                "peak_jerk_fraction_linking_moves", "smoothing_deviation_mm", "smoothing_deviation_deg"):
        assert key in r, key
    assert r["cycle_time_s"] <= 1.05 * r["cycle_time_lower_bound_s"]
    assert data[-1, 0] == pytest.approx(r["cycle_time_s"], abs=1e-3)
    # the peak jerk: the CSV's jerk columns against the limits, and the differences of its
    # accelerations within them
    jmax = np.array(r["joint_jerk_limits"])
    assert rows[0][20:26] == [f"jerk{i}" for i in range(1, 7)] and rows[0][14:20] == [f"qdd{i}" for i in range(1, 7)]
    np.testing.assert_allclose(r["peak_jerk_fraction"], np.abs(data[:, 20:26]).max(axis=0) / jmax, atol=1e-4)
    np.testing.assert_allclose(r["peak_jerk_deg_s3"], np.degrees(np.abs(data[:, 20:26]).max(axis=0)), rtol=1e-6)
    assert 0.5 < max(r["peak_jerk_fraction"]) <= 1.01
    assert (np.abs(differenced_jerk(data[:, 0], data[:, 14:20])) <= jmax * 1.01).all()
    assert "jerk" in run.err.split("peaks", 1)[1].splitlines()[0]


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


def test_linking_moves_are_evaluated_as_ruckig_does():
    """The vectorised evaluation of a ruckig move equals ruckig's own at_time, also for
    tiny moves, small limits (--override) and after the end."""
    from postproc.motion.timing import _eval_ruckig, _ruckig_move
    from postproc.robot.arm import load_robot

    lim = load_robot("rv-7frl").limits
    rng = np.random.default_rng(1)
    for k in range(60):
        a, b = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
        if k % 3 == 0:
            b = a.copy()
            b[k % 6] += 1e-4
        scale = 10 ** rng.uniform(-4, 0)
        traj = _ruckig_move(a, b, lim.velocity * scale, lim.acceleration * scale, lim.jerk * scale)
        t = np.linspace(0.0, traj.duration * 1.01, 300)
        q, qd, qdd = _eval_ruckig(traj)(t)
        ref = np.array([np.concatenate(traj.at_time(float(x))) for x in t])
        np.testing.assert_allclose(np.hstack([q, qd, qdd]), ref, rtol=0, atol=1e-9)


def test_a_longer_run_in_that_brings_a_via_move_too_near_places_the_part_again():
    """test_surface on the UR5e from a placement where the run-in must grow to 16 mm for the
    runs to be at speed at the laser start: the approach then brings link_2 within 4.4 mm of
    the table (the old code kept the placement and failed, exit 1, after every remedy). The
    part is placed again, and the timed trajectory keeps the cell's 5 mm."""
    from postproc.pipeline import plan_file
    from postproc.robot.cell import Cell

    start = np.array([0.443, 0.331, -2.013])  # (m, m, rad): where the search went with a smaller budget
    tp = plan_timed(plan_file(PARTS / "test_surface.stl", PlanSettings()), "ur", cell=Cell(start=start))
    assert not np.allclose(tp.robot_plan.placed, start, atol=1e-3)
    assert tp.clearance.smallest.distance >= tp.robot_plan.cell.motion.collision
    assert not tp.clearance.below
