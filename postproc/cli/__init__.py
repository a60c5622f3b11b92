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
from ..fileio import stdout_to_devnull
from . import check, cosim, ik, main_job, plan, robots, simulate

#: subcommand name -> module with ``add_parser(subparsers)`` and ``run(args) -> int``
SUBCOMMANDS = {"plan": plan, "ik": ik, "simulate": simulate, "check": check, "cosim": cosim,
               "robots": robots}


def _top_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="scanpost",
        description="Scan-path planning and robot programs for laser-line scanner inspection.",
        epilog="The main job, 'scanpost PART --robot melfa|kuka|abb|fanuc|ur|robodk', writes a robot "
               "program; 'scanpost SUBCOMMAND -h' tells about each subcommand.")
    parser.add_argument("--version", action="version", version=f"scanpost {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND")
    for module in SUBCOMMANDS.values():
        module.add_parser(sub)
    return parser


#: the least address space (``ulimit -v``) a run is started in, bytes: below it the BLAS
#: library's start fails (it raises SIGINT) or a sparse factorisation waits for memory for
#: ever, and the shipped example itself does not fit
MIN_ADDRESS_SPACE = 768 * 2**20


def _address_space_too_small() -> str | None:
    """The error line where the address-space limit is below :data:`MIN_ADDRESS_SPACE`."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY or soft >= MIN_ADDRESS_SPACE:
        return None
    return (f"scanpost: error: the memory limit (ulimit -v) is {soft / 2**20:.0f} MiB; scanpost needs at "
            f"least {MIN_ADDRESS_SPACE / 2**20:.0f} MiB (and more for big parts)")


class _Once(logging.Filter):
    """Lets a warning through once a run: a plan solved again (the paper's orientation, a
    re-plan after a collision) repeats its warnings word for word."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno < logging.WARNING:
            return True
        text = record.getMessage()
        if text in self.seen:
            return False
        self.seen.add(text)
        return True


def _configure_logging(verbosity: int) -> None:
    log = logging.getLogger("scanpost")
    for h in list(log.handlers):
        if getattr(h, "_scanpost", False):
            log.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler._scanpost = True  # type: ignore[attr-defined]
    handler.addFilter(_Once())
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
    if (small := _address_space_too_small()) is not None:
        print(small, file=sys.stderr)
        return 2
    empty = sorted(k for k, v in vars(args).items() if v == "")
    if empty:
        print(f"scanpost: error: --{empty[0].replace('_', '-')} is empty: give a file name (or leave the "
              "option out)", file=sys.stderr)
        return 2
    with _terminate_as_interrupt():
        try:
            return args.run(args)
        except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM (below): outputs are all-or-nothing
            print("scanpost: interrupted", file=sys.stderr)
            return 128 + getattr(exc, "signum", signal.SIGINT)
        except BrokenPipeError:  # the reader of stdout went away (`| head`): stop quietly, as on SIGPIPE
            return stdout_gone()
        except MemoryError as exc:  # nothing is written: the outputs are all-or-nothing
            print(f"scanpost: error: memory ran out ({str(exc)[:80] or 'MemoryError'}): the job does not fit in "
                  "this machine's memory (or its ulimit -v); try a coarser mesh (--tessellation for CAD) "
                  "or a part of fewer triangles", file=sys.stderr)
            return 2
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
