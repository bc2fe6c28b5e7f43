"""Scene-1 calibration: the linear background model is solved exactly, bounded at 0, and the
expected noise rate counts every pixel at the leak rate when the Sun is off the field (shot
noise off)."""

from __future__ import annotations

import numpy as np
import pytest
from sunsim_testpaths import scene_path

from sunsim.scene.loader import load_scene
from sunsim.validation.calibration import expected_noise_rate, fit_background_scale


def test_fit_recovers_the_scale_of_a_linear_model():
    s, b, k0 = 200e3, 50e3, 2.0
    r = fit_background_scale(s + k0 * b, k0 * b, k0, target_ev_s=832.3e3, leak_rate_hz=0.05, shot_rate_hz=0.1)
    assert r.signal_ev_s == pytest.approx(s) and r.noise_per_unit_ev_s == pytest.approx(b)
    assert r.signal_ev_s + r.scale * r.noise_per_unit_ev_s == pytest.approx(832.3e3, rel=1e-6)
    assert r.leak_rate_hz == pytest.approx(0.05 * r.scale) and r.shot_rate_hz == pytest.approx(0.1 * r.scale)


def test_fit_is_bounded_at_zero_when_the_signal_alone_exceeds_the_target():
    r = fit_background_scale(2e6, 1e5, 1.0, target_ev_s=832.3e3, leak_rate_hz=0.05, shot_rate_hz=0.1)
    assert r.scale == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ValueError):
        fit_background_scale(0.0, 1e5, 1.0, leak_rate_hz=0.05, shot_rate_hz=0.1)


def test_expected_noise_counts_unsaturated_pixels_at_the_leak_rate():
    scene = load_scene(scene_path(1))
    n = scene.camera.width * scene.camera.height
    off = expected_noise_rate(scene, np.array([2.0]), leak_rate=1.0, shot_rate=0.0)   # Sun far off the field
    on = expected_noise_rate(scene, np.array([30.0]), leak_rate=1.0, shot_rate=0.0)   # Sun at the centre
    # leak = 1 Hz · (1 + I/1 nA): background photocurrents are ~pA, so ≈ 1 Hz per pixel
    assert n * 0.999 < off < n * 1.01
    # with the Sun on the sensor the leak rises with light on the lit disk and the ghosts
    # (doubling at 1 nA), although its saturated core emits nothing
    assert on > off
