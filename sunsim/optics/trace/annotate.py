"""Ghost annotations in the style of the Sun-E dataset: for each ghost on the sensor, its
image-plane centroid, its radius (the radius about the centroid that holds 90 % of its power on
the sensor) and its intensity relative to the sun simulator's beam."""

from __future__ import annotations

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


def _moments(im: PathImage, grid: SensorGrid, shift: tuple[float, float]):
    b = im.level
    h, w = im.data.shape
    x = b * (im.x0 + np.arange(w)) + 0.5 * (b - 1) + shift[0]
    y = b * (im.y0 + np.arange(h)) + 0.5 * (b - 1) + shift[1]
    inx = (x >= -0.5) & (x <= grid.width - 0.5)
    iny = (y >= -0.5) & (y <= grid.height - 0.5)
    v = im.data.astype(np.float64)[np.ix_(iny, inx)]
    return x[inx], y[iny], v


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
        xs, ys, vs, peak = [], [], [], 0.0
        for p in parts:
            im, weight = p.image, p.weight
            x, y, v = _moments(im, grid, p.shift)
            if v.size == 0 or not np.any(v):
                continue
            xx, yy = np.meshgrid(x, y)
            keep = v > 0
            xs.append(xx[keep])
            ys.append(yy[keep])
            vs.append(weight * v[keep] * im.level**2)  # per sensor pixel: W/m² × pixels
            peak = max(peak, float((weight * v).max()))
        if not vs:
            continue
        x, y, v = np.concatenate(xs), np.concatenate(ys), np.concatenate(vs)
        total = v.sum()
        cx, cy = float((v * x).sum() / total), float((v * y).sum() / total)
        r = np.hypot(x - cx, y - cy)
        order = np.argsort(r)
        cum = np.cumsum(v[order])
        r90 = float(r[order][min(np.searchsorted(cum, 0.9 * total), len(r) - 1)])
        power = float(total * pix_area)
        mean = 0.9 * power / (np.pi * max(r90, 0.5) ** 2 * pix_area)
        im0 = parts[0].image
        rows.append((name, -1 if im0.i is None else im0.i, -1 if im0.j is None else im0.j, cx, cy, r90, power, peak, mean,
                     peak / beam_w_m2 if beam_w_m2 > 0 else 0.0, mean / beam_w_m2 if beam_w_m2 > 0 else 0.0))
    out = np.array(rows, dtype=ANNOTATION_DTYPE)
    return out[np.argsort(-out["peak_w_m2"])] if out.size else out
