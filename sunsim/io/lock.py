"""An exclusive, advisory lock per output file (:class:`OutputLock`) and a file for HDF5 writers
that a failed write cannot crash (:class:`GuardedFile`).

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
                self.path.parent.mkdir(parents=True, exist_ok=True)  # as atomic_path does for the output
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


class GuardedFile:
    """A binary file for h5py's ``fileobj`` driver that never lets a write fail inside HDF5.

    HDF5 writes at many points (flushes, but also when an object id is released or a cache
    entry evicted); a write that fails there leaves h5py's ids half released and the process
    ends in a segmentation fault. This file catches the OSError of a failed write, records it in
    :attr:`error` and reports success to HDF5; later writes are dropped. The writer checks
    :attr:`error` after each step, gives the file up (its content is then garbage) and reports
    the first error. Reads, seeks and truncation go to the real file (unbuffered).
    """

    def __init__(self, path: str | Path, mode: str):
        self.name = str(path)
        self._fh = open(path, mode, buffering=0)  # noqa: SIM115 - closed by close()
        self.error: OSError | None = None

    def write(self, data: Any) -> int:
        n = memoryview(data).nbytes
        if self.error is None:
            try:
                view, done = memoryview(data).cast("B"), 0
                while done < n:
                    done += self._fh.write(view[done:])
            except OSError as exc:
                self.error = exc
        return n

    def readinto(self, buf: Any) -> int:
        return self._fh.readinto(buf)

    def read(self, n: int = -1) -> bytes:
        return self._fh.read(n)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._fh.seek(offset, whence)

    def tell(self) -> int:
        return self._fh.tell()

    def truncate(self, size: int | None = None) -> int:
        if self.error is None:
            try:
                return self._fh.truncate(size)
            except OSError as exc:
                self.error = exc
        return self._fh.tell() if size is None else size

    def flush(self) -> None:
        pass  # unbuffered: every write is already with the OS

    def fileno(self) -> int:
        return self._fh.fileno()

    def close(self) -> None:
        self._fh.close()

    @property
    def closed(self) -> bool:
        return self._fh.closed
