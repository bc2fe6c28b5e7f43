"""Zemax .zmx import and lens TOML writing (sunsim.optics.zmx)."""

import pytest
from optics_testdata import DATA_DIR

from sunsim.config.base import read_toml
from sunsim.core.errors import ConfigError
from sunsim.optics import lens_from_dict, load_lens
from sunsim.optics.zmx import CoverGlass, read_zmx, write_lens_toml

ZMX = DATA_DIR / "achromat_f50.zmx"


def test_round_trip_zmx_toml_lens(tmp_path):
    data = read_zmx(ZMX)
    assert data["lens"]["design_wavelength"] == pytest.approx(587.5618)
    stop = [s for s in data["surfaces"] if s.get("stop")]
    assert len(stop) == 1 and stop[0]["name"] == "iris"
    assert [s.get("coating") for s in data["surfaces"][:4]] == ["uncoated", "mgf2", "uncoated", "mgf2"]
    path = write_lens_toml(data, tmp_path / "achromat.toml", comment="imported from achromat_f50.zmx")
    assert read_toml(path) == data
    assert path.read_text().startswith("# imported from achromat_f50.zmx\n")
    lens = load_lens(path)
    direct = lens_from_dict(data)
    assert lens.efl_mm == pytest.approx(direct.efl_mm, rel=1e-15)
    # the file's numbers are the 40 mm doublet of lens_models/doublet.toml scaled by 1.25
    assert lens.efl_mm == pytest.approx(50.0, rel=1e-5)
    assert lens.min_f_number == pytest.approx(lens.efl_mm / 11.0, rel=1e-9)  # front stop Ø11 mm


def test_cover_glass_insertion_keeps_the_image_plane():
    with_cover = lens_from_dict(read_zmx(ZMX))
    thin = lens_from_dict(read_zmx(ZMX, cover_glass=CoverGlass(thickness_mm=1e-4, gap_to_sensor_mm=0.7)))
    assert with_cover.focus_shift_mm == pytest.approx(thin.focus_shift_mm, abs=1e-6)
    assert with_cover.sensor_z_mm != pytest.approx(thin.sensor_z_mm, abs=1e-3)


def test_utf16_and_units(tmp_path):
    text = ZMX.read_text()
    u16 = tmp_path / "u16.zmx"
    u16.write_bytes(text.encode("utf-16"))  # OpticStudio writes UTF-16 with a BOM
    assert read_zmx(u16)["surfaces"] == read_zmx(ZMX)["surfaces"]
    cm = tmp_path / "cm.zmx"
    cm.write_text(text.replace("UNIT MM", "UNIT CM"))
    cover = CoverGlass(thickness_mm=5.0, gap_to_sensor_mm=7.0, semi_aperture_mm=50.0)
    lens_cm = lens_from_dict(read_zmx(cm, cover_glass=cover))
    assert lens_cm.efl_mm == pytest.approx(10 * lens_from_dict(read_zmx(ZMX)).efl_mm, rel=1e-12)


def test_glass_outside_catalogue_uses_nd_vd(tmp_path):
    f = tmp_path / "model.zmx"
    f.write_text(ZMX.read_text().replace("GLAS F2 0 0 1.62004", "GLAS OLDFLINT 0 0 1.62004"))
    data = read_zmx(f)
    assert data["surfaces"][2]["glass"] == {"nd": 1.62004, "vd": pytest.approx(36.366491)}
    assert lens_from_dict(data).efl_mm == pytest.approx(lens_from_dict(read_zmx(ZMX)).efl_mm, rel=1e-4)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('  CURV -4.297600000000E-004 0 0 0 0 ""', "  CURV -4.2976E-004\n  CONI -1.0", "conic"),
        ("SURF 3\n  TYPE STANDARD", "SURF 3\n  TYPE EVENASPH", "EVENASPH"),
        ("GLAS F2 0 0 1.62004 3.6366491E+1", "GLAS MIRROR", "mirror"),
        ("GLAS F2 0 0 1.62004 3.6366491E+1", "GLAS NOSUCH 0 0 0 0", "not in sunsim's catalogue"),
        ("SURF 1\n  STOP", "SURF 1", "SURF 2: the stop is on a curved surface"),  # stop moved below
        ("UNIT MM", "UNIT FURLONG", "unit"),
        ("  DISZ 4.4E+1", "  DISZ 0.5", "no room for the cover glass"),
        ('  DIAM 7.5 1 0 0 1 ""\nSURF 4', "SURF 4", "DIAM"),
    ],
)
def test_unsupported_or_broken_zmx_is_a_config_error(tmp_path, old, new, message):
    text = ZMX.read_text()
    assert old in text
    text = text.replace(old, new)
    if message.startswith("SURF 2"):
        text = text.replace("SURF 2\n", "SURF 2\n  STOP\n")
    f = tmp_path / "bad.zmx"
    f.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_zmx(f)


def test_without_cover_glass_the_lens_check_names_it():
    with pytest.raises(ConfigError, match="cover glass"):
        lens_from_dict(read_zmx(ZMX, cover_glass=None))
    with pytest.raises(ConfigError, match="file not found"):
        read_zmx(DATA_DIR / "nope.zmx")
