"""The interpolated ghost/flare background of ``Renderer.total_at`` (``background_interval``):
exact at the knots, within its stated tolerance between them, and the windowed composition of
the exact paths equals the full one."""

from __future__ import annotations

import numpy as np
import pytest

E_DARK = 3.6e-4  # W/m², the IMX636 dark irradiance of the default biases (the pixel model's floor)
TOLERANCE = 1e-3
"""Largest |interpolated − exact| / (exact + E_dark) accepted: well below the pixel model's
default static tolerance (2.2e-3) and the 0.22 ln threshold. Measured: ~1e-6 here (preview), 3.6e-4 on
scene 1 at full resolution over the 0.1 s around the centre crossing (benchmarks/pipeline.py)."""


@pytest.fixture()
def interpolating(preview_renderer):
    return preview_renderer.variant(background_interval=1e-3)


def _exact(r, t):
    return r.variant(background_interval=0.0).total_at(t)


def _rel(a, b):
    return float((np.abs(a.astype(np.float64) - b) / (b.astype(np.float64) + E_DARK)).max())


@pytest.mark.parametrize("t0", [29.0, 31.3])
def test_interpolated_background_within_tolerance(interpolating, t0):
    r = interpolating
    for t in t0 + np.arange(0.0, 4e-3, 1.7e-4):
        exact = _exact(r, float(t))
        assert _rel(r.total_at(float(t)), exact) <= TOLERANCE, t


def test_interpolated_background_exact_at_knots(interpolating):
    r = interpolating
    t = 30.0 + 7 * r.background_interval
    assert _rel(r.total_at(t), _exact(r, t)) <= 1e-5


def test_window_composition_equals_full(preview_renderer):
    from sunsim.optics.trace.images import compose, compose_window

    r = preview_renderer
    placed = r.placed_at(30.2)
    ims, sh, wt = [p.image for p in placed], [p.shift for p in placed], [p.weight for p in placed]
    full = compose(ims, r.grid, sh, wt)
    win = compose_window(ims, r.grid, sh, wt, np.zeros_like(full))
    np.testing.assert_allclose(win, full, rtol=1e-5, atol=1e-6 * float(full.max()))
