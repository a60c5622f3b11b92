"""What the main job made (:class:`Job`): the result :func:`postproc.run_job` returns and the
command line writes out. Its own module, so that the command line and the job API both take
it without importing each other."""

from __future__ import annotations

from dataclasses import dataclass, field

from .pipeline.page import scan_page


@dataclass(frozen=True)
class Job:
    """What the main job made.

    files: output name → text (bytes for an FMU): the program's files (under ``-o``'s path, or
    their own names where no ``output`` was given), and the report, the trajectory, the page,
    the cell and the FMU where they were asked for (under the names given). report: the JSON
    report as a dict (the ``--report`` file's content). plan: the
    :class:`~postproc.pipeline.Plan` as solved; timed: the :class:`~postproc.pipeline.TimedPlan`
    (the robot's joints, the timed trajectory); coverage: the simulator's
    :class:`~postproc.scanner.simulate.Coverage`. summary: the text the command line prints on
    stderr. printed: the files the command line prints instead of writing (no ``-o``);
    stdout: that text.
    """

    files: dict
    report: dict
    plan: object
    timed: object
    coverage: object
    summary: str
    printed: tuple = ()
    stdout: str | None = field(default=None, repr=False)

    def page(self) -> str:
        """The scan report page (HTML; the ``html`` option's file, or made now)."""
        made = [v for k, v in self.files.items() if k.lower().endswith((".html", ".htm"))]
        if made:
            return made[0]
        path = self.timed.toolpath
        return scan_page(self.plan, self.coverage, self.report, path.path, path.scanning, self.timed)
