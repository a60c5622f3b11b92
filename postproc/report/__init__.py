"""The report's figures as typed records, and what turns them into the JSON report.

A record holds a stage's figures as computed, in SI units and unrounded; its ``to_dict()``
gives them as the JSON report has them (mm, mm², rounded). Nothing here computes a figure:
the pipeline does (:mod:`postproc.pipeline.coverage`), and hands the records over.
"""

from .coverage import AreaCoverage, CoverageFigures, OrientationFigures, with_coverage
from .plan import CadFigures, PatchFigures, PlanFigures, ViewFigures
from .robot import ClearanceFigures, RobotFigures, TimingFigures, robot_sections

__all__ = ["AreaCoverage", "CadFigures", "ClearanceFigures", "CoverageFigures", "OrientationFigures", "PatchFigures",
           "PlanFigures", "RobotFigures", "TimingFigures", "ViewFigures", "robot_sections", "with_coverage"]
