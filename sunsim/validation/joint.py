"""The joint pass over two aligned sequences: event-frame distances and matched event frames.

Sequence B is read with its times mapped onto A's clock (:meth:`Alignment.to_reference_us`),
both streams are cut into windows of the longest frame window over their common span, and
each window is split into the shorter ones; see :mod:`sunsim.validation.distances` for the
distance. Matched frames (``analysis.window`` long, evenly spread over the common span) are
kept for the report's side-by-side figure.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from sunsim.analysis.config import AnalysisConfig
from sunsim.analysis.stats import Stats
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.events.stream.windows import Window, iter_windows
from sunsim.io.formats import EventSource
from sunsim.validation.align import Alignment
from sunsim.validation.distances import RATE_L1_BIN_S, hellinger


@dataclass
class FramePair:
    """Events of A and of B (B's times on A's clock) in [t0_us, t1_us) of A's clock [µs]."""

    t0_us: int
    t1_us: int
    events_a: np.ndarray
    events_b: np.ndarray


def _mapped(chunks: Iterable[np.ndarray], alignment: Alignment, t0_us: int) -> Iterator[np.ndarray]:
    for c in chunks:
        if c.size:
            c = c.copy()
            c["t"] = alignment.to_reference_us(c["t"], t0_us)
            yield c


def _paired(wa: Iterator[Window], wb: Iterator[Window], n_max: int) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """(index, events A, events B) for window indices 0..n_max − 1 (missing windows: empty)."""
    empty = np.zeros(0, EVENT_DTYPE)
    na, nb = next(wa, None), next(wb, None)
    for k in range(n_max):
        while na is not None and na.index < k:
            na = next(wa, None)
        while nb is not None and nb.index < k:
            nb = next(wb, None)
        ea = na.events if na is not None and na.index == k else empty
        eb = nb.events if nb is not None and nb.index == k else empty
        yield k, ea, eb


class _FrameDistance:
    """Mean Hellinger distance of cell histograms over strided window pairs of one length."""

    def __init__(self, width_us: int, stride: int, width: int, height: int, cell: int):
        self.width_us, self.stride, self.cell = width_us, stride, cell
        self.nx, self.ny = math.ceil(width / cell), math.ceil(height / cell)
        self.values: list[float] = []

    def hist(self, ev: np.ndarray) -> np.ndarray:
        """Counts per (polarity, cell) of ``ev``, flattened."""
        lin = (ev["p"].astype(np.int64) * self.ny + ev["y"] // self.cell) * self.nx + ev["x"] // self.cell
        return np.bincount(lin, minlength=2 * self.nx * self.ny)

    def add(self, first_index: int, t_start: int, n: int, ea: np.ndarray, eb: np.ndarray, hi: int, short: bool) -> None:
        """Sub-windows ``first_index`` .. + n − 1 starting at ``t_start`` [µs] of one big window;
        sub-windows reaching past ``hi`` [µs] are skipped unless ``short`` (span below one
        window: the one sub-window is cut at ``hi``)."""
        cuts = t_start + np.arange(n + 1, dtype=np.int64) * self.width_us
        if short:
            cuts = np.minimum(cuts, hi)
        ia, ib = np.searchsorted(ea["t"], cuts), np.searchsorted(eb["t"], cuts)
        for j in range(n):
            if (first_index + j) % self.stride or cuts[j] >= hi or cuts[j + 1] > hi:
                continue
            d = hellinger(self.hist(ea[ia[j] : ia[j + 1]]), self.hist(eb[ib[j] : ib[j + 1]]))
            if d is not None:
                self.values.append(d)

    def result(self) -> tuple[float | None, float | None, int]:
        """(mean distance, its standard error, number of window pairs)."""
        v = np.asarray(self.values)
        if v.size == 0:
            return None, None, 0
        return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None), int(v.size)


def common_span(a: Stats, b: Stats, alignment: Alignment) -> tuple[int, int] | None:
    """[lo, hi) [µs, A's clock] where both sequences have events, or None."""
    if a.t_first_us is None or b.t_first_us is None or not a.n_events or not b.n_events:
        return None
    t0 = int(a.t_first_us)
    bl, bh = alignment.to_reference_us(np.array([b.t_first_us, b.t_last_us]), t0)
    lo, hi = max(int(a.t_first_us), int(bl)), min(int(a.t_last_us), int(bh)) + 1
    return (lo, hi) if hi > lo else None


def joint_pass(
    src_a: EventSource,
    src_b: EventSource,
    a: Stats,
    b: Stats,
    alignment: Alignment,
    cfg: AnalysisConfig,
    chunk_size: int = 1_000_000,
) -> tuple[dict[str, tuple[float | None, float | None, int]], list[FramePair], str]:
    """Frame distances (``<window>`` → (mean, σ, pairs)) and ``rate_curve_l1`` (value, None,
    bins), matched frames, and a note."""
    from sunsim.validation.distances import window_name

    span = common_span(a, b, alignment)
    names = [window_name(w) for w in cfg.frame_windows]
    if span is None:
        return {n: (None, None, 0) for n in [*names, "rate_curve_l1"]}, [], "no common time span after alignment"
    if a.resolution != b.resolution:
        return (
            {n: (None, None, 0) for n in [*names, "rate_curve_l1"]},
            [],
            f"resolutions differ ({a.resolution} vs {b.resolution}): no frame distances",
        )
    lo, hi = span
    widths = [max(1, int(round(w * 1e6))) for w in cfg.frame_windows]
    big = max(widths)
    n_big = math.ceil((hi - lo) / big)
    width, height = a.resolution
    meters = {}
    for name, w in zip(names, widths, strict=True):
        total = max(1, (hi - lo) // w)
        meters[name] = _FrameDistance(w, max(1, math.ceil(total / cfg.frame_max_pairs)), width, height, cfg.frame_cell)
    snap_w = cfg.window_us
    snap_t = [lo + int((i + 0.5) * (hi - lo) / cfg.snapshots) // snap_w * snap_w for i in range(cfg.snapshots)]
    snap_t = [max(lo, min(t, hi - snap_w)) for t in snap_t]
    frames = [FramePair(t, t + snap_w, [], []) for t in snap_t]
    rate_us = int(RATE_L1_BIN_S * 1e6)
    n_rate = max(1, (hi - lo) // rate_us)
    rates = np.zeros((2, n_rate))
    wa = iter_windows(src_a.chunks(chunk_size), big, lo)
    wb = iter_windows(_mapped(src_b.chunks(chunk_size), alignment, int(a.t_first_us)), big, lo)
    for k, ea, eb in _paired(wa, wb, n_big):
        t_start = lo + k * big
        for name, w in zip(names, widths, strict=True):
            meters[name].add(k * (big // w), t_start, big // w, ea, eb, hi, hi - lo < w)
        for row, ev in ((0, ea), (1, eb)):
            k_rate = (ev["t"] - lo) // rate_us
            rates[row] += np.bincount(k_rate[k_rate < n_rate], minlength=n_rate)[:n_rate]
        for f in frames:
            if f.t0_us < t_start + big and f.t1_us > t_start:
                for ev, store in ((ea, f.events_a), (eb, f.events_b)):
                    i0, i1 = np.searchsorted(ev["t"], [f.t0_us, f.t1_us])
                    store.append(ev[i0:i1])
    for f in frames:
        f.events_a = np.concatenate(f.events_a) if f.events_a else np.zeros(0, EVENT_DTYPE)
        f.events_b = np.concatenate(f.events_b) if f.events_b else np.zeros(0, EVENT_DTYPE)
    short = [window_name(w * 1e-6) for w in widths if hi - lo < w]
    note = (
        f"common span {(hi - lo) / 1e3:g} ms is shorter than the {', '.join(short)} window(s): one cut window compared"
        if short
        else ""
    )
    out = {n: m.result() for n, m in meters.items()}
    total = rates.sum()
    out["rate_curve_l1"] = (float(np.abs(rates[0] - rates[1]).sum() / total) if total > 0 else None, None, n_rate)
    return out, frames, note
