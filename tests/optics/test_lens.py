"""Loading, checking and using lens files (sunsim.optics.lens)."""

import math

import numpy as np
import pytest
from optics_testdata import LENS_DIR, SHIPPED, lens_dict

from sunsim.core.errors import ConfigError
from sunsim.optics import LensModel, lens_from_dict, load_lens


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_lenses_load_and_are_in_focus(name):
    lens = load_lens(LENS_DIR / f"{name}.toml")
    assert isinstance(lens, LensModel)
    assert lens.efl_mm == pytest.approx(40.0, rel=1e-4)
    assert abs(lens.focus_shift_mm) < 1e-3  # sensor at the paraxial focus (< 1 µm)
    assert lens.surfaces[-1].is_sensor and lens.surfaces[lens.stop_index].is_stop
    assert lens.min_f_number >= lens.f_number(lens.max_stop_radius_mm) - 1e-12  # other apertures only slow it
    for f_number in (5.0, 8.0):
        r = lens.stop_radius_for(f_number)
        assert 0 < r < lens.max_stop_radius_mm
        assert lens.f_number(r) == pytest.approx(f_number, rel=1e-12)


def test_sun_e_lens_first_order_data():
    lens = load_lens(LENS_DIR / "sun-e-40mm.toml")
    assert lens.efl_mm == pytest.approx(40.0, abs=0.001)
    assert lens.min_f_number < 2.1  # about f/2: faster than the f/5 and f/8 of the Sun-E scenes
    assert lens.bfd_mm == pytest.approx(28.849, abs=0.001)
    front, back = lens.cover_glass_indices
    assert lens.surfaces[front].thickness_mm == 0.5 and lens.surfaces[back].thickness_mm == 0.7
    assert lens.surfaces[0].coating.name == "mgf2" and lens.surfaces[3].coating.name == "uncoated"
    p = lens.paraxial()
    assert p.front_principal_z_mm > p.back_principal_z_mm  # double-Gauss: crossed principal planes
    assert lens.paraxial(486.13).efl_mm != pytest.approx(lens.efl_mm, abs=1e-4)  # dispersive


def test_stop_radius_for_too_fast_names_the_f_number():
    lens = load_lens(LENS_DIR / "singlet.toml")
    with pytest.raises(ConfigError) as err:
        lens.stop_radius_for(2.0)
    assert err.value.problems[0][0] == "f_number" and "f/2" in str(err.value)
    with pytest.raises(ConfigError, match="scene.toml: camera.f_number"):
        lens.stop_radius_for(1.0, file="scene.toml", key="camera.f_number")
    for bad in (0, -4, math.nan, math.inf, "f/4"):
        with pytest.raises(ConfigError):
            lens.stop_radius_for(bad)
    assert lens.stop_radius_for(lens.min_f_number) == pytest.approx(lens.max_stop_radius_mm)  # stop-limited


def test_surface_rt_orientation_and_sensor():
    lens = load_lens(LENS_DIR / "singlet.toml")
    lam = np.array([450.0, 550.0, 650.0])
    front = lens.surface_rt(1, 0.0, lam)  # air -> glass, MgF2 on the glass
    back_from_inside = lens.surface_rt(2, 0.0, lam)  # glass -> air (forward)
    back_from_outside = lens.surface_rt(2, 0.0, lam, forward=False)
    np.testing.assert_allclose(back_from_inside.r, back_from_outside.r, rtol=1e-12)
    assert np.all(front.r < 0.02)
    tir = lens.surface_rt(2, np.radians(60.0), 550.0)  # inside BK7 at 60°: beyond critical
    assert float(tir.r) == pytest.approx(1.0)
    sensor = lens.surface_rt(lens.sensor_index, np.zeros((2, 3)), lam)
    assert sensor.r.shape == (2, 3) and np.all(sensor.r == 0.05)
    cover = lens.surface_rt(lens.cover_glass_indices[0], 0.0, 550.0)
    assert float(cover.r) == pytest.approx(0.0422, abs=5e-4)  # uncoated cover glass


def _set(d, path, value):
    *head, last = path
    for p in head:
        d = d[p]
    if value is _DELETE:
        del d[last]
    else:
        d[last] = value


_DELETE = object()

INVALID = [
    ("negative thickness", [(("surfaces", 1, "thickness"), -1.0)], "surfaces[1].thickness", "must be > 0"),
    ("zero thickness", [(("surfaces", 2, "thickness"), 0)], "surfaces[2].thickness", "must be > 0"),
    ("thickness not a length", [(("surfaces", 1, "thickness"), "3 s")], "surfaces[1].thickness", "unit"),
    ("overlapping sags", [(("surfaces", 1, "thickness"), 0.5)], "surfaces[1].thickness", "overlap"),
    (
        "semi-aperture beyond |R|",
        [(("surfaces", 1, "semi_aperture"), 21.0)],
        "surfaces[1].semi_aperture",
        "larger than |radius|",
    ),
    ("zero semi-aperture", [(("surfaces", 2, "semi_aperture"), 0.0)], "surfaces[2].semi_aperture", "must be > 0"),
    ("unknown glass", [(("surfaces", 1, "glass"), "N-BK8")], "surfaces[1].glass", "did you mean N-BK7"),
    ("bad nd", [(("surfaces", 1, "glass"), {"nd": 0.9, "vd": 50})], "surfaces[1].glass", "nd"),
    ("no stop", [(("surfaces", 0, "stop"), _DELETE)], "surfaces", "no aperture stop"),
    ("two stops", [(("surfaces", 2, "stop"), True)], "surfaces[2].stop", "second aperture stop"),
    (
        "stop on the cover glass",
        [(("surfaces", 0, "stop"), _DELETE), (("surfaces", 4, "stop"), True)],
        "surfaces[4].stop",
        "in front of the sensor cover glass",
    ),
    (
        "curved stop",
        [(("surfaces", 0, "stop"), _DELETE), (("surfaces", 1, "stop"), True)],
        "surfaces[1].radius",
        "must be flat",
    ),
    ("unknown coating", [(("surfaces", 1, "coating"), "vbar")], "surfaces[1].coating", "unknown coating"),
    ("coating in air", [(("surfaces", 0, "coating"), "mgf2")], "surfaces[0].coating", "no effect"),
    ("unknown key", [(("surfaces", 1, "thikness"), 3.0)], "surfaces[1].thikness", "unknown key"),
    ("missing thickness", [(("surfaces", 1, "thickness"), _DELETE)], "surfaces[1].thickness", "required"),
    ("cover glass of air", [(("surfaces", 3, "glass"), "air")], "surfaces[3].glass", "cover glass"),
    ("curved cover glass", [(("surfaces", 4, "radius"), -100.0)], "surfaces[4].radius", "flat"),
    ("sensor with thickness", [(("surfaces", 5, "thickness"), 1.0)], "surfaces[5].thickness", "no thickness"),
    ("sensor reflectance > 1", [(("surfaces", 5, "reflectance"), 1.5)], "surfaces[5].reflectance", "less than 1"),
    ("sensor not last", [(("surfaces", 5, "sensor"), _DELETE)], "surfaces[5].sensor", "must be the sensor plane"),
    ("barrel too narrow", [(("barrel", "inner_radius"), 5.0)], "barrel.inner_radius", "smaller than"),
    ("barrel scatter", [(("barrel", "scatter"), {"model": "mirror"})], "barrel.scatter", ""),
    (
        "harvey slope",
        [(("barrel", "scatter"), {"model": "harvey", "b0": 1.0, "s": 1.0, "l": 0.01})],
        "barrel.scatter.harvey.s",
        "",
    ),
    (
        "wavelength outside glass",
        [(("lens", "design_wavelength"), "3000 nm")],
        "lens.design_wavelength",
        "outside the range",
    ),
    ("diverging lens", [(("surfaces", 1, "radius"), -20.672)], "surfaces", "diverges"),
    ("no name", [(("lens", "name"), _DELETE)], "lens.name", "required"),
    (
        "film both ways",
        [(("coatings",), {"ar": {"layers": [{"n": 1.38, "qwot": 1, "thickness": 99}]}})],
        "coatings.ar.layers[0]",
        "exactly one",
    ),
    (
        "film in mm",
        [(("coatings",), {"ar": {"layers": [{"n": 1.38, "thickness": 0.0001}]}})],
        "coatings.ar.layers[0].thickness",
        "bare numbers are nm",
    ),
    ("shadowing builtin", [(("coatings",), {"mgf2": {"layers": [{"n": 1.38, "qwot": 1}]}})], "coatings", "built in"),
]


@pytest.mark.parametrize(("what", "edits", "key", "message"), INVALID, ids=[c[0] for c in INVALID])
def test_invalid_lens_gives_config_error_naming_key(what, edits, key, message):
    data = lens_dict("singlet")
    for path, value in edits:
        _set(data, path, value)
    with pytest.raises(ConfigError) as err:
        lens_from_dict(data, "lens_models/x.toml")
    keys = [k for k, _ in err.value.problems]
    assert key in keys, (what, err.value.problems)
    msg = dict(err.value.problems)[key]
    assert message in msg, (what, msg)
    assert str(err.value).startswith("lens_models/x.toml: ") or "problems in lens_models/x.toml" in str(err.value)


def test_named_multilayer_coating_and_units(tmp_path):
    data = lens_dict("singlet")
    data["coatings"] = {
        "bbar": {"wavelength": "0.55 um", "layers": [{"n": 1.38, "qwot": 1.0}, {"n": 2.0, "thickness": "0.1 um"}]}
    }
    data["surfaces"][1]["coating"] = "bbar"
    data["surfaces"][1]["thickness"] = "3.5 mm"
    lens = lens_from_dict(data)
    assert lens.surfaces[1].coating.layers == ((1.38, pytest.approx(550 / (4 * 1.38))), (2.0, pytest.approx(100.0)))
    assert lens.surfaces[1].thickness_mm == 3.5


def test_radius_spellings_mean_flat():
    for flat in ("inf", "Infinity", 0, 0.0, float("inf"), "flat"):
        data = lens_dict("singlet")
        data["surfaces"][2]["radius"] = flat
        assert math.isinf(lens_from_dict(data).surfaces[2].radius_mm)


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_lens(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[lens\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_lens(bad)
