"""Command line: ``scanpost SUBCOMMAND ...`` or ``scanpost PART --robot R`` (the main job).

``main(argv=None) -> int`` never calls ``sys.exit``: exit codes are 0 success, 1 a check
failed, 2 bad input or usage. stdout carries only the program or path (or nothing); logs
and summaries go to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
import threading

from .. import __version__, signals
from ..errors import ScanpostError
from . import check, cosim, ik, main_job, plan, robots, simulate

#: subcommand name -> module with ``add_parser(subparsers)`` and ``run(args) -> int``
SUBCOMMANDS = {"plan": plan, "ik": ik, "simulate": simulate, "check": check, "cosim": cosim,
               "robots": robots}


def _top_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="scanpost",
        description="Scan-path planning and robot programs for laser-line scanner inspection.",
        epilog="The main job, 'scanpost PART --robot melfa|kuka|robodk', writes a robot "
               "program; 'scanpost SUBCOMMAND -h' tells about each subcommand.")
    parser.add_argument("--version", action="version", version=f"scanpost {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND")
    for module in SUBCOMMANDS.values():
        module.add_parser(sub)
    return parser


def _configure_logging(verbosity: int) -> None:
    log = logging.getLogger("scanpost")
    for h in list(log.handlers):
        if getattr(h, "_scanpost", False):
            log.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler._scanpost = True  # type: ignore[attr-defined]
    handler.setFormatter(logging.Formatter("scanpost: %(levelname)s: %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.ERROR if verbosity < 0 else logging.WARNING if verbosity == 0
                 else logging.INFO if verbosity == 1 else logging.DEBUG)
    log.propagate = False


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    first = argv[0] if argv else None
    if first is None or first in SUBCOMMANDS or first.startswith("-") and first != "-":
        parser = _top_parser()
    else:
        parser = main_job.parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help, --version (0) or a usage error (2)
        return int(exc.code or 0)
    if getattr(args, "command", None) is None:  # the top parser without a subcommand
        parser.print_usage(sys.stderr)
        print("scanpost: error: give a part file or a subcommand", file=sys.stderr)
        return 2
    _configure_logging(getattr(args, "verbose", 0) - getattr(args, "quiet", 0))
    if sys.stdout is None:  # started with stdout closed (`>&-`)
        if not getattr(args, "output", None) and (hasattr(args, "output") or getattr(args, "command", "") == "robots"):
            hint = ": give -o FILE" if hasattr(args, "output") else ""
            print(f"scanpost: error: standard output is closed, and the output goes there{hint}", file=sys.stderr)
            return 2
        sys.stdout = open(os.devnull, "w")  # nothing of this command goes there  # noqa: SIM115
    with _terminate_as_interrupt():
        try:
            return args.run(args)
        except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM (below): outputs are all-or-nothing
            print("scanpost: interrupted", file=sys.stderr)
            return 128 + getattr(exc, "signum", signal.SIGINT)
        except BrokenPipeError:  # the reader of stdout went away (`| head`): stop quietly, as on SIGPIPE
            return stdout_gone()
        except Exception as exc:
            if signals.pending() is not None:
                # an interrupt a library swallowed (trimesh's imports) broke what came after it
                print("scanpost: interrupted", file=sys.stderr)
                return 128 + signals.pending()
            if not isinstance(exc, ScanpostError):
                raise
            hint = ("; to try: a bigger robot (--robot-model; `scanpost robots` lists them), a cell that places "
                    "the part where the robot reaches it (--cell), or one side only (--view X,Y,Z)"
                    if getattr(exc, "stage", None) == "placement" else "")
            print(f"scanpost: error: {exc}{hint}", file=sys.stderr)
            return exc.exit_code
        finally:
            signals.clear()


def stdout_gone() -> int:
    """Exit code 141 (as SIGPIPE's) once the reader of stdout has gone; stdout to /dev/null, so
    that the interpreter's last flush does not fail again."""
    from ..fileio import stdout_to_devnull

    stdout_to_devnull()
    return 128 + signal.SIGPIPE


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM raises :class:`~postproc.errors.Interrupted` like SIGINT does (main thread only), then as before."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    old = signal.signal(signal.SIGTERM, signals.handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
