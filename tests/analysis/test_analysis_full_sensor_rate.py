"""The full-sensor MER of a binned preview: area-like events count 1/s², the sun's rim 1/s."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from sunsim.analysis.blocks import TimeBins
from sunsim.analysis.measures import _full_sensor_rate


def _analyzer(scale: float, n_on: int, n_off: int, n_sun: int, span_s: float):
    pol = TimeBins(0, 100_000, 64, (3,))
    pol.add(0, np.array([n_on, n_off, span_s], dtype=np.float64))
    zone = TimeBins(0, 100_000, 64, (2,))
    zone.add(0, np.array([n_sun, n_on + n_off], dtype=np.float64))
    return SimpleNamespace(polarity=pol, radial=SimpleNamespace(zone=zone), resolution_scale=scale)


def test_full_resolution_is_the_plain_mean_rate():
    m = _full_sensor_rate(_analyzer(1.0, 6000, 4000, 3000, 2.0))["mean_rate_full_kev_s"]
    assert m.value == pytest.approx(10000 / 2.0 / 1e3)
    assert m.sigma == pytest.approx(np.sqrt(10000) / 2.0 / 1e3)


def test_preview_scales_area_and_rim_differently():
    m = _full_sensor_rate(_analyzer(0.25, 6000, 4000, 3000, 2.0))["mean_rate_full_kev_s"]
    assert m.value == pytest.approx((7000 * 16 + 3000 * 4) / 2.0 / 1e3)
