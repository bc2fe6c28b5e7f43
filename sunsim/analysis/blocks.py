"""Streaming time bins, the block bootstrap, and :class:`Measure` (a value with its uncertainty).

:class:`TimeBins` keeps a fixed-origin series of bins with any payload (counts per polarity, a
radial histogram, ...). When a stream outgrows ``max_bins`` the width doubles and neighbouring
bins are summed, so memory is bounded whatever the duration while the resolution stays as fine
as the duration allows.

Uncertainties of statistics that are functions of summed payloads (rates, fractions, profiles)
come from a block bootstrap: the bins are merged into at most N consecutive blocks, blocks are
resampled with replacement, the statistic is recomputed from each resample's sum, and σ is the
standard deviation over resamples. Blocks of consecutive time keep the short-range correlation
of event streams (bursts, the Sun's motion) inside a block (Künsch 1989, "The jackknife and the
bootstrap for general stationary observations", Ann. Statist. 17).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Measure:
    """A statistic's value and 1-σ uncertainty, both in ``unit`` (None: unavailable).

    ``method``: how σ was obtained (``"bootstrap"``, ``"poisson"``, ``"binomial"``, ``"none"``);
    ``n``: the number of blocks, events or samples behind it.
    """

    value: float | None
    sigma: float | None
    unit: str
    method: str = "none"
    n: int = 0

    def to_dict(self) -> dict:
        """JSON-ready dict (NaN/inf become None)."""
        out = asdict(self)
        for k in ("value", "sigma"):
            out[k] = finite(out[k])
        return out

    def fmt(self, digits: int = 4) -> str:
        """``value ± sigma`` with ``digits`` significant digits (— when unavailable)."""
        v = finite(self.value)
        if v is None:
            return "—"
        s = finite(self.sigma)
        return f"{v:.{digits}g}" if s is None else f"{v:.{digits}g} ± {s:.2g}"


def finite(v: float | None) -> float | None:
    """``v`` as a float, or None when it is None, NaN or infinite."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


class TimeBins:
    """Payload arrays of ``shape`` per time bin of ``width_us`` [µs] from ``origin_us`` [µs].

    Bin k covers [origin + k·width, origin + (k+1)·width). At most ``max_bins`` bins are kept:
    a time beyond them doubles the width (pairs of bins summed) until it fits.
    """

    def __init__(self, origin_us: int, min_width_us: int, max_bins: int, shape: tuple[int, ...] = (), dtype=np.float64):
        if min_width_us <= 0 or max_bins < 2:
            raise ValueError("bin width must be positive and max_bins at least 2")
        self.origin_us = int(origin_us)
        self.width_us = int(min_width_us)
        self.max_bins = int(max_bins) // 2 * 2
        self.shape = tuple(shape)
        self.data = np.zeros((self.max_bins, *self.shape), dtype=dtype)
        self.n_used = 0

    def reserve(self, t_max_us: int) -> None:
        """Make room for time ``t_max_us`` [µs] (doubling the width as needed)."""
        if t_max_us < self.origin_us:
            raise ValueError(f"time {t_max_us} µs before the bins' origin {self.origin_us} µs")
        while (t_max_us - self.origin_us) // self.width_us >= self.max_bins:
            half = self.max_bins // 2
            merged = self.data[0::2] + self.data[1::2]
            self.data[:half] = merged
            self.data[half:] = 0
            self.width_us *= 2
            self.n_used = (self.n_used + 1) // 2
        self.n_used = max(self.n_used, int((t_max_us - self.origin_us) // self.width_us) + 1)

    def index(self, t_us: np.ndarray | int) -> np.ndarray:
        """Bin index of times ``t_us`` [µs] at the current width (no growth)."""
        return (np.asarray(t_us, dtype=np.int64) - self.origin_us) // self.width_us

    def add_counts(self, t_us: np.ndarray, channel: np.ndarray | None = None) -> None:
        """Count events at times ``t_us`` [µs] (sorted or not) into channel ``channel[i]`` of a
        1-D payload (``None``: a scalar payload)."""
        t_us = np.asarray(t_us, dtype=np.int64)
        if t_us.size == 0:
            return
        self.reserve(int(t_us.max()))
        k = self.index(t_us)
        flat = self.data.reshape(self.max_bins, -1)
        n_ch = flat.shape[1]
        lin = k * n_ch + (0 if channel is None else np.asarray(channel, dtype=np.int64))
        counts = np.bincount(lin, minlength=self.n_used * n_ch)
        flat[: self.n_used] += counts.reshape(self.n_used, n_ch)

    def add(self, t_us: int, payload: np.ndarray | float) -> None:
        """Add one payload (array of ``shape``) to the bin holding time ``t_us`` [µs]."""
        self.reserve(int(t_us))
        self.data[int(self.index(int(t_us)))] += payload

    def values(self) -> np.ndarray:
        """The used bins' payloads, shape (n_bins, *shape)."""
        return self.data[: self.n_used]

    def edges_us(self) -> np.ndarray:
        """Bin edges [µs], n_bins + 1 of them."""
        return self.origin_us + np.arange(self.n_used + 1, dtype=np.int64) * self.width_us

    def blocks(self, n_max: int) -> np.ndarray:
        """The bins merged into at most ``n_max`` consecutive blocks (equal numbers of bins, the
        last may hold fewer), shape (n_blocks, *shape)."""
        v = self.values()
        if v.shape[0] == 0:
            return v
        g = max(1, math.ceil(v.shape[0] / n_max))
        starts = np.arange(0, v.shape[0], g)
        return np.add.reduceat(v, starts, axis=0)

    def coarsened(self, factor: int) -> tuple[np.ndarray, int]:
        """Payloads summed over ``factor`` consecutive bins and the new width [µs]."""
        v = self.values()
        if factor <= 1 or v.shape[0] == 0:
            return v.copy(), self.width_us
        return np.add.reduceat(v, np.arange(0, v.shape[0], factor), axis=0), self.width_us * factor


def bootstrap_many(
    blocks: np.ndarray,
    statistics: Callable[[np.ndarray], Mapping[str, float | None]],
    n_resamples: int = 200,
    seed: int = 0,
) -> dict[str, tuple[float | None, float | None]]:
    """Several statistics of the summed blocks at once: name → ``(value, σ)``, the value from
    the sum of all blocks (axis 0), σ the standard deviation over ``n_resamples`` resamples of
    the blocks with replacement. σ is None with fewer than 2 blocks, or when fewer than 10
    resamples give a finite value."""
    if blocks.shape[0] == 0:
        return {}
    full = {k: finite(v) for k, v in statistics(blocks.sum(axis=0)).items()}
    n = blocks.shape[0]
    if n < 2:
        return {k: (v, None) for k, v in full.items()}
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(n, np.full(n, 1.0 / n), size=n_resamples).astype(np.float64)
    sums = (weights @ blocks.reshape(n, -1)).reshape(n_resamples, *blocks.shape[1:])
    draws: dict[str, list[float]] = {k: [] for k in full}
    for s in sums:
        for k, v in statistics(s).items():
            v = finite(v)
            if v is not None and k in draws:
                draws[k].append(v)
    out = {}
    for k, v in full.items():
        d = draws[k]
        sigma = float(np.std(d, ddof=1)) if v is not None and len(d) >= 10 else None
        if sigma is not None and sigma <= 1e-12 * max(abs(v), 1e-300):
            sigma = 0.0  # every resample gives the same value (up to rounding)
        out[k] = (v, sigma)
    return out


def bootstrap(
    blocks: np.ndarray,
    statistic: Callable[[np.ndarray], float | None],
    n_resamples: int = 200,
    seed: int = 0,
) -> tuple[float | None, float | None]:
    """``(statistic(sum of all blocks), σ)`` by the block bootstrap (see :func:`bootstrap_many`)."""
    return bootstrap_many(blocks, lambda s: {"v": statistic(s)}, n_resamples, seed).get("v", (None, None))


def measures(
    blocks: np.ndarray,
    statistics: Callable[[np.ndarray], Mapping[str, float | None]],
    units: Mapping[str, str],
    n_resamples: int,
    seed: int,
) -> dict[str, Measure]:
    """:func:`bootstrap_many` as :class:`Measure` objects (``units``: name → unit)."""
    out = {}
    for k, (v, s) in bootstrap_many(blocks, statistics, n_resamples, seed).items():
        out[k] = Measure(v, s, units.get(k, ""), "bootstrap" if s is not None else "none", int(blocks.shape[0]))
    return out


def ratio(num: float, den: float) -> float | None:
    """``num / den``, or None when the denominator is zero or not finite."""
    return float(num) / float(den) if den and math.isfinite(den) else None
