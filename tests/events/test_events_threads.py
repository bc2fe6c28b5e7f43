"""The fast path on two threads (``PixelArray(threads=2)``, the pipeline's default): the same
events, statistics and final state as on one, with the step split in two halves."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from sunsim.events import EventSimulator, FrameSteps, MovingSpot, PixelArray, PixelParams
from sunsim.events import model as model_mod


def _spots():
    a = MovingSpot((96, 160), 30.0, 40.0, 900.0, 150.0, 9.0, 1.2, 4e5, 2e-2)
    b = MovingSpot((96, 160), 120.0, 60.0, -600.0, 0.0, 6.0, 0.8, 3e5, 0.0)
    return lambda t: a(t) + b(t)


def _run(threads: int, **kw):
    p = PixelParams.nominal(160, 96)
    sim = EventSimulator(_spots(), p, 0.03, seed=7, policy=FrameSteps(), chunk=0.01, static_tolerance=2e-3,
                         pixel_threads=threads, **kw)
    ev = sim.events()
    sim.pixels.close()
    return ev, sim


def test_two_threads_give_the_events_of_one(monkeypatch):
    monkeypatch.setattr(model_mod, "SPLIT_MIN_SEGMENTS", 2)  # split even this small sensor's steps
    monkeypatch.setattr(model_mod, "SPLIT_MIN_PIXELS", 1)
    used = set()
    orig = PixelArray._run_range

    def spy(self, *a):
        used.add(threading.current_thread().name)
        return orig(self, *a)

    monkeypatch.setattr(PixelArray, "_run_range", spy)
    ev1, s1 = _run(1)
    ev2, s2 = _run(2)
    assert ev1.size > 5000 and np.array_equal(ev1, ev2)
    a, b = s1.stats, s2.stats
    assert (a.steps, a.pixel_events, a.pixels_updated, a.segments_flagged, a.substeps) == \
           (b.steps, b.pixel_events, b.pixels_updated, b.segments_flagged, b.substeps)
    for name in ("record", "e_held", "t_due", "t_safe"):
        assert np.array_equal(getattr(s1.pixels.state, name), getattr(s2.pixels.state, name)), name
    assert np.array_equal(s1.pixels._seg_next, s2.pixels._seg_next)
    assert any(n.startswith("sunsim-pixels") for n in used)


def test_a_small_step_stays_on_one_thread(monkeypatch):
    """Below SPLIT_MIN_SEGMENTS visited segments the updates are not split (handing half over
    would cost more than it saves); the change check is split above SPLIT_MIN_PIXELS only."""
    used = []
    orig = PixelArray._run_range

    def spy(self, lo, hi, *a):
        used.append((threading.current_thread().name, lo, hi))
        return orig(self, lo, hi, *a)

    monkeypatch.setattr(PixelArray, "_run_range", spy)
    monkeypatch.setattr(model_mod, "SPLIT_MIN_PIXELS", 1)
    p = PixelParams.nominal(64, 8)
    arr = PixelArray(p, seed=1, threads=2, static_tolerance=2e-3, defer_dlog=0.1, sub_dlog=0.1, sub_dt=2e-4)
    arr.reset(np.full((8, 64), 10.0, np.float32), 0.0)
    ev, _ = arr.step(np.full((8, 64), 20.0, np.float32), 1e-3)
    assert ev.size > 0 and used == [(threading.current_thread().name, 0, 8)]
    assert arr._helper is not None  # the check's second half ran there
    arr.close()
    assert arr._helper is None


@pytest.mark.parametrize("bad", [0, 3, True, 1.5])
def test_thread_count_is_checked(bad):
    with pytest.raises(ValueError, match="threads must be 1 or 2"):
        PixelArray(PixelParams.nominal(8, 4), threads=bad)


def test_a_small_sensor_is_checked_on_one_thread():
    p = PixelParams.nominal(64, 8)
    arr = PixelArray(p, seed=1, threads=2, static_tolerance=2e-3, defer_dlog=0.1, sub_dlog=0.1, sub_dt=2e-4)
    arr.reset(np.full((8, 64), 10.0, np.float32), 0.0)
    arr.step(np.full((8, 64), 20.0, np.float32), 1e-3)
    assert p.n_pixels < model_mod.SPLIT_MIN_PIXELS and arr._helper is None


def test_chunk_bounds_cut_the_work_into_equal_runs():
    """fast.chunk_bounds: the first segment where the running count of segments to visit reaches
    j/k of the total ends run j − 1 (numpy's cumsum + searchsorted as the oracle)."""
    from sunsim.events.fast import chunk_bounds

    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 300))
        changed = rng.random(n) < rng.random()
        seg_next = np.where(rng.random(n) < 0.3, 0.5, 2.0)
        chunks, min_work = int(rng.integers(1, 10)), int(rng.integers(1, 80))
        work = np.cumsum(changed | (seg_next <= 1.0))
        total = int(work[-1])
        got = chunk_bounds(changed, seg_next, 1.0, chunks, min_work).tolist()
        if total < min_work:
            assert got == []
            continue
        k = min(chunks, total // max(min_work // 2, 1))
        assert got == [0, *(int(c) + 1 for c in np.searchsorted(work, (total * np.arange(1, k)) // k)), n]


def test_a_slow_second_thread_leaves_its_chunks_to_the_first(monkeypatch):
    """The threads take the next chunk in turn: when the second one is held up (its core busy),
    the calling thread does the rest, and the events are still those of one thread."""
    monkeypatch.setattr(model_mod, "SPLIT_MIN_SEGMENTS", 2)
    monkeypatch.setattr(model_mod, "SPLIT_MIN_PIXELS", 1)
    ran = []
    orig = PixelArray._run_range

    def slow_helper(self, lo, hi, *a):
        helper = threading.current_thread().name.startswith("sunsim-pixels")
        if helper:
            threading.Event().wait(0.02)
        ran.append((helper, lo, hi))
        return orig(self, lo, hi, *a)

    monkeypatch.setattr(PixelArray, "_run_range", slow_helper)
    ev2, s2 = _run(2)
    monkeypatch.setattr(PixelArray, "_run_range", orig)
    ev1, _ = _run(1)
    assert ev1.size > 5000 and np.array_equal(ev1, ev2)
    by_main = sum(1 for helper, _, _ in ran if not helper)
    by_helper = len(ran) - by_main
    assert by_helper > 0 and by_main > 2 * by_helper  # the first thread took most chunks
