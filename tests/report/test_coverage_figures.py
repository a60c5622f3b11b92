"""The coverage records (postproc/report/coverage.py): what the JSON report holds of them."""

from __future__ import annotations

import dataclasses

import pytest

from postproc.report import AreaCoverage, CoverageFigures, OrientationFigures, with_coverage


def _figures(**kw) -> CoverageFigures:
    base = dict(coverage=0.98765432, quality_coverage=None, overlap_fraction=0.2, missed_fraction=0.01234567,
                overlap_width_mean_mm=11.1234567, overlap_width_std_mm=None, effective_width_mm=77.0,
                overlap_obtained=0.15, laser_frames=10, samples=20, rays=30,
                uncovered=(("not swept", 1.23456789e-6), ("camera", 0.0)),
                areas=(AreaCoverage("up", 1.0, 2e-3), AreaCoverage("sides", None, 0.0)),
                coverage_of="every face not facing the table (n·up > -0.2)", patch_coverage=(0.5, None))
    return CoverageFigures(**{**base, **kw})


def test_coverage_figures_become_the_reports_keys_rounded_in_its_units():
    """to_dict: shares and mm to 6 digits, m² as mm² to 3, each area's share and size under
    its key, then what the coverage is a share of, then each patch's share; nothing else."""
    d = _figures().to_dict()
    assert list(d) == ["coverage", "quality_coverage", "overlap_fraction", "missed_fraction",
                       "overlap_width_mean_mm", "overlap_width_std_mm", "effective_width_mm", "overlap_obtained",
                       "laser_frames", "coverage_samples", "rays", "uncovered_area_mm2", "coverage_up",
                       "up_area_mm2", "coverage_sides", "sides_area_mm2", "coverage_of", "patch_coverage"]
    assert d["coverage"] == 0.987654 and d["missed_fraction"] == 0.012346 and d["quality_coverage"] is None
    assert d["overlap_width_mean_mm"] == 11.123457 and d["overlap_width_std_mm"] is None
    assert d["uncovered_area_mm2"] == {"not swept": 1.235, "camera": 0.0}
    assert (d["coverage_up"], d["up_area_mm2"], d["coverage_sides"], d["sides_area_mm2"]) == (1.0, 2000.0, None, 0.0)
    assert d["patch_coverage"] == [0.5, None]
    assert "coverage_up" not in _figures(areas=()).to_dict()
    with pytest.raises(dataclasses.FrozenInstanceError):
        _figures().coverage = 1.0  # type: ignore[misc]


def test_with_coverage_puts_each_patchs_share_in_its_entry():
    report = {"part": "p.stl", "patches": [{"area_mm2": 1.0}, {"area_mm2": 2.0}]}
    out = with_coverage(report, _figures())
    assert out["patches"] == [{"area_mm2": 1.0, "coverage": 0.5}, {"area_mm2": 2.0, "coverage": None}]
    assert "patch_coverage" not in out and out["part"] == "p.stl" and out["coverage"] == 0.987654
    assert report["patches"][0] == {"area_mm2": 1.0}  # the plan's report is not changed


def test_orientation_figures_give_the_pass_interval_in_mm():
    d = OrientationFigures(coverage=0.9999996, quality_coverage=0.5, passes=3, overlap_obtained=None,
                           pass_interval=0.06545).to_dict()
    assert d == {"coverage": 1.0, "quality_coverage": 0.5, "passes": 3, "overlap_obtained": None,
                 "pass_interval_mm": 65.45}
