"""Frames between rendered sun directions: keyframes along a scene's sun path, and each path's
image moved by its own displacement in between.

Keyframes are rendered at times where the sun vector has turned by ``spacing_deg`` since the
previous one (plus the scene's start and end, and at most ``max_gap_s`` apart). A frame at time
t between keyframes a and b is

    I(t) = E(t) · [(1 − f) Σₚ shift(Iₚᵃ, J̄ₚ (q(t) − qᵃ)) + f Σₚ shift(Iₚᵇ, J̄ₚ (q(t) − qᵇ))]

with f = (t − tᵃ)/(tᵇ − tᵃ), q the sun's pinhole coordinates (s_x/s_z, s_y/s_z), J̄ₚ the mean
of the path's image Jacobians at both keyframes (:class:`~sunsim.optics.trace.images.PathImage`;
ghosts move up to several times faster than the sun image, or the other way) and E(t) the beam
irradiance (keyframes are rendered for 1 W/m²). Vibration between keyframes is followed by the
shift. Shortcut (README "Model limits"): inside an interval each path's image only moves and
cross-fades; changes of shape (vignetting, distortion across the field) are linear in f. The
error against direct renders is measured by the tests and the benchmark.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sunsim.optics.trace.images import PathImage, Placed
from sunsim.optics.trace.sampling import pinhole_coords


@dataclass(frozen=True)
class Keyframe:
    """Path images rendered at time ``t_s`` [s] for the sun vector ``sun`` and 1 W/m²."""

    t_s: float
    sun: NDArray[np.float64]
    images: tuple[PathImage, ...]

    @property
    def q(self) -> NDArray[np.float64]:
        """Pinhole coordinates of the sun vector."""
        return pinhole_coords(self.sun)


def keyframe_times(sun_vector, duration_s: float, spacing_deg: float, max_gap_s: float = 1.0, probe_dt_s: float = 0.005) -> NDArray[np.float64]:
    """Keyframe times [s] along ``sun_vector(t)`` (vectorised callable, camera frame) over
    [0, ``duration_s``]: a new keyframe each ``spacing_deg`` [deg] of turn, at most
    ``max_gap_s`` [s] apart; the path is sampled every ``probe_dt_s`` [s]."""
    t = np.linspace(0.0, duration_s, max(2, int(np.ceil(duration_s / probe_dt_s)) + 1))
    v = np.asarray(sun_vector(t), dtype=np.float64)
    step = np.degrees(np.arccos(np.clip(np.sum(v[1:] * v[:-1], axis=1), -1.0, 1.0)))
    out = [0.0]
    turned, last = 0.0, 0.0
    for k in range(1, len(t)):
        turned += step[k - 1]
        if turned >= spacing_deg or t[k] - last >= max_gap_s:
            out.append(float(t[k]))
            turned, last = 0.0, float(t[k])
    if out[-1] < duration_s:
        out.append(float(duration_s))
    return np.asarray(out)


def blend(a: Keyframe, b: Keyframe, t_s: float, sun: NDArray[np.float64]) -> list[tuple[PathImage, tuple[float, float], float]]:
    """(image, shift [px], weight) for every path image of keyframes ``a`` and ``b`` at time
    ``t_s`` [s] with true sun vector ``sun`` (weights for 1 W/m²; see the module docstring)."""
    span = b.t_s - a.t_s
    f = 0.0 if span <= 0 else float(np.clip((t_s - a.t_s) / span, 0.0, 1.0))
    q = pinhole_coords(np.asarray(sun, dtype=np.float64))
    ja = {im.name: im.jacobian for im in a.images}
    jb = {im.name: im.jacobian for im in b.images}
    out = []
    for kf, weight, other in ((a, 1.0 - f, jb), (b, f, ja)):
        if weight <= 0:
            continue
        dq = q - kf.q
        for im in kf.images:
            j = 0.5 * (im.jacobian + other[im.name]) if im.name in other else im.jacobian
            s = j @ dq
            out.append(Placed(im, (float(s[0]), float(s[1])), weight))
    return out
