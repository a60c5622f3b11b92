"""The ``scanpost`` console command: signals handled from the first line, the imports included.

SIGINT and SIGTERM stop the run with one line on stderr and exit code 128 + the signal's
number (130, 143); the outputs are written all-or-nothing, so none is left half done.
"""

from __future__ import annotations

import signal
import sys

from . import signals


def _quiet_signals() -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)


def quiet_unraisable(hook):
    """``sys.unraisablehook`` that says nothing of an interrupt raised inside a finalizer
    (``__del__``): Python would print it as "Exception ignored"; the signal is pending, and the
    next checkpoint raises it again (:func:`postproc.signals.checkpoint`). Anything else goes
    to ``hook``."""
    def quiet(unraisable) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and signals.pending() is not None:
            return
        hook(unraisable)
    return quiet


def run() -> None:
    """Run the command line in this process and exit with its code."""
    sys.unraisablehook = quiet_unraisable(sys.unraisablehook)
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):  # also where the shell ignored SIGINT (`&`)
            signal.signal(sig, signals.handler)
        try:
            from .cli import main  # numpy and the rest load here: an interrupt now is caught too
        except ImportError:  # an interrupt inside a C extension's import surfaces as its ImportError
            signals.checkpoint()  # (numpy: "PyCapsule_Import could not import module datetime")
            raise
        code = main()
    except KeyboardInterrupt as exc:
        _quiet_signals()
        sys.stderr.write("scanpost: interrupted\n")
        code = 128 + getattr(exc, "signum", signal.SIGINT)
    _quiet_signals()  # nothing more to stop: finish the exit in peace
    try:
        if sys.stdout is not None:  # None: started with stdout closed
            sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (`| head`): the program did not all arrive
        from .cli import stdout_gone

        code = stdout_gone()
    except OSError as exc:  # a full disk: what the last write left in the buffer did not fit
        from .fileio import stdout_to_devnull

        stdout_to_devnull()
        sys.stderr.write(f"scanpost: error: <stdout>: write: cannot write to standard output ({exc.strerror or exc})\n")
        code = 2
    sys.exit(code)
