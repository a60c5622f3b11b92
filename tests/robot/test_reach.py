"""The pieces of a pass out of reach that the robot reaches (postproc.robot.reach)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from postproc.robot.reach import PIECE_MIN, PIECE_PAD, pieces_on, reached_pieces

from conftest import plane

LO, HI = np.full(6, -3.0), np.full(6, 3.0)
STEP = 0.002  # m between rows


def _pass(n: int = 100, branch: int = 2):
    """One straight pass of n rows STEP apart, reached on ``branch`` only, its joints slowly
    varying: (q (1, n, 8, 6), wrist (1, n, 8), position (n, 3), pass_index, pair)."""
    q = np.full((1, n, 8, 6), np.nan)
    q[0, :, branch] = np.linspace(0.0, 0.5, n)[:, None] + np.arange(6) * 0.1
    wrist = np.full((1, n, 8), 0.5)
    position = np.c_[np.arange(n) * STEP, np.zeros(n), np.zeros(n)]
    return q, wrist, position, np.zeros(n, np.int64), np.r_[np.ones(n - 1, bool), False]


def _kept(q, wrist, position, pas, pair, lo=LO, hi=HI, **kw):
    return reached_pieces(q, wrist, lo, hi, 0.1, math.radians(5.0), position, pas, pair, [0], **kw)


def test_the_pieces_either_side_of_a_gap_are_kept_less_their_pads():
    q, wrist, position, pas, pair = _pass()
    q[0, 40:60] = np.nan  # out of reach in the middle
    keep = _kept(q, wrist, position, pas, pair)
    pad = math.ceil(PIECE_PAD / STEP - 1e-9)
    assert not keep[:pad].any() and keep[pad:40 - pad].all() and not keep[40 - pad:60 + pad].any()
    assert keep[60 + pad:100 - pad].all() and not keep[100 - pad:].any()


def test_a_piece_shorter_than_the_least_is_left_out():
    q, wrist, position, pas, pair = _pass()
    short = int((PIECE_MIN + 2 * PIECE_PAD) / STEP) - 2  # rows of a piece just too short
    q[0, short:] = np.nan
    assert not _kept(q, wrist, position, pas, pair).any()
    q, wrist, position, pas, pair = _pass()
    q[0, short + 4:] = np.nan
    assert _kept(q, wrist, position, pas, pair).any()


def test_near_the_wrist_singularity_or_a_jump_or_a_via_out_of_reach_ends_a_piece():
    q, wrist, position, pas, pair = _pass()
    wrist[0, 50] = 0.05  # below the 0.1 rad threshold
    keep = _kept(q, wrist, position, pas, pair)
    assert not keep[50] and keep[40] and keep[60]
    q, wrist, position, pas, pair = _pass()
    q[0, 50:, 2, 3] += 0.5  # joint 4 jumps by more than 5° between rows 49 and 50
    keep = _kept(q, wrist, position, pas, pair)
    assert not keep[47:53].any() and keep[40] and keep[60]
    q, wrist, position, pas, pair = _pass()
    qv = q[:, [30, 70]].copy()
    qv[0, 1] = np.nan  # row 70's via has no solution; row 30's is fine
    keep = _kept(q, wrist, position, pas, pair, qv=qv, attach=np.array([30, 70]))
    assert keep[30] and not keep[70]
    qv = q[:, [30]].copy()
    qv[0, 0, 2, 0] = 3.2  # the via's joint 1 past the limit: its row is out of reach
    assert not _kept(q, wrist, position, pas, pair, qv=qv, attach=np.array([30]))[30]


def test_a_joint_sweeping_past_its_range_along_a_pass_cuts_it():
    """Joint 1's range is ±3.5 rad, more than a turn: each row alone fits. It sweeps 9 rad
    along the pass: the rows kept, unwrapped, fit within the limits by one turn."""
    q, wrist, position, pas, pair = _pass(200)
    sweep = np.linspace(-3.5, 5.5, 200)
    q[0, :, 2, 0] = (sweep + math.pi) % (2 * math.pi) - math.pi
    wide = np.r_[3.5, np.full(5, 3.0)]
    keep = _kept(q, wrist, position, pas, pair, lo=-wide, hi=wide)
    assert 100 < keep.sum() < 200
    kept = sweep[keep]
    assert kept.max() - kept.min() <= 7.0


def test_the_configuration_reaching_the_longest_pieces_wins_and_other_passes_are_not_touched():
    q, wrist, position, pas, pair = _pass(branch=2)
    q[0, 30:, 2] = np.nan  # branch 2 reaches 60 mm
    q[0, 20:, 6] = np.linspace(0.0, 0.5, 80)[:, None]  # branch 6 reaches 160 mm
    keep = _kept(q, wrist, position, pas, pair)
    assert keep[25:95].all() and not keep[:20].any()
    two = reached_pieces(np.concatenate([q, q], axis=1), np.concatenate([wrist, wrist], axis=1), LO, HI, 0.1,
                         math.radians(5.0), np.r_[position, position], np.r_[pas, pas + 1],
                         np.r_[pair, pair], [1])
    assert not two[:100].any() and two[125:195].all()


def test_pieces_on_the_planned_path_keep_the_run_in_within_reach():
    """The placement was solved on a resampled path (twice as dense); the planned path's rows
    are kept where they are ``margin`` from every row out of reach."""
    from postproc.pipeline import PlanSettings, plan_mesh

    path = plan_mesh(plane(), PlanSettings()).path
    assert path.n_passes >= 2
    p = 1
    rows = np.flatnonzero(path.pass_index == p)
    dense = dataclasses.replace(path, position=np.repeat(path.position, 2, axis=0),
                                pass_index=np.repeat(path.pass_index, 2),
                                segment_index=np.repeat(path.segment_index, 2))
    reached = np.ones(len(dense.position), bool)
    x = dense.position[:, 0]
    cut = float(np.median(path.position[rows, 0]))
    reached[(dense.pass_index == p) & (x > cut)] = False  # the pass's far half out of reach
    keep = pieces_on(path, dense, reached, [p], 0.02)
    assert keep[path.pass_index != p].all()
    xs = path.position[rows, 0]
    assert (xs[keep[rows]] < cut - 0.02 + 1e-9).all() and keep[rows][xs < cut - 0.03].all()


def test_a_pass_cut_to_its_pieces_runs_them_as_segments_and_the_rest_is_reported_unreachable():
    from postproc.pipeline import PlanSettings, plan_mesh
    from postproc.pipeline.remedies import _drop_rows

    plan = plan_mesh(plane(), PlanSettings())
    path = plan.path
    # pass 1's segment numbered 3 (as if others had gone before): a pass not cut keeps its numbers
    path = dataclasses.replace(path, segment_index=np.where(path.pass_index == 0, 3, path.segment_index))
    plan = dataclasses.replace(plan, path=path)
    rows = np.flatnonzero(path.pass_index == 1)
    out = np.zeros(len(path.position), bool)
    out[rows[len(rows) // 3: 2 * len(rows) // 3]] = True  # the middle third of pass 2 out of reach
    cut = _drop_rows(plan, out)
    kept = cut.path
    assert kept.n_passes == path.n_passes and len(kept.position) == len(path.position) - out.sum()
    assert np.unique(kept.segment_index[kept.pass_index == 1]).tolist() == [0, 1]
    assert len(kept.runs()) == len(path.runs()) + 1
    for p in range(path.n_passes):
        if p != 1:
            assert np.array_equal(kept.position[kept.pass_index == p], path.position[path.pass_index == p])
            assert np.array_equal(kept.segment_index[kept.pass_index == p], path.segment_index[path.pass_index == p])
    assert np.array_equal(cut.dropped.position, path.position[out]) and (cut.dropped.segment_index == 0).all()
    assert cut.patches[0].passes == plan.patches[0].passes and "parts of its passes out of reach" in cut.patches[0].note


def test_a_round_that_kept_pieces_does_not_use_up_the_rounds_of_leaving_passes_out(monkeypatch):
    """solve_reachable, the placement faked: the first failure names pass 2 with the second
    half of it out of reach, and the pass is cut to its first half; named again, it is left
    out whole, and that round is not counted: two more rounds (each naming another pass) still
    end in a placement, where without the spared round the job would have failed."""
    import manifold3d as m3d

    from postproc.model import Mesh
    from postproc.pipeline import PlanSettings, plan_mesh, remedies
    from postproc.robot.placement import PlacementError

    m = m3d.Manifold.cube((240.0, 160.0, 50.0)).to_mesh()
    box = Mesh(np.asarray(m.vert_properties, float)[:, :3] * 1e-3, np.asarray(m.tri_verts, np.int64), "box.stl")
    plan = plan_mesh(box, PlanSettings())
    assert plan.path.n_passes >= 5 and 1 not in remedies._fill_passes(plan)
    calls = []

    def half(p):
        out = np.ones(len(p.path.position), bool)
        rows = np.flatnonzero(p.path.pass_index == 1)
        out[rows[len(rows) // 2:]] = False
        return out

    def fake(p, robot_model, cell=None, timings=None, path=None):
        calls.append(p)
        if len(calls) == 5:
            return "placed"
        raise PlacementError("faked", unreachable=(1,), placed=np.zeros(3), stage="placement",
                             reached=half(p) if len(calls) == 1 else None)
    monkeypatch.setattr(remedies, "plan_robot", fake)
    monkeypatch.setattr(remedies, "_housing_above_table", lambda *a: False)  # no leaning
    solved, _, got = remedies.solve_reachable(plan, "rv-7frl")
    assert got == "placed" and len(calls) == 5
    first = plan.path.pass_index == 1
    cut = calls[1].path  # pass 2 cut to its first half
    assert cut.n_passes == plan.path.n_passes and (cut.pass_index == 1).sum() < first.sum() // 2 + 1
    assert calls[2].path.n_passes == plan.path.n_passes - 1  # then left out whole
    assert solved.path.n_passes == plan.path.n_passes - 3
