"""Deferral bands of the fast path (``FrameSteps.defer_dlog``, on in ``sunsim.pipeline.simulate``):
a pixel whose input stays inside a band where it provably cannot fire is not updated. Under a
drifting veil that removes most pixel updates, while the events keep the counts and the timing
bound of frames without bands, both against a fine fixed-step run."""

from __future__ import annotations

import numpy as np
import pytest
from events_helpers import matched_timing_errors

from sunsim.events import EventSimulator, FixedSteps, FrameSteps, MovingSpot, PixelParams
from sunsim.events.model import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

TOL = 7.5e-3  # the simulate() default with the Sun-E scenes' 0.3 % lamp ripple


def _scene():
    p = PixelParams.nominal(96, 48, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((48, 96), 16.0, 24.0, 600.0, 0.0, 9.0, 1.5, 5e5, 1e-2)
    yy, xx = np.mgrid[0:48, 0:96]
    veil = (0.5 + 0.5 * np.exp(-((xx - 70.0) ** 2 + (yy - 24.0) ** 2) / 400.0)).astype(np.float32)

    def irr(t):  # the spot crosses, then stops; the veil brightens by ln 3 over the run
        return spot(min(t, 0.04)) + np.float32(30.0 * np.exp(np.log(3.0) * t / 0.08)) * veil

    return p, irr


def test_bands_remove_most_updates_and_keep_the_events():
    p, irr = _scene()
    t_end = 0.08
    kw = dict(seed=4, backend="numba", hot_pixel_filter=False, readout=False, chunk=t_end)
    fine = EventSimulator(irr, p, t_end, policy=FixedSteps(dt=5e-6), **kw)
    plain = EventSimulator(irr, p, t_end, policy=FrameSteps(defer_dlog=0.0), static_tolerance=TOL, **kw)
    banded = EventSimulator(irr, p, t_end, policy=FrameSteps(), static_tolerance=TOL, **kw)
    ev_f, ev_p, ev_b = fine.events(), plain.events(), banded.events()
    assert FrameSteps().defer_dlog > 0
    assert ev_f.size > 5000
    # the bands leave the veil alone between its events: far fewer pixel updates
    assert banded.stats.pixels_updated < 0.5 * plain.stats.pixels_updated, (banded.stats.pixels_updated,
                                                                             plain.stats.pixels_updated)
    # the same events as without bands, and as the fine run
    assert abs(ev_b.size - ev_f.size) <= 0.01 * ev_f.size
    assert abs(ev_b.size - ev_p.size) <= 0.005 * ev_p.size
    share_b, fast_b, errs_b = matched_timing_errors(ev_b, ev_f, p.width)
    share_p, fast_p, errs_p = matched_timing_errors(ev_p, ev_f, p.width)
    assert share_b >= share_p - 0.02
    # rim pixels within the frames' bound; the veil's events no later than without bands
    policy = FrameSteps()
    bound_us = policy.timing_tolerance * 1e6 + 5 + 1 + 2 * TOL / (0.22 / 2e-3) * 1e6
    assert np.percentile(fast_b, 99) <= bound_us, np.percentile(fast_b, 99)
    assert np.median(errs_b) <= max(1.5 * np.median(errs_p), 12.0), (np.median(errs_b), np.median(errs_p))
    assert np.percentile(errs_b, 99) <= max(1.5 * np.percentile(errs_p, 99), policy.frame_interval * 1e6)


def test_no_bands_without_a_static_tolerance():
    """Without a static tolerance nothing is deferred: the same pixel updates as frames without
    bands. (Events may differ by the ramps' start: with bands configured a pixel leaving
    saturation ramps from its previous frame's input rather than from its last update's.)"""
    p, irr = _scene()
    kw = dict(seed=4, backend="numba", hot_pixel_filter=False, readout=False, chunk=0.03)
    a = EventSimulator(irr, p, 0.03, policy=FrameSteps(defer_dlog=0.0), **kw)
    b = EventSimulator(irr, p, 0.03, policy=FrameSteps(), **kw)
    ea, eb = a.events(), b.events()
    assert a.stats.pixels_updated == b.stats.pixels_updated
    assert abs(ea.size - eb.size) <= 0.002 * ea.size
