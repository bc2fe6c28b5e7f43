"""The compose kernels of sunsim.optics.trace.images against plain-Python oracles, bit for bit.

The kernels are written for speed (a gather instead of a scatter, separable upsampling, sliced
loops that vectorise); the oracles below are the direct definitions — a scatter of each crop
pixel onto its four bilinear neighbours in row-major order, and the four-tap upsampling sum
a0·(b0·c00 + b1·c01) + a1·(b0·c10 + b1·c11) — in float64 Python arithmetic, so any change of
operation order shows up as a differing bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.optics.trace import images as I


def _scatter_oracle(canvas, crop, ox, oy, scale):
    h, w = canvas.shape
    fx, fy = math.floor(ox), math.floor(oy)
    ax, ay = ox - fx, oy - fy
    ix, iy = int(fx), int(fy)
    wts = ((0, 0, scale * (1 - ax) * (1 - ay)), (0, 1, scale * ax * (1 - ay)),
           (1, 0, scale * (1 - ax) * ay), (1, 1, scale * ax * ay))
    for j in range(crop.shape[0]):
        for i in range(crop.shape[1]):
            v = float(crop[j, i])
            if v == 0.0:
                continue
            for dy, dx, wt in wts:
                y, x = j + iy + dy, i + ix + dx
                if 0 <= y < h and 0 <= x < w:
                    canvas[y, x] = float(canvas[y, x]) + wt * v


def _taps(x, m):
    q = x - m
    return (q // 2 + m - 1, 0.25, 0.75) if q % 2 == 0 else ((q - 1) // 2 + m, 0.75, 0.25)


def _four_tap(coarse, y, x, m):
    j0, a0, a1 = _taps(y, m)
    i0, b0, b1 = _taps(x, m)
    ch, cw = coarse.shape
    if not (j0 >= 0 and j0 + 1 < ch and i0 >= 0 and i0 + 1 < cw):
        return None
    c = coarse
    return a0 * (b0 * c[j0, i0] + b1 * c[j0, i0 + 1]) + a1 * (b0 * c[j0 + 1, i0] + b1 * c[j0 + 1, i0 + 1])


def _same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


@pytest.mark.parametrize("seed", range(6))
def test_add_shifted_equals_the_scatter(seed):
    rng = np.random.default_rng(seed)
    for trial in range(8):
        h, w = (int(v) for v in rng.integers(4, 30, 2))
        canvas = rng.random((h, w)) if trial % 2 else np.zeros((h, w))
        ch, cw = (int(v) for v in rng.integers(1, 14, 2))
        crop = (rng.random((ch, cw)) * (rng.random((ch, cw)) < 0.7)).astype(np.float32)
        ox, oy = (float(v) for v in rng.uniform(-16, 34, 2))  # partly or wholly off the canvas too
        if trial == 3:
            ox, oy = float(round(ox)), float(round(oy))  # whole-pixel shifts: zero weights
        scale = float(rng.uniform(0.1, 3.0))
        want, got = canvas.copy(), canvas.copy()
        _scatter_oracle(want, crop, ox, oy, scale)
        I._add_shifted(got, crop, ox, oy, scale)
        assert _same_bits(got, want), (trial, ox, oy)


@pytest.mark.parametrize("seed", range(6))
def test_upsample2_add_equals_the_four_tap_sum(seed):
    rng = np.random.default_rng(100 + seed)
    m = 2
    for _ in range(4):
        fh, fw = (int(v) for v in rng.integers(5, 26, 2))
        fine = rng.random((fh, fw))
        coarse = rng.random(((fh - 2 * m + 1) // 2 + 2 * m + int(rng.integers(-1, 2)),
                             (fw - 2 * m + 1) // 2 + 2 * m + int(rng.integers(-1, 2))))
        want = fine.copy()
        for y in range(fh):
            for x in range(fw):
                v = _four_tap(coarse, y, x, m)
                if v is not None:
                    want[y, x] = float(want[y, x]) + v
        got = fine.copy()
        I._upsample2_add(got, coarse, float(m))
        assert _same_bits(got, want)


@pytest.mark.parametrize("have_fine", [True, False])
@pytest.mark.parametrize("seed", range(4))
def test_upsample2_finish_equals_the_four_tap_sum(seed, have_fine):
    rng = np.random.default_rng(200 + seed)
    m = 2
    for _ in range(3):
        hh, ww = (int(v) for v in rng.integers(3, 24, 2))
        out = rng.random((hh, ww)).astype(np.float32)
        fine = rng.random((hh + 2 * m, ww + 2 * m))
        coarse = rng.random(((hh + 1) // 2 + 2 * m + int(rng.integers(-1, 1)), (ww + 1) // 2 + 2 * m))
        want = out.copy()
        for yy in range(hh):
            for xx in range(ww):
                v = float(fine[yy + m, xx + m]) if have_fine else 0.0
                up = _four_tap(coarse, yy + m, xx + m, m)
                if up is not None:
                    v += up
                want[yy, xx] = np.float32(float(want[yy, xx]) + v)
        got = out.copy()
        I._upsample2_finish(got, fine if have_fine else coarse, have_fine, coarse, float(m))
        assert _same_bits(got, want)


def test_window_views_compose_like_the_whole_sensor():
    """compose_window passes non-contiguous views of the frame; the kernels give the sums the
    whole-sensor compose gives there (up to the float32 rounding compose_window documents)."""
    rng = np.random.default_rng(7)
    grid = I.SensorGrid(96, 64, 4.86e-3, 48.0, 32.0)
    ims = [I.PathImage("a", "ghost", 1, 2, 2, 10, 6, rng.random((12, 14)).astype(np.float32), np.eye(2), 1.0),
           I.PathImage("b", "ghost", 2, 1, 1, 50, 20, rng.random((9, 11)).astype(np.float32), np.eye(2), 1.0)]
    shifts, weights = [(0.3, -0.6), (1.7, 0.2)], [2.0, 0.5]
    whole = I.compose(ims, grid, shifts, weights)
    win = I.compose_window(ims, grid, shifts, weights, np.zeros((64, 96), np.float32))
    np.testing.assert_allclose(win, whole, rtol=1e-6, atol=1e-6 * float(whole.max()))
    assert float(whole.sum()) > 0
