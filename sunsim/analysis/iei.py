"""Inter-event intervals per pixel: the distribution of times between consecutive events at one pixel.

Every event after a pixel's first contributes Δt = t − t_prev(same pixel), whatever the
polarity; the last time of every pixel is carried across chunks, so the histogram is exact for
a stream fed chunk by chunk. Intervals are histogrammed in logarithmic bins (``iei_bins_per_decade``
per decade from ``iei_min`` to ``iei_max``; one bin below, the last bin takes everything above).

The refractory period bounds these intervals from below: a pixel cannot fire again within it
(the Sun-E paper's scene 9 uses a bias with a longer refractory period, §3.2). The lower
percentiles of Δt (1 %, 5 %) measure it; percentiles are interpolated in log Δt within a bin.
"""

from __future__ import annotations

import numpy as np

from sunsim.analysis.blocks import TimeBins


def iei_edges_us(min_s: float, max_s: float, per_decade: int) -> np.ndarray:
    """Histogram edges [µs]: 0, then log-spaced from ``min_s`` to ``max_s`` [s]."""
    lo, hi = np.log10(min_s * 1e6), np.log10(max_s * 1e6)
    n = int(np.ceil((hi - lo) * per_decade))
    return np.concatenate([[0.0], 10 ** np.linspace(lo, hi, n + 1)])


class IntervalAccumulator:
    """Histogram of same-pixel inter-event intervals per time block (module docstring)."""

    def __init__(self, width: int, height: int, edges_us: np.ndarray, origin_us: int, block_us: int, max_bins: int):
        self.width = width
        self.edges = edges_us
        self.last = np.full(width * height, np.iinfo(np.int64).min, dtype=np.int64)
        self.bins = TimeBins(origin_us, block_us, max_bins, (edges_us.size - 1,))

    def add(self, events: np.ndarray) -> None:
        """Add a chunk (sorted by t [µs], following the previous chunk)."""
        if events.size == 0:
            return
        lin = events["y"].astype(np.int64) * self.width + events["x"]
        order = np.argsort(lin, kind="stable")  # stable: each pixel's events stay in time order
        pix, t = lin[order], events["t"][order].astype(np.int64)
        prev = np.empty_like(t)
        prev[1:] = t[:-1]
        first = np.ones(t.size, dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        prev[first] = self.last[pix[first]]
        valid = prev != np.iinfo(np.int64).min
        last_of = np.ones(t.size, dtype=bool)
        last_of[:-1] = pix[1:] != pix[:-1]
        self.last[pix[last_of]] = t[last_of]
        dt = (t - prev)[valid]
        k = np.searchsorted(self.edges, dt, side="right") - 1
        k = np.clip(k, 0, self.edges.size - 2)
        n_k = self.edges.size - 1
        tb = self.bins
        tb.reserve(int(t[valid].max()) if valid.any() else int(t.max()))
        blk = tb.index(t[valid])
        counts = np.bincount(blk * n_k + k, minlength=tb.n_used * n_k).reshape(tb.n_used, n_k)
        tb.data[: tb.n_used] += counts


def percentile_us(edges_us: np.ndarray, hist: np.ndarray, q: float) -> float | None:
    """The ``q``-th percentile (0–100) [µs] of a histogram over ``edges_us``, interpolated in
    log Δt inside the bin (linearly in the first bin, which starts at 0); None if empty."""
    total = float(hist.sum())
    if total <= 0:
        return None
    cdf = np.cumsum(hist) / total
    target = q / 100.0
    k = int(np.searchsorted(cdf, target, side="left"))
    k = min(k, hist.size - 1)
    below = cdf[k - 1] if k > 0 else 0.0
    f = (target - below) / (cdf[k] - below) if cdf[k] > below else 0.0
    lo, hi = edges_us[k], edges_us[k + 1]
    if lo <= 0:
        return float(lo + f * (hi - lo))
    return float(10 ** (np.log10(lo) + f * (np.log10(hi) - np.log10(lo))))
