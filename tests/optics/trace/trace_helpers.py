"""Helpers of the tracer tests (importable: conftest puts this folder on sys.path)."""

from __future__ import annotations

import numpy as np


def camera_sun(fx_deg: float, fy_deg: float = 0.0) -> np.ndarray:
    """Camera-frame unit sun vector at pinhole field angles (tan-plane) [deg]."""
    s = np.array([np.tan(np.radians(fx_deg)), np.tan(np.radians(fy_deg)), 1.0])
    return s / np.linalg.norm(s)


def reference_trace(lens, stop_radius: float, direction: np.ndarray, n: int = 96, wavelength: float | None = None):
    """An independent sequential real-ray trace in plain numpy (float64), for comparison.

    Spheres by their centres (z_vertex + R), Snell's law through the angle of incidence and a
    rotation in the plane of incidence; hard apertures. Returns landing x, y [mm] on the sensor
    plane of the rays that get there.
    """
    lam = lens.design_wavelength_nm if wavelength is None else wavelength
    rb = lens.barrel.inner_radius
    u = -rb + (np.arange(n) + 0.5) * 2 * rb / n
    uu, vv = np.meshgrid(u, u)
    keep = uu**2 + vv**2 <= rb**2
    pos = np.stack([uu[keep], vv[keep], np.full(keep.sum(), -1e-3)], -1)
    d = np.tile(np.asarray(direction, float), (len(pos), 1))
    alive = np.ones(len(pos), bool)
    n_prev = 1.0
    for k, s in enumerate(lens.surfaces):
        if np.isinf(s.radius_mm):
            t = (s.z_mm - pos[:, 2]) / d[:, 2]
            hit = pos + t[:, None] * d
            normal = np.tile([0.0, 0.0, -1.0], (len(pos), 1))
        else:
            centre = np.array([0.0, 0.0, s.z_mm + s.radius_mm])
            oc = pos - centre
            b = np.sum(oc * d, axis=1)
            c = np.sum(oc * oc, axis=1) - s.radius_mm**2
            disc = b * b - c
            alive &= disc >= 0
            sq = np.sqrt(np.maximum(disc, 0))
            # the intersection nearer the vertex: for R > 0 the first one, for R < 0 the second
            t = -b - sq if s.radius_mm > 0 else -b + sq
            hit = pos + t[:, None] * d
            normal = (hit - centre) / s.radius_mm  # unit, towards -z at the vertex for either sign
        r = np.hypot(hit[:, 0], hit[:, 1])
        radius = stop_radius if k == lens.stop_index else s.semi_aperture_mm
        alive &= r <= radius
        pos = hit
        if s.is_sensor:
            break
        n_next = float(s.glass.n(lam))
        cos_i = -np.sum(normal * d, axis=1)
        sin_i = np.sqrt(np.maximum(0, 1 - cos_i**2))
        sin_t = n_prev / n_next * sin_i
        alive &= sin_t < 1
        cos_t = np.sqrt(np.maximum(0, 1 - sin_t**2))
        # Tangential unit vector in the plane of incidence, then the refracted direction.
        tang = d + cos_i[:, None] * normal
        tn = np.linalg.norm(tang, axis=1, keepdims=True)
        tang = np.where(tn > 1e-15, tang / np.where(tn > 1e-15, tn, 1), 0.0)
        d = sin_t[:, None] * tang - cos_t[:, None] * normal
        n_prev = n_next
    return pos[alive, 0], pos[alive, 1]
