"""Aperture: the sun-spot irradiance scales with the entrance-pupil area, (N₁/N₂)²."""

from __future__ import annotations

import numpy as np
import pytest
from trace_helpers import camera_sun

from sunsim.optics.render import Renderer
from sunsim.optics.trace import Quality


@pytest.mark.parametrize("field", [(0.0, 0.0), (1.5, 0.8)])
def test_spot_irradiance_scales_with_f_number(scene4, field):
    q = Quality(probe_size=16, refine=4, max_rays=1024)
    sun = camera_sun(*field)
    spots = {}
    for n in (5.0, 8.0):
        r = Renderer(scene4, 0.5, f_number=n, quality=q, scatter=False)
        img = r.render(sun, 1361.0).direct
        # The plateau: pixels within half the sun image's radius of its centre.
        yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
        cx, cy = (img * xx).sum() / img.sum(), (img * yy).sum() / img.sum()
        radius = np.sqrt((img > 0.5 * img.max()).sum() / np.pi)
        spots[n] = img[np.hypot(xx - cx, yy - cy) < 0.5 * radius].mean()
    assert spots[5.0] / spots[8.0] == pytest.approx((8.0 / 5.0) ** 2, rel=0.01)
