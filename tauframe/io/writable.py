"""Where a command writes: a place that cannot be written is the user's error.

``--out`` under ``/proc``, under a file, on a read-only file system or an immutable
folder fails in ``mkdir`` or ``open`` with an ``OSError``, which would reach the
user as a traceback and exit 1. Permission bits are no test (root ignores them, and
a read-only mount or ``chattr +i`` stops root too), so the way to know is to try:
:func:`writing` turns the ``OSError`` of the attempt into one line naming the option
and the path, and :func:`check_writable` tries once, up front, where the real
write comes only after minutes of work.
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from tauframe.errors import UserError


def reason(exc: OSError) -> str:
    """Why the OS refused, in words: its message, the path it refused when that is
    another one (the partial folder of a recording), and what that usually means."""
    words = exc.strerror or type(exc).__name__
    name = str(exc.filename or "")
    blocker = _file_above(Path(name)) if exc.errno == errno.ENOTDIR and name else None
    if blocker is not None:
        words += f" ({blocker} is a file)"
    elif exc.errno == errno.ENOENT and (name + "/").startswith("/proc/"):
        words += " (/proc holds only the kernel's files)"
    elif exc.errno == errno.EPERM:
        words += " (an immutable folder, chattr +i?)"
    return words


def _file_above(path: Path) -> Path | None:
    """The nearest folder on the way to ``path`` that is a file, blocking it."""
    for parent in path.parents:
        if parent.exists():
            return parent if not parent.is_dir() else None
    return None


def cannot_write(what: str, path: Path, exc: OSError) -> UserError:
    """The one-line error for ``path`` (given as ``what``, e.g. ``--out``)."""
    other = exc.filename and str(exc.filename) != str(path)
    where = f" ({exc.filename})" if other else ""
    return UserError(f"{what} {path}: cannot write here{where}: {reason(exc)}")


@contextmanager
def writing(what: str, path: Path) -> Iterator[None]:
    """Inside, an ``OSError`` is a :class:`UserError` naming ``what`` and ``path``.

    Only around the file-system calls that create or write ``path``, never around
    a run: an ``OSError`` from a stage is a bug to see with its traceback."""
    try:
        yield
    except OSError as exc:
        raise cannot_write(what, path, exc) from None


def check_writable(what: str, path: Path) -> None:
    """Fail now, in one line, if the file ``path`` could not be written: its folder
    is made (as the writer would) and a temporary file created in it and removed."""
    with writing(what, path):
        if path.is_dir():
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
        if _file_above(path) is not None:
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(path))
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            fd, probe = tempfile.mkstemp(prefix=".tauframe-probe-", dir=path.parent)
        except OSError as exc:  # named by its folder, not by the probe's random name
            raise OSError(exc.errno, exc.strerror, str(path.parent)) from None
        os.close(fd)
        os.unlink(probe)
