"""The fast path's static tolerance (``static_tolerance``, what ``sunsim.pipeline.simulate`` uses by
default): input changes below it are deferred until they accumulate past it, so ripple far below
threshold costs no pixel updates, slow drifts still fire, and event times stay within
timing_tolerance + 2·tolerance / |ds/dt| of the exact run (s = the pixel's filtered signal).
Entering or leaving saturation is never deferred (it resets the pixel)."""

from __future__ import annotations

import numpy as np
import pytest
from events_helpers import per_pixel

from sunsim.events import (
    EventSimulator,
    FixedSteps,
    MovingSpot,
    PixelParams,
    StepPolicy,
)
from sunsim.events.model import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

TOL = 0.01 * 0.22  # the simulate() default: 1 % of the nominal threshold


def _ripple(t):
    return np.float32(1.0 + 0.003 * np.sin(2 * np.pi * 100.0 * t))  # 0.3 % lamp ripple at 100 Hz


def test_moving_spot_with_ripple_matches_exact_within_the_bound():
    p = PixelParams.nominal(64, 32, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((32, 64), 12.0, 16.0, 600.0, 0.0, 9.0, 1.5, 5e5, 1e-2)
    irr = lambda t: spot(min(t, 0.04)) * _ripple(t)
    t_end = 0.06
    policy = StepPolicy(timing_tolerance=200e-6)
    kw = dict(seed=4, backend="numba", hot_pixel_filter=False, readout=False, chunk=t_end, policy=policy)
    fine = EventSimulator(irr, p, t_end, **{**kw, "policy": FixedSteps(dt=5e-6)})
    tol = EventSimulator(irr, p, t_end, static_tolerance=TOL, **kw)
    exact = EventSimulator(irr, p, t_end, **kw)
    ev_f, ev_t, ev_e = fine.events(), tol.events(), exact.events()
    assert ev_f.size > 5000
    assert abs(ev_t.size - ev_f.size) <= 0.005 * ev_f.size
    assert abs(ev_t.size - ev_e.size) <= 0.001 * ev_e.size
    assert tol.stats.pixels_updated < 0.5 * exact.stats.pixels_updated
    a, f = per_pixel(ev_t, p.width), per_pixel(ev_f, p.width)
    keys = set(a) | set(f)
    same = [k for k in keys if k in a and k in f and a[k].size == f[k].size]
    assert len(same) >= 0.98 * len(keys)
    # rim pixels (same-pixel interval <= 2 ms: |ds/dt| >= C / 2 ms) are deferred by at most
    # 2·TOL / (C / 2 ms) = 40 µs on top of the exact run's bound (timing tolerance + 5 µs + 1 µs)
    bound_us = policy.timing_tolerance * 1e6 + 5 + 1 + 2 * TOL / (0.22 / 2e-3) * 1e6
    fast = []
    for k in same:
        gaps = np.diff(f[k].astype(float))
        local = np.minimum(np.r_[np.inf, gaps], np.r_[gaps, np.inf])
        fast.append(np.abs(a[k] - f[k])[local <= 2000])
    fast = np.concatenate(fast)
    assert fast.size > 0 and fast.max() <= bound_us, fast.max()


def test_slow_drift_below_the_tolerance_per_step_still_fires_on_time():
    p = PixelParams.nominal(16, 8, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    rate = 0.5  # ln/s: 1e-4 ln per 200 µs step, far below TOL; a threshold every ~0.44 s
    base = np.full((8, 16), 10.0, np.float32)
    irr = lambda t: base * np.float32(np.exp(rate * t))
    policy = StepPolicy()
    kw = dict(seed=2, backend="numba", hot_pixel_filter=False, readout=False, chunk=2.0, policy=policy)
    exact = EventSimulator(irr, p, 2.0, **kw).events()
    tol = EventSimulator(irr, p, 2.0, static_tolerance=TOL, **kw).events()
    assert exact.size >= 3 * p.width * p.height
    assert tol.size == exact.size
    a, e = per_pixel(tol, p.width), per_pixel(exact, p.width)
    for k in e:
        assert a[k].size == e[k].size
        # the deferred input (≤ TOL in ln, ≤ 2·TOL in s = low-pass − high-pass) delays a crossing by
        # ≤ 2·TOL / |ds/dt| ≈ (2·TOL / C) of the interval between the pixel's events: 2 % for the
        # nominal C = 0.22 ln; allow 5 % for threshold mismatch (measured: 2.5 %)
        gaps = np.diff(np.r_[0.0, e[k].astype(float)])
        bound_us = 0.05 * gaps + 2 * policy.timing_tolerance * 1e6 + 2
        d = a[k] - e[k]
        assert d.min() >= -2 and np.all(d <= bound_us), (k, d, bound_us)
