"""The shared kernel arithmetic (:mod:`sunsim.events.kernel_math`) against its definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.events.kernel_math import EXPM1_FLOOR, EXPM1_SMALL, band_halfwidth, expm1_neg, expm1_small, stays_inside


def _ulps(a: float, b: float) -> float:
    return abs(a - b) / math.ulp(b) if b != 0 else abs(a) / math.ulp(0.0)


def test_expm1_small_is_within_an_ulp_of_expm1():
    rng = np.random.default_rng(0)
    x = np.r_[rng.uniform(-EXPM1_SMALL, EXPM1_SMALL, 20_000), -np.geomspace(1e-12, EXPM1_SMALL, 2000),
              np.geomspace(1e-12, EXPM1_SMALL, 2000), 0.0, np.nextafter(EXPM1_SMALL, 0), -np.nextafter(EXPM1_SMALL, 0)]
    worst = max(_ulps(expm1_small(float(v)), math.expm1(float(v))) for v in x)
    assert worst <= 1.0
    assert expm1_small(0.0) == 0.0
    # beyond the polynomial's range it is the library's
    for v in (EXPM1_SMALL, -EXPM1_SMALL, 0.5, -3.0, 20.0):
        assert expm1_small(v) == math.expm1(v)


def test_expm1_small_on_the_high_pass_arguments_the_kernel_takes():
    """−Δt/τ_hp with τ_hp ≈ 16 s and Δt from 1 µs to 0.4 s (the longest hold of a deferred pixel
    before the horizon): the first-order and second-order terms, to the last ulp."""
    tau_hp = 15.915494309189533
    for dt in np.geomspace(1e-6, 0.4, 500):
        x = -dt / tau_hp
        assert _ulps(expm1_small(x), math.expm1(x)) <= 1.0


def test_expm1_neg_is_within_an_ulp_and_exact_past_the_floor():
    rng = np.random.default_rng(1)
    a = np.r_[rng.uniform(0, 1, 5000), rng.uniform(1, EXPM1_FLOOR, 20_000), np.geomspace(1e-9, EXPM1_FLOOR, 3000), 1.0,
              np.nextafter(1.0, 2.0)]
    worst = max(_ulps(expm1_neg(float(v)), math.expm1(-float(v))) for v in a)
    assert worst <= 1.0
    for v in a[a <= 1.0]:  # below a = 1 it is the library call itself
        assert expm1_neg(float(v)) == math.expm1(-float(v))
    for v in (np.nextafter(EXPM1_FLOOR, np.inf), 41.0, 1e3, 1e300, math.inf):
        assert expm1_neg(float(v)) == -1.0 == math.expm1(-float(v))


def _band_ok(lf, hp, l_in, ref, con, coff, d, drift):
    """The band condition as the fast path states it (sunsim.events.fast._band_ok)."""
    pytest.importorskip("numba")
    from sunsim.events.fast import _band_ok as band_ok

    return bool(band_ok(lf, hp, l_in, ref, con, coff, d, drift))


def _random_state(rng):
    ref = rng.normal(0, 0.5)
    con, coff = rng.uniform(0.05, 0.4, 2)
    hp = rng.normal(0, 2)
    s = ref + rng.uniform(-coff, con)  # the signal l_f - b inside its thresholds
    lf = hp + s
    l_in = lf + rng.normal(0, 0.1) * rng.choice([0.0, 1.0, 3.0])
    drift = rng.choice([0.0, 10 ** rng.uniform(-6, -1), rng.uniform(0, 0.3)])
    return lf, hp, l_in, ref, con, coff, drift


def test_band_halfwidth_is_the_edge_of_the_band_condition():
    """Below the closed-form half-width the condition holds, just above it it fails (or the
    condition never holds and the half-width is 0); it agrees with a fine bisection."""
    rng = np.random.default_rng(2)
    n_zero = n_pos = 0
    for _ in range(20_000):
        lf, hp, l_in, ref, con, coff, drift = _random_state(rng)
        d = band_halfwidth(lf, hp, l_in, ref, con, coff, drift)
        assert d >= 0.0
        if d == 0.0:
            n_zero += 1
            assert not _band_ok(lf, hp, l_in, ref, con, coff, 1e-9, drift)
            continue
        n_pos += 1
        assert _band_ok(lf, hp, l_in, ref, con, coff, d * (1 - 1e-9), drift)
        assert _band_ok(lf, hp, l_in, ref, con, coff, 0.9 * d, drift)
        assert not _band_ok(lf, hp, l_in, ref, con, coff, d * (1 + 1e-9) + 1e-15, drift)
        ok, bad = 0.0, 10.0  # bisection on the condition, to 1e-12
        while bad - ok > 1e-12:
            mid = 0.5 * (ok + bad)
            ok, bad = (mid, bad) if _band_ok(lf, hp, l_in, ref, con, coff, mid, drift) else (ok, mid)
        assert d == pytest.approx(ok, abs=2e-12)
    assert n_zero > 100 and n_pos > 10_000  # both cases were exercised


def test_band_halfwidth_compiles_to_the_same_numbers():
    """numba's compiled copy (the one the kernels inline) gives the Python values to the bit."""
    nb = pytest.importorskip("numba")
    jitted = nb.njit(band_halfwidth)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        args = _random_state(rng)
        assert jitted(*args) == band_halfwidth(*args)
    e_small = nb.njit(expm1_small)
    e_neg = nb.njit(expm1_neg)
    for v in rng.uniform(-0.05, 0.05, 2000):
        assert e_small(v) == expm1_small(v)
    for v in rng.uniform(0, 45, 2000):
        assert e_neg(v) == expm1_neg(v)


def test_stays_inside_only_where_the_signal_never_reaches_a_threshold():
    """Wherever :func:`stays_inside` says a substep held no crossing, the exact solution of the
    filter cascade (constant τ, linear ramp) sampled at 400 times inside it keeps the signal
    strictly between the thresholds; and it says so for most such substeps of a steady drift."""
    nb = pytest.importorskip("numba")
    from sunsim.events.fast import _cascade

    tau_h = 15.915494309189533

    @nb.njit
    def inside_throughout(lf, hp, xa, xb, dt, tau, ref, con, coff, n):
        for i in range(1, n + 1):
            t = dt * i / n
            x = xa + (xb - xa) * (i / n)
            lf1, hp1 = _cascade(lf, hp, xa, x, t, 1.0 / t, tau, tau_h, math.expm1(-t / tau_h))
            s = lf1 - hp1 - ref
            if not (-coff < s < con):
                return False
        return True

    rng = np.random.default_rng(4)
    said = crossed = steady = steady_said = 0
    for _ in range(6000):
        ref = rng.normal(0, 0.3)
        con, coff = rng.uniform(0.1, 0.3, 2)
        hp = rng.normal(0, 1)
        s0 = rng.uniform(-coff, con) * 0.999
        lf = hp + ref + s0
        tau = 10 ** rng.uniform(-5, -3.5)
        dt = 10 ** rng.uniform(-4, -3)
        slope = rng.normal(0, 300)  # [ln/s]
        lag = -slope * tau if rng.random() < 0.7 else rng.normal(0, 0.05)  # settled behind the ramp, or not
        xa = lf - lag
        xb = xa + slope * dt
        lf1, hp1 = _cascade(lf, hp, xa, xb, dt, 1.0 / dt, tau, tau_h, math.expm1(-dt / tau_h))
        ok = stays_inside(lf, hp, xa, xb, dt, tau, lf1, hp1, ref, con, coff, 1.0 / tau_h)
        truth = inside_throughout(lf, hp, xa, xb, dt, tau, ref, con, coff, 400)
        if ok:
            said += 1
            assert truth
        crossed += not truth
        if truth and lag == -slope * tau and abs(slope) > 1.0:
            steady += 1
            steady_said += ok
    assert said > 1000 and crossed > 500  # both kinds of substep were drawn
    assert steady_said > 0.9 * steady  # a settled low-pass on a steady ramp is recognised
