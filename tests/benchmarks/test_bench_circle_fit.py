"""The algebraic circle fit of Algorithm 1 recovers centre and radius of noisy arcs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sunsim.benchmarks.circle_fit import fit_circle, fit_circle_geometric, refine_circle


def test_exact_circle_points():
    th = np.linspace(0.3, 2.0, 40)
    cx, cy, r = fit_circle(612.25 + 38.0 * np.cos(th), 301.5 + 38.0 * np.sin(th))
    assert (cx, cy, r) == pytest.approx((612.25, 301.5, 38.0), abs=1e-9)


def test_degenerate_inputs_give_nan():
    assert all(math.isnan(v) for v in fit_circle([1.0, 2.0], [1.0, 2.0]))
    assert all(math.isnan(v) for v in fit_circle([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 3.0]))  # collinear
    assert all(math.isnan(v) for v in fit_circle([5.0] * 10, [7.0] * 10))  # one point repeated


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    cx=st.floats(0.0, 1280.0),
    cy=st.floats(0.0, 720.0),
    r=st.floats(20.0, 120.0),
    start=st.floats(0.0, 2 * np.pi),
    span=st.floats(2 * np.pi / 3, 2 * np.pi),
    seed=st.integers(0, 2**32 - 1),
)
def test_noisy_arc_subpixel(cx, cy, r, start, span, seed):
    """500 points on an arc of ≥ 120°, radial noise σ = 0.3 px (the rounding noise of contour
    pixels): centre and radius within 0.5 px (the 99.99th percentile at r = 20 px is 0.45 px)."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(start, start + span, 500)
    rr = r + 0.3 * rng.standard_normal(th.size)
    fx, fy, fr = fit_circle(cx + rr * np.cos(th), cy + rr * np.sin(th))
    assert math.hypot(fx - cx, fy - cy) < 0.5
    assert abs(fr - r) < 0.5


@settings(max_examples=30, deadline=None, derandomize=True)
@given(cx=st.floats(60.0, 1200.0), cy=st.floats(60.0, 660.0), r=st.floats(20.0, 60.0), seed=st.integers(0, 2**32 - 1))
def test_pixel_rounded_ring_subpixel(cx, cy, r, seed):
    """A full ring rounded to pixel centres (as contour points are) still fits to < 0.3 px."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(0, 2 * np.pi, 400)
    fx, fy, fr = fit_circle(np.rint(cx + r * np.cos(th)), np.rint(cy + r * np.sin(th)))
    assert math.hypot(fx - cx, fy - cy) < 0.3
    assert abs(fr - r) < 0.3


def test_geometric_refinement_beats_the_algebraic_fit_on_a_short_noisy_arc():
    """A 60° arc with σ = 1 px radial noise: the algebraic fit shrinks the radius and pulls the
    centre towards the arc; the geometric refinement removes most of that bias (mean over 200)."""
    rng = np.random.default_rng(21)
    alg, geo = [], []
    for _ in range(200):
        th = rng.uniform(0.0, np.pi / 3, 120)
        rr = 40.0 + rng.standard_normal(th.size)
        x, y = 500 + rr * np.cos(th), 300 + rr * np.sin(th)
        alg.append(fit_circle(x, y)[2] - 40.0)
        geo.append(fit_circle_geometric(x, y)[2] - 40.0)
    assert np.mean(alg) < -0.5
    assert abs(np.mean(geo)) < 0.5 * abs(np.mean(alg))


def test_refinement_of_exact_points_and_degenerate_start():
    th = np.linspace(0.0, 2.0, 50)
    x, y = 10.0 + 25.0 * np.cos(th), -3.0 + 25.0 * np.sin(th)
    assert refine_circle(x, y, (12.0, -1.0, 20.0)) == pytest.approx((10.0, -3.0, 25.0), abs=1e-6)
    assert all(math.isnan(v) for v in fit_circle_geometric([1.0, 2.0], [1.0, 2.0]))
    assert math.isnan(refine_circle(x, y, (math.nan, 0.0, 1.0))[0])  # a NaN start comes back unchanged


def test_batched_fits_equal_one_by_one():
    from sunsim.benchmarks.circle_fit import fit_circles

    rng = np.random.default_rng(3)
    sets = []
    for k in range(40):
        n = int(rng.integers(1, 200))
        a = rng.uniform(0, 2 * np.pi, n) * rng.uniform(0.1, 1.0)
        r = rng.uniform(3, 150)
        sets.append(np.column_stack([rng.uniform(0, 1280) + r * np.cos(a), rng.uniform(0, 720) + r * np.sin(a)])
                    + rng.normal(0, 0.5, (n, 2)))
    sets.append(np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0]]))  # collinear: undefined
    batch = fit_circles(sets)
    for pts, row in zip(sets, batch):
        one = np.array(fit_circle(pts[:, 0], pts[:, 1]))
        if np.isnan(one).any():
            assert np.isnan(row).all()
        else:
            np.testing.assert_allclose(row, one, rtol=1e-9, atol=1e-7)
    assert fit_circles([]).shape == (0, 3)
