"""Spectral irradiance tables of the sun simulator (wavelength [nm] vs W m⁻² nm⁻¹).

The built-in ``am0`` table is the ASTM G173-03 extraterrestrial spectrum (5 nm bins, 280-4000 nm),
normalised to its stated total of 1366.1 W/m²; :meth:`Spectrum.scaled_to` rescales it to a
simulator setting (1 solar constant = 1361 W/m²). A user table is a CSV of two columns
(wavelength nm, spectral irradiance W/m²/nm), ``#`` comments allowed; a comment line
``# total_irradiance_W_m2 = X`` states the total it represents (default: its own integral).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from sunsim.core.errors import SunsimError

BUILTIN_SPECTRA = {"am0": "am0.csv"}
"""Built-in spectrum names → files in ``sunsim/data/spectra``."""

_TOTAL = re.compile(r"#\s*total_irradiance_W_m2\s*=\s*([0-9.eE+-]+)")


@dataclass(frozen=True)
class Spectrum:
    """A tabulated spectrum: ``spectral_irradiance`` [W m⁻² nm⁻¹] at ``wavelength_nm``.

    ``total_irradiance`` [W/m²] is the broadband irradiance the table stands for (it can exceed
    the table's own integral when the table is truncated in wavelength).
    """

    wavelength_nm: np.ndarray
    spectral_irradiance: np.ndarray
    total_irradiance: float

    @property
    def in_band_irradiance(self) -> float:
        """Integral of the table over its wavelength range [W/m²]."""
        return float(np.trapezoid(self.spectral_irradiance, self.wavelength_nm))

    def scaled_to(self, total_w_m2: float) -> Spectrum:
        """The same shape scaled so that its broadband total is ``total_w_m2`` [W/m²]."""
        k = total_w_m2 / self.total_irradiance
        return Spectrum(self.wavelength_nm, self.spectral_irradiance * k, total_w_m2)

    def __call__(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        """Spectral irradiance [W m⁻² nm⁻¹] at the given wavelengths (0 outside the table)."""
        return np.interp(wavelength_nm, self.wavelength_nm, self.spectral_irradiance, left=0.0, right=0.0)

    def band_irradiance(self, edges_nm: np.ndarray) -> np.ndarray:
        """Irradiance [W/m²] in each band between consecutive ``edges_nm`` (energy preserving)."""
        edges = np.asarray(edges_nm, dtype=np.float64)
        if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ValueError("band edges must be an increasing 1-D array of at least two wavelengths")
        wl, s = self.wavelength_nm, self.spectral_irradiance
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(wl))])
        return np.diff(np.interp(edges, wl, cumulative))


def read_spectrum_csv(path: str | Path) -> Spectrum:
    """Read a two-column spectrum CSV (see module docstring); malformed tables raise SunsimError."""
    path = Path(path)
    text = path.read_text()
    total = None
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _TOTAL.match(stripped)
            if match:
                total = float(match.group(1))
            continue
        fields = [f.strip() for f in stripped.split(",")]
        try:
            rows.append((float(fields[0]), float(fields[1])))
        except (ValueError, IndexError):
            if rows:
                raise SunsimError(f"{path}:{lineno}: expected 'wavelength_nm, W/m^2/nm', got {line!r}") from None
            continue  # a header row
    if len(rows) < 2:
        raise SunsimError(f"{path}: a spectrum needs at least two rows of 'wavelength_nm, W/m^2/nm'")
    wl, s = (np.array(col) for col in zip(*rows))
    if np.any(np.diff(wl) <= 0):
        raise SunsimError(f"{path}: wavelengths must increase strictly")
    if np.any(s < 0) or not np.all(np.isfinite(s)):
        raise SunsimError(f"{path}: spectral irradiance must be finite and >= 0")
    spectrum = Spectrum(wl, s, 0.0)
    return Spectrum(wl, s, total if total is not None else spectrum.in_band_irradiance)


def load_spectrum(name_or_path: str | Path) -> Spectrum:
    """A built-in spectrum by name (``"am0"``) or a CSV file by path."""
    if str(name_or_path) in BUILTIN_SPECTRA:
        ref = resources.files("sunsim") / "data" / "spectra" / BUILTIN_SPECTRA[str(name_or_path)]
        with resources.as_file(ref) as file:
            return read_spectrum_csv(file)
    return read_spectrum_csv(name_or_path)
