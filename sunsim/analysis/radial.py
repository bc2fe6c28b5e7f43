"""Radial event density around the sun centroid, the black-sun radius and the ring width.

Per analysis window with a known centroid c, each event's distance r = ‖(x, y) − c‖ [px] is
histogrammed in bins of ``radial_bin`` up to ``radial_max``; the exposure of each bin is the
number of sensor pixels in that annulus times the window length [px²·s] (annuli clipped by the
sensor edge are counted pixel by pixel), so density ρ(r) = events / exposure [ev/px²/s].

Profile shape (:func:`ring_shape`), our definitions following the paper's description of the
black sun (§3: "a lack of reported events relative to the average background event density"
at the centre, a ring of events at the edge):

- ring peak r_p: the radius of the largest density at r ≥ 3 bins;
- centre level ρ_c: events / exposure pooled over r < r_p / 2;
- background ρ_bg: median density over r ≥ max(2 r_p, r_p + 20 px) (the outer quarter of the
  profile if that is empty);
- black-sun radius r_b: going inwards from r_p, where ρ first falls below the half-rise level
  ρ_c + (ρ(r_p) − ρ_c)/2 (linear interpolation between bin centres);
- ring width: from r_b outwards to where ρ falls below ρ_bg + (ρ(r_p) − ρ_bg)/2 (the ring's
  full width at half height above its surroundings);
- black-sun contrast ρ_c / ρ_bg (< 1: the centre is darker than the background).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sunsim.analysis.blocks import TimeBins

MIN_PEAK_BINS = 3
"""The ring peak is searched from this many bins out (the innermost bins hold a few pixels)."""


@dataclass(frozen=True)
class RingShape:
    """Shape numbers of one radial profile; radii [px], densities [ev/px²/s]; None if undefined."""

    peak_radius: float | None
    black_sun_radius: float | None
    ring_width: float | None
    centre_density: float | None
    background_density: float | None
    peak_density: float | None
    contrast: float | None


def _crossing(r: np.ndarray, rho: np.ndarray, start: int, level: float, step: int) -> float | None:
    """Radius where ρ first drops below ``level`` going from bin ``start`` in direction ``step``."""
    k = start
    while 0 <= k + step < r.size:
        nxt = k + step
        if np.isfinite(rho[nxt]) and rho[nxt] < level:
            a, b = rho[k], rho[nxt]
            f = (a - level) / (a - b) if a != b else 0.0
            return float(r[k] + f * (r[nxt] - r[k]))
        k = nxt
    return None


def ring_shape(edges: np.ndarray, counts: np.ndarray, exposure: np.ndarray) -> RingShape:
    """Black-sun radius, ring width, levels and contrast of a radial profile (module docstring);
    ``edges`` [px] (n+1), ``counts`` [events] and ``exposure`` [px²·s] per bin (n)."""
    none = RingShape(None, None, None, None, None, None, None)
    r = 0.5 * (edges[1:] + edges[:-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(exposure > 0, counts / np.where(exposure > 0, exposure, 1.0), np.nan)
    if r.size <= MIN_PEAK_BINS + 2 or not np.isfinite(rho[MIN_PEAK_BINS:]).any() or np.nansum(counts) == 0:
        return none
    kp = MIN_PEAK_BINS + int(np.nanargmax(rho[MIN_PEAK_BINS:]))
    rp, peak = float(r[kp]), float(rho[kp])
    inner = r < rp / 2
    c_exp = float(exposure[inner].sum())
    rho_c = float(counts[inner].sum()) / c_exp if c_exp > 0 else math.nan
    outer = (r >= max(2 * rp, rp + 20.0)) & np.isfinite(rho)
    if not outer.any():
        outer = (r >= r[int(0.75 * r.size)]) & np.isfinite(rho)
    rho_bg = float(np.median(rho[outer])) if outer.any() else math.nan
    if not (peak > 0) or (math.isfinite(rho_bg) and peak <= rho_bg):
        return RingShape(rp, None, None, rho_c, rho_bg, peak, rho_c / rho_bg if rho_bg > 0 else None)
    rb = _crossing(r, rho, kp, rho_c + 0.5 * (peak - rho_c), -1) if math.isfinite(rho_c) else None
    ro = _crossing(r, rho, kp, rho_bg + 0.5 * (peak - rho_bg), +1) if math.isfinite(rho_bg) else None
    width = (ro - rb) if (ro is not None and rb is not None) else None
    contrast = rho_c / rho_bg if (math.isfinite(rho_c) and math.isfinite(rho_bg) and rho_bg > 0) else None
    return RingShape(rp, rb, width, rho_c, rho_bg, peak, contrast)


class AnnulusArea:
    """Sensor pixels per radial bin around a centre (analytic inside, counted at the edges)."""

    def __init__(self, width: int, height: int, edges: np.ndarray):
        self.width, self.height, self.edges = width, height, edges
        self.r_max = float(edges[-1])
        self._full = np.pi * np.diff(edges**2)
        self._cache: dict[tuple[int, int], np.ndarray] = {}

    def __call__(self, cx: float, cy: float) -> np.ndarray:
        """Pixels (centres) of the sensor in each bin about (cx, cy) [px]."""
        R = self.r_max
        if cx - R >= -0.5 and cy - R >= -0.5 and cx + R <= self.width - 0.5 and cy + R <= self.height - 0.5:
            return self._full
        key = (int(round(cx * 2)), int(round(cy * 2)))  # half-pixel cache
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        qx, qy = key[0] / 2, key[1] / 2
        xs = np.arange(max(0, math.floor(qx - R)), min(self.width, math.ceil(qx + R) + 1))
        ys = np.arange(max(0, math.floor(qy - R)), min(self.height, math.ceil(qy + R) + 1))
        if xs.size == 0 or ys.size == 0:
            area = np.zeros_like(self._full)
        else:
            d = np.hypot(xs[None, :] - qx, ys[:, None] - qy).ravel()
            k = np.searchsorted(self.edges, d, side="right") - 1
            k = k[(k >= 0) & (k < self._full.size)]
            area = np.bincount(k, minlength=self._full.size).astype(np.float64)
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[key] = area
        return area


class RadialAccumulator:
    """Radial histograms per time block: payload rows (all events, ON events, exposure [px²·s])
    per radial bin, plus (events in the sun zone, events in windows with a centroid)."""

    def __init__(
        self,
        width: int,
        height: int,
        r_max: float,
        r_bin: float,
        sun_zone: float,
        origin_us: int,
        block_us: int,
        max_bins: int,
    ):
        n = int(math.ceil(r_max / r_bin))
        self.edges = np.arange(n + 1) * r_bin
        self.sun_zone = sun_zone
        self.area = AnnulusArea(width, height, self.edges)
        self.bins = TimeBins(origin_us, block_us, max_bins, (3, n))
        self.zone = TimeBins(origin_us, block_us, max_bins, (2,))
        self.windows = 0

    def add(
        self,
        events: np.ndarray,
        cx: np.ndarray | float,
        cy: np.ndarray | float,
        centre: tuple[float, float],
        duration_s: float,
        t_us: int,
    ) -> None:
        """Add one window's events (centroid per event or for the window) [px]; ``centre`` is the
        window-centre centroid for the exposure, ``duration_s`` [s], ``t_us`` its time [µs]."""
        n = self.edges.size - 1
        payload = np.zeros((3, n))
        in_zone = 0
        if events.size:
            d = np.hypot(events["x"] - np.asarray(cx), events["y"] - np.asarray(cy))
            k = np.floor(d / self.edges[1]).astype(np.int64)
            ok = k < n
            payload[0] = np.bincount(k[ok], minlength=n)
            payload[1] = np.bincount(k[ok & (events["p"] == 1)], minlength=n)
            in_zone = int(np.count_nonzero(d <= self.sun_zone))
        payload[2] = self.area(*centre) * duration_s
        self.bins.add(t_us, payload)
        self.zone.add(t_us, np.array([in_zone, events.size], dtype=np.float64))
        self.windows += 1

    def profile(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(edges [px], counts, ON counts, exposure [px²·s]) summed over the whole stream."""
        total = self.bins.values().sum(axis=0) if self.bins.n_used else np.zeros(self.bins.shape)
        return self.edges, total[0], total[1], total[2]
