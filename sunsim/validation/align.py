"""Time alignment of two sequences from their event-rate curves.

Model: an event at time t_b [µs] of sequence B happened at t_a = t0 + (t_b − offset − t0)/(1 + drift)
on A's clock, t0 being A's first event; i.e. t_b ≈ t_a + offset + drift·(t_a − t0).

The offset is the lag that maximises the normalised cross-correlation of the two rate curves
(total events per bin, mean removed), computed by FFT over every lag, refined to a fraction of
a bin by a parabola through the peak and its neighbours. With ``drift`` the curves are split in
two halves of A; each half gives an offset, and their difference over the distance between the
halves' centres is the drift (dimensionless, s/s).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from sunsim.analysis.stats import Stats


@dataclass(frozen=True)
class Alignment:
    """``offset_s`` [s] and ``drift`` [s/s] of B relative to A (module docstring); ``method``
    is ``"given"`` or ``"rate cross-correlation"``; ``correlation`` the peak coefficient (−1..1);
    ``bin_s`` the rate bin used [s]."""

    offset_s: float
    drift: float = 0.0
    method: str = "given"
    correlation: float | None = None
    bin_s: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)

    def to_reference_us(self, t_b_us: np.ndarray, t0_a_us: int) -> np.ndarray:
        """B's times [µs] mapped onto A's clock [µs] (rounded to 1 µs; monotone)."""
        t = (np.asarray(t_b_us, dtype=np.float64) - self.offset_s * 1e6 - t0_a_us) / (1.0 + self.drift) + t0_a_us
        return np.rint(t).astype(np.int64)


def _common_curves(a: Stats, b: Stats, min_bin_s: float) -> tuple[np.ndarray, int, np.ndarray, int, int]:
    """Total counts per bin of A and B at a common width: (a, origin_a, b, origin_b, width) [µs]."""
    if a.rate is None or b.rate is None:
        raise ValueError("both sequences need rate curves (from summarize)")
    width = max(a.rate.width_us, b.rate.width_us, int(round(min_bin_s * 1e6)))
    out = []
    for s in (a, b):
        f = 1
        while s.rate.width_us * f < width:
            f *= 2
        v, w = s.rate.coarsened(f)
        out.append((v.sum(axis=1).astype(np.float64), s.rate.origin_us, w))
    width = max(out[0][2], out[1][2])
    curves = []
    for v, _, w in out:
        f = width // w
        curves.append(np.add.reduceat(v, np.arange(0, v.size, f)) if f > 1 and v.size else v)
    return curves[0], out[0][1], curves[1], out[1][1], width


def _xcorr_peak(x: np.ndarray, y: np.ndarray, max_lag: int | None) -> tuple[float, float | None]:
    """Lag (bins, sub-bin) of y relative to x at the correlation peak, and its coefficient."""
    if x.size < 3 or y.size < 3:
        return 0.0, None
    x = x - x.mean()
    y = y - y.mean()
    nx, ny = np.linalg.norm(x), np.linalg.norm(y)
    if nx == 0 or ny == 0:
        return 0.0, None
    n = 1 << int(np.ceil(np.log2(x.size + y.size)))
    # c[k] = Σ_i x[i] · y[i + k], k from −(x.size − 1) to y.size − 1
    c = np.fft.irfft(np.conj(np.fft.rfft(x, n)) * np.fft.rfft(y, n), n)
    lags = np.concatenate([np.arange(0, y.size), np.arange(-(x.size - 1), 0)])
    vals = np.concatenate([c[: y.size], c[n - (x.size - 1) :]]) / (nx * ny)
    order = np.argsort(lags)
    lags, vals = lags[order], vals[order]
    if max_lag is not None:
        keep = np.abs(lags) <= max_lag
        lags, vals = lags[keep], vals[keep]
    k = int(np.argmax(vals))
    frac = 0.0
    if 0 < k < vals.size - 1:
        y0, y1, y2 = vals[k - 1], vals[k], vals[k + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            frac = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5))
    return float(lags[k] + frac), float(vals[k])


def estimate_alignment(
    a: Stats, b: Stats, drift: bool = False, min_bin_s: float = 0.001, max_offset_s: float | None = None
) -> Alignment:
    """Offset (and with ``drift`` the clock drift) of B relative to A from their rate curves.

    ``min_bin_s``: coarsest-needed resolution [s] (the finer of the two curves is merged to the
    coarser one); ``max_offset_s``: search only offsets up to this magnitude [s], measured from
    the offset that lines up the two first events.
    """
    xa, oa, xb, ob, w = _common_curves(a, b, min_bin_s)
    max_lag = None if max_offset_s is None else int(np.ceil(max_offset_s * 1e6 / w))
    lag, corr = _xcorr_peak(xa, xb, max_lag)
    # bin i of A starts at oa + i·w, bin i + lag of B at ob + (i + lag)·w: B is late by this much
    offset_us = (ob - oa) + lag * w
    if not drift or xa.size < 8:
        return Alignment(offset_us * 1e-6, 0.0, "rate cross-correlation", corr, w * 1e-6)
    half = xa.size // 2
    shift = int(round(lag))
    window = max(4, half // 4)
    offs, centres = [], []
    for lo, hi in ((0, half), (half, xa.size)):
        seg_lag, _ = _xcorr_peak(xa[lo:hi], xb, None)
        full_lag = seg_lag - lo  # bin i of the half is bin lo + i of A
        if abs(full_lag - shift) > window:  # no clear peak near the global one: keep the global lag
            full_lag = float(lag)
        offs.append((ob - oa) + full_lag * w)
        centres.append(oa + 0.5 * (lo + hi) * w)
    d = (offs[1] - offs[0]) / (centres[1] - centres[0])
    t0 = float(a.t_first_us or oa)
    offset0 = offs[0] - d * (centres[0] - t0)
    return Alignment(offset0 * 1e-6, float(d), "rate cross-correlation + drift", corr, w * 1e-6)
