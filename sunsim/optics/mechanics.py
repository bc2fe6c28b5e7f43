"""The lens mechanics: retaining rings, spacers, the iris, the sensor package and their finish.

The optional ``[mechanics]`` section of a lens file (every key has a default, so every lens
file without it stays valid and gets the defaults below when a mechanics scene is asked for)::

    [mechanics]
    ring_clearance = 0.1        # mm: ring/seat bore = clear semi-aperture + this
    ring_depth = 1.0            # mm: axial depth of the front and rear retaining rings
    spacer_clearance = 0.25     # mm: spacer bore = larger adjacent clear semi-aperture + this
    stop = { shape = "blades", blades = 7, thickness = 0.15 }   # or { shape = "annulus" }
    sensor_package = { window = [7.0, 4.4], frame_radius = 6.5 }
    finish = { diffuse = 0.025, ior = 1.65, alpha = 0.3 }

Geometry (lens frame, mm; z towards the sensor; see :mod:`sunsim.optics.mitsuba_scene`):

* **Front retaining ring**: a tube of bore r₀ = sa₀ + ``ring_clearance`` from ``ring_depth`` in
  front of L1's edge to the edge, and its front face (an annulus out to the barrel + 1 mm).
* **Rear retaining ring**: the same behind the last lens surface.
* **Seats**: at every lens and cover-glass surface an annulus from the clear aperture out to
  the barrel (what the fast tracer calls the clear aperture's mount).
* **Spacers**: in every air gap between two lens surfaces a tube of bore
  max(sa_k, sa_k+1) + ``spacer_clearance`` over the gap (it hides the barrel wall there).
* **Iris**: two plates ``thickness`` apart about the stop plane, with a circular hole
  (``annulus``) or a regular ``blades``-gon of the same area as the stop circle (the f-number
  is kept).
* **Sensor package**: a frame plate at the cover glass's front face with a rectangular window
  (``window``, full width × height) out to ``frame_radius``; the package floor around the die at
  the sensor plane.
* The barrel wall (``[barrel].inner_radius``) stays where no spacer is.

Finish (all parts): black anodised aluminium as Mitsuba's ``roughplastic`` — a dyed diffuse
base of albedo ``diffuse`` under the anodic oxide film, a dielectric of index ``ior`` with a GGX
surface of roughness ``alpha``. Defaults are assumptions from published measurement classes:

* diffuse 0.025: black anodise's total hemispherical reflectance in the visible is 2–5 %
  (S. M. Pompea, R. P. Breault, "Black surfaces for optical systems", Handbook of Optics
  Vol. IV, ch. 7, McGraw-Hill 2010; M. J. Persky, Rev. Sci. Instrum. 70, 2193 (1999)).
* ior 1.65: amorphous anodic Al₂O₃ films have n ≈ 1.6–1.7 (the specular lobe then carries
  ~6 % at normal incidence and rises towards grazing, the measured behaviour of anodise).
* alpha 0.3: a matte (bead-blasted) anodise; the lobe widths of measured black anodise BRDFs
  are tens of degrees (Pompea & Breault, ibid.).
* Ring depth 1 mm, clearances 0.1/0.25 mm: typical of threaded retaining rings and spacers
  (P. R. Yoder, "Mounting Optics in Optical Instruments", 2nd ed., SPIE Press 2008, ch. 3).
* Iris: 7 blades, 0.15 mm blade stack (typical machine-vision C-mount irises; assumption).
* Sensor package window 7.0 × 4.4 mm around the IMX636's 6.22 × 3.50 mm active area, frame
  radius 6.5 mm (Sony does not publish the package drawing; assumption).

Shortcut (README "Model limits"): the mechanics are ideal shapes (no threads' profile, no
chamfers, no dust), and one finish is used for every part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from sunsim.config.base import Length, StrictModel


class StopShapeSpec(StrictModel):
    """``[mechanics].stop``: the iris."""

    shape: Literal["annulus", "blades"] = "blades"
    blades: int = Field(default=7, ge=3, le=24)
    thickness: Length = Field(default=0.15, ge=0.0, le=5.0)


class SensorPackageSpec(StrictModel):
    """``[mechanics].sensor_package``: the cover-glass frame and the package floor."""

    window: tuple[Length, Length] = (7.0, 4.4)
    frame_radius: Length = Field(default=6.5, gt=0.0, le=50.0)


class FinishSpec(StrictModel):
    """``[mechanics].finish``: black anodise as diffuse base + rough dielectric film."""

    diffuse: float = Field(default=0.025, ge=0.0, le=1.0, allow_inf_nan=False)
    ior: float = Field(default=1.65, ge=1.0, le=3.0, allow_inf_nan=False)
    alpha: float = Field(default=0.3, ge=0.001, le=1.0, allow_inf_nan=False)


class MechanicsSpec(StrictModel):
    """``[mechanics]``: optional; see the module docstring for the defaults and their sources."""

    ring_clearance: Length = Field(default=0.1, ge=0.0, le=5.0)
    ring_depth: Length = Field(default=1.0, ge=0.0, le=20.0)
    spacer_clearance: Length = Field(default=0.25, ge=0.0, le=10.0)
    stop: StopShapeSpec = Field(default_factory=StopShapeSpec)
    sensor_package: SensorPackageSpec = Field(default_factory=SensorPackageSpec)
    finish: FinishSpec = Field(default_factory=FinishSpec)


def mechanics_of(lens) -> MechanicsSpec:
    """The lens file's ``[mechanics]`` or, if it has none, the documented defaults."""
    spec = getattr(getattr(lens, "spec", None), "mechanics", None)
    return spec if spec is not None else MechanicsSpec()


def finish_bsdf(finish: FinishSpec) -> dict:
    """The Mitsuba BSDF dict of the mechanics' finish (two-sided)."""
    return {"type": "twosided", "bsdf": {"type": "roughplastic", "distribution": "ggx", "alpha": float(finish.alpha),
                                         "int_ior": float(finish.ior), "ext_ior": 1.0, "nonlinear": False,
                                         "diffuse_reflectance": {"type": "rgb", "value": [finish.diffuse] * 3}}}


@dataclass(frozen=True)
class Part:
    """One mechanical part as a triangle mesh (vertices (n, 3) [mm], faces (m, 3))."""

    name: str
    vertices: NDArray[np.float64]
    faces: NDArray[np.uint32]


def sag(c: float, h: float) -> float:
    """Sag [mm] of a sphere of curvature ``c`` [1/mm] at height ``h`` [mm]."""
    return c * h * h / (1.0 + math.sqrt(max(0.0, 1.0 - (c * h) ** 2)))


def annulus(r_in: float, r_out: float, z: float, sectors: int, phi_range: float = 2 * math.pi):
    """Flat ring [mm] between radii ``r_in`` and ``r_out`` at ``z``: (vertices, faces)."""
    closed = phi_range >= 2 * math.pi - 1e-12
    nphi = sectors if closed else sectors + 1
    phi = np.linspace(0.0, phi_range, nphi, endpoint=not closed)
    v = np.concatenate([np.stack([r * np.cos(phi), r * np.sin(phi), np.full(nphi, z)], -1) for r in (r_in, r_out)])
    f = []
    for j in range(sectors):
        a, b = j, (j + 1) % nphi
        f += [(a, nphi + a, nphi + b), (a, nphi + b, b)]
    return v, np.asarray(f, np.uint32)


def tube(radius: float, z0: float, z1: float, sectors: int, phi_range: float = 2 * math.pi, rows: int = 1):
    """Open cylinder [mm] about the axis from ``z0`` to ``z1``: (vertices, faces)."""
    closed = phi_range >= 2 * math.pi - 1e-12
    nphi = sectors if closed else sectors + 1
    phi = np.linspace(0.0, phi_range, nphi, endpoint=not closed)
    zs = np.linspace(z0, z1, rows + 1)
    v = np.array([(radius * math.cos(p), radius * math.sin(p), z) for z in zs for p in phi])
    f = []
    for i in range(rows):
        for j in range(sectors):
            a, b = i * nphi + j, i * nphi + (j + 1) % nphi
            c, d = (i + 1) * nphi + j, (i + 1) * nphi + (j + 1) % nphi
            f += [(a, b, d), (a, d, c)]
    return v, np.asarray(f, np.uint32)


def holed_plate(hole: NDArray[np.float64], r_out: float, z: float, sectors_per_edge: int = 8):
    """A flat plate [mm] at ``z`` from a convex polygonal hole (k, 2), counter-clockwise, out to
    the circle of radius ``r_out``: each hole vertex is joined to the circle along its own ray
    from the centre (so the hole must be star-shaped about the axis)."""
    k = len(hole)
    pts = []
    for e in range(k):  # subdivide each edge so the outer circle is smooth
        a, b = hole[e], hole[(e + 1) % k]
        for s in range(sectors_per_edge):
            pts.append(a + (b - a) * s / sectors_per_edge)
    inner = np.asarray(pts)
    ang = np.arctan2(inner[:, 1], inner[:, 0])
    outer = np.stack([r_out * np.cos(ang), r_out * np.sin(ang)], -1)
    n = len(inner)
    v = np.concatenate([np.c_[inner, np.full(n, z)], np.c_[outer, np.full(n, z)]])
    f = []
    for j in range(n):
        a, b = j, (j + 1) % n
        f += [(a, n + a, n + b), (a, n + b, b)]
    return v, np.asarray(f, np.uint32)


def blade_polygon(radius: float, blades: int) -> NDArray[np.float64]:
    """Vertices (blades, 2) [mm] of the regular polygon with the area of the circle ``radius``."""
    circum = radius * math.sqrt(2 * math.pi / (blades * math.sin(2 * math.pi / blades)))
    ang = np.arange(blades) * 2 * math.pi / blades + math.pi / blades
    return np.stack([circum * np.cos(ang), circum * np.sin(ang)], -1)


def rectangle(w: float, h: float) -> NDArray[np.float64]:
    """Corners (4, 2) [mm] of a centred rectangle, counter-clockwise."""
    return np.array([[w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2], [-w / 2, -h / 2]])


def _box_wall(w: float, h: float, z0: float, z1: float):
    """The four side walls [mm] of a centred rectangular box from z0 to z1."""
    c = rectangle(w, h)
    v, f = [], []
    for e in range(4):
        a, b = c[e], c[(e + 1) % 4]
        base = len(v)
        v += [(*a, z0), (*b, z0), (*b, z1), (*a, z1)]
        f += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.asarray(v, np.float64), np.asarray(f, np.uint32)


def lens_parts(lens, stop_radius_mm: float, spec: MechanicsSpec | None = None, *, sectors: int = 192) -> list[Part]:
    """Every mechanical part of ``lens`` (a :class:`~sunsim.optics.lens.LensModel`) with the
    iris at ``stop_radius_mm`` [mm], as meshes (see the module docstring)."""
    spec = spec or mechanics_of(lens)
    s = lens.surfaces
    stop, sensor = lens.stop_index, lens.sensor_index
    cover = lens.cover_glass_indices
    rear = lens.rear_lens_index
    rb = float(lens.barrel.inner_radius)
    edge = [x.z_mm + sag(x.curvature, x.semi_aperture_mm) for x in s]
    parts: list[Part] = []
    # Front and rear retaining rings.
    r0 = s[0].semi_aperture_mm + spec.ring_clearance
    zf = min(edge[0], s[0].z_mm) - spec.ring_depth
    parts.append(Part("front_ring", *tube(r0, zf, edge[0], sectors)))
    parts.append(Part("front_face", *annulus(r0, rb + 1.0, zf, sectors)))
    rr = s[rear].semi_aperture_mm + spec.ring_clearance
    parts.append(Part("rear_ring", *tube(rr, edge[rear], max(edge[rear], s[rear].z_mm) + spec.ring_depth, sectors)))
    parts.append(Part("rear_face", *annulus(rr, rb, max(edge[rear], s[rear].z_mm) + spec.ring_depth, sectors)))
    # Seats at every lens / cover-glass surface.
    for k in range(sensor):
        if k != stop and s[k].semi_aperture_mm < rb:
            parts.append(Part(f"seat_{k}", *annulus(s[k].semi_aperture_mm, rb, edge[k], sectors)))
    # Spacers in the air gaps of the lens (the stop's gap bridged over).
    lens_k = [k for k in range(rear + 1) if k != stop]
    for a, b in zip(lens_k[:-1], lens_k[1:]):
        if abs(float(s[a].glass.n(lens.design_wavelength_nm)) - 1.0) > 1e-9:
            continue  # glass between a and b: an element, not a gap
        r = max(s[a].semi_aperture_mm, s[b].semi_aperture_mm) + spec.spacer_clearance
        if r < rb:
            parts.append(Part(f"spacer_{a}_{b}", *tube(r, edge[a], edge[b], sectors, rows=4)))
    # Iris.
    zs = s[stop].z_mm
    r_bore = max(s[stop - 1].semi_aperture_mm, s[stop + 1].semi_aperture_mm) + spec.spacer_clearance
    blades = spec.stop.blades if spec.stop.shape == "blades" else 96
    hole = blade_polygon(stop_radius_mm, blades)
    half = spec.stop.thickness / 2
    for name, z in (("iris_front", zs - half), ("iris_rear", zs + half)) if half > 0 else (("iris", zs),):
        parts.append(Part(name, *holed_plate(hole, min(r_bore, rb), z, max(2, 192 // blades))))
    # Sensor package.
    w, h = spec.sensor_package.window
    zc0, zc1 = s[cover[0]].z_mm, s[cover[1]].z_mm
    fr = float(spec.sensor_package.frame_radius)
    parts.append(Part("package_frame", *holed_plate(rectangle(w, h), max(fr, rb), zc0 - 1e-3, 16)))
    parts.append(Part("package_wall", *_box_wall(w, h, zc1 + 1e-3, s[sensor].z_mm - 1e-3)))
    parts.append(Part("package_floor", *annulus(s[sensor].semi_aperture_mm, max(fr, rb), s[sensor].z_mm + 1e-3, sectors)))
    return parts
