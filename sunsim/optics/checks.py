"""How the surfaces of a lens file fit together: the rules beyond single values.

Each check returns ``(dotted key, message)`` problems (keys such as ``surfaces[4].thickness``);
:func:`sunsim.optics.lens.lens_from_dict` raises them as one :class:`~sunsim.core.errors.ConfigError`.
"""

from __future__ import annotations

import math

import numpy as np

from sunsim.optics.coatings import coating_names
from sunsim.optics.glass import AIR, AbbeGlass, Glass, get_glass
from sunsim.optics.prescription import AbbeGlassSpec, GlassSpec, LensSpec, SurfaceSpec

Problems = list[tuple[str, str]]


def glass_of(spec: GlassSpec) -> Glass:
    """The :class:`~sunsim.optics.glass.Glass` a surface's ``glass`` entry names."""
    if isinstance(spec, AbbeGlassSpec):
        return AbbeGlass(spec.nd, spec.vd)
    return get_glass(spec)


def sag(curvature: float, h: np.ndarray | float) -> np.ndarray:
    """Sag [mm] of a sphere of ``curvature`` [1/mm] at height ``h`` [mm] (needs |c·h| ≤ 1)."""
    h = np.asarray(h, dtype=float)
    if curvature == 0.0:
        return np.zeros_like(h)
    return curvature * h**2 / (1.0 + np.sqrt(np.maximum(0.0, 1.0 - (curvature * h) ** 2)))


def _curvature(s: SurfaceSpec) -> float:
    return 0.0 if math.isinf(s.radius) else 1.0 / s.radius


def _sensor_rules(surfaces: list[SurfaceSpec]) -> Problems:
    last = len(surfaces) - 1
    out: Problems = [
        (f"surfaces[{i}].sensor", f"only the last surface (surfaces[{last}]) can be the sensor plane")
        for i, s in enumerate(surfaces[:last])
        if s.sensor
    ]
    s = surfaces[last]
    key = f"surfaces[{last}]"
    if not s.sensor:
        return out + [(f"{key}.sensor", "the last surface must be the sensor plane (sensor = true)")]
    given = s.model_fields_set
    if "thickness" in given:
        out.append((f"{key}.thickness", "the sensor plane is the last surface; it has no thickness"))
    if not math.isinf(s.radius):
        out.append((f"{key}.radius", "the sensor plane must be flat"))
    if s.stop:
        out.append((f"{key}.stop", "the sensor plane cannot be the aperture stop"))
    has_coating = "coating" in given
    if s.reflectance is None and not has_coating:
        out.append((f"{key}.reflectance", "give the sensor's reflectance (0..1), or a coating and its glass"))
    elif s.reflectance is not None and (has_coating or "glass" in given):
        out.append((f"{key}.reflectance", "give either reflectance or coating + glass, not both"))
    elif has_coating and glass_of(s.glass) is AIR:
        out.append((f"{key}.glass", "a sensor coating needs the substrate glass it sits on"))
    return out


def _stop_and_cover_rules(surfaces: list[SurfaceSpec]) -> Problems:
    out: Problems = []
    last = len(surfaces) - 1
    front, back = last - 2, last - 1
    for i, s in enumerate(surfaces[:last]):
        if s.thickness is None:
            out.append((f"surfaces[{i}].thickness", "required key is missing (distance to the next surface)"))
        if s.reflectance is not None:
            out.append(
                (
                    f"surfaces[{i}].reflectance",
                    "only the sensor plane has a reflectance; lens surfaces take a coating",
                )
            )
    stops = [i for i, s in enumerate(surfaces[:last]) if s.stop]
    if not stops:
        out.append(("surfaces", "no aperture stop: mark one flat surface with stop = true"))
    for j in stops[1:]:
        out.append((f"surfaces[{j}].stop", f"a second aperture stop (surfaces[{stops[0]}] is already the stop)"))
    for i in stops[:1]:
        if not math.isinf(surfaces[i].radius):
            out.append((f"surfaces[{i}].radius", 'the aperture stop must be flat (radius = "inf")'))
        if i >= front:
            out.append(
                (
                    f"surfaces[{i}].stop",
                    f"the aperture stop must lie in the lens, in front of the sensor cover glass (surfaces[{front}])",
                )
            )
    cover = f"the sensor cover glass (surfaces[{front}] and surfaces[{back}], just before the sensor)"
    for i in (front, back):
        if not math.isinf(surfaces[i].radius):
            out.append((f"surfaces[{i}].radius", f"{cover} must be flat"))
    if glass_of(surfaces[front].glass) is AIR:
        out.append((f"surfaces[{front}].glass", f"{cover} needs a glass between its two surfaces"))
    if glass_of(surfaces[back].glass) is not AIR:
        out.append((f"surfaces[{back}].glass", "the gap between the cover glass and the sensor must be air"))
    return out


def _geometry_rules(surfaces: list[SurfaceSpec]) -> Problems:
    out: Problems = []
    ok = []
    for i, s in enumerate(surfaces):
        fits = math.isinf(s.radius) or s.semi_aperture < abs(s.radius)
        ok.append(fits)
        if not fits:
            out.append(
                (
                    f"surfaces[{i}].semi_aperture",
                    f"clear semi-aperture {s.semi_aperture:g} mm is larger than |radius| = {abs(s.radius):g} mm "
                    "allows (must be < |R|)",
                )
            )
    for i in range(len(surfaces) - 1):
        a, b = surfaces[i], surfaces[i + 1]
        if a.thickness is None or not (ok[i] and ok[i + 1]):
            continue
        h = np.linspace(0.0, min(a.semi_aperture, b.semi_aperture), 65)
        gap = a.thickness + sag(_curvature(b), h) - sag(_curvature(a), h)
        k = int(np.argmin(gap))
        in_glass = glass_of(a.glass) is not AIR
        if gap[k] < 0 or (in_glass and gap[k] <= 0):
            what = "glass edge thickness" if in_glass else "air gap"
            out.append(
                (
                    f"surfaces[{i}].thickness",
                    f"surfaces[{i}] and surfaces[{i + 1}] overlap: at height {h[k]:.4g} mm the {what} is "
                    f"{gap[k]:.4g} mm; thickness {a.thickness:g} mm is too small for their sags at the clear "
                    "apertures",
                )
            )
    return out


def _coating_rules(spec: LensSpec) -> Problems:
    out: Problems = []
    known = set(coating_names()) | set(spec.coatings)
    surfaces = spec.surfaces
    for i, s in enumerate(surfaces):
        if s.coating not in known:
            out.append(
                (
                    f"surfaces[{i}].coating",
                    f"unknown coating {s.coating!r} (built in: {', '.join(coating_names())}; "
                    f"or define [coatings.{s.coating}])",
                )
            )
        elif s.coating != "uncoated" and not s.sensor:
            before = glass_of(surfaces[i - 1].glass) if i > 0 else AIR
            if before == glass_of(s.glass):
                out.append(
                    (
                        f"surfaces[{i}].coating",
                        f"coating {s.coating!r} on a surface with the same medium on both sides has no "
                        "effect; remove it",
                    )
                )
    return out


def _wavelength_rules(spec: LensSpec) -> Problems:
    out: Problems = []
    lam = spec.lens.design_wavelength
    seen = set()
    for i, s in enumerate(spec.surfaces):
        g = glass_of(s.glass)
        lo, hi = g.range_nm
        if g.name not in seen and not lo <= lam <= hi:
            seen.add(g.name)
            out.append(
                (
                    "lens.design_wavelength",
                    f"{lam:g} nm is outside the range of glass {g.name} (surfaces[{i}]: {lo:g}–{hi:g} nm)",
                )
            )
    return out


def _barrel_rules(spec: LensSpec) -> Problems:
    front = len(spec.surfaces) - 3
    lens_surfaces = spec.surfaces[:front]
    if not lens_surfaces:
        return []
    i = max(range(front), key=lambda k: lens_surfaces[k].semi_aperture)
    sa = lens_surfaces[i].semi_aperture
    if spec.barrel.inner_radius < sa:
        return [
            (
                "barrel.inner_radius",
                f"{spec.barrel.inner_radius:g} mm is smaller than the clear semi-aperture of "
                f"surfaces[{i}] ({sa:g} mm)",
            )
        ]
    return []


def check_prescription(spec: LensSpec) -> Problems:
    """All structural problems of a lens file (sensor, stop, cover glass, sags, coatings, ranges)."""
    out = _sensor_rules(spec.surfaces)
    if out:
        return out
    out += _stop_and_cover_rules(spec.surfaces)
    out += _geometry_rules(spec.surfaces)
    out += _coating_rules(spec)
    out += _wavelength_rules(spec)
    out += _barrel_rules(spec)
    return out
