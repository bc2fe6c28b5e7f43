"""Hot-pixel filter (pure function, online, in the simulator) and the readout rate limit."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.events import (
    EVENT_DTYPE,
    EventSimulator,
    HotPixelFilterConfig,
    MovingSpot,
    OnlineHotPixelFilter,
    PixelParams,
    ReadoutLimiter,
    as_events,
    filter_hot_pixels,
)
from sunsim.events.readout import delay_times, drop_mask
from sunsim.events.stream.hot_pixels import _window_bounds, detect_hot_pixels


def _synthetic_stream(rng, w=64, h=32, t_end_us=3_000_000):
    """A vertical edge sweeping right (each column fires 40 events as it passes), sparse noise,
    and one hot pixel at (50, 5) firing at 300 Hz."""
    parts = []
    speed = w / (t_end_us / 1e6)  # px/s
    for x in range(w):
        t0 = x / speed * 1e6
        ts = t0 + rng.uniform(0, 0.05e6, (h, 40))
        ys = np.repeat(np.arange(h)[:, None], 40, axis=1)
        parts.append((np.full(ts.size, x), ys.ravel(), ts.ravel()))
    n_noise = 200
    parts.append((rng.integers(0, w, n_noise), rng.integers(0, h, n_noise), rng.uniform(0, t_end_us, n_noise)))
    hot_t = np.arange(0, t_end_us, 1e6 / 300)
    parts.append((np.full(hot_t.size, 50), np.full(hot_t.size, 5), hot_t))
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    t = np.concatenate([p[2] for p in parts]).astype(np.int64)
    order = np.argsort(t, kind="stable")
    ev = as_events(x[order], y[order], t[order], rng.integers(0, 2, t.size))
    return ev, w, h


def test_hot_pixel_filter_removes_the_hot_pixel_and_keeps_the_rest():
    ev, w, h = _synthetic_stream(np.random.default_rng(0))
    out, mask = filter_hot_pixels(ev, w, h, HotPixelFilterConfig(window=1.0, min_rate=10.0, neighbour_ratio=8.0))
    assert mask.sum() == 1 and mask[5, 50]
    is_hot = (ev["x"] == 50) & (ev["y"] == 5)
    assert not ((out["x"] == 50) & (out["y"] == 5)).any()
    assert out.size == (~is_hot).sum()  # every other event kept (edge and noise)
    assert np.all(np.diff(out["t"]) >= 0)


def test_online_filter_matches_the_pure_function_chunk_by_chunk():
    ev, w, h = _synthetic_stream(np.random.default_rng(1))
    cfg = HotPixelFilterConfig(window=0.5)
    ref, _ = filter_hot_pixels(ev, w, h, cfg)
    online = OnlineHotPixelFilter(w, h, cfg)
    bounds = np.searchsorted(ev["t"], np.arange(0, 3_000_001, 170_000))
    got = [online.push(ev[a:b], now_us=float(ev["t"][b - 1]) if b > a else None) for a, b in zip(bounds[:-1], bounds[1:])]
    got.append(online.push(ev[bounds[-1]:]))
    got.append(online.flush())
    got = np.concatenate([g for g in got if g.size])
    assert np.array_equal(got, ref)
    assert online.removed == ev.size - ref.size
    assert [tuple(p) for p in online.hot_pixels] == [(50, 5)]


def test_simulator_filters_seeded_hot_pixels_by_default():
    """Hot pixels away from the sun's path are removed from the start; no other event is touched."""
    w, h = 128, 96
    p = PixelParams.nominal(w, h, hot_pixel_fraction=3e-3, hot_rate_min=200.0, hot_rate_max=400.0, leak_rate=0.5)
    spot = MovingSpot((h, w), 10.0, 12.0, 100.0, 0.0, 5.0, 1.0, 5e5, 1e-2)
    on = EventSimulator(spot, p, 1.2, seed=2, chunk=0.1)
    off = EventSimulator(spot, p, 1.2, seed=2, chunk=0.1, hot_pixel_filter=False)
    ev_on, ev_off = on.events(), off.events()
    hot = on.pixels.consts.hot_pixels(p.width)
    far = hot[hot[:, 1] > 40]  # well away from the sun's path along y = 12 (and its blurred halo)
    assert len(far) >= 5
    flat = lambda ev: ev["y"].astype(int) * w + ev["x"]
    at = lambda ev, pix: np.isin(flat(ev), pix[:, 1] * w + pix[:, 0])
    assert at(ev_off, far).sum() > 200 * len(far) * 1.2 * 0.8
    assert at(ev_on, far).sum() == 0
    kept = ev_off[~at(ev_off, hot)]
    assert np.array_equal(ev_on[~at(ev_on, hot)], kept)  # every non-hot event kept, unchanged
    assert {tuple(x) for x in far} <= {tuple(x) for x in on.hot_filter.hot_pixels}


def test_readout_delay_stretches_a_burst_and_keeps_order():
    t = np.array([0, 0, 0, 5, 5, 100], dtype=np.int64)
    out, last = delay_times(t, 1e6)  # 1 event per µs
    np.testing.assert_array_equal(out, [0, 1, 2, 5, 6, 100])
    # carried state: the next chunk waits for the previous one
    out2, _ = delay_times(np.array([100, 100], dtype=np.int64), 1e6, last)
    np.testing.assert_array_equal(out2, [101, 102])
    burst = np.zeros(100_000, dtype=np.int64)
    out3, _ = delay_times(burst, 1.066e9)
    assert out3[-1] == pytest.approx(100_000 / 1066, abs=1) and np.all(np.diff(out3) >= 0)


def test_readout_drop_keeps_the_budget_per_window():
    lim = ReadoutLimiter(2e6, policy="drop", drop_window=1e-6)  # 2 events per µs
    ev = np.zeros(7, dtype=EVENT_DTYPE)
    ev["t"] = [0, 0, 0, 1, 1, 1, 1]
    out = lim(ev[:5])
    np.testing.assert_array_equal(out["t"], [0, 0, 1, 1])
    out = lim(ev[5:])  # same window as the previous chunk's last: budget used up
    assert out.size == 0 and lim.dropped == 3
    keep, w, used = drop_mask(np.array([5, 5, 5, 6], dtype=np.int64), 2e6, 1.0)
    np.testing.assert_array_equal(keep, [True, True, False, True])
    with pytest.raises(ValueError):
        ReadoutLimiter(1e9, policy="queue")


def test_simulator_applies_the_readout_limit():
    p = PixelParams.nominal(64, 32, max_event_rate=2e5, readout_policy="drop", drop_window=1e-3)
    img0 = np.full((32, 64), 1e-2, np.float32)
    img1 = np.full((32, 64), 10.0, np.float32)  # a flash: every pixel fires a burst
    irr = lambda t: img0 if t < 0.01 else img1
    sim = EventSimulator(irr, p, 0.03, seed=1, hot_pixel_filter=False)
    ev = sim.events()
    assert sim.stats.readout_dropped > 0
    per_ms = np.bincount((ev["t"] // 1000).astype(int))
    assert per_ms.max() <= 200


def _reference_filter(ev, w, h, cfg, mask=None):
    """The hot-pixel rule written out plainly: the window index of every event, one window at a time."""
    mask = np.zeros((h, w), bool) if mask is None else mask.copy()
    if not ev.size:
        return ev, mask
    win = np.floor(ev["t"] / (cfg.window * 1e6)).astype(np.int64)
    kept = []
    for k in np.unique(win):
        part = ev[win == k]
        counts = np.zeros((h, w), np.int64)
        np.add.at(counts, (part["y"].astype(np.int64), part["x"].astype(np.int64)), 1)
        mask |= detect_hot_pixels(counts, cfg.window, cfg)
        kept.append(part[~mask[part["y"], part["x"]]])
    return np.concatenate(kept), mask


@pytest.mark.parametrize("window", [1.0, 0.3, 1 / 3, 0.0523457])
def test_windows_and_buffering_give_the_plain_rule(window):
    """Windows that are not whole µs (their boundaries are found by search, not per event), and the
    online filter's chunk buffering (empty chunks, no ``now_us``), against the rule written out."""
    ev, w, h = _synthetic_stream(np.random.default_rng(3))
    cfg = HotPixelFilterConfig(window=window)
    ref, ref_mask = _reference_filter(ev, w, h, cfg)
    assert 0 < ref.size < ev.size
    got, mask = filter_hot_pixels(ev, w, h, cfg)
    assert np.array_equal(got, ref) and np.array_equal(mask, ref_mask)
    # the window runs found by search are those of the index of every event, also for events
    # on or next to a boundary (k·window rounded both ways, ±1 µs) and windows with no events
    win_us = window * 1e6
    k = np.arange(1, 30)
    t = np.sort(np.r_[ev["t"][::97], np.floor(k * win_us), np.ceil(k * win_us), np.floor(k * win_us) - 1,
                      np.ceil(k * win_us) + 1, np.full(3, 40 * win_us + 7)].astype(np.int64))
    idx = np.floor(t / win_us)
    assert np.array_equal(_window_bounds(t, win_us), np.flatnonzero(np.r_[True, idx[1:] != idx[:-1], True]))
    online = OnlineHotPixelFilter(w, h, cfg)
    cuts = np.sort(np.random.default_rng(4).integers(0, ev.size, 40))
    cuts = np.sort(np.r_[0, cuts, cuts[:5], ev.size])  # some chunks empty
    out = []
    for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        now = None if i % 3 == 0 or b == a else float(ev["t"][b - 1])
        out.append(online.push(ev[a:b], now_us=now))
    out.append(online.flush())
    assert np.array_equal(np.concatenate([o for o in out if o.size]), ref)
    assert online.removed == ev.size - ref.size


def test_finishing_chunks_on_their_own_thread_changes_nothing():
    """The readout limit and hot-pixel filter of a chunk run beside the next chunk's simulation
    (``finish_ahead``, the default): the same chunks, in order, and the same counters."""
    w, h = 64, 48
    p = PixelParams.nominal(w, h, hot_pixel_fraction=3e-3, hot_rate_min=200.0, hot_rate_max=400.0, leak_rate=0.5,
                            max_event_rate=2e5)
    spot = MovingSpot((h, w), 10.0, 12.0, 100.0, 0.0, 5.0, 1.0, 5e5, 1e-2)
    runs = [EventSimulator(spot, p, 0.5, seed=2, chunk=0.05, hot_pixel_filter=HotPixelFilterConfig(window=0.1),
                           finish_ahead=ahead) for ahead in (True, False)]
    chunks = [list(r.run()) for r in runs]
    assert len(chunks[0]) == len(chunks[1]) == runs[0].n_chunks == 10
    assert all(np.array_equal(a, b) for a, b in zip(*chunks))
    assert sum(c.size for c in chunks[0]) > 1000
    a, b = runs[0].stats, runs[1].stats
    assert a.hot_pixel_removed == b.hot_pixel_removed > 0
    assert a.readout_dropped == b.readout_dropped and a.steps == b.steps
