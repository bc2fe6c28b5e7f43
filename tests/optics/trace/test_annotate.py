"""Ghost annotations (sunsim.optics.trace.annotate) against a direct evaluation of their
definition: every on-sensor pixel of every placed part, the power-weighted centroid, and the
90 %-power radius from a full sort by distance."""

from __future__ import annotations

import numpy as np
import pytest
from trace_helpers import camera_sun

from sunsim.optics.trace.annotate import _radius_holding, annotate
from sunsim.optics.trace.images import Placed


def _by_definition(parts, grid):
    """(cx, cy, r90, peak) of one ghost's placed parts, straight from the definition."""
    xs, ys, vs, peak = [], [], [], 0.0
    for p in parts:
        im, b = p.image, p.image.level
        h, w = im.data.shape
        x = b * (im.x0 + np.arange(w)) + 0.5 * (b - 1) + p.shift[0]
        y = b * (im.y0 + np.arange(h)) + 0.5 * (b - 1) + p.shift[1]
        inx, iny = (x >= -0.5) & (x <= grid.width - 0.5), (y >= -0.5) & (y <= grid.height - 0.5)
        v = im.data.astype(np.float64)[np.ix_(iny, inx)]
        if v.size:
            peak = max(peak, float((p.weight * v).max()))
        xx, yy = np.meshgrid(x[inx], y[iny])
        keep = v > 0
        xs.append(xx[keep])
        ys.append(yy[keep])
        vs.append(p.weight * v[keep] * b**2)
    x, y, v = np.concatenate(xs), np.concatenate(ys), np.concatenate(vs)
    total = v.sum()
    cx, cy = (v * x).sum() / total, (v * y).sum() / total
    r = np.hypot(x - cx, y - cy)
    order = np.argsort(r, kind="stable")
    cum = np.cumsum(v[order])
    return cx, cy, r[order][min(np.searchsorted(cum, 0.9 * total), len(r) - 1)], peak


def test_annotations_match_their_definition(preview_renderer):
    res = preview_renderer.render(camera_sun(0.4, -0.3), 1361.0)
    ghosts = [p for p in res.placed if p.image.kind == "ghost"]
    # two keyframes' worth of each ghost: the same images shifted and blended 0.3 / 0.7
    parts = [Placed(p.image, (p.shift[0] + 0.37, p.shift[1] - 1.6), 0.3 * p.weight) for p in ghosts]
    parts += [Placed(p.image, p.shift, 0.7 * p.weight) for p in ghosts]
    ann = annotate(parts, preview_renderer.grid, 1361.0)
    assert len(ann) > 10
    for row in ann:
        mine = [p for p in parts if p.image.name == row["name"]]
        cx, cy, r90, peak = _by_definition(mine, preview_renderer.grid)
        assert row["x_px"] == pytest.approx(cx, rel=1e-12) and row["y_px"] == pytest.approx(cy, rel=1e-12)
        assert row["radius_px"] == pytest.approx(r90, rel=1e-12)
        assert row["peak_w_m2"] == peak


def test_radius_holding_is_the_weighted_quantile():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 500, 20_000):
        x, y = rng.normal(0, 30, n), rng.normal(5, 10, n)
        v = rng.exponential(1.0, n)
        v[rng.random(n) < 0.1] *= 1e-6  # faint pixels
        r = np.hypot(x - 1.5, y - 4.0)
        order = np.argsort(r)
        cum = np.cumsum(v[order])
        for frac in (0.0, 0.1, 0.5, 0.9, 0.999, 1.0):
            want = r[order][min(np.searchsorted(cum, frac * v.sum()), n - 1)]
            assert _radius_holding(x, y, v, 1.5, 4.0, frac * v.sum()) == pytest.approx(want, rel=1e-12)
    # ties: pixels on a grid around its centre (many equal distances)
    yy, xx = np.mgrid[-20:21, -20:21].astype(np.float64)
    v = np.ones(xx.size)
    r = np.hypot(xx.ravel(), yy.ravel())
    cum = np.cumsum(v[np.argsort(r)])
    want = np.sort(r)[np.searchsorted(cum, 0.9 * v.sum())]
    assert _radius_holding(xx.ravel(), yy.ravel(), v, 0.0, 0.0, 0.9 * v.sum()) == want
