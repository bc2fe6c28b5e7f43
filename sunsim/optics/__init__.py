"""Optics of the camera lens: prescriptions, glasses, coatings and first-order analysis.

The lens model, glass, coatings and paraxial modules below are pure numpy; the tracer and
renderer (:mod:`~sunsim.optics.trace`, :mod:`~sunsim.optics.render`) and the Mitsuba scene
(:mod:`~sunsim.optics.mitsuba_scene`) use Dr.Jit/Mitsuba via :mod:`sunsim.backend`. Modules:

* :mod:`~sunsim.optics.prescription` — the lens file format (TOML) as pydantic models;
* :mod:`~sunsim.optics.checks` — rules on how the surfaces fit together;
* :mod:`~sunsim.optics.lens` — :class:`LensModel` and :func:`load_lens`;
* :mod:`~sunsim.optics.glass` — n(λ) of catalogue (Sellmeier) and nd/νd glasses;
* :mod:`~sunsim.optics.paraxial` — y–nu ray trace: EFL, BFD, principal planes, pupils, f/#;
* :mod:`~sunsim.optics.coatings` — Fresnel and thin-film reflectance/transmittance;
* :mod:`~sunsim.optics.zmx` — import of Zemax ``.zmx`` prescriptions, writing lens TOML files.
"""

from sunsim.optics.coatings import (
    RT,
    Coating,
    coating_names,
    fresnel_rt,
    get_coating,
    register_coating,
    thin_film_rt,
)
from sunsim.optics.glass import (
    AIR,
    AbbeGlass,
    Glass,
    SellmeierGlass,
    get_glass,
    glass_names,
)
from sunsim.optics.lens import (
    LensModel,
    Surface,
    focus_gap_mm,
    lens_from_dict,
    load_lens,
)
from sunsim.optics.paraxial import ParaxialResult, analyse

__all__ = [
    "AIR",
    "RT",
    "AbbeGlass",
    "Coating",
    "Glass",
    "LensModel",
    "ParaxialResult",
    "SellmeierGlass",
    "Surface",
    "analyse",
    "coating_names",
    "focus_gap_mm",
    "fresnel_rt",
    "get_coating",
    "get_glass",
    "glass_names",
    "lens_from_dict",
    "load_lens",
    "register_coating",
    "thin_film_rt",
]
