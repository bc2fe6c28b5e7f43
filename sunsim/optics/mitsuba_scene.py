"""The lens as a Mitsuba 3 scene: the geometry description used for pictures and checks.

:func:`scene_dict` builds a ``mi.load_dict`` dictionary from a
:class:`~sunsim.optics.lens.LensModel`: every lens surface as a triangulated spherical cap
(Mitsuba has no spherical-cap shape), the element rims and retaining rings, the aperture stop
(an annulus), the barrel (an open cylinder), the sensor cover glass and the sensor (a
rectangle). Coordinates are the tracer's lens frame in mm: z along the optical axis towards the
sensor, first vertex at z = 0 (:mod:`sunsim.optics.trace.sampling`).

The tracer (:mod:`sunsim.optics.trace.kernel`) intersects the caps analytically; the meshes
approximate them to :func:`cap_tolerance_mm`, which the tests check with ``scene.ray_intersect``.
Shape ids are ``surface_<k>``, ``rim_<k>``, ``stop``, ``barrel``, ``sensor`` (``scene.shapes()``
is not in dict order: look shapes up by ``shape.id()``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sunsim.backend import mitsuba
from sunsim.optics.mechanics import tube

SENSOR_SIZE_MM = (6.221, 3.499)
"""Active area of the IMX636 [mm] (1280 × 720 × 4.86 µm), drawn as the sensor rectangle."""


def _sag(c: float, h: NDArray[np.float64]) -> NDArray[np.float64]:
    return c * h * h / (1.0 + np.sqrt(np.maximum(0.0, 1.0 - (c * h) ** 2)))


def cap_intersect(c: float, z0: float, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Analytic hit points (n, 3) [mm] of rays ``o + t d`` with the vertex-side cap of the sphere
    of curvature ``c`` [1/mm] through (0, 0, ``z0``) — the tracer's formula, in numpy float64
    (NaN where the ray misses)."""
    o = np.asarray(o, np.float64).copy()
    d = np.asarray(d, np.float64)
    o[:, 2] -= z0
    b = c * np.sum(o * d, axis=1) - d[:, 2]
    cc = c * np.sum(o * o, axis=1) - 2.0 * o[:, 2]
    disc = b * b - c * cc
    with np.errstate(invalid="ignore", divide="ignore"):
        t = cc / (-b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), -b))
    t = np.where(disc >= 0, t, np.nan)
    p = o + t[:, None] * d
    p[:, 2] += z0
    return p


def _polar_grid(r_in: float, r_out: float, rings: int, sectors: int, phi_range: float):
    """Vertices (r, φ) of a polar grid and its triangles; r_in = 0 gives a centre fan."""
    closed = phi_range >= 2 * math.pi - 1e-12
    nphi = sectors if closed else sectors + 1
    phis = np.linspace(0.0, phi_range, sectors, endpoint=False) if closed else np.linspace(0.0, phi_range, nphi)
    radii = np.linspace(r_in, r_out, rings + 1)
    start = 1 if r_in == 0 else 0
    rr = [np.array([0.0])] if r_in == 0 else []
    pp = [np.array([0.0])] if r_in == 0 else []
    for r in radii[start:]:
        rr.append(np.full(nphi, r))
        pp.append(phis)
    r_all, p_all = np.concatenate(rr), np.concatenate(pp)
    faces = []

    def ring(i: int) -> int:  # first vertex of ring i (i counted in radii[start:])
        return (1 if r_in == 0 else 0) + i * nphi

    nseg = sectors if closed else sectors
    if r_in == 0:
        for j in range(nseg):
            faces.append((0, ring(0) + j, ring(0) + (j + 1) % nphi))
    for i in range(len(radii) - start - 1):
        for j in range(nseg):
            a, b = ring(i) + j, ring(i) + (j + 1) % nphi
            c, d = ring(i + 1) + j, ring(i + 1) + (j + 1) % nphi
            faces.append((a, c, d))
            faces.append((a, d, b))
    return r_all, p_all, np.asarray(faces, dtype=np.uint32)


def _mesh(name: str, v: NDArray[np.float64], f: NDArray[np.uint32], normals: NDArray[np.float64] | None, bsdf: dict):
    mi = mitsuba()
    import drjit as dr

    m = mi.Mesh(name, len(v), len(f), has_vertex_normals=normals is not None, props=mi.Properties())
    params = mi.traverse(m)
    params["vertex_positions"] = dr.ravel(mi.Point3f(*(np.ascontiguousarray(v[:, i], np.float32) for i in range(3))))
    params["faces"] = dr.ravel(mi.Vector3u(*(np.ascontiguousarray(f[:, i], np.uint32) for i in range(3))))
    if normals is not None:
        params["vertex_normals"] = dr.ravel(mi.Normal3f(*(np.ascontiguousarray(normals[:, i], np.float32) for i in range(3))))
    params.update()
    m.set_bsdf(mi.load_dict(bsdf))
    return m


def cap_geometry(c: float, z0: float, semi_aperture: float, rings: int, sectors: int, phi_range: float = 2 * math.pi):
    """Vertices, triangles and unit normals (towards −z) of a spherical cap [mm]."""
    r, p, f = _polar_grid(0.0, semi_aperture, rings, sectors, phi_range)
    x, y = r * np.cos(p), r * np.sin(p)
    z = z0 + _sag(c, r)
    v = np.stack([x, y, z], -1)
    n = np.stack([c * x, c * y, c * (z - z0) - 1.0], -1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return v, f[:, ::-1].copy(), n  # winding reversed: geometric normals towards −z too


def cap_tolerance_mm(c: float, semi_aperture: float, rings: int, sectors: int) -> float:
    """Largest distance [mm] between a cap mesh and the true sphere (chord sagitta h²/8R of the
    longest triangle edge, which for a cap is a ring segment or a diagonal)."""
    if c == 0:
        return 1e-6
    dr_ = semi_aperture / rings
    ds = 2 * math.pi * semi_aperture / sectors
    h = math.hypot(dr_, ds)
    return h * h * abs(c) / 8.0 * 1.5 + 1e-5


def _annulus(r_in: float, r_out: float, z: float, sectors: int, phi_range: float):
    r, p, f = _polar_grid(r_in, r_out, 1, sectors, phi_range)
    return np.stack([r * np.cos(p), r * np.sin(p), np.full(r.shape, z)], -1), f


def half_mesh(v: NDArray[np.float64], f: NDArray[np.uint32]) -> tuple[NDArray[np.float64], NDArray[np.uint32]]:
    """The triangles of a mesh with every vertex at y ≥ 0 (a cut-away of a closed part)."""
    keep = np.all(v[f][:, :, 1] >= -1e-9, axis=1)
    return v, f[keep]


def mechanics_shapes(lens, stop_radius_mm: float, spec=None, *, sectors: int = 192, cutaway: bool = False) -> dict:
    """Mesh shapes ``mech_<part>`` of the lens mechanics (:func:`sunsim.optics.mechanics.lens_parts`)
    with the finish's BSDF (``spec``: a :class:`~sunsim.optics.mechanics.MechanicsSpec`, default the
    lens file's or the documented defaults)."""
    from sunsim.optics.mechanics import finish_bsdf, lens_parts, mechanics_of

    spec = spec or mechanics_of(lens)
    bsdf = finish_bsdf(spec.finish)
    out = {}
    for part in lens_parts(lens, stop_radius_mm, spec, sectors=sectors):
        v, f = half_mesh(part.vertices, part.faces) if cutaway else (part.vertices, part.faces)
        if len(f):
            out[f"mech_{part.name}"] = _mesh(f"mech_{part.name}", v, f, None, bsdf)
    return out


def scene_dict(lens, stop_radius_mm: float | None = None, *, rings: int = 48, sectors: int = 192,
               cutaway: bool = False, camera: dict | None = None, lights: bool = True, glass_tint: float = 0.0,
               mechanics=None) -> dict:
    """A Mitsuba scene dict of ``lens`` (a :class:`~sunsim.optics.lens.LensModel`).

    Parameters
    ----------
    stop_radius_mm:
        Iris opening [mm] (default: fully open).
    rings, sectors:
        Cap triangulation (radial rings × azimuthal sectors); see :func:`cap_tolerance_mm`.
    cutaway:
        Keep only the half y ≥ 0 of every part (a cut-away view of the interior).
    camera:
        An optional sensor (Mitsuba camera) dict for pictures.
    lights:
        Add a dim environment and an area light for pictures.
    glass_tint:
        Blend weight (0..1) of a light-blue diffuse layer on the glass surfaces (pictures only;
        0 = clear dielectric interfaces with the design-wavelength indices).
    mechanics:
        None: the fast tracer's mount (a black rim from each clear aperture to the barrel, an
        annular stop, the barrel). True or a :class:`~sunsim.optics.mechanics.MechanicsSpec`:
        the lens mechanics instead (rings, seats, spacers, iris, sensor package; shapes
        ``mech_<part>``) and the barrel.
    """
    phi = math.pi if cutaway else 2 * math.pi
    surfaces = lens.surfaces
    stop = lens.stop_index
    r_stop = lens.max_stop_radius_mm if stop_radius_mm is None else float(stop_radius_mm)
    rb = lens.barrel.inner_radius
    black = {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.03, 0.03, 0.035]}}}
    out: dict = {"type": "scene"}
    for k, s in enumerate(surfaces[:-1]):
        if k == stop:
            continue
        n_before = float(lens.medium_before(k).n(lens.design_wavelength_nm))
        n_after = float(s.glass.n(lens.design_wavelength_nm))
        v, f, n = cap_geometry(s.curvature, s.z_mm, s.semi_aperture_mm, rings, sectors, phi)
        bsdf = {"type": "dielectric", "int_ior": n_after, "ext_ior": n_before}
        if glass_tint > 0:  # pictures: make the glass visible against the dark barrel
            bsdf = {"type": "blendbsdf", "weight": glass_tint, "bsdf_0": bsdf,
                    "bsdf_1": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.45, 0.65, 0.9]}}}}
        out[f"surface_{k}"] = _mesh(f"surface_{k}", v, f, n, bsdf)
        if mechanics is not None and mechanics is not False:
            continue
        # Rim / retaining ring: from the clear aperture out to the barrel, at the cap's edge.
        z_edge = s.z_mm + float(_sag(s.curvature, np.array(s.semi_aperture_mm)))
        if rb > s.semi_aperture_mm:
            va, fa = _annulus(s.semi_aperture_mm, rb, z_edge, sectors, phi)
            out[f"rim_{k}"] = _mesh(f"rim_{k}", va, fa, None, black)
    if mechanics is not None and mechanics is not False:
        out.update(mechanics_shapes(lens, r_stop, None if mechanics is True else mechanics, sectors=sectors,
                                    cutaway=cutaway))
    else:
        s = surfaces[stop]
        va, fa = _annulus(r_stop, rb, s.z_mm, sectors, phi)
        out["stop"] = _mesh("stop", va, fa, None, black)
    z_end = surfaces[lens.cover_glass_indices[0]].z_mm
    vt, ft = tube(rb, 0.0, z_end, sectors, phi, rows=8)
    out["barrel"] = _mesh("barrel", vt, ft, None, {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.12, 0.12, 0.13]}}})
    w, h = SENSOR_SIZE_MM
    out["sensor"] = {
        "type": "rectangle", "id": "sensor",
        "to_world": mitsuba().ScalarTransform4f().translate([0.0, 0.0, lens.sensor_z_mm]).scale([w / 2, h / 2, 1.0]),
        "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.15, 0.35, 0.25]}},
    }
    if lights:
        out["environment"] = {"type": "constant", "radiance": {"type": "rgb", "value": [0.25, 0.25, 0.28]}}
        out["lamp"] = {
            "type": "rectangle",
            "to_world": mitsuba().ScalarTransform4f().look_at(origin=[-70.0, -80.0, -30.0], target=[0.0, 0.0, 25.0], up=[0, 0, 1]).scale(25.0),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [6.0, 6.0, 5.5]}},
        }
    if camera is not None:
        out["camera"] = camera
    return out


def perspective_camera(width: int = 960, height: int = 540, spp: int = 64, *, origin=(-45.0, -105.0, 2.0),
                       target=(0.0, 0.0, 27.0), fov_deg: float = 36.0) -> dict:
    """A perspective camera dict looking at the lens from the side (a cut-away view)."""
    mi = mitsuba()
    return {
        "type": "perspective", "fov": fov_deg,
        "to_world": mi.ScalarTransform4f().look_at(origin=list(origin), target=list(target), up=[-1, 0, 0]),
        "sampler": {"type": "independent", "sample_count": spp},
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "gaussian"}},
    }


def render_picture(lens, path: str | Path, stop_radius_mm: float | None = None, *, width: int = 960, height: int = 540,
                   spp: int = 64, max_depth: int = 12) -> Path:
    """Render a cut-away perspective picture of ``lens`` with Mitsuba's path tracer to ``path`` (PNG)."""
    mi = mitsuba()
    d = scene_dict(lens, stop_radius_mm, cutaway=True, camera=perspective_camera(width, height, spp), glass_tint=0.35)
    d["integrator"] = {"type": "path", "max_depth": max_depth}
    scene = mi.load_dict(d)
    img = mi.render(scene)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mi.util.write_bitmap(str(path), img, write_async=False)  # 8-bit sRGB PNG
    return path
