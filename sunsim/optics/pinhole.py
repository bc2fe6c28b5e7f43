"""Toy optics for comparisons: an ideal pinhole image of the sun disk, and the direct path alone.

What a v2e user feeds a simulator is an ideal video of the Sun: a uniformly bright disk, no
lens ghosts, no stray light. :class:`PinholeSun` draws it on a :class:`~sunsim.optics.render.Renderer`'s
grid — the disk of radius R = f·tan(α_sun) [px] centred on the camera's projection of the sun
vector, anti-aliased by its linear pixel-coverage ramp, blurred by a Gaussian PSF of σ — with
the direct path's flux: E_disk = τ · E_beam · cos θ · (D/2)² / R² [W/m²] (D the entrance pupil
f/N, θ the field angle), the transmission τ taken from the traced direct path
(:func:`direct_transmission`). :class:`DirectOnly` is the renderer's own direct image alone
(aberration blur, vignetting, coating transmission), without ghosts or scatter.

Physics shortcuts (named in the README's model limits for the v2e-style comparison): the pinhole
disk has no limb darkening, no aberrations and a Gaussian PSF; τ is calibrated once per run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sunsim.core.geometry import binned_coordinate
from sunsim.optics.trace.images import compose


class PinholeSun:
    """Ideal pinhole image of the sun disk, Gaussian-blurred, on a renderer's grid (see the module
    docstring); ``sigma_grid_px`` is the PSF σ in grid pixels, ``transmission`` τ (dimensionless)."""

    def __init__(self, renderer: Any, sigma_grid_px: float, transmission: float):
        scene = renderer.scene
        self.renderer, self.camera, self.grid = renderer, scene.camera, renderer.grid
        self.scale = self.grid.width / self.camera.width
        self.radius = self.camera.focal_px * self.scale * math.tan(renderer.alpha_rad)
        """Disk radius on the grid [px]."""
        pupil_r_mm = 0.5 * self.camera.focal_length_mm / renderer.f_number
        r_mm = self.radius * self.grid.pitch_mm
        self.level = transmission * (pupil_r_mm / r_mm) ** 2
        """Disk irradiance per beam irradiance and cos θ (dimensionless)."""
        self.sigma = float(sigma_grid_px)
        half = int(math.ceil(4 * self.sigma)) if self.sigma > 0 else 0
        k = np.exp(-0.5 * (np.arange(-half, half + 1) / max(self.sigma, 1e-12)) ** 2)
        self.kernel = k / k.sum()
        self.pad = half + 2

    def image(self, sun: NDArray[np.float64], beam_w_m2: float) -> NDArray[np.float32]:
        """Sensor irradiance [W/m²] for a camera-frame sun vector and beam irradiance [W/m²]."""
        g = self.grid
        out = np.zeros((g.height, g.width), dtype=np.float32)
        sun = np.asarray(sun, dtype=np.float64) / np.linalg.norm(sun)
        if sun[2] <= 0:
            return out
        x, y = self.camera.project(sun)
        xc, yc = binned_coordinate(float(x), self.scale), binned_coordinate(float(y), self.scale)
        reach = self.radius + self.pad
        x0, x1 = max(0, math.floor(xc - reach)), min(g.width, math.ceil(xc + reach) + 1)
        y0, y1 = max(0, math.floor(yc - reach)), min(g.height, math.ceil(yc + reach) + 1)
        if x0 >= x1 or y0 >= y1:
            return out
        # work on a window padded by the kernel so that the blur near the sensor edge is right
        h = self.kernel.size // 2
        xs = np.arange(x0 - h, x1 + h, dtype=np.float64)
        ys = np.arange(y0 - h, y1 + h, dtype=np.float64)
        d = np.hypot(xs[None, :] - xc, ys[:, None] - yc)
        disk = np.clip(self.radius - d + 0.5, 0.0, 1.0)  # linear coverage ramp: continuous in (xc, yc)
        if h:
            disk = np.apply_along_axis(np.convolve, 1, disk, self.kernel, mode="same")
            disk = np.apply_along_axis(np.convolve, 0, disk, self.kernel, mode="same")
            disk = disk[h:-h, h:-h]
        out[y0:y1, x0:x1] = disk * (self.level * beam_w_m2 * sun[2])
        return out

    def __call__(self, t: float) -> NDArray[np.float32]:
        rig = self.renderer.rig
        return self.image(np.asarray(rig.sun_vector(float(t)), dtype=np.float64), float(rig.irradiance(float(t))))


class DirectOnly:
    """The renderer's direct path alone at scene time t [s] → (H, W) float32 irradiance [W/m²]."""

    def __init__(self, renderer: Any):
        self.renderer = renderer

    def __call__(self, t: float) -> NDArray[np.float32]:
        placed = [p for p in self.renderer.placed_at(float(t)) if p.image.kind == "direct"]
        return compose([p.image for p in placed], self.renderer.grid, [p.shift for p in placed],
                       [p.weight for p in placed])


def direct_transmission(renderer: Any, t: float) -> float:
    """Fraction τ of the beam power entering the pupil that the direct path puts on the grid at
    scene time ``t`` [s] (dimensionless; flux of ``direct`` / (E_beam · cos θ · π (D/2)²))."""
    res = renderer.irradiance_at(float(t))
    g = renderer.grid
    flux = float(np.sum(res.direct, dtype=np.float64)) * (g.pitch_mm * 1e-3) ** 2  # W
    pupil_r_m = 0.5e-3 * renderer.scene.camera.focal_length_mm / renderer.f_number
    sun = res.sun_vector / np.linalg.norm(res.sun_vector)
    entering = res.irradiance_w_m2 * max(float(sun[2]), 0.0) * math.pi * pupil_r_m**2
    return flux / entering if entering > 0 else 0.0
