"""Render ahead (:mod:`sunsim.events.ahead`): the next frame computed on a second thread gives the
same events, bit for bit, as computing it when asked — with rejected proposals (whose frames
rendered ahead are dropped), chunk boundaries and each step policy that can predict its next
proposal; and the wrapper's own contract (hits, drops, errors, idle)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from sunsim.events import EventSimulator, FixedSteps, FrameSteps, MovingSpot, PixelParams, StepPolicy
from sunsim.events.ahead import AheadIrradiance
from sunsim.events.simulator import AHEAD


class _Recorder:
    """A source that records the times it was asked for and the threads that asked."""

    def __init__(self, fn):
        self.fn, self.times, self.threads = fn, [], set()

    def __call__(self, t):
        self.times.append(t)
        self.threads.add(threading.current_thread().name)
        return self.fn(t)


def _spot():
    # fast enough that frame proposals are rejected (Δ ln I beyond frame_dlog at the rim)
    return MovingSpot((32, 64), 10.0, 16.0, 2500.0, 0.0, 7.0, 0.8, 5e5, 1e-2)


def _run(policy, ahead: bool, t_end=0.012, chunk=0.005, backend="numba"):
    p = PixelParams.nominal(64, 32, hot_pixel_fraction=0.0)
    src = _Recorder(_spot())
    irr = AheadIrradiance(src) if ahead else src
    sim = EventSimulator(irr, p, t_end, seed=3, policy=policy, chunk=chunk, backend=backend, static_tolerance=2e-3)
    with irr if ahead else _nothing():
        ev = sim.events()
    return ev, sim, src, irr


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None


@pytest.mark.parametrize("policy", [FrameSteps(), FixedSteps(dt=2e-4)], ids=["frames", "fixed"])
def test_render_ahead_gives_the_same_events(policy):
    ev0, sim0, src0, _ = _run(policy, ahead=False)
    ev1, sim1, src1, irr = _run(policy, ahead=True)
    assert ev0.size > 1000
    assert np.array_equal(ev0, ev1)
    assert sim0.stats.steps == sim1.stats.steps and sim0.stats.rejected == sim1.stats.rejected
    # the serial run's frames, in the same order, among those computed ahead (guesses of the
    # frame after next may be wrong and are dropped); each step's first proposal (after the
    # first) came ahead
    assert _subsequence(src0.times, src1.times)
    assert irr.hits == sim1.stats.steps - 1 and irr.calls == len(src1.times)
    if isinstance(policy, FixedSteps):  # fixed steps: the guesses are right
        assert src1.times == src0.times
    assert any(name.startswith("sunsim-render-ahead") for name in src1.threads)


def _subsequence(short, long) -> bool:
    it = iter(long)
    return all(any(x == y for y in it) for x in short)


def test_rejected_proposals_are_retried_on_the_calling_thread():
    ev0, sim0, src0, _ = _run(FrameSteps(), ahead=False)
    ev1, sim1, src1, irr = _run(FrameSteps(), ahead=True)
    st = sim1.stats
    assert st.rejected > 0  # the test's spot is fast enough to be rejected
    assert np.array_equal(ev0, ev1)
    # the first frame and each retry after a rejection are computed when asked; frames computed
    # ahead on a wrong guess are the only extra calls
    assert st.evaluations == 1 + st.steps + st.rejected == len(src0.times)
    assert irr.hits == st.steps - 1
    assert len(src0.times) <= irr.calls <= len(src0.times) + (AHEAD - 1) * st.steps


def test_a_steadily_moving_input_is_guessed_two_frames_ahead():
    """While the frame interval caps the steps (the sun moving), the frames after next are known
    too: every guess made from then on is a frame asked for later, so nothing is computed in
    vain. (The first steps grow towards the cap, and guesses made then may be wrong; whether
    the worker has started such a frame before it is dropped depends on the threads' timing,
    so those are only counted.)"""
    slow = MovingSpot((32, 64), 10.0, 16.0, 100.0, 0.0, 7.0, 3.0, 5e5, 1e-2)
    p = PixelParams.nominal(64, 32, hot_pixel_fraction=0.0)
    src = _Recorder(slow)
    log = []

    class Logged(AheadIrradiance):
        def __call__(self, t):
            log.append(("ask", t))
            return super().__call__(t)

        def prefetch(self, *times):
            log.append(("guess", times))
            return super().prefetch(*times)

    policy = FrameSteps()
    with Logged(src) as irr:
        sim = EventSimulator(irr, p, 0.03, seed=3, policy=policy, chunk=0.01, static_tolerance=2e-3)
        sim.events()
    assert sim.stats.rejected == 0 and sim.stats.steps > 25
    asked = [t for kind, t in log if kind == "ask"]
    capped = next(k for k in range(len(asked) - 1) if asked[k + 1] - asked[k] >= policy.frame_interval * (1 - 1e-9))
    later = set(asked)
    wrong_early = 0
    n_ask = 0
    for kind, value in log:
        if kind == "ask":
            n_ask += 1
        elif n_ask > capped + 1:  # guessed once the steps are capped: all right
            assert all(t in later for t in value), value
        else:
            wrong_early += sum(t not in later for t in value)
    assert irr.hits == sim.stats.steps - 1
    assert sim.stats.evaluations <= irr.calls <= sim.stats.evaluations + wrong_early


def test_the_adaptive_policy_is_not_rendered_ahead():
    """Its next step depends on the pixels' result (ds_fire), so it is not predicted."""
    ev0, _, _, _ = _run(StepPolicy(), ahead=False, t_end=0.004)
    ev1, _, src1, irr = _run(StepPolicy(), ahead=True, t_end=0.004)
    assert np.array_equal(ev0, ev1)
    assert irr.hits == 0 and not any(name.startswith("sunsim-render-ahead") for name in src1.threads)


def test_render_ahead_can_be_switched_off():
    p = PixelParams.nominal(16, 8)
    src = _Recorder(lambda t: np.full((8, 16), 10.0 + 1e3 * t, np.float32))
    with AheadIrradiance(src) as irr:
        EventSimulator(irr, p, 0.01, policy=FrameSteps(), render_ahead=False).events()
    assert irr.hits == 0 and src.threads == {threading.current_thread().name}


def test_a_prefetched_frame_answers_its_call_once():
    src = _Recorder(lambda t: np.full((2, 2), t, np.float32))
    with AheadIrradiance(src) as irr:
        irr.prefetch(0.5)
        irr.prefetch(0.5)  # already pending: not computed twice
        assert irr(0.5)[0, 0] == np.float32(0.5)
        assert irr.hits == 1 and src.times == [0.5]
        assert irr(0.5)[0, 0] == np.float32(0.5)  # asked again: computed here
        assert irr.hits == 1 and src.times == [0.5, 0.5]
        irr.prefetch(0.7)
        irr.idle()  # computed (not just cancelled) before it is dropped
        assert irr(0.6)[0, 0] == np.float32(0.6)  # another time: the pending frame is dropped
        assert src.times == [0.5, 0.5, 0.7, 0.6] and irr.calls == 4
        irr.prefetch(0.8)
        irr.idle()  # waits, keeps the frame
        assert irr(0.8)[0, 0] == np.float32(0.8) and irr.hits == 2
        irr.prefetch(0.9, 1.0)
        irr.prefetch(0.9, 1.1)  # 0.9 is kept, the guess 1.0 replaced
        assert irr(0.9)[0, 0] == np.float32(0.9) and irr(1.1)[0, 0] == np.float32(1.1) and irr.hits == 4
        assert 0.9 in src.times and 1.1 in src.times and src.times.count(0.9) == 1
    assert irr.busy_s > 0 and irr.wait_s >= 0


def test_an_error_reaches_the_call_that_asks_for_the_frame():
    def source(t):
        if t > 1.0:
            raise ValueError(f"no frame at {t}")
        return np.zeros((2, 2), np.float32)

    with AheadIrradiance(source) as irr:
        irr.prefetch(2.0)
        with pytest.raises(ValueError, match="no frame at 2.0"):
            irr(2.0)
        irr.prefetch(3.0)  # dropped unasked: its error is dropped with it
        assert irr(0.5).shape == (2, 2)


def test_a_source_reusing_its_output_buffer_is_refused():
    """Frames computed ahead are alive together: a source writing each frame into one buffer
    would overwrite frames in use, so it is refused with a clear error (serial runs take it)."""
    from sunsim.core.errors import SunsimError

    spot = _spot()
    buf = np.empty((32, 64), np.float32)

    def reusing(t):
        buf[...] = spot(t)
        return buf

    p = PixelParams.nominal(64, 32, hot_pixel_fraction=0.0)
    kw = dict(seed=3, policy=FrameSteps(), chunk=0.005, static_tolerance=2e-3)
    ref = EventSimulator(spot, p, 0.012, **kw).events()
    assert ref.size > 1000 and np.array_equal(EventSimulator(reusing, p, 0.012, **kw).events(), ref)
    with AheadIrradiance(reusing) as irr, pytest.raises(SunsimError, match="reused output buffer"):
        EventSimulator(irr, p, 0.012, **kw).events()
    with AheadIrradiance(spot) as fresh:  # a new array per frame
        assert np.array_equal(EventSimulator(fresh, p, 0.012, **kw).events(), ref)


def test_a_call_runs_on_the_worker_in_order_and_never_beside_the_caller():
    import time

    log = []  # (what, thread, start, end): the source and the call must never overlap

    def source(t):
        t0 = time.perf_counter()
        time.sleep(0.01)
        log.append(("frame", t, threading.current_thread().name, t0, time.perf_counter()))
        return np.full((2, 2), t, np.float32)

    def task(tag):
        t0 = time.perf_counter()
        time.sleep(0.03)
        log.append(("call", tag, threading.current_thread().name, t0, time.perf_counter()))
        return tag * 2

    with AheadIrradiance(source) as irr:
        irr.prefetch(0.1, 0.2)
        fut = irr.call(task, 21)
        irr.prefetch(0.1, 0.2, 0.3)  # asked after the call: computed after it
        assert irr(0.1)[0, 0] == np.float32(0.1)
        assert fut.result() == 42
        assert irr(0.2)[0, 0] == np.float32(0.2) and irr(0.3)[0, 0] == np.float32(0.3)
        fut2 = irr.call(task, 5)
        assert irr(0.9)[0, 0] == np.float32(0.9)  # not prefetched: computed here once the call is done
        assert fut2.done() and fut2.result() == 10
    order = [(what, tag) for what, tag, *_ in log]
    assert order == [("frame", 0.1), ("frame", 0.2), ("call", 21), ("frame", 0.3), ("call", 5), ("frame", 0.9)]
    assert {th for what, _, th, *_ in log if what == "call"} == {"sunsim-render-ahead_0"}
    spans = sorted((a, b) for *_, a, b in log)
    assert all(b0 <= a1 for (_, b0), (a1, _) in zip(spans, spans[1:]))  # one at a time
