"""The interpolated ghost/flare background of ``Renderer.total_at`` (``background_interval``):
exact at the knots, within its stated tolerance between them, and the windowed composition of
the exact paths equals the full one."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.optics.render import BACKGROUND_INTERVAL

E_FLOOR = 0.49  # W/m², the pixel's calibrated low-light floor (1.38 pA, sensors/imx636.toml) as irradiance
TOLERANCE = 3e-3
"""Largest |ln((interpolated + E_floor) / (exact + E_floor))| accepted at the default knot spacing
(:data:`~sunsim.optics.render.BACKGROUND_INTERVAL`, 5 ms): below 1.4 % of the 0.22 ln threshold
and 2.5× below the default static tolerance (7.5e-3). Measured on scene 1 at full resolution
halfway between knots: at most 2.1e-3 (see BACKGROUND_INTERVAL)."""


@pytest.fixture()
def interpolating(preview_renderer):
    return preview_renderer.variant(background_interval=BACKGROUND_INTERVAL)


def _exact(r, t):
    return r.variant(background_interval=0.0).total_at(t)


def _rel(a, b):
    return float(np.abs(np.log((a.astype(np.float64) + E_FLOOR) / (b.astype(np.float64) + E_FLOOR))).max())


@pytest.mark.parametrize("t0", [29.0, 31.3])
def test_interpolated_background_within_tolerance(interpolating, t0):
    r = interpolating
    for t in t0 + np.arange(0.0, 2 * BACKGROUND_INTERVAL, 7.3e-4):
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


def test_the_interpolation_error_grows_with_the_knot_spacing(preview_renderer):
    """The measure is live: the error grows about quadratically with the knot spacing (10× the
    spacing, ~100× the error at preview size; at full resolution the default spacing gives 2.1e-3)."""
    def worst(interval):
        r = preview_renderer.variant(background_interval=interval)
        return max(_rel(r.total_at(t), _exact(r, t)) for t in 29.0 + (np.arange(3) + 0.5) * interval)

    fine, coarse = worst(BACKGROUND_INTERVAL), worst(10 * BACKGROUND_INTERVAL)
    assert 0 < fine <= TOLERANCE
    assert coarse > 20 * fine


def test_window_composition_of_the_exact_paths_equals_full(preview_renderer):
    """The exact paths (direct image, the halos around it, focused ghosts): overlapping windows
    of one level are composed together, and the sum still equals the full composition."""
    from sunsim.optics.trace.images import compose, compose_window

    r = preview_renderer
    placed, _ = r._unit_placed(30.2, only=r._exact_path)
    assert len(placed) >= 4
    ims, sh, wt = [p.image for p in placed], [p.shift for p in placed], [p.weight for p in placed]
    full = compose(ims, r.grid, sh, wt)
    win = compose_window(ims, r.grid, sh, wt, np.zeros_like(full))
    np.testing.assert_allclose(win, full, rtol=1e-5, atol=1e-6 * float(full.max()))
    assert float(full.max()) > 0


def test_overlapping_windows_of_one_level_merge():
    from sunsim.optics.trace.images import _merge_overlapping

    a, b = (2, [0], 0, 0, 10, 10), (2, [1], 5, 5, 20, 20)
    other_level, apart = (4, [2], 0, 0, 12, 12), (2, [3], 30, 0, 40, 10)
    out = _merge_overlapping([a, other_level, b, apart])
    assert sorted(out, key=lambda w: (w[0], w[2])) == [(2, [0, 1], 0, 0, 20, 20), (2, [3], 30, 0, 40, 10), other_level]
    # a chain: the union of the first two reaches the third
    chain = _merge_overlapping([(1, [0], 0, 0, 10, 10), (1, [1], 9, 0, 19, 10), (1, [2], 18, 0, 30, 10)])
    assert chain == [(1, [0, 1, 2], 0, 0, 30, 10)]
    # touching edges do not overlap
    assert len(_merge_overlapping([(1, [0], 0, 0, 10, 10), (1, [1], 10, 0, 20, 10)])) == 2


def test_blend_of_a_subset_is_that_subset_of_the_whole_blend(preview_renderer):
    r = preview_renderer
    whole, beam = r._unit_placed(30.2037)
    part, beam2 = r._unit_placed(30.2037, only=r._exact_path)
    assert beam == beam2
    expected = [p for p in whole if r._exact_path(p.image)]
    assert 0 < len(part) == len(expected) < len(whole)
    assert all(p.image is q.image and p.shift == q.shift and p.weight == q.weight for p, q in zip(part, expected))
