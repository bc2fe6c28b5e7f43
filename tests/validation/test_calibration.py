"""Scene-1 calibration: the power-law fit recovers its parameters and refuses unusable samples; the
expected noise rate counts every pixel at the leak rate when the Sun is off the field (shot
noise off)."""

from __future__ import annotations

import numpy as np
import pytest
from sunsim_testpaths import scene_path

from sunsim.scene.loader import load_scene
from sunsim.validation.calibration import expected_noise_rate, fit_power_law


def test_fit_recovers_a_power_law():
    xs = [1.0, 0.25, 0.0625]
    rates = [3000.0 * x**0.4 for x in xs]
    r = fit_power_law(xs, rates, target_kev_s=832.3)
    assert r.slope == pytest.approx(0.4, rel=1e-6)
    assert 3000.0 * r.value**0.4 == pytest.approx(832.3, rel=1e-6)
    assert r.predicted_kev_s(0.25) == pytest.approx(rates[1], rel=1e-6)


def test_fit_rejects_unusable_samples():
    with pytest.raises(ValueError):
        fit_power_law([1.0], [900.0])
    with pytest.raises(ValueError):
        fit_power_law([1.0, 0.5], [900.0, 900.0])  # the rate does not depend on it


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
