"""Hot-pixel filtering, as the Sun-E acquisition applied it online (on by default).

The Sun-E paper says its acquisition script performs online hot-pixel filtering and that the
published recordings have persistent hot pixels removed, without giving the algorithm. sunsim
uses a rate test with a neighbourhood check, in windows of ``window`` seconds:

    hot  ⇔  n ≥ min_rate · window   and   n ≥ neighbour_ratio · (max of the 8 neighbours' n + 1)

where n is the pixel's event count in the window. A pixel found hot stays masked for the rest of
the stream ("persistent"). Events of the window in which a pixel is found are already removed
(the filter looks one window ahead, as a buffering acquisition would). The neighbourhood test
keeps pixels on the moving sun edge, whose neighbours fire as much as they do.

:func:`filter_hot_pixels` is the pure function over a whole event array;
:class:`OnlineHotPixelFilter` applies the same rule to a stream of chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter

from sunsim.events.dtype import EVENT_DTYPE


@dataclass(frozen=True)
class HotPixelFilterConfig:
    """Parameters of the hot-pixel rule: ``window`` [s], ``min_rate`` [Hz], ``neighbour_ratio``."""

    window: float = 1.0
    min_rate: float = 10.0
    neighbour_ratio: float = 8.0

    def __post_init__(self) -> None:
        if not (self.window > 0 and self.min_rate >= 0 and self.neighbour_ratio >= 1):
            raise ValueError("need window > 0 s, min_rate >= 0 Hz and neighbour_ratio >= 1")


def event_counts(events: np.ndarray, width: int, height: int) -> np.ndarray:
    """Events per pixel, an (H, W) int64 array."""
    flat = events["y"].astype(np.int64) * width + events["x"]
    return np.bincount(flat, minlength=width * height).reshape(height, width)


def detect_hot_pixels(counts: np.ndarray, window_s: float, cfg: HotPixelFilterConfig) -> np.ndarray:
    """Boolean (H, W) mask of pixels that are hot by the rule above, from one window's counts."""
    ring = np.ones((3, 3), dtype=bool)
    ring[1, 1] = False
    busiest_neighbour = maximum_filter(counts, footprint=ring, mode="constant", cval=0)
    return (counts >= cfg.min_rate * window_s) & (counts >= cfg.neighbour_ratio * (busiest_neighbour + 1)) & (counts > 0)


def remove_pixels(events: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The events not at masked pixels (``mask`` (H, W) bool)."""
    return events[~mask[events["y"], events["x"]]]


def filter_hot_pixels(events: np.ndarray, width: int, height: int, cfg: HotPixelFilterConfig = HotPixelFilterConfig(),
                      mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Remove hot pixels from a time-sorted event array; returns (kept events, final hot mask).

    Windows are [k·window, (k+1)·window) in stream time. ``mask``: pixels already known hot.
    """
    mask = np.zeros((height, width), dtype=bool) if mask is None else mask.copy()
    if events.size == 0:
        return events, mask
    win_us = cfg.window * 1e6
    w = np.floor(events["t"] / win_us).astype(np.int64)
    bounds = np.flatnonzero(np.r_[True, w[1:] != w[:-1], True])
    kept = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        part = events[a:b]
        mask |= detect_hot_pixels(event_counts(part, width, height), cfg.window, cfg)
        kept.append(remove_pixels(part, mask))
    return np.concatenate(kept), mask


class OnlineHotPixelFilter:
    """:func:`filter_hot_pixels` over a stream of sorted chunks; output lags by up to one window."""

    def __init__(self, width: int, height: int, cfg: HotPixelFilterConfig = HotPixelFilterConfig()):
        self.width, self.height, self.cfg = width, height, cfg
        self.mask = np.zeros((height, width), dtype=bool)
        self.removed = 0
        self._pending = np.zeros(0, dtype=EVENT_DTYPE)

    @property
    def hot_pixels(self) -> np.ndarray:
        """(x, y) of the pixels masked so far, shape (n, 2)."""
        y, x = np.nonzero(self.mask)
        return np.stack([x, y], axis=1)

    def push(self, events: np.ndarray, now_us: float | None = None) -> np.ndarray:
        """Add a chunk; return the filtered events of the windows completed by ``now_us`` [µs].

        ``now_us`` is the stream time up to which no earlier events can arrive (default: the last
        event's time).
        """
        self._pending = np.concatenate([self._pending, events]) if self._pending.size else events
        if not self._pending.size:
            return self._pending
        now = float(self._pending["t"][-1]) if now_us is None else now_us
        win_us = self.cfg.window * 1e6
        done_before = np.floor(now / win_us) * win_us
        split = int(np.searchsorted(self._pending["t"], done_before, side="left"))
        ready, self._pending = self._pending[:split], self._pending[split:]
        return self._filter(ready)

    def flush(self) -> np.ndarray:
        """Filter and return everything still buffered."""
        ready, self._pending = self._pending, np.zeros(0, dtype=EVENT_DTYPE)
        return self._filter(ready)

    def _filter(self, ready: np.ndarray) -> np.ndarray:
        if not ready.size:
            return ready
        out, self.mask = filter_hot_pixels(ready, self.width, self.height, self.cfg, self.mask)
        self.removed += int(ready.size - out.size)
        return out
