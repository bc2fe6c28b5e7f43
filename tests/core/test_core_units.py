import math

import pytest

from sunsim.core.units import SOLAR_CONSTANT_W_M2, parse_quantity


@pytest.mark.parametrize(
    ("value", "dimension", "expected"),
    [
        ("60 s", "time", 60.0),
        ("10 ms", "time", 0.01),
        ("2 min", "time", 120.0),
        (5, "time", 5.0),
        ("0.533 deg", "angle", 0.533),
        ("30 arcmin", "angle", 0.5),
        (f"{math.pi} rad", "angle", 180.0),
        ("1 deg/s", "angular_rate", 1.0),
        ("4.86 um", "length", 4.86e-3),
        ("4.86 µm", "length", 4.86e-3),
        ("0.2 m", "length", 200.0),
        ("1.0 sun", "irradiance", SOLAR_CONSTANT_W_M2),
        ("136.1 W/m^2", "irradiance", 136.1),
        ("100 Hz", "frequency", 100.0),
        ("1e-3 s", "time", 1e-3),
    ],
)
def test_parse_quantity_converts_to_canonical_unit(value, dimension, expected):
    assert parse_quantity(value, dimension) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("value", "dimension", "fragment"),
    [
        ("60 deg", "time", "unit 'deg' is not a time"),
        ("1 m", "angular_rate", "is not an angular rate"),
        ("fast", "time", "expected a time"),
        (True, "angle", "expected an angle"),
        ([1, 2], "angle", "expected"),
        ("nan s", "time", "expected"),
    ],
)
def test_parse_quantity_rejects_wrong_units_with_a_clear_message(value, dimension, fragment):
    with pytest.raises(ValueError) as info:
        parse_quantity(value, dimension)
    assert fragment in str(info.value)
