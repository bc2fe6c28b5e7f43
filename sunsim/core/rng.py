"""Seeded random components that can be evaluated at any time (no time grid is baked in).

The event simulator asks for the scene state at arbitrary (adaptive) times, so every random
signal here is a deterministic function of time drawn once from the scene seed: a sum of
sinusoids with random phases, whose amplitudes follow the requested power spectrum. With a few
dozen terms its values are close to Gaussian; its spectrum is exact by construction.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

_CHUNK = 1 << 20  # elements of the (times x terms) matrix evaluated at once


def component_rng(seed: int, component: str) -> np.random.Generator:
    """An independent generator for one named component of a scene (stable across runs/processes)."""
    return np.random.default_rng([int(seed), zlib.crc32(component.encode())])


@dataclass(frozen=True)
class SineSum:
    """x(t) = Σ_k a_k sin(2π f_k t + φ_k), evaluated at any times [s]."""

    freqs_hz: np.ndarray
    amps: np.ndarray
    phases: np.ndarray

    @classmethod
    def from_spectrum(
        cls,
        rng: np.random.Generator,
        f_lo: float,
        f_hi: float,
        rms: float,
        exponent: float = 0.0,
        n_terms: int = 48,
    ) -> SineSum:
        """Random-phase noise with PSD ∝ f^-exponent on [f_lo, f_hi] [Hz] and the given RMS.

        Frequencies are stratified on a log scale (one per log-band, jittered inside it), so
        both a white band and a 1/f drift are represented over the whole range.
        """
        if not 0 < f_lo < f_hi:
            raise ValueError(f"need 0 < f_lo < f_hi, got {f_lo}, {f_hi}")
        edges = np.geomspace(f_lo, f_hi, n_terms + 1)
        freqs = edges[:-1] * (edges[1:] / edges[:-1]) ** rng.random(n_terms)
        power = freqs ** (-exponent) * np.diff(edges)
        amps = np.sqrt(2.0 * power / power.sum()) * rms
        phases = rng.uniform(0.0, 2.0 * np.pi, n_terms)
        return cls(freqs, amps, phases)

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        flat = t.reshape(-1)
        out = np.empty_like(flat)
        step = max(1, _CHUNK // max(1, self.freqs_hz.size))
        omega = 2.0 * np.pi * self.freqs_hz
        for i in range(0, flat.size, step):
            block = flat[i : i + step, None]
            out[i : i + step] = np.sin(block * omega + self.phases) @ self.amps
        return out.reshape(t.shape)

    def scaled(self, factor: float) -> SineSum:
        """The same signal multiplied by ``factor``."""
        return SineSum(self.freqs_hz, self.amps * factor, self.phases)


def peak_to_peak_ratio(values: np.ndarray) -> float:
    """IEC 60904-9 (non-)uniformity/instability of positive values: (max − min) / (max + min)."""
    hi, lo = float(np.max(values)), float(np.min(values))
    return (hi - lo) / (hi + lo)
