"""Writing ``--out PATH`` (``verify simulate``, ``verify plot``, ``verify check``).

* ``-`` is standard output;
* a FIFO, a character device (``/dev/null``, a terminal) or a socket that exists is
  written as a stream, in one write of the complete data (nothing is written when
  producing the data failed);
* a regular file (or a new path) is written **atomically**: a temporary file in the
  same directory, then :func:`os.replace`, so readers see the old or the new content,
  never half of it.  A new file gets the normal permissions ``0o666 & ~umask``; a
  file that is replaced keeps its permissions;
* a symbolic link is followed: its target is replaced, the link stays;
* a directory, or a path ending in ``/``, is refused.

Every error is a :class:`verify.usage.UsageError` naming the user's path (exit
status 2), never the temporary file.
"""
from __future__ import annotations

__all__ = ["write_output", "write_atomically", "check_output_path"]

import os
import stat
import sys
import tempfile

from .usage import UsageError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _problem(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_output_path(path: str | None, option: str = "--out") -> None:
    """Refuse an output path that can never be written, before any work is done
    (a directory, a path ending in ``/``, a missing directory)."""
    if path is None or path == "-":
        return
    shown = f"{option} {path}"
    if not path:
        raise UsageError(f"{option}: expected a file path, got an empty one")
    if path.endswith(("/", os.sep)) or (os.altsep and path.endswith(os.altsep)):
        raise UsageError(f"{shown}: is a directory path (it ends with '/'); expected "
                         "a file path")
    target = os.path.realpath(path)
    if os.path.isdir(target):
        raise UsageError(f"{shown}: is a directory; expected a file path")
    if not os.path.exists(target) and not os.path.isdir(os.path.dirname(target) or "."):
        raise UsageError(f"{shown}: the directory {os.path.dirname(path) or '.'!r} "
                         "does not exist")


def write_output(path: str, data: bytes, option: str = "--out") -> None:
    """Write ``data`` to ``path`` as described in the module docstring.

    Raises
    ------
    UsageError
        The path is a directory, its directory does not exist, or it cannot be
        written; the message names ``path``.
    """
    if path == "-":
        stream = getattr(sys.stdout, "buffer", None)
        if stream is None:                    # a text-only stdout (tests)
            sys.stdout.write(data.decode("utf-8", errors="replace"))
        else:
            sys.stdout.flush()
            stream.write(data)
            stream.flush()
        return
    check_output_path(path, option)
    shown = f"{option} {path}"
    target = os.path.realpath(path)          # a symlink's target is replaced
    try:
        info = os.stat(target)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise UsageError(f"{shown}: cannot write: {_problem(exc)}") from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise UsageError(f"{shown}: is a directory; expected a file path")
    if info is not None and not stat.S_ISREG(info.st_mode):
        # FIFO, character or block device, socket: write in place as a stream.
        try:
            with open(target, "wb") as handle:
                handle.write(data)
        except OSError as exc:
            raise UsageError(f"{shown}: cannot write: {_problem(exc)}") from None
        return
    folder = os.path.dirname(target) or "."
    if not os.path.isdir(folder):
        raise UsageError(f"{shown}: the directory {os.path.dirname(path) or '.'!r} "
                         "does not exist")
    mode = stat.S_IMODE(info.st_mode) if info is not None else 0o666 & ~_umask()
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".verify-", suffix=".tmp")
    except OSError as exc:
        raise UsageError(f"{shown}: cannot write in {os.path.dirname(path) or '.'!r}: "
                         f"{_problem(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fchmod(handle.fileno(), mode)
        os.replace(tmp, target)
    except OSError as exc:
        _remove(tmp)
        raise UsageError(f"{shown}: cannot write: {_problem(exc)}") from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def write_atomically(path: str, data: bytes) -> None:
    """Former name of :func:`write_output` (kept for callers)."""
    write_output(path, data)
