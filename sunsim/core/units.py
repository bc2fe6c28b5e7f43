"""Physical quantities in config files: ``"60 s"``, ``"0.533 deg"``, ``"4.86 um"``, ``"1 deg/s"``.

Every dimensioned config value is either a bare number in the field's canonical unit or a string
``"<number> <unit>"``. Values are converted to the canonical unit of their dimension on load:

==============  ==========  ==========================================
dimension       canonical   accepted units
==============  ==========  ==========================================
length          mm          nm, um, µm, mm, cm, m
time            s           us, µs, ms, s, min, h
angle           deg         deg, °, arcmin, arcsec, rad, mrad, urad
angular_rate    deg/s       deg/s, °/s, rad/s, mrad/s, arcsec/s
frequency       Hz          Hz, kHz, MHz, 1/s
wavelength      nm          nm, um, µm
irradiance      W/m^2       W/m^2, W/m2, mW/cm^2, kW/m^2, sun (1 sun = 1361 W/m^2)
==============  ==========  ==========================================
"""

from __future__ import annotations

import math
import re

SOLAR_CONSTANT_W_M2 = 1361.0
"""Total solar irradiance at 1 AU [W/m²] (IAU 2015 nominal value), i.e. one "solar constant"."""

_UNITS: dict[str, tuple[str, dict[str, float]]] = {
    "length": ("mm", {"nm": 1e-6, "um": 1e-3, "µm": 1e-3, "mm": 1.0, "cm": 10.0, "m": 1e3}),
    "time": ("s", {"us": 1e-6, "µs": 1e-6, "ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0}),
    "angle": (
        "deg",
        {
            "deg": 1.0,
            "°": 1.0,
            "arcmin": 1 / 60,
            "arcsec": 1 / 3600,
            "rad": 180 / math.pi,
            "mrad": 0.18 / math.pi,
            "urad": 1.8e-4 / math.pi,
        },
    ),
    "angular_rate": (
        "deg/s",
        {"deg/s": 1.0, "°/s": 1.0, "rad/s": 180 / math.pi, "mrad/s": 0.18 / math.pi, "arcsec/s": 1 / 3600},
    ),
    "frequency": ("Hz", {"hz": 1.0, "khz": 1e3, "mhz": 1e6, "1/s": 1.0}),
    "wavelength": ("nm", {"nm": 1.0, "um": 1e3, "µm": 1e3}),
    "irradiance": (
        "W/m^2",
        {
            "w/m^2": 1.0,
            "w/m2": 1.0,
            "kw/m^2": 1e3,
            "kw/m2": 1e3,
            "mw/cm^2": 10.0,
            "mw/cm2": 10.0,
            "sun": SOLAR_CONSTANT_W_M2,
            "suns": SOLAR_CONSTANT_W_M2,
        },
    ),
}
_CASE_INSENSITIVE = {"frequency", "irradiance"}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def canonical_unit(dimension: str) -> str:
    """The unit a value of ``dimension`` is stored in after parsing."""
    return _UNITS[dimension][0]


def accepted_units(dimension: str) -> list[str]:
    """The unit names accepted for ``dimension`` (for error messages and docs)."""
    return list(_UNITS[dimension][1])


def parse_quantity(value: object, dimension: str) -> float:
    """Convert a config value to a float in the canonical unit of ``dimension``.

    Parameters
    ----------
    value:
        A number (already in the canonical unit) or a string ``"<number> <unit>"``.
    dimension:
        One of the keys of the table in this module's docstring.

    Raises
    ------
    ValueError
        With a message naming the expected dimension and the accepted units.
    """
    canonical, table = _UNITS[dimension]
    name = dimension.replace("_", " ")
    article = "an" if name[0] in "aeiou" else "a"
    expected = f"{article} {name} such as \"1.5 {canonical}\" (units: {', '.join(table)})"
    if isinstance(value, bool):
        raise ValueError(f"expected {expected}, got {value!r}")
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        match = _NUMBER.match(value)
        if not match:
            raise ValueError(f"expected {expected}, got {value!r}")
        number = float(match.group(1))
        unit = match.group(2)
        if unit:
            key = unit.lower() if dimension in _CASE_INSENSITIVE else unit
            if key not in table:
                raise ValueError(f"unit {unit!r} is not {expected}")
            number *= table[key]
    else:
        raise ValueError(f"expected {expected}, got {type(value).__name__} {value!r}")
    if not math.isfinite(number):
        raise ValueError(f"expected a finite number, got {value!r}")
    return number
