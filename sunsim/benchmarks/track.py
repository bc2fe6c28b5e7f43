"""A tracker's output: one estimate per window, with the sun vector and α, β through the camera.

Time convention: ``t`` is the window *centre* [s]. A circle fitted to the events of [t₀, t₀ + 𝕋)
is the sun spot averaged over the window, i.e. at t₀ + 𝕋/2 for a spot moving at constant speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from sunsim.events.stream.windows import Window
from sunsim.scene.camera import CameraModel


class Estimate(NamedTuple):
    """One window's output: a detection flag and the centroid (x, y) and radius r [px] (NaN: none)."""

    detected: bool
    x: float
    y: float
    r: float


class Tracker(Protocol):
    """What the benchmark runner drives: one call per window, in time order."""

    name: str

    def step(self, window: Window) -> Estimate:
        """Process the events of ``window`` and return its estimate."""
        ...


@dataclass(frozen=True)
class Track:
    """Per-window estimates of one method; all arrays have one entry per window.

    ``x``, ``y``, ``r`` are NaN where the method has no estimate at all. For Sun-E a window without
    an accepted candidate still carries the Kalman prediction (``detected`` False); TFS has no
    estimate there.
    """

    method: str
    t_start: float
    """Start of the first window [s]."""
    window: float
    """Window length 𝕋 [s]; window i covers [t_start + i𝕋, t_start + (i+1)𝕋)."""
    t: np.ndarray
    """Window centre [s]."""
    detected: np.ndarray
    """True where the window produced a measurement (an accepted candidate / circle)."""
    x: np.ndarray
    """Centroid column [px]."""
    y: np.ndarray
    """Centroid row [px]."""
    r: np.ndarray
    """Fitted sun-spot radius [px]."""
    alpha: np.ndarray
    """Sun latitude α [deg] of the centroid (eq. 1, via the sun vector)."""
    beta: np.ndarray
    """Sun azimuth β [deg] in (−180, 180] (eq. 2, via the sun vector)."""
    sun: np.ndarray
    """Unit sun vector in the camera frame (N, 3) (eq. 3)."""

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def detection_fraction(self) -> float:
        """Fraction of all windows with a detection (not synchronised to telemetry; see metrics)."""
        return float(self.detected.mean()) if len(self) else math.nan

    def window_index(self, t: np.ndarray) -> np.ndarray:
        """Index of the window containing each time ``t`` [s] (rounded to 1 µs); −1 outside the track."""
        t_us = np.round((np.asarray(t, dtype=np.float64) - self.t_start) * 1e6)
        w_us = round(self.window * 1e6)
        k = np.floor_divide(t_us, w_us).astype(np.int64)
        return np.where((k >= 0) & (k < len(self)), k, -1)

    def records(self) -> list[dict]:
        """JSON-ready records {t [s], detected, x [px], y [px], r [px]}; NaN becomes None."""

        def num(v: float) -> float | None:
            return None if not math.isfinite(v) else round(float(v), 4)

        return [
            {"t": round(float(t), 6), "detected": bool(d), "x": num(x), "y": num(y), "r": num(r)}
            for t, d, x, y, r in zip(self.t, self.detected, self.x, self.y, self.r, strict=True)
        ]


@dataclass
class TrackBuilder:
    """Collects per-window estimates, then builds a :class:`Track` (angles through the camera)."""

    method: str
    t_start: float
    window: float
    detected: list[bool] = field(default_factory=list)
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    r: list[float] = field(default_factory=list)

    def append(self, detected: bool, x: float, y: float, r: float) -> None:
        """Add the next window's estimate (pixels; NaN for none)."""
        self.detected.append(bool(detected))
        self.x.append(float(x))
        self.y.append(float(y))
        self.r.append(float(r))

    def build(self, camera: CameraModel) -> Track:
        """The finished track, with the sun vector (eq. 3) and α, β of every estimate."""
        n = len(self.detected)
        x = np.asarray(self.x, dtype=np.float64)
        y = np.asarray(self.y, dtype=np.float64)
        sun = camera.unproject(x, y).reshape(n, 3)
        alpha, beta = camera.alpha_beta_of_vector(sun)
        return Track(
            method=self.method,
            t_start=self.t_start,
            window=self.window,
            t=self.t_start + (np.arange(n) + 0.5) * self.window,
            detected=np.asarray(self.detected, dtype=bool),
            x=x,
            y=y,
            r=np.asarray(self.r, dtype=np.float64),
            alpha=np.asarray(alpha, dtype=np.float64).reshape(n),
            beta=np.asarray(beta, dtype=np.float64).reshape(n),
            sun=sun,
        )
