"""Photoconversion: sensor-plane irradiance [W/m²] → photocurrent [A], with dark current and saturation.

The optics stage delivers a *broadband* irradiance image (W/m², integrated over the source
spectrum). A pixel turns it into a photocurrent

    I = E · A_pix · FF · R_eff + I_dark,     A_pix = pitch²,

where ``R_eff`` [A/W] is the quantum efficiency weighted by the photon flux of the source spectrum
(:func:`effective_responsivity`). Above ``I_sat`` the photoreceptor stops responding
(:func:`clipped_photocurrent`): that is the "black sun" of the Sun-E recordings.

Helpers for the black sun: :func:`image_irradiance` (on-axis image irradiance of a disk source
through an f/N lens, ∝ 1/N²), :func:`sun_spot_image` (a disk with a Gaussian-blurred edge) and
:func:`black_sun_radius` (equivalent radius of the saturated area of an image).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erfc, erfcinv

from sunsim.core.spectrum import Spectrum

PLANCK_H = 6.62607015e-34
"""Planck constant [J s] (exact, SI 2019)."""
LIGHT_C = 299792458.0
"""Speed of light [m/s] (exact)."""
ELEMENTARY_Q = 1.602176634e-19
"""Elementary charge [C] (exact, SI 2019)."""


def effective_responsivity(wavelength_nm: np.ndarray, qe: np.ndarray, spectrum: Spectrum) -> float:
    """Broadband responsivity R_eff [A/W] of a detector with quantum efficiency ``qe`` under ``spectrum``.

    R_eff = ∫ QE(λ) · qλ/(hc) · S(λ) dλ / S_total, with S the spectral irradiance [W m⁻² nm⁻¹],
    S_total the broadband total the irradiance image stands for [W/m²] and the QE curve
    linearly interpolated on the spectrum's grid (0 outside ``wavelength_nm``). Multiply by a
    broadband irradiance [W/m²] and an area [m²] to get a current [A].
    """
    wl = np.asarray(spectrum.wavelength_nm, dtype=np.float64)
    q = np.interp(wl, np.asarray(wavelength_nm, dtype=np.float64), np.asarray(qe, dtype=np.float64), left=0.0, right=0.0)
    amps_per_watt = q * ELEMENTARY_Q * wl * 1e-9 / (PLANCK_H * LIGHT_C)
    return float(np.trapezoid(amps_per_watt * spectrum.spectral_irradiance, wl) / spectrum.total_irradiance)


def irradiance_gain(pixel_pitch_m: float, fill_factor: float, responsivity_a_w: float) -> float:
    """Photocurrent per unit irradiance of one pixel [A per W/m²]: pitch² [m²] · FF · R_eff [A/W]."""
    return pixel_pitch_m**2 * fill_factor * responsivity_a_w


def photocurrent(irradiance_w_m2: np.ndarray, gain_a_per_w_m2: float, dark_current_a: float) -> np.ndarray:
    """Photocurrent [A] of each pixel: E [W/m²] · gain [A/(W/m²)] + I_dark [A] (float64, unclipped)."""
    return np.asarray(irradiance_w_m2, dtype=np.float64) * gain_a_per_w_m2 + dark_current_a


def clipped_photocurrent(current_a: np.ndarray, saturation_current_a: float) -> tuple[np.ndarray, np.ndarray]:
    """The photoreceptor's effective current min(I, I_sat) [A] and the saturated mask (I ≥ I_sat)."""
    current_a = np.asarray(current_a, dtype=np.float64)
    return np.minimum(current_a, saturation_current_a), current_a >= saturation_current_a


def image_irradiance(source_irradiance_w_m2: float, angular_radius_rad: float, f_number: float, transmission: float = 1.0) -> float:
    """On-axis image irradiance [W/m²] of a uniform disk source seen through an f/N lens.

    The source radiance is L = E_src / (π sin²θ) for a disk of angular radius θ giving E_src at
    the pupil; an aberration-free lens of working f-number N images it with E = T π L / (4 N²)
    (paraxial, on axis, no cos⁴ fall-off), i.e. E = T E_src / (4 N² sin²θ) — ∝ 1/N².
    """
    if f_number <= 0 or angular_radius_rad <= 0:
        raise ValueError("f_number and angular_radius_rad must be > 0")
    return transmission * source_irradiance_w_m2 / (4.0 * f_number**2 * math.sin(angular_radius_rad) ** 2)


def sun_spot_image(
    shape: tuple[int, int],
    center_xy: tuple[float, float],
    radius_px: float,
    blur_px: float,
    peak_w_m2: float,
    background_w_m2: float = 0.0,
) -> np.ndarray:
    """A sun spot: a uniform disk [W/m²] whose edge is blurred by a Gaussian PSF of σ = ``blur_px``.

    Radial profile E(r) = bg + peak · ½ erfc((r − R) / (√2 σ)) (the 1-D edge approximation of a
    disk convolved with a Gaussian, good for R ≫ σ). Returns float32 (H, W); pixel centres at
    integer coordinates, x = column, y = row.
    """
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w]
    r = np.hypot(xx - center_xy[0], yy - center_xy[1])
    if blur_px > 0:
        profile = 0.5 * erfc((r - radius_px) / (math.sqrt(2.0) * blur_px))
    else:
        profile = (r <= radius_px).astype(np.float64)
    return (background_w_m2 + peak_w_m2 * profile).astype(np.float32)


def saturation_irradiance(gain_a_per_w_m2: float, dark_current_a: float, saturation_current_a: float) -> float:
    """Irradiance [W/m²] at which a pixel saturates: (I_sat − I_dark) / gain."""
    return (saturation_current_a - dark_current_a) / gain_a_per_w_m2


def black_sun_radius(image_w_m2: np.ndarray, saturation_irradiance_w_m2: float) -> float:
    """Equivalent radius [px] of the saturated area of an image: √(n_saturated / π)."""
    n = int(np.count_nonzero(np.asarray(image_w_m2) >= saturation_irradiance_w_m2))
    return math.sqrt(n / math.pi)


def black_sun_radius_analytic(radius_px: float, blur_px: float, peak_w_m2: float, saturation_irradiance_w_m2: float, background_w_m2: float = 0.0) -> float:
    """Radius [px] where the blurred-disk profile of :func:`sun_spot_image` reaches saturation.

    Solves bg + peak · ½ erfc((r − R)/(√2 σ)) = E_sat: r = R + √2 σ erfc⁻¹(2 (E_sat − bg)/peak);
    0 when the peak stays below saturation. Grows with the peak (∝ 1/N²), so it shrinks with f/#.
    """
    frac = (saturation_irradiance_w_m2 - background_w_m2) / peak_w_m2
    if frac >= 1.0:
        return 0.0
    if frac <= 0.0:
        return math.inf
    return max(0.0, radius_px + math.sqrt(2.0) * blur_px * float(erfcinv(2.0 * frac)))
