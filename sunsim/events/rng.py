"""Counter-based random numbers for per-pixel noise: u = hash(key, pixel, counter).

Every pixel owns a draw counter; its k-th draw is a pure function of (key, pixel index, k), so the
numpy reference and the compiled fast path produce the same noise whatever order they visit
pixels in, and skipping a pixel for many steps changes nothing. The hash is the SplitMix64
finaliser (Steele, Lea & Flood, OOPSLA 2014) of ``key ^ (pixel << 32) + counter``.

:func:`uniform` works elementwise on numpy arrays; :func:`uniform_scalar` is the same arithmetic
on scalars, written so that numba can compile it (the fast path imports it).
"""

from __future__ import annotations

import numpy as np

from sunsim.core.rng import component_rng

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S32, _S11 = (np.uint64(v) for v in (30, 27, 31, 32, 11))
_TO_UNIT = 2.0**-53


def noise_key(seed: int) -> np.uint64:
    """The 64-bit key of the pixel-noise stream of a simulation seed (via ``component_rng``)."""
    return np.uint64(component_rng(seed, "events.pixel-noise").integers(0, 2**63))


def uniform(key: np.uint64, pixel: np.ndarray, counter: np.ndarray) -> np.ndarray:
    """Uniform draws in (0, 1] (float64), one per (pixel, counter) pair of equal-shaped integer arrays.

    ``counter`` may be an integral float64 array (the state record stores it that way).
    """
    with np.errstate(over="ignore"):
        z = (np.uint64(key) ^ (pixel.astype(np.uint64) << _S32)) + counter.astype(np.uint64) + _GOLDEN
        z = (z ^ (z >> _S30)) * _MIX1
        z = (z ^ (z >> _S27)) * _MIX2
        z = z ^ (z >> _S31)
    return ((z >> _S11).astype(np.float64) + 1.0) * _TO_UNIT


def uniform_scalar(key: np.uint64, pixel: np.uint64, counter: np.uint64) -> float:
    """Scalar twin of :func:`uniform` (same bits); numba-compilable."""
    z = (key ^ (pixel << _S32)) + counter + _GOLDEN
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return (float(z >> _S11) + 1.0) * _TO_UNIT
