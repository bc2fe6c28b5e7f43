"""Where independent tasks run: in this process, a local process pool, or a Dask cluster.

One interface for every experiment that fans out (``sunsim sweep``'s points, ``sunsim dataset``'s
scenes): ``map_unordered(fn, tasks, key=...)`` yields ``(task, fn(task))`` as each finishes and
``close(cancel)`` releases the workers. ``fn`` must be a module-level (picklable) function and
each task plain picklable data; results come back in completion order.

* :class:`SerialExecutor` — one by one, lazily (Ctrl-C stops between tasks);
* :class:`PoolExecutor` — ``workers`` local processes, started with ``spawn`` (the parent may
  hold Dr.Jit/LLVM threads, which ``fork`` would copy unsafely), so a script that uses one needs
  the usual ``if __name__ == "__main__":`` guard;
* :class:`DaskExecutor` — a Dask distributed scheduler at an address (``tcp://host:8786``);
  the workers must see the same file system as the caller (outputs are written by them).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from sunsim.core.errors import SunsimError

KeyOf = Callable[[Any], str]
"""key(task): a short, file-name-like name of a task (Dask task keys, messages)."""

CONNECT_TIMEOUT_S = 10.0
"""How long [s] :class:`DaskExecutor` tries to reach its scheduler before giving up."""


class SerialExecutor:
    """Runs tasks one by one in this process (lazily, so Ctrl-C stops between tasks)."""

    def map_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any],
                      key: KeyOf | None = None) -> Iterator[tuple[Any, Any]]:
        """Yield (task, fn(task)) as each finishes (``key`` is not needed here)."""
        for t in tasks:
            yield t, fn(t)

    def close(self, cancel: bool = False) -> None:
        """Nothing to release."""


class PoolExecutor:
    """A local process pool (``spawn`` start method: workers start clean of the parent's JIT state)."""

    def __init__(self, workers: int):
        import multiprocessing

        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))

    def map_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any],
                      key: KeyOf | None = None) -> Iterator[tuple[Any, Any]]:
        """Yield (task, result) as each finishes; a worker's exception is re-raised here."""
        futures: dict[Future, Any] = {self.pool.submit(fn, t): t for t in tasks}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                try:
                    result = f.result()
                except BrokenProcessPool as exc:
                    raise SunsimError(
                        f"a worker process died ({exc}); from a Python script, use workers > 1 only under "
                        "`if __name__ == \"__main__\":` (workers are spawned and re-import the script)"
                    ) from None
                yield futures[f], result

    def close(self, cancel: bool = False) -> None:
        """Shut the pool down (dropping queued tasks when ``cancel``)."""
        self.pool.shutdown(wait=not cancel, cancel_futures=cancel)


class DaskExecutor:
    """A Dask distributed cluster at ``address`` (``tcp://host:8786``); needs a shared file system.

    An address that does not answer within ``timeout`` [s] is a SunsimError naming it.
    """

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT_S):
        try:
            from dask.distributed import Client
        except ImportError:
            raise SunsimError('--scheduler needs Dask distributed: pip install "dask[distributed]"') from None
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, ValueError, TypeError) as exc:
            raise SunsimError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self._futures: list[Any] = []

    def map_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any],
                      key: KeyOf | None = None) -> Iterator[tuple[Any, Any]]:
        """Yield (task, result) as each finishes on the cluster (Dask keys ``sunsim-<key>-<token>``)."""
        from dask.distributed import as_completed

        token = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        futures = {}
        for i, t in enumerate(tasks):
            name = key(t) if key is not None else f"task{i}"
            futures[self.client.submit(fn, t, pure=False, key=f"sunsim-{name}-{token}")] = t
        self._futures = list(futures)
        for f in as_completed(self._futures):
            yield futures[f], f.result()

    def close(self, cancel: bool = False) -> None:
        """Disconnect (cancelling the unfinished tasks when ``cancel``)."""
        if cancel and self._futures:
            self.client.cancel(self._futures)
        self.client.close()


Executor = SerialExecutor | PoolExecutor | DaskExecutor


def make_executor(workers: int = 1, scheduler: str | None = None) -> Executor:
    """Serial for 1 worker, a process pool for more, Dask when ``scheduler`` is given."""
    if scheduler:
        return DaskExecutor(scheduler)
    if workers < 1:
        raise SunsimError("--workers must be >= 1")
    return SerialExecutor() if workers == 1 else PoolExecutor(workers)
