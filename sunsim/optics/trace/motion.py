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

from collections.abc import Callable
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


def _pair_jacobians(a: Keyframe, b: Keyframe) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per image of ``a`` and of ``b``: the Jacobian used to shift it between the two keyframes
    (the mean of its own and the same path's at the other keyframe, else its own), stacked
    (n, 2, 2). Kept for the last pair asked (a frame interval blends the same pair ~100 times)."""
    last = _PAIR_CACHE.get("last")
    if last is not None and last[0] is a and last[1] is b:
        return last[2]
    ja = {im.name: im.jacobian for im in a.images}
    jb = {im.name: im.jacobian for im in b.images}
    out = []
    for kf, other in ((a, jb), (b, ja)):
        js = [0.5 * (im.jacobian + other[im.name]) if im.name in other else im.jacobian for im in kf.images]
        out.append(np.asarray(js, dtype=np.float64).reshape(len(js), 2, 2))
    _PAIR_CACHE["last"] = (a, b, (out[0], out[1]))
    return out[0], out[1]


_PAIR_CACHE: dict[str, tuple] = {}


def blend(a: Keyframe, b: Keyframe, t_s: float, sun: NDArray[np.float64],
          only: Callable[[PathImage], bool] | None = None) -> list[Placed]:
    """(image, shift [px], weight) for every path image of keyframes ``a`` and ``b`` at time
    ``t_s`` [s] with true sun vector ``sun`` (weights for 1 W/m²; see the module docstring);
    ``only``: just the images it accepts."""
    span = b.t_s - a.t_s
    f = 0.0 if span <= 0 else float(np.clip((t_s - a.t_s) / span, 0.0, 1.0))
    q = pinhole_coords(np.asarray(sun, dtype=np.float64))
    out = []
    for kf, weight, j in zip((a, b), (1.0 - f, f), _pair_jacobians(a, b)):
        if weight <= 0 or not kf.images:
            continue
        dq = q - kf.q
        # shift = J @ dq for every image at once (a stacked matmul: bit for bit the per-image product)
        s = (j @ dq).tolist()
        out.extend(Placed(im, (x, y), weight) for im, (x, y) in zip(kf.images, s) if only is None or only(im))
    return out
