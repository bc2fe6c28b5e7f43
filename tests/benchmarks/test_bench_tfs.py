"""TFS adapted to a maskless camera: weighted centroid, then a Hough circle around it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.benchmarks.config import TFSConfig
from sunsim.benchmarks.synthetic import merge_events, noise_events, ring_events
from sunsim.benchmarks.tfs import TFSTracker, weighted_centroid
from sunsim.events.stream.windows import Window

W, H = 1280, 720
TOL = 3.5
"""Centre tolerance [px]: the Hough accumulator has 1-px cells; over 300 random rings the error
is ≈ 1 px rms and at most 3 px."""


def _step(ev, config=None):
    return TFSTracker(W, H, config).step(Window(0, 0, 10_000, ev))


@pytest.mark.parametrize("centre", [(640.0, 360.0), (201.3, 148.8), (1100.6, 611.2), (15.0, 300.0)])
def test_finds_ring_centre(centre):
    rng = np.random.default_rng(int(centre[0]))
    est = _step(merge_events(ring_events(rng, centre, 38, 6000), noise_events(rng, 1500)))
    assert est.detected
    assert math.hypot(est.x - centre[0], est.y - centre[1]) < TOL
    assert est.r == pytest.approx(38, abs=4)


def test_ignores_a_fainter_ghost():
    rng = np.random.default_rng(11)
    sun, ghost = ring_events(rng, (300.0, 300.0), 38, 6000), ring_events(rng, (980.0, 420.0), 60, 1000)
    ev = merge_events(sun, ghost, noise_events(rng, 1500))
    est = _step(ev)
    assert math.hypot(est.x - 300.0, est.y - 300.0) < TOL


def test_noise_only_and_sparse_windows_have_no_detection():
    """With sunsim's per-pixel threshold (2 events) noise gives no circle; the paper's TFS (every
    pixel with an event is active, the default) may find one in pure noise."""
    rng = np.random.default_rng(12)
    two = TFSConfig(min_pixel_events=2)
    for n in (10, 1500, 20_000):
        assert not _step(merge_events(noise_events(rng, n)), two).detected
    est = _step(merge_events(noise_events(rng, 10)))
    assert math.isnan(est.x)
    assert TFSConfig().min_pixel_events == 1
    assert _step(merge_events(noise_events(np.random.default_rng(12), 1500))).detected  # the paper's TFS


def test_on_polarity_option():
    rng = np.random.default_rng(13)
    ev = ring_events(rng, (500.0, 400.0), 38, 6000, p_on=0.0)  # OFF events only
    ev = merge_events(ev, noise_events(rng, 500))
    assert _step(ev).detected
    assert not _step(ev, TFSConfig(polarity="on")).detected


def test_weighted_centroid_of_top_pixels():
    x = np.array([0.0, 10.0, 20.0, 100.0])
    y = np.array([0.0, 0.0, 10.0, 100.0])
    counts = np.array([3, 1, 1, 0])
    assert weighted_centroid(x, y, counts, top=4) == pytest.approx((6.0, 2.0))
    assert weighted_centroid(x, y, np.array([1, 5, 5, 1]), top=2) == pytest.approx((15.0, 5.0))
