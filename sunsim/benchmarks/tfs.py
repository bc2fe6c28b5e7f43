"""TFS adapted to a maskless camera (the Sun-E paper's second benchmark).

The temporal firing sensor (TFS) of Gomez-Merchan et al. takes the weighted centroid of its most
active pixels. On a maskless high-resolution sensor the black sun leaves the spot's centre
without events, so the paper follows the weighted centroid with a circular Hough transform in
the region around it (the paper's own extension, kept). Per window 𝕋:

1. count the events of every pixel (both polarities, or ON only); by default every pixel with an
   event is active (the paper); ``min_pixel_events`` > 1 is sunsim's option against background;
2. weighted centroid (weights = counts) of the ``top_pixels`` most active pixels;
3. in the square of half side ``roi_half_size`` around it, blur the count image, scale it to
   0–255 and run ``cv2.HoughCircles`` (gradient method); the strongest circle is the detection.

Lengths are in units of R, the Sun's image radius from K (:mod:`~.scale`); see :mod:`~.config`
for the values and their pixel floors.

A window without a circle has no detection and no estimate (TFS keeps no state between windows;
the sensor "resets" after every estimate).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import cv2
import numpy as np

from sunsim.benchmarks.config import TFSConfig
from sunsim.benchmarks.scale import rig_sun_radius_px
from sunsim.benchmarks.track import Estimate
from sunsim.events.stream.frames import pixel_counts
from sunsim.events.stream.windows import Window

_NONE = Estimate(False, math.nan, math.nan, math.nan)


def weighted_centroid(x: np.ndarray, y: np.ndarray, counts: np.ndarray, top: int) -> tuple[float, float]:
    """Count-weighted centroid (x, y) [px] of the ``top`` pixels with the highest counts."""
    if counts.size > top:
        idx = np.argpartition(counts, counts.size - top)[counts.size - top :]
        x, y, counts = x[idx], y[idx], counts[idx]
    w = counts.astype(np.float64)
    return float(w @ x / w.sum()), float(w @ y / w.sum())


class TFSGeometry(NamedTuple):
    """TFS lengths [px] (and the pixel count and vote threshold) for one Sun image radius R [px]."""

    top_pixels: int
    roi_half_size: int
    blur_sigma: float
    accumulator_threshold: float
    min_radius: int
    max_radius: int

    @classmethod
    def of(cls, config: TFSConfig, r: float) -> TFSGeometry:
        """Pixel values of ``config`` for R = ``r`` [px]."""
        if not r > 0:
            raise ValueError(f"the Sun's image radius must be positive, got {r} px")
        lo = max(int(round(config.min_radius * r)), 2)
        hi = max(int(round(config.max_radius * r)), lo + 1)
        return cls(
            top_pixels=max(int(round(config.top_pixels * r * r)), 8),
            roi_half_size=max(int(round(config.roi_half_size * r)), hi),
            blur_sigma=config.blur_sigma * r,
            accumulator_threshold=max(config.accumulator_threshold * r, 4.0),
            min_radius=lo,
            max_radius=hi,
        )


def hough_circle(image: np.ndarray, config: TFSConfig, geo: TFSGeometry) -> tuple[float, float, float] | None:
    """Strongest circle (cx, cy, r) [px, image coordinates] in a float count image, or None."""
    if geo.blur_sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), geo.blur_sigma)
    peak = float(image.max())
    if peak <= 0:
        return None
    img8 = np.clip(image * (255.0 / peak), 0, 255).astype(np.uint8)
    circles = cv2.HoughCircles(
        img8,
        cv2.HOUGH_GRADIENT,
        dp=1,
        minDist=float(max(img8.shape)),
        param1=config.canny_threshold,
        param2=geo.accumulator_threshold,
        minRadius=geo.min_radius,
        maxRadius=geo.max_radius,
    )
    if circles is None:
        return None
    cx, cy, r = circles[0, 0]
    return float(cx), float(cy), float(r)


class TFSTracker:
    """Stateless per-window TFS estimate on a ``width`` × ``height`` [px] sensor; ``sun_radius_px``
    is R [px] (default: the Sun-E rig binned to ``width`` columns)."""

    name = "tfs"

    def __init__(self, width: int, height: int, config: TFSConfig | None = None, sun_radius_px: float | None = None):
        self.width, self.height = width, height
        self.config = config or TFSConfig()
        self.geometry = TFSGeometry.of(self.config, sun_radius_px or rig_sun_radius_px(width))

    def step(self, window: Window) -> Estimate:
        """Weighted centroid of the most active pixels, then the Hough circle around it."""
        ev = window.events
        if self.config.polarity == "on":
            ev = ev[ev["p"] == 1]
        if ev.size < self.config.min_events:
            return _NONE
        px, py, counts = pixel_counts(ev["x"], ev["y"], self.width)
        active = counts >= self.config.min_pixel_events
        if np.count_nonzero(active) < 3:
            return _NONE
        px, py, counts = px[active], py[active], counts[active]
        gx, gy = weighted_centroid(px, py, counts, self.geometry.top_pixels)
        h = self.geometry.roi_half_size
        x0 = min(max(int(round(gx)) - h, 0), max(self.width - 2 * h, 0))
        y0 = min(max(int(round(gy)) - h, 0), max(self.height - 2 * h, 0))
        w_roi, h_roi = min(2 * h, self.width), min(2 * h, self.height)
        sel = (px >= x0) & (px < x0 + w_roi) & (py >= y0) & (py < y0 + h_roi)
        image = np.zeros((h_roi, w_roi), dtype=np.float32)
        image[py[sel] - y0, px[sel] - x0] = counts[sel]
        found = hough_circle(image, self.config, self.geometry)
        if found is None:
            return _NONE
        cx, cy, r = found
        return Estimate(True, cx + x0, cy + y0, r)
