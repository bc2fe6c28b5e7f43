"""The mechanics' flare from Mitsuba in the fast path (sunsim.optics.trace.mechanics_scatter) and
the aimed scatter sampling behind it (sunsim.optics.mitsuba_render.ReferenceScene.scatter_sample).

Scene 4 (f/8) at 320 × 180 with the sun 25° off axis, where the beam reaches the barrel and
the rings behind the stop. Small ray counts and fixed seeds: each power is checked against
its own Monte-Carlo standard error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

THETA = 25.0


def _sun(theta_deg: float, azimuth_deg: float = 0.0) -> np.ndarray:
    t, p = math.radians(theta_deg), math.radians(azimuth_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


@pytest.fixture(scope="module")
def fast(scene4):
    from sunsim.optics.render import Renderer

    return Renderer(scene4, 0.25, scatter=False)


@pytest.fixture(scope="module")
def mech(fast):
    from sunsim.optics.mitsuba_render import ReferenceScene

    return ReferenceScene(fast, True, rings=32, sectors=128)


@pytest.fixture(scope="module")
def table(fast):
    from sunsim.optics.trace.mechanics_scatter import build_table

    return build_table(fast, angles_deg=(0.0, 15.0, THETA), rays=40_000, seed=3, azimuths_deg=(0.0, 45.0, 90.0))


def test_aimed_sampling_is_unbiased_and_finds_more_light(mech):
    """BSDF sampling alone and the aimed mixture estimate the same flare power (within 3.5
    combined standard errors); the mixture lands several times more rays."""
    from sunsim.optics.mitsuba_render import render_class

    plain = render_class(mech, _sun(THETA), "scatter", rays=40_000, seed=5, aim=0.0)
    aimed = render_class(mech, _sun(THETA), "scatter", rays=40_000, seed=5, aim=0.9)
    assert plain.power_w > 0 and aimed.power_w > 0
    err = math.hypot(plain.power_se_w, aimed.power_se_w)
    assert abs(aimed.power_w - plain.power_w) < 3.5 * err
    assert aimed.hits > 3 * plain.hits
    assert aimed.power_se_w < plain.power_se_w


def test_aim_targets_are_the_next_refracting_surface(mech):
    """A point in front of the lens aims at the first surface; one just behind the last glass
    aims at the sensor; one behind the sensor has no target."""
    lens = mech.lens
    z = np.array([-5.0, float(lens.sensor_z) - 1e-2, float(lens.sensor_z) + 1.0])
    cz, rad = mech.aim_targets(np.c_[np.zeros(3), np.zeros(3), z])
    assert rad[0] > 0 and abs(cz[0] - float(lens.z[0])) < 2.0
    assert rad[1] == pytest.approx(float(lens.semi_aperture[lens.sensor_index]))
    assert rad[2] == 0.0


@pytest.mark.parametrize("azimuth", [60.0, -120.0])
def test_table_matches_the_reference_between_its_azimuths(fast, mech, table, azimuth):
    """At an azimuth the table does not hold (60°: between 45° and 90°; −120°: the same folded
    by the mirror symmetry) it gives the reference's flare: the power on the sensor within 4
    standard errors + 10 % (measured 0.92–1.0 with 100 000 rays; the smoothing moves light
    across the sensor's edge) and the light on the same side of the sensor."""
    from sunsim.optics.mitsuba_render import image_stats, render_class

    sun = _sun(THETA, azimuth)
    ref = render_class(mech, sun, "scatter", rays=40_000, seed=7, aim=0.9)
    im = table.image(fast.grid, 4, sun)
    assert im is not None
    full = im.full(fast.grid)
    a = image_stats(full, fast.grid.pitch_mm)
    b = image_stats(ref.image, fast.grid.pitch_mm)
    assert a["power_w"] == pytest.approx(b["power_w"], rel=0.1, abs=4 * ref.power_se_w)
    assert abs(a["cx"] - b["cx"]) < 0.05 * fast.grid.width
    assert abs(a["cy"] - b["cy"]) < 0.05 * fast.grid.height


def test_table_interpolates_folds_and_is_zero_without_light(fast, table):
    """Linear in field angle between the table's angles, held beyond; no light on the axis (no
    image); the mirror symmetry folds 180° onto 0° (x mirrored) and −60° onto 60° (y mirrored);
    at a tabulated azimuth the map is sampled unturned."""
    assert table.power_w[0].max() == 0 and table.image(fast.grid, 4, _sun(0.0)) is None
    f = (20.0 - 15.0) / (THETA - 15.0)
    np.testing.assert_allclose(table.map_at(20.0, 1), (1 - f) * table.maps[1, 1] + f * table.maps[2, 1])
    np.testing.assert_array_equal(table.map_at(40.0, 2), table.maps[-1, 2])
    x, y = np.meshgrid(np.linspace(-2.5, 2.5, 11), np.linspace(-1.5, 1.5, 7))
    e0 = table.irradiance(x, y, _sun(THETA, 0.0))
    assert e0.max() > 0
    np.testing.assert_allclose(table.irradiance(-x, y, _sun(THETA, 180.0)), e0, rtol=1e-9, atol=1e-12 * e0.max())
    np.testing.assert_allclose(table.irradiance(x, -y, _sun(THETA, -60.0)), table.irradiance(x, y, _sun(THETA, 60.0)),
                               rtol=1e-9, atol=1e-12 * e0.max())
    h, b = table.half_mm, table.bin_mm
    centres = -h + b * (np.arange(table.maps.shape[-1]) + 0.5)
    np.testing.assert_allclose(table.irradiance(centres[20] * np.ones(3), centres[[10, 30, 40]], _sun(THETA, 90.0)),
                               table.maps[2, 2][[10, 30, 40], 20], rtol=1e-9)


def test_table_is_cached_and_keyed(fast, tmp_path, monkeypatch):
    from sunsim.optics.trace import mechanics_scatter as ms

    monkeypatch.setenv("SUNSIM_CACHE_DIR", str(tmp_path))
    kw = dict(angles_deg=(0.0, THETA), azimuths_deg=(0.0,), rays=4000, seed=2)
    t1 = ms.scatter_table(fast, **kw)
    files = list((tmp_path / "mechanics-scatter").glob("*.npz"))
    assert len(files) == 1
    t2 = ms.scatter_table(fast, **kw)
    np.testing.assert_array_equal(t1.maps, t2.maps)
    assert ms.table_key(fast, kw["angles_deg"], (0.0,), 4000, 2, 0.9, ms.MAP_BINS, 1.0) == files[0].stem
    assert ms.table_key(fast, kw["angles_deg"], (0.0,), 4000, 3, 0.9, ms.MAP_BINS, 1.0) != files[0].stem
    with pytest.raises(ValueError, match="increasing"):
        ms.build_table(fast, angles_deg=(5.0, 1.0), rays=100)
    with pytest.raises(ValueError, match="azimuths"):
        ms.build_table(fast, azimuths_deg=(0.0, 120.0), rays=100)


def test_renderer_draws_the_table_instead_of_the_barrel(scene4, table, monkeypatch):
    """With ``mechanics_scatter`` the flare image is the table's (scaled by ``scatter_scale``),
    not the barrel model's."""
    from sunsim.optics.render import Renderer
    from sunsim.optics.trace import mechanics_scatter as ms

    monkeypatch.setattr(ms, "scatter_table", lambda renderer, **kw: table)
    r = Renderer(scene4, 0.25, mechanics_scatter=True, scatter_scale=2.0)
    assert r.scatter_setup is None and r.scatter_table is table
    flare = [im for im in r.images(_sun(THETA)) if im.kind == "scatter"]
    assert len(flare) == 1
    want = table.image(r.grid, r.scatter_level, _sun(THETA), 2.0)
    np.testing.assert_allclose(flare[0].data, want.data)


def test_node_angle_matches_the_distance_from_the_package_window(table):
    """Near the package window a tabulated azimuth is read where its sun image lies as far from
    the window's edge as the sun's own image; far from it at the sun's field angle."""
    efl = table.efl_mm
    a, b = table.window_mm
    assert efl == pytest.approx(40.0, abs=0.05) and (2 * a, 2 * b) == (7.0, 4.4)
    # the image 0.1 mm outside the right edge (azimuth 0) is 0.1 mm outside the top edge at 90°
    theta = math.degrees(math.atan((a + 0.1) / efl))
    t90 = table.node_angle(theta, 0.0, 90.0)
    assert efl * math.tan(math.radians(t90)) == pytest.approx(b + 0.1, abs=1e-6)
    assert table.node_angle(theta, 0.0, 0.0) == pytest.approx(theta, abs=1e-9)
    assert table.node_angle(20.0, 10.0, 90.0) == 20.0  # far outside the window: the field angle
