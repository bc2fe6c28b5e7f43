"""Event-by-event matching of two runs (:mod:`sunsim.events.matching`)."""

from __future__ import annotations

import numpy as np
import pytest
from events_helpers import per_pixel

from sunsim.events import EVENT_DTYPE
from sunsim.events.matching import match_events


def _events(x, y, t, p) -> np.ndarray:
    ev = np.zeros(len(t), EVENT_DTYPE)
    ev["x"], ev["y"], ev["t"], ev["p"] = x, y, t, p
    return ev[np.argsort(ev["t"], kind="stable")]


def _loop_oracle(ev_a, ev_ref, width, gap_us):
    """The same pairing written as a loop over keys (what the tests used before)."""
    a, f = per_pixel(ev_a, width), per_pixel(ev_ref, width)
    keys = set(a) | set(f)
    same = [k for k in keys if k in a and k in f and a[k].size == f[k].size]
    rim, errs = [np.zeros(0)], [np.zeros(0)]
    for k in same:
        gaps = np.diff(f[k].astype(float))
        local = np.minimum(np.r_[np.inf, gaps], np.r_[gaps, np.inf])
        err = np.abs(a[k].astype(np.int64) - f[k].astype(np.int64))
        rim.append(err[local <= gap_us])
        errs.append(err)
    return len(same) / max(len(keys), 1), np.concatenate(rim), np.concatenate(errs)


def test_known_shifts_are_paired_per_pixel_and_polarity():
    ref = _events([0, 0, 1, 1, 2], [0, 0, 0, 0, 1], [100, 900, 150, 5000, 40], [1, 1, 0, 0, 1])
    new = _events([0, 0, 1, 1, 2, 2], [0, 0, 0, 0, 1, 1], [110, 905, 150, 5200, 40, 60], [1, 1, 0, 0, 1, 1])
    m = match_events(new, ref, width=4, fast_gap_us=1000.0)
    # pixel (2, 1) has 2 events against 1: not paired; the other two keys pair all their events
    assert m.keys == 3 and m.share_same_count == pytest.approx(2 / 3)
    assert sorted(m.errors_us.tolist()) == [0.0, 5.0, 10.0, 200.0]
    # rim: events whose nearest reference neighbour is <= 1000 µs away (pixel (0, 0): 800 µs apart)
    assert sorted(m.rim_errors_us.tolist()) == [5.0, 10.0]
    s = m.summary()
    assert s["paired"] == 4 and s["rim_max_us"] == 10.0


def test_polarities_are_separate_keys():
    ref = _events([3, 3], [0, 0], [100, 200], [1, 0])
    new = _events([3, 3], [0, 0], [100, 230], [0, 1])  # the polarities swapped: paired by polarity
    m = match_events(new, ref, width=8)
    assert m.share_same_count == 1.0 and sorted(m.errors_us.tolist()) == [100.0, 130.0]


def test_identical_streams_match_exactly():
    rng = np.random.default_rng(3)
    n = 2000
    ev = _events(rng.integers(0, 16, n), rng.integers(0, 4, n), rng.integers(0, 10**6, n), rng.integers(0, 2, n))
    m = match_events(ev, ev, width=16)
    assert m.share_same_count == 1.0 and m.errors_us.size == n and not m.errors_us.any()


def test_agrees_with_the_per_pixel_loop():
    rng = np.random.default_rng(11)
    n = 4000
    ref = _events(rng.integers(0, 24, n), rng.integers(0, 6, n), rng.integers(0, 200_000, n), rng.integers(0, 2, n))
    new = ref.copy()
    new["t"] = np.maximum(new["t"].astype(np.int64) + rng.integers(-40, 41, n), 0)
    new = new[rng.random(n) > 0.03]  # some pixels lose an event
    new = new[np.argsort(new["t"], kind="stable")]
    share, rim, errs = _loop_oracle(new, ref, 24, 500.0)
    m = match_events(new, ref, 24, 500.0)
    assert m.share_same_count == pytest.approx(share)
    assert np.array_equal(np.sort(m.errors_us), np.sort(errs.astype(float)))
    assert np.array_equal(np.sort(m.rim_errors_us), np.sort(rim.astype(float)))
    assert 0 < rim.size < errs.size


def test_empty_streams_and_bad_width():
    empty = np.zeros(0, EVENT_DTYPE)
    m = match_events(empty, empty, width=4)
    assert m.keys == 0 and m.errors_us.size == 0 and np.isnan(m.summary()["median_us"])
    with pytest.raises(ValueError, match="width"):
        match_events(empty, empty, width=0)
