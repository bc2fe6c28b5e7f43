"""fast.process_step is resumable: when its event buffers run short it returns at a segment
boundary and the caller continues from there. With buffers that force a return after every
segment that emitted events, the run gives the events, statistics and final state of a run with
the usual buffers — also across the look-ahead (a segment's candidates are found, and its
records prefetched, while the one before it is updated)."""

from __future__ import annotations

import numpy as np

from sunsim.events import EventSimulator, FrameSteps, MovingSpot, PixelParams
from sunsim.events import fast


def _run(small: bool):
    p = PixelParams.nominal(160, 96)
    a = MovingSpot((96, 160), 30.0, 40.0, 900.0, 150.0, 9.0, 1.2, 4e5, 2e-2)
    b = MovingSpot((96, 160), 120.0, 60.0, -600.0, 0.0, 6.0, 0.8, 3e5, 0.0)
    sim = EventSimulator(lambda t: a(t) + b(t), p, 0.02, seed=3, policy=FrameSteps(), chunk=0.01,
                         static_tolerance=2e-3, pixel_threads=1)
    calls = [0]
    if small:  # room for one segment's worst case and a few events: a return after each emitting segment
        cap = fast.SEG * fast.PIXEL_MAX + 8
        sim.pixels._bufs = [(np.empty(cap, np.uint16), np.empty(cap, np.uint16), np.empty(cap, np.int64),
                             np.empty(cap, np.int8))]
        orig = fast.process_step

        def counted(*args):
            calls[0] += 1
            return orig(*args)

        fast.process_step = counted
    try:
        ev = sim.events()
    finally:
        if small:
            fast.process_step = orig
    return ev, sim, calls[0]


def test_resuming_after_every_emitting_segment_changes_nothing():
    ev1, s1, _ = _run(False)
    ev2, s2, calls = _run(True)
    assert ev1.size > 3000 and np.array_equal(ev1, ev2)
    assert calls > 2 * s2.stats.steps  # it did return and resume, many times per step
    a, b = s1.stats, s2.stats
    assert (a.steps, a.pixel_events, a.pixels_updated, a.substeps) == (b.steps, b.pixel_events, b.pixels_updated, b.substeps)
    for name in ("record", "e_held", "t_due", "t_safe"):
        assert np.array_equal(getattr(s1.pixels.state, name), getattr(s2.pixels.state, name)), name
    assert np.array_equal(s1.pixels._seg_next, s2.pixels._seg_next)


def test_the_previous_frame_is_the_one_last_stepped():
    """With deferral bands the ramps of a step start at the previous frame (``_e_prev``). The band
    check copies the frame it checks on its way through and the step swaps that copy in; an exact
    check (static tolerance 0) leaves it to a copy. Either way, after each step ``_e_prev`` holds
    the frame just stepped, also when a proposal was checked and dropped before it, and a frame
    the caller changes afterwards does not leak into it."""
    from sunsim.events import PixelArray

    p = PixelParams.nominal(96, 40)
    rng = np.random.default_rng(5)
    base = rng.uniform(50.0, 500.0, (40, 96)).astype(np.float32)
    arr = PixelArray(p, seed=2, threads=1, static_tolerance=2e-3, defer_dlog=0.1, sub_dlog=0.1, sub_dt=2e-4)
    arr.reset(base, 0.0)
    buf = base.copy()
    for k in range(1, 9):
        if k % 3 == 0:  # a proposal checked and dropped (as a rejected step is)
            arr.check(base * np.float32(1.5))
        arr.static_tolerance = 0.0 if k == 8 else 2e-3  # the run's last step is exact
        buf[:] = base * np.float32(1.0 + 0.04 * k) + rng.uniform(0, 2, base.shape).astype(np.float32)
        want = buf.reshape(-1).copy()
        arr.check(buf)
        arr.step(buf, k * 1e-3, checked=True)
        buf[:] = -1.0  # the caller reuses its buffer
        assert np.array_equal(arr._e_prev, want), k
