"""The one exception hierarchy of scanpost.

Every error a stage raises is a :class:`ScanpostError`. Its message names where the
problem is: the file, the stage, the pass, the point and the joint, as far as known.
The CLI maps :class:`InputError` to exit code 2 and :class:`CheckError` to exit code 1.
"""

from __future__ import annotations


class ScanpostError(Exception):
    """Base of all scanpost errors.

    Parameters
    ----------
    problem:
        What is wrong, in one sentence, without the location.
    file, stage, pass_index, point_index, joint:
        Where it is; each is optional and shows in the message when set.
        ``pass_index`` and ``point_index`` are zero-based inside the code and shown as given.
    """

    exit_code = 2

    def __init__(
        self,
        problem: str,
        *,
        file: str | None = None,
        stage: str | None = None,
        pass_index: int | None = None,
        point_index: int | None = None,
        joint: int | str | None = None,
    ) -> None:
        self.problem = problem
        self.file = file
        self.stage = stage
        self.pass_index = pass_index
        self.point_index = point_index
        self.joint = joint
        super().__init__(self._message())

    def _message(self) -> str:
        where = []
        if self.file is not None:
            where.append(str(self.file))
        if self.stage is not None:
            where.append(self.stage)
        loc = []
        if self.pass_index is not None:
            loc.append(f"pass {self.pass_index}")
        if self.point_index is not None:
            loc.append(f"point {self.point_index}")
        if self.joint is not None:
            loc.append(f"joint {self.joint}")
        if loc:
            where.append(", ".join(loc))
        return ": ".join(where + [self.problem])

    def located(self, **where: object) -> ScanpostError:
        """Return a copy of this error with the given location fields filled where unset."""
        fields = {k: getattr(self, k) for k in ("file", "stage", "pass_index", "point_index", "joint")}
        for key, value in where.items():
            if key not in fields:
                raise TypeError(f"unknown location field {key!r}")
            if fields[key] is None:
                fields[key] = value
        new = type(self)(self.problem, **fields)  # type: ignore[arg-type]
        new.__cause__ = self.__cause__
        return new

    def __reduce__(self):  # keep pickling (multiprocessing) working with keyword fields
        return (_rebuild, (type(self), self.problem, self.file, self.stage, self.pass_index,
                           self.point_index, self.joint))


def _rebuild(cls, problem, file, stage, pass_index, point_index, joint):  # pragma: no cover
    return cls(problem, file=file, stage=stage, pass_index=pass_index,
               point_index=point_index, joint=joint)


class InputError(ScanpostError):
    """Bad input or usage: unreadable, empty or invalid files, impossible settings (exit 2)."""

    exit_code = 2


class CheckError(ScanpostError):
    """A check failed on valid input: unreachable point, joint limit, singularity (exit 1)."""

    exit_code = 1


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM: the run stops; the CLI exits with 128 + ``signum``."""

    def __init__(self, signum: int = 2) -> None:
        self.signum = signum
        super().__init__(f"signal {signum}")

    def __reduce__(self):  # across processes (the CAD reader's child) with its number
        return (type(self), (self.signum,))
