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
    return _counts(_flat_pixels(events, width), width, height)


def _flat_pixels(events: np.ndarray, width: int) -> np.ndarray:
    """The events' flat pixel indices y·width + x (int64)."""
    return events["y"].astype(np.int64) * width + events["x"]


def _counts(flat: np.ndarray, width: int, height: int) -> np.ndarray:
    return np.bincount(flat, minlength=width * height).reshape(height, width)


def detect_hot_pixels(counts: np.ndarray, window_s: float, cfg: HotPixelFilterConfig) -> np.ndarray:
    """Boolean (H, W) mask of pixels that are hot by the rule above, from one window's counts."""
    ring = np.ones((3, 3), dtype=bool)
    ring[1, 1] = False
    busiest_neighbour = maximum_filter(counts, footprint=ring, mode="constant", cval=0)
    return (counts >= cfg.min_rate * window_s) & (counts >= cfg.neighbour_ratio * (busiest_neighbour + 1)) & (counts > 0)


def _window_bounds(t_us: np.ndarray, win_us: float) -> np.ndarray:
    """Start indices of the runs of equal window index floor(t / ``win_us``) in sorted times
    ``t_us`` [µs], and len(t_us) at the end. The window index is evaluated only at the first and
    last event and around each boundary a search proposes, so the runs are exactly those of the
    index computed for every event (the times are sorted, the index never decreases)."""
    n = t_us.size
    first, last = int(np.floor(t_us[0] / win_us)), int(np.floor(t_us[-1] / win_us))
    bounds = [0]
    for k in range(first + 1, last + 1):
        i = int(np.searchsorted(t_us, k * win_us, side="left"))
        # the first event whose index reaches k (the division may round across k·win_us)
        while i > bounds[-1] and np.floor(t_us[i - 1] / win_us) >= k:
            i -= 1
        while i < n and np.floor(t_us[i] / win_us) < k:
            i += 1
        if i > bounds[-1]:
            bounds.append(i)
    bounds.append(n)
    return np.asarray(bounds, dtype=np.int64)


def filter_hot_pixels(events: np.ndarray, width: int, height: int, cfg: HotPixelFilterConfig = HotPixelFilterConfig(),
                      mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Remove hot pixels from a time-sorted event array; returns (kept events, final hot mask).

    Windows are [k·window, (k+1)·window) in stream time. ``mask``: pixels already known hot.
    """
    mask = np.zeros((height, width), dtype=bool) if mask is None else mask.copy()
    if events.size == 0:
        return events, mask
    kept = _filter_parts([events], width, height, cfg, mask)
    return (kept[0] if len(kept) == 1 else np.concatenate(kept)), mask


def _filter_parts(parts: list[np.ndarray], width: int, height: int, cfg: HotPixelFilterConfig,
                  mask: np.ndarray) -> list[np.ndarray]:
    """The rule over consecutive time-sorted pieces of one stream, updating ``mask`` in place;
    returns the kept events piece by piece. A window's counts are summed over its pieces, so no
    window is ever joined into one array (the online filter's memory then holds the window's
    events once, plus what it keeps)."""
    win_us = cfg.window * 1e6
    windows: list[tuple[int, list[np.ndarray]]] = []  # (window index, its pieces)
    for part in parts:
        if not part.size:
            continue
        t = np.ascontiguousarray(part["t"])
        bounds = _window_bounds(t, win_us)
        for a, b in zip(bounds[:-1], bounds[1:]):
            k = int(np.floor(t[a] / win_us))
            if windows and windows[-1][0] == k:
                windows[-1][1].append(part[a:b])
            else:
                windows.append((k, [part[a:b]]))
    flat_mask = mask.reshape(-1)
    kept = []
    for _, pieces in windows:
        counts = _counts(_flat_pixels(pieces[0], width), width, height)
        for piece in pieces[1:]:
            counts += _counts(_flat_pixels(piece, width), width, height)
        mask |= detect_hot_pixels(counts, cfg.window, cfg)
        # the flat indices again rather than kept from the counts: 8 bytes per event of the whole
        # window held would be more than the window's events themselves (13 bytes)
        kept.extend(piece[~flat_mask[_flat_pixels(piece, width)]] for piece in pieces)
    return kept


class OnlineHotPixelFilter:
    """:func:`filter_hot_pixels` over a stream of sorted chunks; output lags by up to one window."""

    def __init__(self, width: int, height: int, cfg: HotPixelFilterConfig = HotPixelFilterConfig()):
        self.width, self.height, self.cfg = width, height, cfg
        self.mask = np.zeros((height, width), dtype=bool)
        self.removed = 0
        self._pending: list[np.ndarray] = []  # the chunks not yet released, in time order

    @property
    def hot_pixels(self) -> np.ndarray:
        """(x, y) of the pixels masked so far, shape (n, 2)."""
        y, x = np.nonzero(self.mask)
        return np.stack([x, y], axis=1)

    def push(self, events: np.ndarray, now_us: float | None = None) -> np.ndarray:
        """Add a chunk; return the filtered events of the windows completed by ``now_us`` [µs].

        ``now_us`` is the stream time up to which no earlier events can arrive (default: the last
        event's time). The chunks are kept as they come; a released window's counts are summed
        over its chunks and only the kept events are joined (memory holds the window once).
        """
        if events.size:
            self._pending.append(events)
        if not self._pending:
            return np.zeros(0, dtype=EVENT_DTYPE)
        now = float(self._pending[-1]["t"][-1]) if now_us is None else now_us
        win_us = self.cfg.window * 1e6
        done_before = np.floor(now / win_us) * win_us
        ready: list[np.ndarray] = []
        while self._pending:
            part = self._pending[0]
            if part["t"][-1] < done_before:  # all of it is ready
                ready.append(self._pending.pop(0))
                continue
            split = int(np.searchsorted(part["t"], done_before, side="left"))
            if split:
                ready.append(part[:split])
                self._pending[0] = part[split:]
            break
        return self._filter(ready)

    def flush(self) -> np.ndarray:
        """Filter and return everything still buffered."""
        ready, self._pending = self._pending, []
        return self._filter(ready)

    def _filter(self, ready: list[np.ndarray]) -> np.ndarray:
        n = sum(part.size for part in ready)
        if not n:
            return np.zeros(0, dtype=EVENT_DTYPE)
        kept = _filter_parts(ready, self.width, self.height, self.cfg, self.mask)
        out = kept[0] if len(kept) == 1 else np.concatenate(kept)
        self.removed += int(n - out.size)
        return out
