"""sunsim's track start and reacquisition, and scale-free parameters, on scripted synthetic streams.

The Sun (a black-sun ring of 1.1 R) enters, leaves and comes back while a fainter, Sun-like ghost
ring sits elsewhere on the sensor; R = f_px · tan 0.2665° = 38.3 px (Sun-E rig).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.benchmarks.scale import camera_sun_radius_px, rig_sun_radius_px, sun_radius_px
from sunsim.benchmarks.sun_e import SunETracker
from sunsim.benchmarks.synthetic import bin_events, binned_camera, scripted_windows
from sunsim.benchmarks.tfs import TFSTracker
from sunsim.events.stream.windows import Window
from sunsim.scene.camera import CameraModel

CAM = CameraModel.centred(1280, 720, 0.00486, 40.0)
R = camera_sun_radius_px(CAM)
GHOST = ((950.0, 500.0, 1.3 * R, 1200),)
"""A Sun-like ghost: empty centre, radius 1.3 R, fewer events than the Sun."""
LOCK_WINDOWS = 5
"""The Sun-E method must be on the Sun within this many windows after its centre enters."""


def _run(tracker, windows):
    out = []
    for k, ev in enumerate(windows):
        out.append(tracker.step(Window(k, k * 10_000, (k + 1) * 10_000, ev)))
    return out


def _sun_counts(n, seed=0):
    return np.random.default_rng(seed).integers(1000, 4000, n)


def _err(est, centre):
    return math.hypot(est.x - centre[0], est.y - centre[1])


def test_sun_radius_from_k():
    assert R == pytest.approx(38.28, abs=0.01)
    assert rig_sun_radius_px(320) == pytest.approx(R / 4)
    assert sun_radius_px(1000.0, 45.0) == pytest.approx(1000.0)
    with pytest.raises(ValueError):
        sun_radius_px(-1.0)


def test_locks_onto_the_sun_after_a_ghost():
    """Ghost only for 20 windows (the track starts on it: Sun-like), then the Sun comes in from
    the left edge at 5 px per window; its centre is on the sensor from window 28."""
    n = 70
    k = np.arange(n)
    x = np.where(k >= 20, -R + 5.0 * (k - 20), np.nan)
    centres = np.stack([x, np.full(n, 300.0)], axis=1)
    est = _run(SunETracker(CAM.width, CAM.height, sun_radius_px=R),
               scripted_windows(1, centres, 1.1 * R, _sun_counts(n), GHOST, noise=2000))
    assert all(e.detected and math.hypot(e.x - 950.0, e.y - 500.0) < 0.1 * R for e in est[5:20])  # on the ghost
    enter = int(np.flatnonzero(x >= -0.5)[0])
    lock = next(i for i in range(20, n) if est[i].detected and _err(est[i], centres[i]) < 0.1 * R)
    assert lock - enter <= LOCK_WINDOWS
    assert all(_err(e, c) < 0.1 * R for e, c in zip(est[lock:], centres[lock:], strict=True))


@pytest.mark.parametrize("gap", [20, 70])
def test_sun_that_leaves_and_comes_back_is_reacquired(gap):
    """The Sun leaves for ``gap`` windows (20: the track coasts, 70: past ``drop_after`` = 50, it
    is dropped) and comes back 400 px away; the ghost stays. Reacquired within LOCK_WINDOWS."""
    n_before, n_after = 30, 25
    centres = np.concatenate([
        np.stack([200.0 + 2.0 * np.arange(n_before), np.full(n_before, 300.0)], axis=1),
        np.full((gap, 2), np.nan),
        np.stack([600.0 + 2.0 * np.arange(n_after), np.full(n_after, 150.0)], axis=1),
    ])
    tr = SunETracker(CAM.width, CAM.height, sun_radius_px=R)
    est = _run(tr, scripted_windows(2, centres, 1.1 * R, _sun_counts(len(centres), 1), GHOST, noise=2000))
    assert all(_err(e, c) < 0.1 * R for e, c in zip(est[5:n_before], centres[5:n_before], strict=True))
    back = n_before + gap
    assert all(_err(e, c) < 0.1 * R for e, c in zip(est[back + LOCK_WINDOWS:], centres[back + LOCK_WINDOWS:],
                                                     strict=True))


def _bin_comparison(tracker_full, tracker_binned, windows, centres, f=4):
    full = _run(tracker_full, windows)
    binned = _run(tracker_binned, [bin_events(ev, f) for ev in windows])
    same = [a.detected == b.detected for a, b in zip(full, binned, strict=True)]
    d = [math.hypot(a.x - ((b.x + 0.5) * f - 0.5), a.y - ((b.y + 0.5) * f - 0.5))
         for a, b in zip(full, binned, strict=True) if a.detected and b.detected]
    err = [_err(b, ((c[0] + 0.5) / f - 0.5, (c[1] + 0.5) / f - 0.5)) * f
           for b, c in zip(binned, centres, strict=True) if b.detected]
    return np.mean(same), np.asarray(d), np.asarray(err)


def test_binned_4x_gives_the_same_detections():
    """The same events on a 320×180 sensor (x, y // 4, K scaled): R = 9.6 px, and the Sun-E
    detections agree with full resolution in ≥ 95 % of the windows, centres within 0.1 R
    (median, in full-resolution pixels) and 0.25 R at most."""
    n = 40
    k = np.arange(n)
    centres = np.stack([300.0 + 3.0 * k, 250.0 + 1.0 * k], axis=1)
    windows = scripted_windows(3, centres, 1.1 * R, _sun_counts(n, 2), GHOST, noise=2000)
    small = binned_camera(CAM, 4)
    assert camera_sun_radius_px(small) == pytest.approx(R / 4)
    agree, d, err = _bin_comparison(SunETracker(CAM.width, CAM.height, sun_radius_px=R),
                                    SunETracker(small.width, small.height, sun_radius_px=camera_sun_radius_px(small)),
                                    windows, centres)
    assert agree >= 0.95 and d.size >= 0.9 * n
    assert np.median(d) < 0.1 * R and d.max() < 0.25 * R
    assert np.median(err) < 0.1 * R


def test_tfs_binned_4x_agrees():
    """TFS on the same binned stream: the Hough accumulator has one binned pixel (4 px) cells, so
    the centres agree within 0.25 R (median)."""
    n = 20
    k = np.arange(n)
    centres = np.stack([300.0 + 3.0 * k, 250.0 + 1.0 * k], axis=1)
    windows = scripted_windows(4, centres, 1.1 * R, 4000, (), noise=2000)
    small = binned_camera(CAM, 4)
    agree, d, _ = _bin_comparison(TFSTracker(CAM.width, CAM.height, sun_radius_px=R),
                                  TFSTracker(small.width, small.height, sun_radius_px=R / 4), windows, centres)
    assert agree >= 0.9 and np.median(d) < 0.25 * R
