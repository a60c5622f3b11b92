"""Writing output files all-or-nothing: temp files beside the targets, then renames.

A temp file is named ``.scanpost-tmp-<pid>-<target name>-<random>`` so that it says what it
is; one left behind by a run that was killed (SIGKILL) is removed by the next run that writes
to the same folder, once its process is gone.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Iterable

from . import signals
from .errors import InputError

TEMP_PREFIX = ".scanpost-tmp-"
_TEMP = re.compile(re.escape(TEMP_PREFIX) + r"(\d+)-")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # someone else's process, or no way to know: keep its files
        return True
    return True


def clean_stale(folder: str) -> list[str]:
    """Remove the temp files that killed scanpost runs left in ``folder``; return their paths."""
    removed = []
    try:
        names = os.listdir(folder or ".")
    except OSError:
        return removed
    for name in names:
        m = _TEMP.match(name)
        if m and not _alive(int(m.group(1))):
            path = os.path.join(folder, name)
            try:
                os.unlink(path)
                removed.append(path)
            except OSError:
                pass
    return removed


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_readable(path: str, stage: str = "read", what: str = "file") -> None:
    """Raise InputError naming ``path`` unless it is a regular file that can be opened for
    reading: missing, a folder, a FIFO or a device (whose reading would block or never end),
    or permission denied. ``what`` names the kind of file in the message."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError("no such file", file=path, stage=stage) from None
    except OSError as exc:
        raise InputError(f"cannot read the {what} ({exc.strerror or exc})", file=path, stage=stage) from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"is a folder, not a {what}", file=path, stage=stage)
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"not a regular file (a pipe or a device): give the {what} itself",
                         file=path, stage=stage)
    try:
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise InputError(f"cannot read the {what} ({exc.strerror or exc})", file=path, stage=stage) from None


def check_targets(outputs: dict[str, str | None], inputs: Iterable[str | None] = ()) -> None:
    """Before any work: every output can be written and none is an input or another output.

    ``outputs`` maps an option (``-o``, ``--report``, ...) to the path given (None: not given);
    ``inputs`` are the files read. Raises :class:`InputError` naming the option and the path.
    """
    given = [(opt, path) for opt, path in outputs.items() if path]
    read = [p for p in inputs if p]
    for k, (opt, path) in enumerate(given):
        where = dict(file=path, stage="settings")
        for src in read:
            if os.path.exists(src) and _same(path, src):
                raise InputError(f"{opt} would overwrite an input file ({src}); give another name", **where)
        for other, prev in given[:k]:
            if _same(path, prev):
                raise InputError(f"{opt} and {other} name the same file", **where)
        if os.path.isdir(path):
            raise InputError(f"{opt}: this is a folder; give a file name", **where)
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise InputError(f"{opt}: the folder {folder} does not exist", **where)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise InputError(f"{opt}: cannot write in the folder {folder} (permission denied)", **where)
        if os.path.exists(path) and not os.path.isfile(path):
            raise InputError(f"{opt}: this is not a regular file", **where)


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it; an OSError there (a full disk, a closed
    descriptor) is an InputError naming standard output. BrokenPipeError (the reader went
    away, ``| head``) is raised as it is: the CLI stops quietly on it."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        stdout_to_devnull()  # what is left in its buffer must not fail again at exit
        raise InputError(f"cannot write to standard output ({exc.strerror or exc})", file="<stdout>",
                         stage="write") from exc


def stdout_to_devnull() -> None:
    """Point file descriptor 1 at /dev/null (where it can be), so that the interpreter's last
    flush of what standard output still holds does not fail again."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)


def write_all(files: dict[str, str | bytes], stdout: str | None = None) -> None:
    """Write every ``{path: text or bytes}`` or none of them, and ``stdout`` (if given) to
    standard output.

    Each file is first written to a temp file in its target's folder; then ``stdout`` is
    written and flushed; only then are the files renamed into place. If a rename fails (or
    the run is interrupted) the targets already renamed are put back as they were; the temp
    files are always removed. Standard output that cannot take the text (a full disk) is an
    InputError and no file is left; a reader that went away raises BrokenPipeError.
    """
    temps: list[tuple[str, str]] = []  # (temp, target)
    done: list[tuple[str, str | None]] = []  # (target, backup of what it held, None: it was new)
    backups: list[str] = []
    target = next(iter(files), "output")
    signals.checkpoint()  # a swallowed interrupt stops the run here, before anything is written
    try:
        for target in files:
            if os.path.isdir(target):
                raise InputError("this is a folder; give a file name", file=target, stage="write")
            folder = os.path.dirname(os.path.abspath(target))
            if not os.path.isdir(folder):
                raise InputError(f"the folder {folder} does not exist", file=target, stage="write")
        for folder in sorted({os.path.dirname(os.path.abspath(t)) for t in files}):
            clean_stale(folder)
        for target, content in files.items():
            folder = os.path.dirname(os.path.abspath(target))
            fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-{os.path.basename(target)}-",
                                       dir=folder)
            temps.append((tmp, target))
            data = content.encode("utf-8") if isinstance(content, str) else content
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        for tmp, target in temps:
            os.chmod(tmp, 0o666 & ~umask)
        if stdout is not None:
            write_stdout(stdout)
        with _signals_held():  # the renames (and their undo) are not cut short by SIGINT/SIGTERM
            try:
                for tmp, target in temps:
                    backup = None
                    if os.path.lexists(target):
                        backup = tmp + "-old"
                        try:
                            os.link(target, backup)
                        except OSError:
                            shutil.copy2(target, backup)
                        backups.append(backup)
                    done.append((target, backup))  # before the rename: undoing one not made is harmless
                    os.replace(tmp, target)
                done.clear()  # all in place: nothing to undo
            finally:
                for placed, backup in reversed(done):  # undo a half-finished set of renames
                    with contextlib.suppress(OSError):
                        if backup is None:
                            os.unlink(placed)
                        else:
                            os.replace(backup, placed)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise InputError(f"cannot write the file ({exc.strerror or exc})", file=target, stage="write") from exc
    finally:
        for path in [tmp for tmp, _ in temps] + backups:
            if os.path.lexists(path):
                with contextlib.suppress(OSError):
                    os.unlink(path)


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM wait (in the main thread) until the block is done, then arrive."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
