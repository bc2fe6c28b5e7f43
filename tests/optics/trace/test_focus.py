"""Focus: the direct image of a distant point lands where the paraxial model says, and its size
agrees with an independent real-ray trace."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trace_helpers import reference_trace

from sunsim.optics.trace import Bands, SensorGrid, TraceLens
from sunsim.optics.trace.sampling import camera_to_lens
from sunsim.optics.trace.spot import spot


@pytest.mark.parametrize("field_deg", [(0.0, 0.0), (1.5, 0.0), (3.0, -1.5), (-4.0, 2.0)])
def test_spot_at_paraxial_position(trace_lens_f5, lens, field_deg):
    fx, fy = field_deg
    s = np.array([math.tan(math.radians(fx)), math.tan(math.radians(fy)), 1.0])
    s /= np.linalg.norm(s)
    sp = spot(trace_lens_f5, camera_to_lens(s), 64)
    grid = SensorGrid(1280, 720, 4.86e-3, 639.5, 359.5)
    x, y = grid.to_pixels(*sp.centroid)
    f_px = lens.efl_mm / 4.86e-3
    assert x == pytest.approx(639.5 + f_px * math.tan(math.radians(fx)), abs=1.0)
    assert y == pytest.approx(359.5 + f_px * math.tan(math.radians(fy)), abs=1.0)


@pytest.mark.parametrize("f_number, field", [(5.0, 0.0), (5.0, 3.0), (2.5, 2.0)])
def test_rms_radius_matches_independent_trace(lens, f_number, field):
    stop = lens.stop_radius_for(f_number)
    tl = TraceLens.from_lens(lens, stop, Bands.single(lens.design_wavelength_nm))
    s = np.array([math.tan(math.radians(field)), 0.0, 1.0])
    d = camera_to_lens(s / np.linalg.norm(s))
    ours = spot(tl, d, 96)
    rx, ry = reference_trace(lens, stop, d, 96)
    assert len(rx) == pytest.approx(len(ours.x), rel=0.02)  # the same rays pass the apertures
    cx, cy = rx.mean(), ry.mean()
    ref_rms = math.sqrt(np.mean((rx - cx) ** 2 + (ry - cy) ** 2))
    assert ours.centroid[0] == pytest.approx(cx, abs=2e-4)  # 0.2 µm
    assert ours.rms_radius == pytest.approx(ref_rms, rel=0.05, abs=2e-4)
