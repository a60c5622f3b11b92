"""The plan's record (postproc/report/plan.py, built by pipeline/report.plan_figures)."""

from __future__ import annotations

import pytest

from conftest import plane


def test_plan_figures_are_si_and_the_report_gives_them_in_mm():
    """A 300 × 200 mm plane: the record holds metres and square metres, unrounded; the report
    the same in mm and mm², and plan_report is the record as the report gives it."""
    from postproc.pipeline import PlanSettings, plan_figures, plan_mesh, plan_report

    plan = plan_mesh(plane(), PlanSettings())
    f = plan_figures(plan)
    assert f.surface_area == pytest.approx(0.3 * 0.2, rel=1e-9) and f.laser_width == pytest.approx(0.077)
    assert f.pass_interval == pytest.approx(0.077 * (1 - 0.15), rel=1e-3) and f.cad is None and f.views is None
    d = f.to_dict()
    assert d == plan_report(plan)
    assert d["surface_area_mm2"] == pytest.approx(60000.0) and d["laser_width_mm"] == 77.0
    assert d["pass_interval_mm"] == round(f.pass_interval * 1e3, 6) and d["passes"] == f.passes
    assert d["standoff_range_mm"] == pytest.approx([60.0, 60.0], abs=1e-3)
    assert [p["patch"] for p in d["patches"]] == list(range(1, len(f.patches) + 1))
    assert d["scanner_model"]["distance_range_mm"] == [35.0, 79.0]
