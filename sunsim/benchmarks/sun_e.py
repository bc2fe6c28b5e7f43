"""The Sun-E sun-spot tracker: Algorithm 1 and eq. 4–9 of the Sun-E paper.

Per window 𝕋: split the events by polarity (eq. 5); build a binary frame from the ON events;
extract contours (OpenCV's border following, Suzuki & Abe [22]); fit a circle to each contour
(algebraic least squares); score each circle with the solar density ρ_j (eq. 6), the central
count ρ_j^center (eq. 7), the arc count ρ_j^arc (eq. 8) and the Kalman consistency
p_j = exp(−γ δ_j²), S_j = (ρ_j^arc − λ ρ_j^center) · p_j (eq. 9); the best candidate updates a
constant-velocity Kalman filter, no candidate leaves it predicted only.

Choices the paper leaves open, made here:

- Events scored: ρ_j, ρ_j^center and ρ_j^arc all count the window's events of both polarities
  (the paper: "the combined number of positive and negative events"); only the frame is ON-only.
- Frame: optionally closed morphologically (``close_px``, default 2 px; 0 reproduces the bare
  binary frame) so that the ring of a sparse window stays one contour. Contours are taken with
  all their boundary pixels (no polygon approximation), inner boundaries included.
- Gates: a candidate is accepted only if ρ_j ≥ ρ (the Algorithm's sun density threshold),
  S_j > 0, p_j ≥ ``min_consistency`` (the "consistency check") and its radius lies in
  [``min_radius``, ``max_radius``].
- Initialisation: before the filter has a state there is no prediction, so p_j = 1 for every
  candidate and the best-scoring accepted candidate initialises the filter at rest (velocity 0,
  σ_v = ``initial_velocity_sigma``).
- Loss of track: after ``reacquire_after`` consecutive windows without an accepted candidate the
  filter is dropped, so that the next candidate re-initialises it (otherwise a gate around a
  stale prediction would reject the Sun forever).
- Output: the filter's posterior position; in windows without a candidate the prediction
  (``detected`` False), NaN while there is no state. The radius is the last accepted fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from sunsim.benchmarks.circle_fit import fit_circle
from sunsim.benchmarks.config import SunEConfig
from sunsim.benchmarks.kalman import ConstantVelocityKalman
from sunsim.benchmarks.track import Estimate
from sunsim.events.stream.frames import event_frame
from sunsim.events.stream.windows import Window

_MODES = {"list": cv2.RETR_LIST, "external": cv2.RETR_EXTERNAL}


@dataclass(frozen=True)
class Candidate:
    """One fitted contour and its scores (pixels; counts are numbers of events)."""

    cx: float
    cy: float
    r: float
    n_points: int
    density: float
    """ρ_j (eq. 6): fraction of the window's events (both polarities) inside the circle."""
    centre_count: int
    """ρ_j^center (eq. 7): events within ε·r of the centre."""
    arc_count: int
    """ρ_j^arc (eq. 8): events within δ of the circle."""
    consistency: float
    """p_j = exp(−γ δ_j²), δ_j the distance to the predicted centre [px]; 1 without prediction."""
    score: float
    """S_j (eq. 9)."""
    accepted: bool
    """Whether the candidate passes every gate (see the module docstring)."""


def contour_circles(frame: np.ndarray, config: SunEConfig) -> list[tuple[float, float, float, int]]:
    """Circles (cx, cy, r [px], number of contour points) fitted to the contours of a binary frame.

    Contours shorter than ``min_contour_points`` and fits outside the radius range are dropped.
    """
    if config.close_px > 0:
        size = 2 * config.close_px + 1
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
        frame = cv2.morphologyEx(frame, cv2.MORPH_CLOSE, kernel)
    contours, _ = cv2.findContours(frame, _MODES[config.contour_mode], cv2.CHAIN_APPROX_NONE)
    circles = []
    for c in contours:
        if len(c) < config.min_contour_points:
            continue
        pts = c.reshape(-1, 2)
        cx, cy, r = fit_circle(pts[:, 0], pts[:, 1])
        if math.isfinite(r) and config.min_radius <= r <= config.max_radius:
            circles.append((cx, cy, r, len(c)))
    return circles


def score_circles(
    circles: list[tuple[float, float, float, int]],
    ex: np.ndarray,
    ey: np.ndarray,
    predicted: tuple[float, float] | None,
    config: SunEConfig,
) -> list[Candidate]:
    """Score circles against the window's events at (ex, ey) [px] (both polarities), eq. 6–9.

    ``predicted`` is the Kalman-predicted centre [px], or None before the filter has a state.
    """
    n = ex.size
    out = []
    for cx, cy, r, npts in circles:
        d2 = (ex - cx) ** 2 + (ey - cy) ** 2
        inside = int(np.count_nonzero(d2 <= r * r))
        centre = int(np.count_nonzero(d2 <= (config.epsilon * r) ** 2))
        lo = max(r - config.arc_width, 0.0)
        arc = int(np.count_nonzero((d2 >= lo * lo) & (d2 <= (r + config.arc_width) ** 2)))
        density = inside / n if n else 0.0
        if predicted is None:
            p = 1.0
        else:
            p = math.exp(-config.gamma * ((cx - predicted[0]) ** 2 + (cy - predicted[1]) ** 2))
        score = (arc - config.suppression * centre) * p
        ok = density >= config.density_threshold and score > 0 and p >= config.min_consistency
        out.append(Candidate(cx, cy, r, npts, density, centre, arc, p, score, ok))
    return out


class SunETracker:
    """Stateful Sun-E tracker over consecutive windows of one sensor (``width`` × ``height`` px)."""

    name = "sun-e"

    def __init__(self, width: int, height: int, config: SunEConfig | None = None):
        self.width, self.height = width, height
        self.config = config or SunEConfig()
        self.kalman = ConstantVelocityKalman(self.config.kalman)
        self.misses = 0
        self.radius = math.nan
        self.candidates: list[Candidate] = []
        """Candidates of the last window (for inspection)."""
        self._frame = np.zeros((height, width), dtype=np.uint8)

    def candidates_of(self, events: np.ndarray) -> list[Candidate]:
        """Score the contours of one window's events against the current prediction (no update)."""
        on = events[events["p"] == 1]
        if on.size < 3:
            return []
        x, y = on["x"], on["y"]
        frame = event_frame(x, y, self.width, self.height, out=self._frame)
        try:
            circles = contour_circles(frame, self.config)
        finally:
            frame[np.minimum(y, self.height - 1), np.minimum(x, self.width - 1)] = 0
        if not circles:
            return []
        ex = events["x"].astype(np.float64)
        ey = events["y"].astype(np.float64)
        predicted = self.kalman.position if self.kalman.initialised else None
        return score_circles(circles, ex, ey, predicted, self.config)

    def step(self, window: Window) -> Estimate:
        """Algorithm 1 for one window: predict, score candidates, update with the best one."""
        self.kalman.predict(window.duration_s)
        self.candidates = self.candidates_of(window.events)
        accepted = [c for c in self.candidates if c.accepted]
        if accepted:
            best = max(accepted, key=lambda c: c.score)
            self.kalman.update((best.cx, best.cy))
            self.misses = 0
            self.radius = best.r
            x, y = self.kalman.position
            return Estimate(True, x, y, best.r)
        self.misses += 1
        if self.misses >= self.config.reacquire_after:
            self.kalman.reset()
            self.radius = math.nan
        x, y = self.kalman.position
        return Estimate(False, x, y, self.radius if self.kalman.initialised else math.nan)
