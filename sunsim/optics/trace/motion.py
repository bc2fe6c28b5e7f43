"""Frames between rendered sun directions: keyframes along a scene's sun path, and each path's
image moved by its own displacement in between.

Keyframes are placed at times where the sun vector has turned by ``spacing_deg`` since the
previous one (plus the scene's start and end, and at most ``max_gap_s`` apart). A keyframe whose
direction lies within ``reuse_deg`` of one rendered before takes that keyframe's images and
direction instead of a render of its own (:func:`keyframe_plan`): a gimbal that goes back and
forth revisits the same directions, and the images are a function of the direction alone. A
frame at time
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

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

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
    _selected: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def q(self) -> NDArray[np.float64]:
        """Pinhole coordinates of the sun vector."""
        return pinhole_coords(self.sun)

    def selected(self, only: Callable[[PathImage], bool]) -> tuple[int, ...]:
        """Indices of the images ``only`` accepts, kept per filter (a frame asks the same filter
        of the same keyframe ~250 times). ``only`` must not change its answer for an image, and is
        looked up by equality (a bound method of the same object is the same filter)."""
        sel = self._selected.get(only)
        if sel is None:
            sel = self._selected[only] = tuple(i for i, im in enumerate(self.images) if only(im))
        return sel


REUSE_DEG = 0.02
"""Default reuse radius [deg] of :func:`keyframe_plan`: a keyframe within this angle of an
earlier keyframe's direction takes its images. Between keyframes each path's image is shifted
from the keyframe's own direction to the frame's (exact for a pure translation), so reusing a
direction 0.02° away only moves where in the interval the images are unshifted. An interval
turns by at most ``spacing_deg`` + 0.02° (0.25° by default), less where the path meets a
rendered direction earlier (after a turn of the gimbal)."""


@dataclass(frozen=True)
class KeyframePlan:
    """Where the keyframes of a scene lie and what each is rendered from.

    ``times`` [s] (increasing); ``source[k]``: the keyframe whose render keyframe k uses (k
    itself when it is rendered, else an earlier one, itself rendered); ``sun[k]``: the unit
    camera-frame sun vector keyframe k's images are rendered for (its source's)."""

    times: NDArray[np.float64]
    source: NDArray[np.int64]
    sun: NDArray[np.float64]

    @property
    def n_rendered(self) -> int:
        """Keyframes that need a render of their own."""
        return int(np.count_nonzero(self.source == np.arange(self.source.size)))

    @cached_property
    def last_use(self) -> NDArray[np.int64]:
        """Per keyframe: the last keyframe index that uses its render (−1 for one not rendered)."""
        out = np.full(self.source.size, -1, np.int64)
        np.maximum.at(out, self.source, np.arange(self.source.size))
        return out


def keyframe_plan(sun_vector, duration_s: float, spacing_deg: float, max_gap_s: float = 1.0,
                  probe_dt_s: float = 0.005, reuse_deg: float = REUSE_DEG) -> KeyframePlan:
    """Keyframes along ``sun_vector(t)`` (vectorised callable, camera frame) over
    [0, ``duration_s``], the path sampled every ``probe_dt_s`` [s]: a new keyframe each
    ``spacing_deg`` [deg] of turn, at most ``max_gap_s`` [s] apart.

    With ``reuse_deg`` > 0 a keyframe within ``reuse_deg`` [deg] of a rendered direction reuses
    it (the nearest), and the path also takes a keyframe, once it has turned by more than
    ``reuse_deg`` since the last one, where it passes nearest to a rendered direction within
    ``reuse_deg``: after a turn the keyframes fall back onto the directions of the way out instead
    of interleaving with them. ``reuse_deg`` = 0: every keyframe is rendered (the plain spacing
    rule)."""
    if not reuse_deg >= 0:
        raise ValueError(f"reuse_deg must be >= 0, got {reuse_deg}")
    t = np.linspace(0.0, duration_s, max(2, int(np.ceil(duration_s / probe_dt_s)) + 1))
    v = np.asarray(sun_vector(t), dtype=np.float64)
    step = np.degrees(np.arccos(np.clip(np.sum(v[1:] * v[:-1], axis=1), -1.0, 1.0)))
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    cos_reuse = math.cos(math.radians(reuse_deg))
    rendered = np.empty((len(t) + 1, 3))  # directions rendered so far (rows 0..n_r-1) ...
    rendered_kf = np.empty(len(t) + 1, np.int64)  # ... and the keyframe each belongs to
    rendered[0], rendered_kf[0], n_r = v[0], 0, 1
    times, source, sun = [0.0], [0], [v[0]]

    def place(k: int, j: int | None) -> None:
        nonlocal n_r
        times.append(float(t[k]))
        if j is None:  # a render of its own
            rendered[n_r], rendered_kf[n_r] = v[k], len(source)
            n_r += 1
            source.append(len(source))
            sun.append(v[k])
        else:
            source.append(int(rendered_kf[j]))
            sun.append(rendered[j])

    def nearest(k: int) -> int | None:
        """The rendered direction within ``reuse_deg`` of the path at probe k, if any."""
        if not reuse_deg > 0:
            return None
        c = rendered[:n_r] @ v[k]
        j = int(np.argmax(c))
        return j if c[j] >= cos_reuse else None

    def closest(k: int, j: int) -> bool:
        """Whether probe k is where the path passes nearest to rendered direction j."""
        c = v[k] @ rendered[j]
        return not ((k + 1 < len(t) and v[k + 1] @ rendered[j] > c) or v[k - 1] @ rendered[j] > c)

    def hit_ahead(k: int) -> bool:
        """Whether the path comes within ``reuse_deg`` of a rendered direction in the next
        ``reuse_deg`` of turn after probe k (then the keyframe waits for it)."""
        ahead = 0.0
        for m in range(k + 1, len(t)):
            ahead += step[m - 1]
            if ahead > reuse_deg:
                return False
            if nearest(m) is not None:
                return True
        return False

    turned, last = 0.0, 0.0
    for k in range(1, len(t)):
        turned += step[k - 1]
        due = turned >= spacing_deg or t[k] - last >= max_gap_s
        if not (due or (reuse_deg > 0 and turned > reuse_deg)):
            continue
        hit = nearest(k)
        if hit is not None and not closest(k, hit) and turned < spacing_deg + reuse_deg:
            continue  # take it where the path passes nearest (within the reuse radius of turn late)
        if hit is None and due and reuse_deg > 0 and turned < spacing_deg + reuse_deg and hit_ahead(k):
            continue  # a rendered direction just ahead: wait for it rather than render a new one
        if due or hit is not None:
            place(k, hit)
            turned, last = 0.0, float(t[k])
    if times[-1] < duration_s:  # the last probe is the scene's end
        place(len(t) - 1, nearest(len(t) - 1))
    return KeyframePlan(np.asarray(times), np.asarray(source, np.int64), np.asarray(sun))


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
    ``only``: just the images it accepts (a filter whose answers are cached per keyframe, see
    :meth:`Keyframe.selected`)."""
    span = b.t_s - a.t_s
    f = 0.0 if span <= 0 else float(np.clip((t_s - a.t_s) / span, 0.0, 1.0))
    q = pinhole_coords(np.asarray(sun, dtype=np.float64))
    out = []
    for kf, weight, j in zip((a, b), (1.0 - f, f), _pair_jacobians(a, b)):
        if weight <= 0 or not kf.images:
            continue
        dq = q - kf.q
        # shift = J @ dq for every image at once (a stacked matmul: bit for bit the per-image product)
        if only is None:
            out.extend(Placed(im, (x, y), weight) for im, (x, y) in zip(kf.images, (j @ dq).tolist()))
        else:
            sel = kf.selected(only)
            ims = kf.images
            out.extend(Placed(ims[i], (x, y), weight) for i, (x, y) in zip(sel, (j[list(sel)] @ dq).tolist()))
    return out
