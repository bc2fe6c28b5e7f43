"""Event-by-event comparison of two runs of the same sensor: how far an approximation moved events.

Two event streams of one sensor (e.g. the default pipeline and :meth:`RunOptions.exact
<sunsim.pipeline.RunOptions.exact>`, or two frame intervals) are matched per (pixel, polarity):
where both streams hold the same number of events for a key, the k-th events of the two are
paired and their timestamp difference |Δt| [µs] is an event-timing error; keys whose counts
differ are counted, not paired (their events are shifted by a whole event somewhere). *Rim*
events are those whose same-pixel, same-polarity neighbours in the reference lie within
``fast_gap_us`` (pixels firing fast, as on the Sun's rim), where the timing bound of
:mod:`sunsim.events.simulator` applies; slow pixels (relaxation tails, drifting veils) have
larger errors ε/|ds/dt| by construction.

Vectorised (sorts, no per-pixel loop): millions of events in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EventMatch", "match_events"]


@dataclass(frozen=True)
class EventMatch:
    """Result of :func:`match_events`."""

    share_same_count: float
    """Share of the (pixel, polarity) keys of either stream with the same event count in both."""
    rim_errors_us: np.ndarray
    """|Δt| [µs] of paired events whose reference neighbours are within the rim gap."""
    errors_us: np.ndarray
    """|Δt| [µs] of all paired events (reference order: by key, then time)."""
    keys: int
    """(pixel, polarity) keys with events in either stream."""

    def summary(self) -> dict[str, float]:
        """Share and error percentiles [µs] (median, 99 %, max; NaN where nothing was paired)."""

        def pct(a: np.ndarray, q: float) -> float:
            return float(np.percentile(a, q)) if a.size else float("nan")

        return {"share_same_count": self.share_same_count, "paired": int(self.errors_us.size),
                "median_us": pct(self.errors_us, 50), "p99_us": pct(self.errors_us, 99),
                "rim_paired": int(self.rim_errors_us.size), "rim_median_us": pct(self.rim_errors_us, 50),
                "rim_p99_us": pct(self.rim_errors_us, 99), "rim_max_us": pct(self.rim_errors_us, 100)}


def _by_key(events: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(key, t [µs]) sorted by key, then time (stable: emission order at equal times)."""
    key = (events["y"].astype(np.int64) * width + events["x"].astype(np.int64)) * 2 + (events["p"] != 0)
    t = events["t"].astype(np.int64)
    order = np.lexsort((t, key))
    return key[order], t[order]


def match_events(events: np.ndarray, reference: np.ndarray, width: int, fast_gap_us: float = 2000.0) -> EventMatch:
    """Pair ``events`` with ``reference`` (both EVENT_DTYPE-like: x, y, t [µs], p) per (pixel,
    polarity) of a sensor ``width`` pixels wide; see the module docstring.

    A paired event is a rim event when the nearer of its neighbours in the reference (the
    previous and next event of the same key) is at most ``fast_gap_us`` [µs] away.
    """
    if width <= 0:
        raise ValueError(f"width must be > 0 pixels, got {width}")
    ka, ta = _by_key(events, width)
    kr, tr = _by_key(reference, width)
    ua, ca = np.unique(ka, return_counts=True)
    ur, cr = np.unique(kr, return_counts=True)
    common, ia, ir = np.intersect1d(ua, ur, assume_unique=True, return_indices=True)
    same = common[ca[ia] == cr[ir]]
    keys = int(np.union1d(ua, ur).size)
    in_a, in_r = np.isin(ka, same), np.isin(kr, same)
    err = np.abs(ta[in_a] - tr[in_r]).astype(np.float64)
    k, t = kr[in_r], tr[in_r].astype(np.float64)
    gap = np.where(k[1:] == k[:-1], np.diff(t), np.inf)  # to the next event of the same key
    nearest = np.minimum(np.r_[np.inf, gap], np.r_[gap, np.inf])[: t.size]  # (no events: none)
    return EventMatch(same.size / max(keys, 1), err[nearest <= fast_gap_us], err, keys)
