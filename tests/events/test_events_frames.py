"""Frame-to-frame steps with per-pixel substeps (:class:`FrameSteps`, what ``sunsim.pipeline.simulate``
uses) against a fine fixed-step run: same events, the same timing bound as the global adaptive
policy, with far fewer irradiance evaluations."""

from __future__ import annotations

import numpy as np
import pytest
from events_helpers import matched_timing_errors

from sunsim.events import (
    EventSimulator,
    FixedSteps,
    FrameSteps,
    MovingSpot,
    PixelArray,
    PixelParams,
    StepPolicy,
)


def _both_backends(p, spot, times, sub_dlog, sub_dt, t_stop=np.inf):
    """Events of the numpy and numba backends stepping through ``times`` with the given substeps."""
    out = {}
    for backend in ("numpy", "numba"):
        arr = PixelArray(p, seed=5, backend=backend, sub_dlog=sub_dlog, sub_dt=sub_dt)
        arr.reset(spot(0.0), 0.0)
        out[backend] = np.concatenate([arr.step(spot(min(t, t_stop)), float(t))[0] for t in times[1:]])
    return out["numpy"], out["numba"]


def test_frames_with_substeps_match_fine_fixed_steps_within_the_timing_bound(backend):
    p = PixelParams.nominal(64, 32, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((32, 64), 12.0, 16.0, 600.0, 0.0, 9.0, 1.5, 5e5, 1e-2)
    irr = lambda t: spot(min(t, 0.04))  # moves 24 px, then stops (the trail relaxes)
    t_end = 0.06
    policy = FrameSteps()
    kw = dict(seed=4, backend=backend, hot_pixel_filter=False, readout=False, chunk=t_end)
    fine = EventSimulator(irr, p, t_end, policy=FixedSteps(dt=5e-6), **kw)
    adaptive = EventSimulator(irr, p, t_end, policy=StepPolicy(), **kw)
    frames = EventSimulator(irr, p, t_end, policy=policy, record_steps=True, **kw)
    ev_f, ev_s = fine.events(), frames.events()
    adaptive.events()
    assert ev_f.size > 5000
    # far fewer frames than the global adaptive policy needs steps
    assert frames.stats.evaluations < adaptive.stats.evaluations / 2.5, (frames.stats.evaluations, adaptive.stats.evaluations)
    assert abs(ev_s.size - ev_f.size) <= 0.01 * ev_f.size
    share, fast, errs = matched_timing_errors(ev_s, ev_f, p.width)
    assert share >= 0.94
    # Rim pixels (same-pixel interval <= 2 ms): typically within the substep length (the timing
    # tolerance) + the fine run's 5 µs + 1 µs; the linear ramp in ln I between frames adds
    # ε/|ds/dt| (ε ≲ frame_dlog²/32 ln), which for dim, slow photoreceptors in the trailing
    # relaxation reaches a fraction of a frame, never a whole frame.
    bound_us = policy.timing_tolerance * 1e6 + 5 + 1
    assert fast.size > 0.9 * errs.size
    assert np.median(errs) <= 12 and np.percentile(fast, 99) <= bound_us, (np.median(errs), np.percentile(fast, 99))
    assert fast.max() <= policy.frame_interval * 1e6, fast.max()


def test_one_substep_is_the_reference_arithmetic():
    """With steps shorter than the substep limits both backends take one substep: the same events."""
    pytest.importorskip("numba")
    p = PixelParams.nominal(48, 16, leak_rate=2.0, shot_rate=2.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((16, 48), 8.0, 8.0, 300.0, 0.0, 5.0, 1.5, 5e5, 1e-2)
    a, b = _both_backends(p, spot, np.arange(0.0, 0.02, 20e-6), 10.0, 1e-3)
    assert a.size > 500 and a.size == b.size
    assert np.array_equal(a["x"], b["x"]) and np.abs(a["t"].astype(np.int64) - b["t"]).max() <= 1


def test_substeps_of_both_backends_agree():
    """Long steps: the fast path's per-pixel substeps and the reference's uniform ones agree."""
    pytest.importorskip("numba")
    p = PixelParams.nominal(48, 16, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    spot = MovingSpot((16, 48), 8.0, 8.0, 300.0, 0.0, 5.0, 1.5, 5e5, 1e-2)
    a, b = _both_backends(p, spot, np.arange(0.0, 0.06, 1e-3), 0.1, 200e-6, t_stop=0.04)
    assert a.size > 1000
    assert abs(a.size - b.size) <= 0.01 * a.size
    share, fast, _ = matched_timing_errors(b, a, p.width)
    assert share >= 0.95 and np.percentile(fast, 95) <= 200


def test_frame_policy_rejects_bad_limits():
    with pytest.raises(ValueError):
        FrameSteps(frame_dlog=0.0)
    with pytest.raises(ValueError):
        FrameSteps(frame_interval=1.0)
    with pytest.raises(ValueError):
        PixelArray(PixelParams.nominal(4, 4), sub_dt=0.0)


@pytest.mark.parametrize("policy", [FrameSteps(), StepPolicy()], ids=["frames", "adaptive"])
def test_a_log_steep_kink_just_before_a_chunk_boundary_terminates(policy):
    """Irradiance falling linearly to 0 at a chunk boundary (ln I ever steeper: a sharp image edge
    leaving a pixel under bilinear resampling): steps shrink to dt_min and the run still ends."""
    p = PixelParams.nominal(4, 2, leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0)
    t_kink = 0.05  # the chunk boundary: steps approaching it leave slivers shorter than dt_min

    calls = 0

    def irr(t):
        nonlocal calls
        calls += 1
        if calls > 20000:
            raise RuntimeError("the step policy is stuck")
        return np.full((2, 4), 1.3e5 * max(0.0, t_kink - t) / 1e-3 + 1e-3, np.float32)

    sim = EventSimulator(irr, p, 0.06, policy=policy, hot_pixel_filter=False, readout=False)
    ev = sim.events()
    assert ev.size > 0 and np.all(ev["p"] == 0)  # falling light: OFF events
