"""Atomic file writes: write to a temporary file beside the target, then rename over it.

The temporary file lives in the target's own directory (a rename never crosses file systems and
nothing is left elsewhere); it gets the permissions a plainly created file would get
(0666 & ~umask, not ``mkstemp``'s 0600). A write that fails for a reason of the file system
(permissions, a read-only or full disk, the file-size limit, a directory in the way) becomes
one :class:`~sunsim.core.errors.SunsimError` naming the target, with the temporary file removed.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from sunsim.core.errors import SunsimError

WRITE_ERRNOS = frozenset(
    {errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EISDIR,
     errno.ENOTDIR, errno.EIO, errno.ENAMETOOLONG, errno.EEXIST}
)
"""Errors of the file system that make a write fail (reported as one message)."""


def current_umask() -> int:
    """The process's file-creation mask (read without changing it where /proc allows)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class OutputError(SunsimError):
    """A write of ``target`` failed for ``reason`` (one line: "cannot write TARGET: reason")."""

    def __init__(self, target: str | Path, reason: str):
        self.target, self.reason = Path(target), reason
        super().__init__(f"cannot write {target}: {reason}")


def write_error(target: str | Path, exc: BaseException) -> OutputError:
    """The one-line error for a failed write of ``target``."""
    import re

    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    found = re.search(r"error message = '([^']+)'", reason)  # HDF5's report of the system error
    if found:
        reason = found.group(1)
    reason = reason.splitlines()[0] if reason else type(exc).__name__
    if (isinstance(exc, OSError) and exc.errno == errno.EFBIG) or "file too large" in reason.lower():
        reason = "file too large (the file-size limit, ulimit -f, or the file system's)"
    return OutputError(target, reason)


def is_write_error(exc: BaseException) -> bool:
    """True for an OSError of the file system that a write can raise (see :data:`WRITE_ERRNOS`),
    including HDF5's write failures, which h5py raises without an errno."""
    if isinstance(exc, RuntimeError) and "write failed" in str(exc):  # h5py's flush/close
        return True
    if not isinstance(exc, OSError) or isinstance(exc, FileNotFoundError):
        return False
    if exc.errno in WRITE_ERRNOS:
        return True
    text = str(exc).lower()
    return any(k in text for k in ("write failed", "can't write", "file write failed",
                                                         "unable to flush", "unable to extend", "file too large",
                                                         "no space left", "unable to create file"))


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``target``; on success it replaces ``target`` atomically.

    On any exception (including KeyboardInterrupt) the temporary file is removed and ``target``
    is left as it was — an interrupted or failed run writes nothing. A file-system error while
    creating, writing or renaming becomes a SunsimError ("cannot write TARGET: reason").
    """
    target = Path(target)
    if target.is_dir():
        raise SunsimError(f"cannot write {target}: it is a directory")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
        os.fchmod(fd, 0o666 & ~current_umask())
        os.close(fd)
    except OSError as exc:
        raise write_error(target, exc) from None
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException as exc:
        tmp_path.unlink(missing_ok=True)
        if isinstance(exc, OutputError) and exc.target != target:  # a writer named the temporary file
            raise OutputError(target, exc.reason) from None
        if is_write_error(exc):
            raise write_error(target, exc) from None
        raise
