"""Render ahead: the next frame's irradiance computed on a second thread while the pixel model
advances the current one.

The event simulator knows the time of its next proposal before it advances the pixels (for
:class:`~sunsim.events.simulator.FrameSteps`, :class:`~sunsim.events.simulator.FrameTimes` and
:class:`~sunsim.events.simulator.FixedSteps` the next step length depends only on the frame just
checked), so it asks :meth:`AheadIrradiance.prefetch` for that time and then steps the pixels;
the pixel kernels release the GIL, so the two stages run on two cores. The frames are the same
calls of the same source at the same times, so the events are identical, bit for bit, to a run
without it (tests/events/test_events_ahead.py); a proposal that is rejected (then retried shorter)
only discards the frame rendered ahead.

The source is called from one thread at a time: the worker while a prefetch is pending, the
caller otherwise. Anything else that uses the source's state (the pipeline's ghost annotations
read the same renderer) first waits until the worker is idle (:meth:`AheadIrradiance.idle`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np


class AheadIrradiance:
    """``irradiance(t)`` [W/m²] of ``source``, with :meth:`prefetch` to start the frame of a
    later call on a worker thread.

    ``busy_s`` accumulates the wall time [s] the source ran (on either thread), ``wait_s`` the
    time callers were blocked on it (a frame not prefetched, or one still rendering), ``calls``
    the frames computed and ``hits`` the calls a prefetch answered. Use as a context manager, or
    call :meth:`close`, to stop the worker.
    """

    def __init__(self, source: Callable[[float], np.ndarray]):
        self.source = source
        self._pool: ThreadPoolExecutor | None = None
        self._pending: tuple[float, Future] | None = None
        self.busy_s = 0.0
        self.wait_s = 0.0
        self.calls = 0
        self.hits = 0

    def _timed(self, t: float) -> np.ndarray:
        t0 = time.perf_counter()
        try:
            return self.source(t)
        finally:
            self.busy_s += time.perf_counter() - t0
            self.calls += 1

    def prefetch(self, t: float) -> None:
        """Start computing the frame at ``t`` [s] on the worker (a no-op if it is already pending;
        a pending frame of another time is dropped)."""
        if self._pending is not None and self._pending[0] == t:
            return
        self._drop()
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sunsim-render-ahead")
        self._pending = (float(t), self._pool.submit(self._timed, float(t)))

    def idle(self) -> None:
        """Wait until the worker is not computing (a pending frame stays pending, ready); then the
        caller may use the source's state until the next :meth:`prefetch`."""
        if self._pending is not None:
            self._wait(self._pending[1])

    def _wait(self, fut: Future) -> None:
        t0 = time.perf_counter()
        try:
            fut.exception()  # waits; the error, if any, stays with the future
        finally:
            self.wait_s += time.perf_counter() - t0

    def _drop(self) -> None:
        """Wait for a pending frame and discard it. Its error, if any, is discarded with it: the
        same call made again raises it."""
        if self._pending is not None:
            fut = self._pending[1]
            self._pending = None
            self._wait(fut)

    def __call__(self, t: float) -> np.ndarray:
        t0 = time.perf_counter()
        if self._pending is not None and self._pending[0] == t:
            _, fut = self._pending
            self._pending = None
            try:
                out = fut.result()
            finally:
                self.wait_s += time.perf_counter() - t0
            self.hits += 1
            return out
        self._drop()
        t1 = time.perf_counter()
        try:
            return self._timed(t)
        finally:
            self.wait_s += time.perf_counter() - t1

    def close(self) -> None:
        """Wait for a pending frame, drop it and stop the worker thread."""
        self._drop()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> AheadIrradiance:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
