"""Render ahead: the next frames' irradiance computed on a second thread while the pixel model
advances the current one.

The event simulator knows the time of its next proposal before it advances the pixels (for
:class:`~sunsim.events.simulator.FrameSteps`, :class:`~sunsim.events.simulator.FrameTimes` and
:class:`~sunsim.events.simulator.FixedSteps` the next step length depends only on the frame just
checked) and can guess the ones after it (exact while the frame interval caps the steps), so it
asks :meth:`AheadIrradiance.prefetch` for those times and then steps the pixels; the pixel
kernels release the GIL, so the two stages run on two cores, and a slow frame (a background
knot) is absorbed by the fast ones queued behind it. The frames are the same calls of the same
source at the same times, so the events are identical, bit for bit, to a run without it
(tests/events/test_events_ahead.py). A wrong guess, or a proposal that is rejected and retried
shorter, only discards frames computed ahead (cancelled if not started).

The source is called from one thread at a time: the worker while frames or tasks are pending,
the caller otherwise. Anything else that uses the source's state (the pipeline's ghost
annotations read the same renderer) either runs on the worker, queued behind the frames asked
so far (:meth:`AheadIrradiance.call`: the caller goes on stepping meanwhile), or first waits
until the worker is idle (:meth:`AheadIrradiance.idle`).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.events.simulator import AHEAD


AHEAD_HELD = AHEAD + 2
"""The last frames computed, checked against a new one for shared memory: the one in the
caller's hands and those queued (the simulator asks :data:`sunsim.events.simulator.AHEAD`
ahead), plus one."""


class AheadIrradiance:
    """``irradiance(t)`` [W/m²] of ``source``, with :meth:`prefetch` to start the frames of the
    next calls on a worker thread.

    ``busy_s`` accumulates the wall time [s] the source ran (on either thread), ``wait_s`` the
    time callers were blocked on it (a frame not prefetched, or one still rendering), ``calls``
    the frames computed and ``hits`` the calls a prefetch answered. The source must return a new
    array for each frame (one it does not write again): a frame sharing memory with an earlier
    one still in use raises :class:`~sunsim.core.errors.SunsimError`. Use as a context manager, or
    call :meth:`close`, to stop the worker.
    """

    def __init__(self, source: Callable[[float], np.ndarray]):
        self.source = source
        self._pool: ThreadPoolExecutor | None = None
        self._pending: deque[tuple[float, Future]] = deque()
        self._tasks: list[Future] = []  # calls queued on the worker (see call)
        self.busy_s = 0.0
        self.wait_s = 0.0
        self.calls = 0
        self.hits = 0
        self._alive: deque[np.ndarray] = deque(maxlen=AHEAD_HELD)

    def _timed(self, t: float) -> np.ndarray:
        t0 = time.perf_counter()
        try:
            out = np.asarray(self.source(t))
            # frames computed ahead are alive together: a source that writes its next frame into
            # the memory of an earlier one (a reused output buffer) has already overwritten a
            # frame the caller may still use, so it is refused
            if any(np.may_share_memory(out, held) for held in self._alive):
                raise SunsimError(f"the irradiance source returned, for t = {t} s, the memory of an earlier frame (a "
                                  "reused output buffer); rendering ahead needs a new array per frame: return a copy, "
                                  "or run without it (RunOptions(render_ahead=False))")
            self._alive.append(out)
            return out
        finally:
            self.busy_s += time.perf_counter() - t0
            self.calls += 1

    def prefetch(self, *times: float) -> None:
        """Compute the frames at ``times`` [s] on the worker, in that order: the calls the caller
        expects to make next (the first a prediction that holds unless a proposal is rejected, a
        later one a guess). Frames already pending for the same leading times are kept; other
        pending frames are dropped (cancelled if not started)."""
        times = [float(t) for t in times]
        pend = self._pending
        keep = 0
        while keep < len(pend) and keep < len(times) and pend[keep][0] == times[keep]:
            keep += 1
        self._drop(keep)
        for t in times[keep:]:
            pend.append((t, self._worker().submit(self._timed, t)))

    def _worker(self) -> ThreadPoolExecutor:
        """The worker thread (started on first use)."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sunsim-render-ahead")
        return self._pool

    def call(self, fn: Callable, *args) -> Future:
        """Run ``fn(*args)`` on the worker, after the frames asked so far (and before any asked
        later), for work that uses the source's state while the caller goes on: its future. The
        caller computes no frame itself until it is done (a frame not prefetched waits for it)."""
        self._tasks = [f for f in self._tasks if not f.done()]
        fut = self._worker().submit(fn, *args)
        self._tasks.append(fut)
        return fut

    def idle(self) -> None:
        """Wait until the worker is not computing (pending frames stay pending, ready); then the
        caller may use the source's state until the next :meth:`prefetch` or :meth:`call`."""
        for _, fut in self._pending:
            self._wait(fut)
        self._finish_tasks()

    def _finish_tasks(self) -> None:
        """Wait for the calls queued on the worker (their errors stay with their futures)."""
        for fut in self._tasks:
            self._wait(fut)
        self._tasks = []

    def _wait(self, fut: Future) -> None:
        t0 = time.perf_counter()
        try:
            fut.exception()  # waits; the error, if any, stays with the future
        finally:
            self.wait_s += time.perf_counter() - t0

    def _drop(self, keep: int = 0) -> None:
        """Discard the pending frames after the first ``keep``: cancel those not started, wait for
        one being computed. Their errors, if any, are discarded with them: the same call made
        again raises them."""
        pend = self._pending
        while len(pend) > keep:
            _, fut = pend.pop()
            if not fut.cancel():
                self._wait(fut)

    def __call__(self, t: float) -> np.ndarray:
        t0 = time.perf_counter()
        if self._pending and self._pending[0][0] == t:
            _, fut = self._pending.popleft()
            try:
                out = fut.result()
            finally:
                self.wait_s += time.perf_counter() - t0
            self.hits += 1
            return out
        self._drop()
        self._finish_tasks()  # the worker may be running a call that uses the source
        t1 = time.perf_counter()
        try:
            return self._timed(t)
        finally:
            self.wait_s += time.perf_counter() - t1

    def close(self) -> None:
        """Drop the pending frames (waiting for one being computed), wait for the queued calls
        and stop the worker thread."""
        self._drop()
        self._finish_tasks()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> AheadIrradiance:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
