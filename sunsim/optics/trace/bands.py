"""Wavelength bands of the renderer: each band is traced at one wavelength and carries its
share of the sun simulator's irradiance.

Physics shortcut (README "Model limits"): inside a band the glass index and the coating
reflectance are taken at one representative wavelength, the irradiance-weighted mean
wavelength of the band; the band's power is the spectrum's integral over the band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sunsim.core.spectrum import Spectrum

DEFAULT_BAND_EDGES_NM: tuple[float, ...] = (400.0, 550.0, 700.0, 1000.0)
"""Default band edges [nm]: the silicon event sensor's useful range in three bands."""


@dataclass(frozen=True)
class Bands:
    """Wavelength bands.

    Attributes
    ----------
    edges_nm:
        Band edges [nm], increasing (``len(centres_nm) + 1`` values).
    centres_nm:
        Wavelength [nm] at which each band is traced.
    fractions:
        Each band's share of the *broadband* irradiance (dimensionless; they sum to the
        fraction of the spectrum inside ``edges_nm[0]..edges_nm[-1]``).
    """

    edges_nm: tuple[float, ...]
    centres_nm: tuple[float, ...]
    fractions: tuple[float, ...]

    @property
    def count(self) -> int:
        """Number of bands."""
        return len(self.centres_nm)

    @property
    def in_band_fraction(self) -> float:
        """Fraction of the broadband irradiance inside all bands together."""
        return float(sum(self.fractions))

    @classmethod
    def from_spectrum(cls, spectrum: Spectrum, edges_nm: tuple[float, ...] | list[float] = DEFAULT_BAND_EDGES_NM) -> Bands:
        """Bands between ``edges_nm`` [nm] weighted by ``spectrum`` (W m⁻² nm⁻¹).

        The centre of a band is its irradiance-weighted mean wavelength; its fraction is the
        band irradiance over the spectrum's broadband total.
        """
        edges = np.asarray(edges_nm, dtype=np.float64)
        band_e = spectrum.band_irradiance(edges)
        centres = []
        for lo, hi, e in zip(edges[:-1], edges[1:], band_e):
            lam = np.linspace(lo, hi, 201)
            s = spectrum(lam)
            centres.append(float(np.trapezoid(s * lam, lam) / np.trapezoid(s, lam)) if e > 0 else 0.5 * (lo + hi))
        return cls(tuple(float(x) for x in edges), tuple(centres), tuple(float(x) for x in band_e / spectrum.total_irradiance))

    @classmethod
    def single(cls, wavelength_nm: float) -> Bands:
        """One band at ``wavelength_nm`` [nm] carrying the whole irradiance (for tests and checks)."""
        return cls((wavelength_nm - 0.5, wavelength_nm + 0.5), (float(wavelength_nm),), (1.0,))
