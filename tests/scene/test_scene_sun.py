"""Sun simulator: spectrum, spatial non-uniformity (Class B), temporal instability (Class A)."""

import numpy as np
import pytest

from sunsim.config.base import validate
from sunsim.config.scene import SunSection
from sunsim.core.errors import ConfigError
from sunsim.core.rng import peak_to_peak_ratio
from sunsim.core.spectrum import load_spectrum, read_spectrum_csv
from sunsim.core.units import SOLAR_CONSTANT_W_M2
from sunsim.scene.sun import SunSimulator


def sun(seed=3, duration=60.0, **cfg):
    return SunSimulator(validate(SunSection, cfg, None), seed, duration)


def test_am0_spectrum_is_scaled_to_the_set_irradiance():
    s = sun(irradiance="0.5 sun").spectrum
    assert s.total_irradiance == pytest.approx(0.5 * SOLAR_CONSTANT_W_M2)
    # The ASTM G173 AM0 table holds 1347.9 of its 1366.1 W/m^2 between 280 and 4000 nm.
    assert s.in_band_irradiance == pytest.approx(0.5 * SOLAR_CONSTANT_W_M2 * 1347.9 / 1366.1, rel=1e-3)
    # Peak near 450-500 nm, about 2.0 W/m^2/nm at 1 AU.
    full = load_spectrum("am0")
    assert 440 < full.wavelength_nm[np.argmax(full.spectral_irradiance)] < 500
    assert 1.9 < full.spectral_irradiance.max() < 2.3


def test_band_irradiance_preserves_energy():
    s = load_spectrum("am0")
    edges = np.linspace(300, 1100, 17)
    bands = s.band_irradiance(edges)
    assert bands.sum() == pytest.approx(s.band_irradiance(np.array([300.0, 1100.0]))[0])
    assert np.all(bands > 0)


def test_user_spectrum_csv(tmp_path):
    p = tmp_path / "flat.csv"
    p.write_text("# a flat test spectrum\nwavelength,E\n400,1\n600,1\n800,1\n")
    s = read_spectrum_csv(p)
    assert s.total_irradiance == pytest.approx(400.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("400,1\n300,1\n")
    with pytest.raises(Exception, match="increase"):
        read_spectrum_csv(bad)


@pytest.mark.parametrize("value", [0.02, 0.04, 0.05])
def test_spatial_nonuniformity_over_the_beam_is_the_configured_class_value(value):
    s = sun(nonuniformity={"value": value, "beam_diameter": "200 mm"})
    g = np.linspace(-100, 100, 121)
    x, y = np.meshgrid(g, g)
    inside = x**2 + y**2 <= 100**2
    assert peak_to_peak_ratio(s.spatial_factor(x[inside], y[inside])) == pytest.approx(value, rel=1e-9)
    # Smooth: neighbouring points 1 mm apart differ by far less than the full range.
    d = np.abs(np.diff(s.spatial_factor(np.linspace(-50, 50, 101), 0.0)))
    assert d.max() < value / 5


def test_temporal_instability_meets_class_a_long_and_short_term():
    s = sun(duration=60.0, instability={"long_term": 0.015, "short_term": 0.003})
    t = np.arange(0, 60, 1e-4)
    f = s.temporal_factor(t)
    assert peak_to_peak_ratio(f) == pytest.approx(0.015, rel=0.05)
    # Short-term: within 20 ms windows the variation is dominated by the 100 Hz ripple.
    windows = f[: (f.size // 200) * 200].reshape(-1, 200)
    sti = (windows.max(1) - windows.min(1)) / (windows.max(1) + windows.min(1))
    assert np.median(sti) == pytest.approx(0.003, rel=0.25)
    assert sti.max() <= 0.005


def test_disabled_components_give_a_constant_beam():
    s = sun(nonuniformity={"enabled": False}, instability={"enabled": False})
    np.testing.assert_array_equal(s.irradiance(np.linspace(0, 60, 7), 30.0, -20.0), SOLAR_CONSTANT_W_M2)


def test_seeded():
    t = np.linspace(0, 60, 1001)
    a, b, c = (sun(seed=k).irradiance(t, 10.0, 5.0) for k in (4, 4, 5))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("irr", ["0.05 sun", "1.2 sun", "100 W/m^2", 2000])
def test_irradiance_outside_the_simulator_range_is_rejected(irr):
    with pytest.raises(ConfigError, match=r"irradiance: must be within the simulator's 0.1-1.1 solar constants"):
        validate(SunSection, {"irradiance": irr}, "s.toml")


def test_radiance_of_the_disk_gives_the_irradiance():
    s = sun(nonuniformity={"enabled": False}, instability={"enabled": False})
    theta = np.radians(s.angular_radius_deg)
    # E = integral of L cos(theta) over the disk = pi L sin^2(theta)
    assert np.pi * s.radiance_w_m2_sr * np.sin(theta) ** 2 == pytest.approx(SOLAR_CONSTANT_W_M2)
    assert s.solid_angle_sr == pytest.approx(2 * np.pi * (1 - np.cos(theta)))
