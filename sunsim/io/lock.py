"""An exclusive, advisory lock per output file (:class:`OutputLock`) and a safe way to give up an
HDF5 file whose writes failed (:func:`discard_h5`).

The lock is ``flock`` on a hidden ``.NAME.lock`` beside the output, taken without waiting: a
second writer of the same output gets a clear SunsimError before it touches the partial file
(HDF5's own lock comes too late: opening with ``"w"`` truncates the file before it fails). The
lock file is removed on release; a writer that locked a lock file just removed by another
re-takes it on the new file (inode check), so two writers never both hold the lock. Where
``fcntl`` is missing (Windows), no lock is taken.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from sunsim.core.errors import SunsimError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


def lock_path(path: str | Path) -> Path:
    """The lock file of an output."""
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


class OutputLock:
    """Exclusive lock of ``path`` (the final output's name); :meth:`acquire` / :meth:`release`."""

    def __init__(self, path: str | Path):
        self.target = Path(path)
        self.path = lock_path(path)
        self._fd: int | None = None

    def acquire(self) -> OutputLock:
        """Take the lock now or raise SunsimError naming the holder's pid (if it wrote one)."""
        if fcntl is None or self._fd is not None:
            return self
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                from sunsim.io.atomic import write_error

                raise write_error(self.target, exc) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
                os.close(fd)
                who = f" (pid {holder})" if holder.isdigit() else ""
                raise SunsimError(
                    f"{self.target} is being written by another sunsim process{who}; wait for it to finish, "
                    f"or write to another file"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.pwrite(fd, str(os.getpid()).encode(), 0)
                self._fd = fd
                return self
            os.close(fd)  # the holder removed the file we locked: lock the new one

    def release(self) -> None:
        """Remove the lock file and drop the lock (idempotent)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc: Any) -> None:
        self.release()


def discard_h5(f: Any) -> None:
    """Close an open h5py File whose writes failed, without a crash, and without writing more.

    HDF5 flushes on close; when the disk is full or the file-size limit reached, that flush fails
    again and leaves h5py's object ids half released, which ends in a segmentation fault when the
    remaining ids are freed. So the file's descriptor is first pointed at /dev/null (the final
    flush then succeeds into nothing), then the file is closed. The caller deletes the file.
    """
    try:
        fd = f.id.get_vfd_handle()
        null = os.open(os.devnull, os.O_RDWR)
        try:
            os.dup2(null, int(fd))
        finally:
            os.close(null)
    except Exception:  # noqa: BLE001 - not a sec2 file, or already closed: close as it is
        pass
    try:
        f.close()
    except Exception:  # noqa: BLE001 - nothing useful remains to be written
        pass
