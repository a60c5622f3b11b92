"""The whole main job from Python: :func:`run_job` does what ``scanpost PART --robot R ...``
does — plan, smoothing, inverse kinematics, timing, collision check, simulation, program,
report — with the same checks, and returns the files instead of writing them."""

from __future__ import annotations

import argparse
import os

from .cli.main_job import parser, prepare, run_args
from .errors import InputError
from .result import Job  # noqa: F401 - the result run_job returns, importable from here too


def run_job(part: str | os.PathLike, *, robot: str = "melfa", **options) -> Job:
    """Run the main job on ``part`` for ``robot`` (melfa, kuka, abb, fanuc, ur or robodk) and return its
    :class:`Job`; nothing is written.

    options: the command line's options by their long names with ``_`` for ``-``
    (``output="PROG.prg"``, ``report="report.json"``, ``html="report.html"``,
    ``units="in"``, ``up=(0, 0, 1)``, ``robot_model="kr16-2"``, ``override=50``,
    ``setups=2``, …); the values they take on the command line, as Python values. An
    unknown option is a TypeError; a bad value the command line's InputError.
    """
    cli = parser()
    actions = {a.dest: a for a in cli._actions if a.option_strings and a.dest not in ("help", "robot")}
    unknown = sorted(set(options) - set(actions))
    if unknown:
        raise TypeError(f"run_job() got unknown options: {', '.join(unknown)}")
    argv = [os.fspath(part), "--robot", robot, "-q"]
    for name, value in options.items():
        action = actions[name]
        flag = max(action.option_strings, key=len)
        if isinstance(action, argparse._StoreTrueAction):
            argv += [flag] if value else []
        elif value is not None:
            text = ",".join(f"{float(x):.17g}" for x in value) if isinstance(value, (tuple, list)) \
                else os.fspath(value) if isinstance(value, os.PathLike) else str(value)
            argv += [flag, text]
    try:
        args = cli.parse_args(argv)
    except SystemExit:  # argparse said why on stderr
        raise InputError(f"run_job(): the options {options} are not what the command line takes "
                         "(see the message above)", stage="settings") from None
    settings, cell, model = prepare(args)
    return run_args(args, settings, cell, model)
