"""Ghost annotations in the style of the Sun-E dataset: for each ghost on the sensor, its
image-plane centroid, its radius (the radius about the centroid that holds 90 % of its power on
the sensor) and its intensity relative to the sun simulator's beam."""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from sunsim.optics.trace.images import PathImage, Placed, SensorGrid

ANNOTATION_DTYPE = np.dtype([
    ("name", "U16"), ("i", "i2"), ("j", "i2"),
    ("x_px", "f8"), ("y_px", "f8"), ("radius_px", "f8"),
    ("power_w", "f8"), ("peak_w_m2", "f8"), ("mean_w_m2", "f8"),
    ("peak_relative", "f8"), ("mean_relative", "f8"),
])
"""Fields: ghost name and its surfaces (i, j); centroid (x, y) [px]; 90 %-power radius [px];
power on the sensor [W]; peak and mean (inside the radius) irradiance [W/m²]; the same
relative to the beam irradiance at the camera (dimensionless)."""


@numba.njit(cache=True, nogil=True)
def _part_pixels(data, b, x0, y0, sx, sy, width, height, weight, xs, ys, vs, k):
    """Append the pixels of one placed path image (level ``b``, origin (x0, y0) in level pixels,
    shift (sx, sy) [sensor px], blend ``weight``) whose centres fall on the sensor and whose value
    is > 0, from index ``k`` of ``xs``, ``ys`` (centre [px]) and ``vs`` (weight · value · b²:
    W/m² × sensor pixels), row-major. Returns (next k, peak weight · value over its on-sensor
    pixels, 0 if none is > 0)."""
    h, w = data.shape
    peak = 0.0
    for j in range(h):
        y = b * (y0 + j) + 0.5 * (b - 1) + sy
        if not (y >= -0.5 and y <= height - 0.5):
            continue
        for i in range(w):
            x = b * (x0 + i) + 0.5 * (b - 1) + sx
            if not (x >= -0.5 and x <= width - 0.5):
                continue
            v = np.float64(data[j, i])
            peak = max(peak, weight * v)
            if v > 0:
                xs[k] = x
                ys[k] = y
                vs[k] = weight * v * (b * b)
                k += 1
    return k, peak


_BINS = 1024
"""Radius bins of :func:`_radius_holding` (only the pixels of the bin where the power crosses the
fraction are sorted)."""


@numba.njit(cache=True, nogil=True)
def _radius_holding(x, y, v, cx, cy, target):
    """The smallest distance r [px] from (cx, cy) such that the pixels (x, y) with power v at
    distances ≤ r hold ``target`` (summed in order of distance; the largest distance if rounding
    leaves the sum short). Exact, without sorting all pixels: the power is binned by distance
    (a monotone binning), and only the pixels of the bin where the sum crosses are sorted."""
    n = v.size
    r = np.empty(n)
    r_max = 0.0
    for k in range(n):
        r[k] = math.hypot(x[k] - cx, y[k] - cy)
        r_max = max(r_max, r[k])
    scale = (_BINS - 1) / r_max if r_max > 0 else 0.0
    hist = np.zeros(_BINS)
    for k in range(n):
        hist[int(r[k] * scale)] += v[k]
    acc = 0.0
    for bb in range(_BINS):
        if acc + hist[bb] < target and bb < _BINS - 1:
            acc += hist[bb]
            continue
        sel = np.array([k for k in range(n) if int(r[k] * scale) == bb], np.int64)
        rs = r[sel]
        order = np.argsort(rs)
        for q in order:
            acc += v[sel[q]]
            if acc >= target:
                return rs[q]
    return r_max


def annotate(ghosts: list[Placed], grid: SensorGrid, beam_w_m2: float) -> NDArray:
    """Annotations (:data:`ANNOTATION_DTYPE`) of ghost images, brightest (peak) first.

    ``ghosts``: :class:`Placed` images (image, shift [px], weight); the same ghost may appear several times
    (two keyframes with their shifts and blend weights) and is then annotated once.
    ``beam_w_m2`` is the beam irradiance the images are scaled to [W/m²].
    """
    groups: dict[str, list] = {}
    for p in ghosts:
        if p.weight > 0:
            groups.setdefault(p.image.name, []).append(p)
    rows = []
    pix_area = (grid.pitch_mm * 1e-3) ** 2
    for name, parts in groups.items():
        size = sum(p.image.data.size for p in parts)
        xs, ys, vs = np.empty(size), np.empty(size), np.empty(size)
        k, peak = 0, 0.0
        for p in parts:
            im = p.image
            k, part_peak = _part_pixels(im.data, im.level, im.x0, im.y0, float(p.shift[0]), float(p.shift[1]),
                                        grid.width, grid.height, float(p.weight), xs, ys, vs, k)
            peak = max(peak, part_peak)
        if k == 0:
            continue
        x, y, v = xs[:k], ys[:k], vs[:k]
        total = v.sum()
        cx, cy = float((v * x).sum() / total), float((v * y).sum() / total)
        r90 = float(_radius_holding(x, y, v, cx, cy, 0.9 * total))
        power = float(total * pix_area)
        mean = 0.9 * power / (np.pi * max(r90, 0.5) ** 2 * pix_area)
        im0 = parts[0].image
        rows.append((name, -1 if im0.i is None else im0.i, -1 if im0.j is None else im0.j, cx, cy, r90, power, peak, mean,
                     peak / beam_w_m2 if beam_w_m2 > 0 else 0.0, mean / beam_w_m2 if beam_w_m2 > 0 else 0.0))
    out = np.array(rows, dtype=ANNOTATION_DTYPE)
    return out[np.argsort(-out["peak_w_m2"])] if out.size else out
