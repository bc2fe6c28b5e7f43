"""Fixed-pattern pixel constants (threshold mismatch, hot pixels) and the noise-event rates.

Noise events are Poisson processes per pixel, superposed:

- *leak* (background activity): ON events at ``leak_rate · (1 + I/I_leak)`` — rises with light,
  as the parasitic photocurrent of the reset switch grows (Nozaki & Delbruck, IEEE TED 2017,
  reported the rise; the linear law and its knee are sunsim assumptions);
- *shot noise*: ON/OFF with equal probability at ``shot_rate / (1 + I/I_shot)`` — falls with light
  (photon/dark shot noise dominates the photoreceptor output in the dark, v2e-style model);
- *hot pixels*: a seeded fraction of pixels with an extra rate, log-uniform in
  [hot_rate_min, hot_rate_max], ON/OFF with equal probability.

A saturated pixel has rate 0 (it emits nothing, see :mod:`sunsim.events.pixel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sunsim.core.rng import component_rng
from sunsim.events.biases import PixelParams
from sunsim.events.rng import noise_key


@dataclass(frozen=True, eq=False)
class PixelConstants:
    """Per-pixel constants drawn once from the seed (flat arrays of length H·W, row-major)."""

    threshold_on: np.ndarray
    """ON threshold of each pixel [ln units] (float64)."""
    threshold_off: np.ndarray
    """OFF threshold of each pixel [ln units] (float64)."""
    hot_rate: np.ndarray
    """Extra event rate of hot pixels [Hz], 0 elsewhere (float64)."""
    key: np.uint64
    """Key of the counter-based noise stream (:mod:`sunsim.events.rng`)."""

    def hot_pixels(self, width: int) -> np.ndarray:
        """(x, y) of the hot pixels, shape (n, 2), for an array ``width`` pixels wide."""
        idx = np.flatnonzero(self.hot_rate > 0)
        return np.stack([idx % width, idx // width], axis=1)


def draw_constants(params: PixelParams, seed: int) -> PixelConstants:
    """Draw threshold mismatch and hot pixels for ``params`` from ``seed`` (independent named streams).

    Thresholds: C = max(C_nominal + σ·z, C_min), z ~ N(0, 1) independently for ON and OFF.
    Hot pixels: each pixel is hot with probability ``hot_pixel_fraction``.
    """
    n = params.n_pixels
    z_on = component_rng(seed, "events.threshold-on").standard_normal(n)
    z_off = component_rng(seed, "events.threshold-off").standard_normal(n)
    c_on = np.maximum(params.threshold_on + params.threshold_sigma * z_on, params.threshold_min)
    c_off = np.maximum(params.threshold_off + params.threshold_sigma * z_off, params.threshold_min)
    rng = component_rng(seed, "events.hot-pixels")
    hot = rng.random(n) < params.hot_pixel_fraction
    rates = np.zeros(n)
    if hot.any():
        lo, hi = np.log(params.hot_rate_min), np.log(params.hot_rate_max)
        rates[hot] = np.exp(rng.uniform(lo, hi, int(hot.sum())))
    return PixelConstants(c_on, c_off, rates, noise_key(seed))


def leak_rate(current_a: np.ndarray, params: PixelParams) -> np.ndarray:
    """Leak (ON) event rate [Hz] at photocurrent ``current_a`` [A]: leak_rate · (1 + I/I_leak)."""
    return params.leak_rate + (params.leak_rate / params.leak_knee_current) * current_a


def shot_rate(current_a: np.ndarray, params: PixelParams) -> np.ndarray:
    """Shot-noise event rate [Hz] at photocurrent ``current_a`` [A]: shot_rate / (1 + I/I_shot)."""
    return params.shot_rate / (1.0 + current_a * (1.0 / params.shot_knee_current))


def noise_rates(current_a: np.ndarray, saturated: np.ndarray, hot_rate: np.ndarray, params: PixelParams) -> tuple[np.ndarray, np.ndarray]:
    """Total noise rate [Hz] and the probability that a noise event is ON, per pixel.

    ``current_a`` is the clipped photocurrent [A], ``saturated`` the saturation mask; saturated
    pixels get rate 0 (their P(ON) is unused). P(ON) = (leak + ½(shot + hot)) / total.
    """
    lk = leak_rate(current_a, params)
    other = shot_rate(current_a, params) + hot_rate
    total = lk + other
    with np.errstate(invalid="ignore", divide="ignore"):
        p_on = (lk + 0.5 * other) / total
    return np.where(saturated, 0.0, total), p_on
