"""The renderer's outputs: components that add up, per-path images, ghost annotations, files."""

from __future__ import annotations

import numpy as np
import pytest
from trace_helpers import camera_sun

from sunsim.io.irradiance_files import save_npz, save_png
from sunsim.optics.trace.annotate import ANNOTATION_DTYPE


def test_components_add_up_and_paths_separate(preview_renderer):
    res = preview_renderer.render(camera_sun(0.4, -0.3), 1361.0)
    assert res.irradiance.shape == (180, 320) and res.irradiance.dtype == np.float32
    np.testing.assert_allclose(res.direct + res.ghosts + res.scatter, res.irradiance, rtol=1e-6)
    names = [p.image.name for p in res.placed]
    assert names[0] == "direct" and sum(n.startswith("ghost") for n in names) > 20
    one = sum(res.path_image(n) for n in names if n.startswith("ghost"))
    np.testing.assert_allclose(one, res.ghosts, rtol=1e-4, atol=1e-6 * res.ghosts.max())
    # The sun spot sits at the pinhole position (quarter resolution: f/p/4 px per unit tan).
    yy, xx = np.mgrid[0:180, 0:320]
    cx = (res.direct * xx).sum() / res.direct.sum()
    f_px = preview_renderer.scene.lens.efl_mm / (4 * 4.86e-3)
    assert abs(cx - (159.5 + f_px * np.tan(np.radians(0.4)))) < 0.5


def test_ghost_annotations(preview_renderer):
    res = preview_renderer.render(camera_sun(0.4, -0.3), 1361.0)
    ann = res.ghost_annotations
    assert ann.dtype == ANNOTATION_DTYPE and len(ann) > 10
    assert np.all(np.diff(ann["peak_w_m2"]) <= 0)
    top = ann[0]
    img = res.path_image(top["name"])
    yy, xx = np.mgrid[0:180, 0:320]
    assert abs((img * xx).sum() / img.sum() - top["x_px"]) < 0.05
    r = np.hypot(xx - top["x_px"], yy - top["y_px"])
    inside = img[r <= top["radius_px"] + 0.5].sum() / img.sum()
    assert 0.88 <= inside <= 0.95
    assert top["peak_relative"] == top["peak_w_m2"] / 1361.0


def test_npz_and_png(preview_renderer, tmp_path):
    res = preview_renderer.render(camera_sun(-0.8, 0.5), 1300.0)
    path = save_npz(res, tmp_path / "frame.npz")
    with np.load(path) as z:
        for key in ("irradiance", "direct", "ghosts", "scatter"):
            assert z[key].shape == (180, 320) and z[key].dtype == np.float32
        np.testing.assert_allclose(z["direct"] + z["ghosts"] + z["scatter"], z["irradiance"], rtol=1e-6)
        assert z["ghost_annotations"].dtype == ANNOTATION_DTYPE
        assert float(z["irradiance_w_m2"]) == 1300.0
    png = save_png(res, tmp_path / "frame.png")
    assert png.stat().st_size > 1000


def test_flare_when_the_sun_is_far_off_axis(preview_renderer):
    res = preview_renderer.render(camera_sun(20.0, 0.5), 1361.0)
    assert res.direct.max() == 0
    assert res.scatter.max() > 0


def test_broadband_equivalent_scaling(scene4, preview_renderer):
    """Default images stand for the whole source spectrum (scaled from the traced bands)."""
    from sunsim.optics.render import Renderer
    from sunsim.optics.trace import Quality

    inband = Renderer(scene4, 0.25, quality=Quality(probe_size=16, refine=4, max_rays=1024), scatter=False, broadband=False)
    sun = camera_sun(0.3, 0.1)
    a = preview_renderer.render(sun, 1361.0).direct.sum()
    b = inband.render(sun, 1361.0).direct.sum()
    assert a / b == pytest.approx(1.0 / inband.bands.in_band_fraction, rel=1e-5)
    assert 0.5 < inband.bands.in_band_fraction < 0.8  # 400–1000 nm of the AM0 spectrum


def test_flare_is_linear_in_the_barrel_scatter_scale(scene4, preview_renderer):
    """Single scatter: a barrel BSDF × k gives flare × k and leaves the other paths alone."""
    from sunsim.optics.render import Renderer
    from sunsim.optics.trace import Quality

    dim = Renderer(scene4, 0.25, quality=Quality(probe_size=16, refine=4, max_rays=1024), scatter_scale=0.25)
    sun = camera_sun(20.0, 0.5)
    a, b = preview_renderer.render(sun, 1361.0), dim.render(sun, 1361.0)
    assert a.scatter.max() > 0
    np.testing.assert_allclose(b.scatter, 0.25 * a.scatter, rtol=1e-5, atol=1e-9 * a.scatter.max())
    np.testing.assert_array_equal(b.ghosts, a.ghosts)
    with pytest.raises(ValueError):
        Renderer(scene4, 0.25, quality=Quality(probe_size=16, refine=4, max_rays=1024), scatter_scale=-1.0)
