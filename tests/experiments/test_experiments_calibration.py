"""Scene-1 calibration: the power-law fit recovers its parameters and refuses unusable samples."""

from __future__ import annotations

import pytest

from sunsim.experiments.calibration import fit_power_law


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
