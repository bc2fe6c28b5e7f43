"""Adaptive time steps against a fine fixed-step run: same events, timing error within the bound."""

from __future__ import annotations

import numpy as np
from events_helpers import matched_timing_errors

from sunsim.events import (
    EventSimulator,
    FixedSteps,
    MovingSpot,
    PixelParams,
    StepPolicy,
)


def test_adaptive_steps_match_fine_fixed_steps_within_the_timing_bound(backend):
    p = PixelParams.nominal(64, 32, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((32, 64), 12.0, 16.0, 600.0, 0.0, 9.0, 1.5, 5e5, 1e-2)
    irr = lambda t: spot(min(t, 0.04))  # moves 24 px, then stops (the trail relaxes)
    t_end = 0.06
    policy = StepPolicy(timing_tolerance=200e-6)
    kw = dict(seed=4, backend=backend, hot_pixel_filter=False, readout=False, chunk=t_end)
    fine = EventSimulator(irr, p, t_end, policy=FixedSteps(dt=5e-6), **kw)
    adaptive = EventSimulator(irr, p, t_end, policy=policy, record_steps=True, **kw)
    ev_f, ev_a = fine.events(), adaptive.events()
    assert ev_f.size > 5000
    assert adaptive.stats.evaluations < fine.stats.evaluations / 5
    # same number of events per pixel and polarity (up to rare threshold ties)
    share, fast, errs = matched_timing_errors(ev_a, ev_f, p.width)
    assert share >= 0.98
    assert abs(ev_a.size - ev_f.size) <= 0.005 * ev_f.size
    # matched events: error < step + (level error)/(signal slope). For events of fast-changing
    # pixels (same-pixel interval <= 2 ms, i.e. |ds/dt| >= C/2 ms: the sun's rim) that is below the
    # timing tolerance (+ the fine run's own 5 µs step + 1 µs rounding); slow relaxation tails can
    # be later by a fraction of their (long) interval.
    bound_us = policy.timing_tolerance * 1e6 + 5 + 1
    assert fast.size > 0.9 * errs.size
    assert fast.max() <= bound_us, fast.max()
    assert np.median(errs) <= 5 and np.percentile(errs, 99) <= bound_us


def test_quiet_scene_takes_long_steps_and_noise_is_still_exact(backend):
    p = PixelParams.nominal(32, 16, leak_rate=5.0, shot_rate=5.0, hot_pixel_fraction=0.0)
    img = np.full((16, 32), 1e-2, np.float32)
    sim = EventSimulator(lambda t: img, p, 2.0, seed=3, backend=backend, hot_pixel_filter=False, record_steps=True)
    ev = sim.events()
    assert sim.stats.steps < 2.0 / 9e-3 + 20
    # the same noise with tiny fixed steps: identical events (noise times do not depend on steps)
    fixed = EventSimulator(lambda t: img, p, 2.0, seed=3, backend=backend, hot_pixel_filter=False, policy=FixedSteps(dt=1e-3))
    ev2 = fixed.events()
    assert ev.size == ev2.size and np.array_equal(ev["x"], ev2["x"]) and np.abs(ev["t"] - ev2["t"]).max() <= 1
