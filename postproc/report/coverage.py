"""The simulated coverage's figures (:func:`~postproc.pipeline.coverage.simulate_plan`) and the
two orientations side by side (:func:`~postproc.pipeline.coverage.compare_orientations`), as
records, and their place in the JSON report."""

from __future__ import annotations

from dataclasses import dataclass

from .numbers import rounded as _r


@dataclass(frozen=True)
class AreaCoverage:
    """The coverage of one of the areas a whole-part plan's coverage is given of. key: "up"
    (the faces within the view cone of up), "sides" (every face not facing the table) or
    "accessible"; share: the share of it digitized (None where the area is empty); area: m²."""

    key: str
    share: float | None
    area: float


@dataclass(frozen=True)
class CoverageFigures:
    """The simulated digitizing of a plan's path (shares of the plan's surface, 0..1).

    coverage, quality_coverage (with the predicted noise at most the scanner's threshold;
    None: no threshold), overlap_fraction, missed_fraction: area shares.
    overlap_width_mean_mm, overlap_width_std_mm: the overlap between adjacent passes, mm (None:
    no two passes side by side); effective_width_mm: the strips' width, mm; overlap_obtained:
    the overlap as ``Scanner.overlap`` asks it (None: not measurable). laser_frames, samples,
    rays: the simulation's size. uncovered: (reason, area m²) of the area left undigitized, in
    the report's order of reasons. areas: the coverage of each area a whole-part plan's
    coverage is given of (none for one surface). coverage_of: the area ``coverage`` is a share
    of, in words. patch_coverage: per patch of the plan, the share of it digitized (None: no
    area).
    """

    coverage: float
    quality_coverage: float | None
    overlap_fraction: float
    missed_fraction: float
    overlap_width_mean_mm: float | None
    overlap_width_std_mm: float | None
    effective_width_mm: float | None
    overlap_obtained: float | None
    laser_frames: int
    samples: int
    rays: int
    uncovered: tuple[tuple[str, float], ...]
    areas: tuple[AreaCoverage, ...]
    coverage_of: str
    patch_coverage: tuple[float | None, ...]

    def to_dict(self) -> dict:
        """The figures as the JSON report gives them: shares to 6 digits, mm to 6 digits, mm²
        to 3, each patch's share as ``patch_coverage``."""
        out = {"coverage": _r(self.coverage, 6), "quality_coverage": _r(self.quality_coverage, 6),
               "overlap_fraction": _r(self.overlap_fraction, 6), "missed_fraction": _r(self.missed_fraction, 6),
               "overlap_width_mean_mm": _r(self.overlap_width_mean_mm, 6),
               "overlap_width_std_mm": _r(self.overlap_width_std_mm, 6),
               "effective_width_mm": _r(self.effective_width_mm, 6), "overlap_obtained": _r(self.overlap_obtained, 6),
               "laser_frames": self.laser_frames, "coverage_samples": self.samples, "rays": self.rays,
               "uncovered_area_mm2": {k: round(a * 1e6, 3) for k, a in self.uncovered}}
        for a in self.areas:
            out[f"coverage_{a.key}"] = _r(a.share, 6)
            out[f"{a.key}_area_mm2"] = round(a.area * 1e6, 3)
        out["coverage_of"] = self.coverage_of
        out["patch_coverage"] = [_r(c, 6) for c in self.patch_coverage]
        return out


@dataclass(frozen=True)
class OrientationFigures:
    """One orientation's plan as planned (before the robot), simulated: coverage and
    quality_coverage (shares), passes, overlap_obtained (None: not measurable), pass_interval
    (m)."""

    coverage: float
    quality_coverage: float | None
    passes: int
    overlap_obtained: float | None
    pass_interval: float

    def to_dict(self) -> dict:
        return {"coverage": _r(self.coverage, 6), "quality_coverage": _r(self.quality_coverage, 6),
                "passes": self.passes, "overlap_obtained": _r(self.overlap_obtained, 6),
                "pass_interval_mm": _r(self.pass_interval * 1e3, 6)}


def with_coverage(report: dict, figures: CoverageFigures) -> dict:
    """The plan report with the simulated figures, each patch's coverage inside its entry."""
    got = figures.to_dict()
    out = {**report, **{k: v for k, v in got.items() if k != "patch_coverage"}}
    out["patches"] = [{**p, "coverage": c} for p, c in zip(report["patches"], got["patch_coverage"])]
    return out
