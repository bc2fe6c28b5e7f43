"""Shortcuts of the fast path's arithmetic that must be exact: they change no bit of the result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.events.model import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")


def test_expm1_is_minus_one_beyond_the_floor():
    """``_cascade`` takes expm1(−a) = −1.0 for a > EXPM1_FLOOR without the call: the compiled
    expm1 (the C library's) gives exactly that there, also just past the floor and for huge a."""
    import numba as nb

    from sunsim.events.fast import EXPM1_FLOOR

    @nb.njit
    def not_minus_one(a):
        n = 0
        for v in a:
            n += math.expm1(-v) != -1.0
        return n

    rng = np.random.default_rng(0)
    a = np.r_[np.nextafter(EXPM1_FLOOR, np.inf), rng.uniform(EXPM1_FLOOR, EXPM1_FLOOR + 5, 200_000),
              np.geomspace(EXPM1_FLOOR, 1e300, 200_000), np.inf]
    assert not_minus_one(a) == 0
    # and the floor is not where it starts to matter: well below it the call is needed
    assert not_minus_one(np.array([30.0, 36.0])) == 2


def test_the_shortcut_cascade_matches_the_full_call_to_its_exponentials_rounding():
    """``_cascade`` takes expm1(−a) from :func:`~sunsim.events.kernel_math.expm1_neg` (e^−a − 1
    for a > 1, −1 beyond the floor): its low-pass output is the one with the library's expm1 to
    the rounding of that one term (an ulp of em1, scaled by the terms it multiplies)."""
    import numba as nb

    from sunsim.events.fast import _cascade

    @nb.njit
    def full(lf0, b0, x0, x1, dt, tau, tau_h):
        a = dt / tau
        em1 = math.expm1(-a)
        lf1 = x1 + (x1 - x0) * (em1 * (tau * (1.0 / dt))) + (lf0 - x0) * (em1 + 1.0)
        return lf1

    @nb.njit
    def short(lf0, b0, x0, x1, dt, tau, tau_h):
        return _cascade(lf0, b0, x0, x1, dt, 1.0 / dt, tau, tau_h, math.expm1(-dt / tau_h))[0]

    rng = np.random.default_rng(1)
    eps = np.finfo(np.float64).eps
    exact = 0
    for _ in range(2000):
        lf0, b0, x0, x1 = rng.normal(0, 3, 4)
        dt = 10 ** rng.uniform(-5, -1)
        tau = 10 ** rng.uniform(-7, -3)
        lf_full = full(lf0, b0, x0, x1, dt, tau, 15.9)
        lf_short = short(lf0, b0, x0, x1, dt, tau, 15.9)
        scale = abs(x1) + abs(x1 - x0) * tau / dt + abs(lf0 - x0)
        assert abs(lf_full - lf_short) <= 4 * eps * scale
        exact += lf_full == lf_short
    assert exact > 1000  # mostly the same bits: e^-a - 1 is correctly rounded there as often as not


def test_the_band_check_gives_the_plain_flags_and_ratio():
    """``check_segments`` with deferral bands against the rule in numpy float32: a segment is
    flagged when a clipped input leaves its band, and the ratio is the largest
    |Δc| / (min(c) + E_dark) from the previous frame over those pixels, to the last bit (the
    vectorised maximum must divide exactly, as IEEE float32 does)."""
    from sunsim.events.fast_check import SEG, check_segments, n_segments

    rng = np.random.default_rng(5)
    w, h = 200, 30  # a last segment of 8 pixels per row
    esat, edark = np.float32(7e4), np.float32(0.49)
    for _ in range(20):
        prev = (10 ** rng.uniform(-1, 5, w * h)).astype(np.float32)
        e1 = (prev * rng.lognormal(0, 0.05, w * h)).astype(np.float32)
        e1[rng.random(w * h) < 0.01] = 9e4  # some saturate
        c = np.minimum(e1, esat)
        half = rng.uniform(0.0, 0.08, w * h)
        lo = (np.minimum(prev, esat) * np.exp(-half)).astype(np.float32)
        hi = (np.minimum(prev, esat) * np.exp(half)).astype(np.float32)
        changed = np.zeros(n_segments(w, h), bool)
        copy = np.empty_like(e1)
        ratio = check_segments(e1, None, esat, edark, 0.01, w, h, changed, lo, hi, prev, e_copy=copy)
        out = (c < lo) | (c > hi)
        cp = np.minimum(prev, esat)
        r = np.abs(c - cp) / (np.minimum(c, cp) + edark)
        assert r.dtype == np.float32
        assert ratio == float(r[out].max())
        seg = (np.arange(w * h) // w) * -(-w // SEG) + (np.arange(w * h) % w) // SEG
        assert np.array_equal(changed, np.bincount(seg, weights=out, minlength=changed.size) > 0)
        assert np.array_equal(copy, e1)
