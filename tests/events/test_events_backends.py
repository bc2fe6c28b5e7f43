"""The compiled fast path against the numpy reference; seeds and reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from events_helpers import run_frames

from sunsim.events import (
    EventSimulator,
    MovingSpot,
    PixelArray,
    PixelParams,
    numba_available,
)

SPOT_PEAK = 5e5  # W/m², saturates the core


def _scene():
    p = PixelParams.nominal(200, 72, leak_rate=5.0, shot_rate=20.0, hot_pixel_fraction=2e-3, hpf_cutoff=2.0, refractory=300e-6)
    spot = MovingSpot((72, 200), 30.0, 36.0, 3000.0, 0.0, 18.0, 2.0, SPOT_PEAK, 1e-2)
    frame = lambda t: spot(min(t, 0.03))  # moves, then stops: relaxing pixels and lazy updates
    times = np.concatenate([[0.0], np.cumsum(np.random.default_rng(0).uniform(2e-5, 5e-4, 300))])
    return p, frame, times


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_fast_path_equals_reference():
    """Identical events (the tolerance we allow, ±1 µs, is not even needed on this scene)."""
    p, frame, times = _scene()
    ref = run_frames(PixelArray(p, seed=7, backend="numpy"), frame, times)
    fast = run_frames(PixelArray(p, seed=7, backend="numba"), frame, times)
    assert ref.size > 50_000 and (ref["p"] == 0).sum() > 1000
    assert fast.size == ref.size
    for f in ("x", "y", "p"):
        np.testing.assert_array_equal(fast[f], ref[f])
    assert np.abs(fast["t"] - ref["t"]).max() <= 1


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_fast_path_with_static_tolerance_stays_close():
    p, frame, times = _scene()
    ref = run_frames(PixelArray(p, seed=7, backend="numpy"), frame, times)
    fast = run_frames(PixelArray(p, seed=7, backend="numba", static_tolerance=1e-4), frame, times)
    assert abs(fast.size - ref.size) < 0.01 * ref.size


def test_same_seed_same_events_and_different_seed_different(backend):
    p = PixelParams.nominal(48, 32, leak_rate=2.0, shot_rate=2.0, hot_pixel_fraction=5e-3)
    spot = MovingSpot((32, 48), 10.0, 16.0, 400.0, 0.0, 8.0, 1.5, SPOT_PEAK, 1e-2)
    runs = [EventSimulator(spot, p, 0.05, seed=s, backend=backend).events() for s in (11, 11, 12)]
    assert runs[0].size > 1000
    assert np.array_equal(runs[0], runs[1])
    assert runs[0].size != runs[2].size or not np.array_equal(runs[0], runs[2])


def test_chunks_are_sorted_and_cover_the_run(backend):
    p = PixelParams.nominal(48, 32, leak_rate=2.0)
    spot = MovingSpot((32, 48), 10.0, 16.0, 400.0, 0.0, 8.0, 1.5, SPOT_PEAK, 1e-2)
    sim = EventSimulator(spot, p, 0.1, seed=1, backend=backend, chunk=0.02)
    chunks = list(sim.run())
    assert len(chunks) == 5
    allev = np.concatenate(chunks)
    assert np.all(np.diff(allev["t"]) >= 0)
    assert allev["t"].min() >= 0 and allev["t"].max() <= 0.1e6 + 1
