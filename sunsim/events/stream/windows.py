"""Windowing of an event stream into consecutive intervals 𝕋 (the Sun-E paper's eq. 5).

Pure functions over :data:`~sunsim.events.dtype.EVENT_DTYPE` arrays. A stream is an iterable of
chunks sorted by t; chunk boundaries need not coincide with window boundaries, and only the
events of the one window that straddles a boundary are copied, so a long recording is never held
in memory twice.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from sunsim.events.dtype import EVENT_DTYPE, to_event_array


@dataclass(frozen=True)
class Window:
    """The events of one interval [t_start, t_end) [µs]: window ``index`` covers [k𝕋, (k+1)𝕋)."""

    index: int
    t_start_us: int
    t_end_us: int
    events: np.ndarray

    @property
    def t_centre_s(self) -> float:
        """Time of the window centre [s]."""
        return 0.5 * (self.t_start_us + self.t_end_us) * 1e-6

    @property
    def duration_s(self) -> float:
        """Window length [s]."""
        return (self.t_end_us - self.t_start_us) * 1e-6


def _checked(chunk: np.ndarray, last_t: int | None) -> np.ndarray:
    """``chunk`` as an EVENT_DTYPE array, after checking that it is sorted and follows ``last_t``."""
    chunk = to_event_array(chunk)
    t = chunk["t"]
    if last_t is not None and t[0] < last_t:
        raise ValueError(f"event chunks must be sorted by t: a chunk starts at {int(t[0])} µs after {last_t} µs")
    if t.size > 1 and np.any(t[1:] < t[:-1]):
        raise ValueError("events within a chunk must be sorted by t")
    return chunk


class Windower:
    """Push-mode windowing: feed chunks sorted by t [µs], get the windows they complete.

    Windows are aligned to ``start_us`` (default 0, the start of the recording): window k covers
    [start + k·𝕋, start + (k+1)·𝕋). Every window from the first one up to the one holding the last
    event is produced, empty ones included, so that a tracker can predict through gaps. Events
    before ``start_us`` are dropped. Only the open window's events are copied (kept between
    chunks); the others are views of the chunk.
    """

    def __init__(self, window_us: int, start_us: int = 0):
        if window_us <= 0:
            raise ValueError(f"window must be positive, got {window_us} µs")
        self.window_us, self.start_us = int(window_us), int(start_us)
        self._k = 0  # index of the open window
        self._carry = np.empty(0, dtype=EVENT_DTYPE)  # events of the open window
        self._last_t: int | None = None

    def _window(self, k: int, events: np.ndarray) -> Window:
        ts = self.start_us + k * self.window_us
        return Window(k, ts, ts + self.window_us, events)

    def push(self, chunk: np.ndarray) -> list[Window]:
        """The windows closed by ``chunk`` (sorted by t, not before the previous chunk; else ValueError)."""
        if chunk.size == 0:
            return []
        chunk = _checked(chunk, self._last_t)
        t = chunk["t"]
        self._last_t = last_t = int(t[-1])
        if last_t < self.start_us:
            return []
        k, w = self._k, self.window_us
        lo = int(np.searchsorted(t, self.start_us, side="left")) if k == 0 else 0
        last_k = (last_t - self.start_us) // w  # the window still open at the end of this chunk
        closing = self.start_us + np.arange(k + 1, last_k + 1, dtype=np.int64) * w
        if closing.size == 0:
            self._carry = np.concatenate([self._carry, chunk[lo:]])
            return []
        cuts = np.searchsorted(t, closing, side="left")
        head = chunk[lo : cuts[0]]
        out = [self._window(k, np.concatenate([self._carry, head]) if self._carry.size else head)]
        out.extend(self._window(k + 1 + j, chunk[cuts[j] : cuts[j + 1]]) for j in range(closing.size - 1))
        self._k = last_k
        self._carry = chunk[cuts[-1] :].copy()
        return out

    def flush(self) -> Window | None:
        """The last, still open window (None if no event arrived); call once at the end."""
        if self._carry.size == 0:
            return None
        window = self._window(self._k, self._carry)
        self._carry = np.empty(0, dtype=EVENT_DTYPE)
        return window


def iter_windows(chunks: Iterable[np.ndarray], window_us: int, start_us: int = 0) -> Iterator[Window]:
    """Split a stream of event chunks (sorted by t [µs]) into consecutive windows of ``window_us``
    [µs], aligned to ``start_us`` (see :class:`Windower`). Raises ValueError if not sorted."""
    windower = Windower(window_us, start_us)
    for chunk in chunks:
        yield from windower.push(chunk)
    last = windower.flush()
    if last is not None:
        yield last
