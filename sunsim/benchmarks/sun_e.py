"""The Sun-E sun-spot tracker: Algorithm 1 and eq. 4–9 of the Sun-E paper, with sunsim's track start.

Per window 𝕋: split the events by polarity (eq. 5); build binary frames from the ON events;
extract contours (OpenCV's border following, Suzuki & Abe [22]); fit a circle to each contour
(algebraic least squares, refined geometrically: the paper's fit "using a least squares
initialization"); score each circle with the solar density ρ_j (eq. 6), the central count
ρ_j^center (eq. 7), the arc count ρ_j^arc (eq. 8) and the Kalman consistency p_j = exp(−γ δ_j²),
S_j = (ρ_j^arc − λ ρ_j^center) · p_j (eq. 9); the best consistent candidate updates a
constant-velocity Kalman filter, no candidate leaves it predicted only (as in the paper).

All lengths are in units of R, the radius of the Sun's image from K (:mod:`~.scale`), so the
method behaves the same on a preview and at full resolution. Choices the paper leaves open, made
here (every value: :mod:`~.config`):

- Events scored: ρ_j, ρ_j^center and ρ_j^arc all count the window's events of both polarities
  (the paper: "the combined number of positive and negative events"); only the frame is ON-only.
- Frames: the paper's binary ON frame (a pixel with any ON event) and, by default, a second one
  of the pixels with at least 2 ON events (``frame_min_events``); the candidates of both are
  scored alike. Around a simulated Sun the flare halo fills the first frame into one blob whose
  contour mixes the black sun's edge with the halo's, while the Sun's rim pixels fire several
  times per window, so the second frame keeps a clean arc; a sparse ring is found in the first.
  Each frame is optionally closed morphologically (``close``); contours are taken with all their
  boundary pixels (no polygon approximation), inner boundaries included; contours shorter than
  ``min_contour_points`` and radii outside [``min_radius``, ``max_radius``] are not candidates.
- Paper checks: ρ_j ≥ ρ (the Algorithm's sun density threshold) and S_j > 0 (before the
  penalty p_j, which only ranks: far from the prediction it underflows to 0).
- Consistency check ("if no candidate passes the consistency check, the filter state is
  propagated without correction"): the paper does not say what the check is; sunsim's is a gate
  on the Kalman innovation covariance, Mahalanobis distance ≤ ``gate``. The soft penalty p_j
  stays inside S_j as in eq. 9 and ranks the candidates within the gate.

sunsim's additions, not in the paper (Algorithm 1 starts from a state and never loses it):

- Sun-like candidates: radius in ``sun_radius`` (R), an empty centre (event density within ε·r
  at most ``sun_max_centre_ratio`` × that of the arc band), arc events on at least
  ``sun_min_arc_coverage`` of the on-sensor part of the circle, at least ``sun_min_arc_events``.
- Track start: only on a Sun-like candidate (the best unpenalised score), at rest.
- Reacquisition: a Sun-like candidate outside the gate and more than R from the prediction (not
  a poor fit of the tracked object) that beats the gated winner (in the unpenalised score) in ``reacquire_wins`` more windows than it loses, at a consistent position,
  re-initialises the filter there — so a track that started on a ghost moves to the Sun when it
  arrives, and a Sun that left and came back elsewhere is found again.
- Loss: after ``drop_after`` consecutive windows without an accepted candidate the state is
  dropped (the next Sun-like candidate starts a new track).
- Output: the filter's posterior position; in windows without an accepted candidate the
  prediction (``detected`` False), NaN while there is no state. The radius is the last accepted fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from sunsim.benchmarks.circle_fit import fit_circles, refine_circle
from sunsim.benchmarks.config import SunEConfig
from sunsim.benchmarks.kalman import ConstantVelocityKalman
from sunsim.benchmarks.scale import rig_sun_radius_px
from sunsim.benchmarks.track import Estimate
from sunsim.events.stream.frames import event_frame, pixel_counts
from sunsim.events.stream.windows import Window

_MODES = {"list": cv2.RETR_LIST, "external": cv2.RETR_EXTERNAL}
_SECTORS = 32
"""Angular sectors of a circle for the arc coverage of Sun-like candidates."""
MIN_ARC_WIDTH_PX = 0.75
"""Floor of δ (eq. 8) [px]: half the diagonal of a pixel, so that a ring on the pixel grid stays
inside its arc band at any scale."""
MIN_CONTOUR_POINTS = 6
"""Floor of the contour length [boundary pixels]."""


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
    """p_j = exp(−γ (δ_j/R)²), δ_j the distance to the predicted centre; 1 without prediction."""
    score: float
    """S_j (eq. 9)."""
    raw_score: float
    """S_j without the penalty: ρ_j^arc − λ ρ_j^center (compares candidates across the gate)."""
    mahalanobis: float
    """Distance from the prediction in the innovation covariance (inf without a state)."""
    coverage: float
    """Fraction of the on-sensor sectors of the circle that hold arc events."""
    centre_ratio: float
    """Event density within ε·r over the density in the arc band."""
    valid: bool
    """Passes the paper's checks: ρ_j ≥ ρ and S_j > 0 (tested without p_j, which only ranks)."""
    gated: bool
    """Within the consistency gate (False without a state)."""
    sun_like: bool
    """Passes sunsim's Sun-like test (radius, empty centre, arc coverage and count)."""

    @property
    def accepted(self) -> bool:
        """Whether the candidate could update the current track (valid and within the gate)."""
        return self.valid and self.gated


@dataclass(frozen=True)
class Geometry:
    """The method's lengths in pixels for one camera: R and the config's lengths times R."""

    sun_radius: float
    arc_width: float
    min_contour_points: int
    min_radius: float
    max_radius: float
    close_px: int
    sun_radius_lo: float
    sun_radius_hi: float

    @classmethod
    def of(cls, config: SunEConfig, sun_radius_px: float) -> Geometry:
        """Pixel lengths of ``config`` for a Sun image radius ``sun_radius_px`` [px]."""
        r = float(sun_radius_px)
        if not r > 0:
            raise ValueError(f"the Sun's image radius must be positive, got {r} px")
        return cls(
            sun_radius=r,
            arc_width=max(config.arc_width * r, MIN_ARC_WIDTH_PX),
            min_contour_points=max(int(round(config.min_contour_points * r)), MIN_CONTOUR_POINTS),
            min_radius=config.min_radius * r,
            max_radius=config.max_radius * r,
            close_px=int(round(config.close * r)),
            sun_radius_lo=config.sun_radius[0] * r,
            sun_radius_hi=config.sun_radius[1] * r,
        )


def contour_circles(frame: np.ndarray, config: SunEConfig, geo: Geometry) -> list[tuple[float, float, float, np.ndarray]]:
    """Algebraic circles (cx, cy, r [px], contour points (n, 2)) fitted to the contours of a binary
    frame. Contours shorter than ``geo.min_contour_points`` and fits outside the radius range are
    dropped; the geometric refinement is left to :meth:`SunETracker.candidates_of`, which applies
    it to the candidates that pass the paper's checks (the others cannot be chosen).
    """
    if geo.close_px > 0:
        size = 2 * geo.close_px + 1
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
        frame = cv2.morphologyEx(frame, cv2.MORPH_CLOSE, kernel)
    contours, _ = cv2.findContours(frame, _MODES[config.contour_mode], cv2.CHAIN_APPROX_NONE)
    # most contours are single noise pixels: select by length with one map, then reshape the rest
    lengths = np.fromiter(map(len, contours), dtype=np.int64, count=len(contours))
    kept = [contours[i].reshape(-1, 2) for i in np.flatnonzero(lengths >= geo.min_contour_points)]
    circles = []
    for pts, (cx, cy, r) in zip(kept, fit_circles(kept)):
        if math.isfinite(r) and geo.min_radius <= r <= geo.max_radius:
            circles.append((float(cx), float(cy), float(r), pts.astype(np.float64)))
    return circles


def refined(circles: list[tuple[float, float, float, np.ndarray]], geo: Geometry) -> list[tuple[float, float, float, np.ndarray]]:
    """The circles refined geometrically (:func:`refine_circle`), those still in the radius range."""
    out = []
    for cx, cy, r, pts in circles:
        cx, cy, r = refine_circle(pts[:, 0], pts[:, 1], (cx, cy, r))
        if math.isfinite(r) and geo.min_radius <= r <= geo.max_radius:
            out.append((cx, cy, r, pts))
    return out


def _coverage(dx: np.ndarray, dy: np.ndarray, cx: float, cy: float, r: float, width: int, height: int) -> float:
    """Fraction of the on-sensor sectors of the circle (cx, cy, r) holding one of the arc events
    at offsets (dx, dy); 0 when under a quarter of the circle is on the sensor."""
    mid = (np.arange(_SECTORS) + 0.5) * (2 * np.pi / _SECTORS)
    mx, my = cx + r * np.cos(mid), cy + r * np.sin(mid)
    on = (mx >= -0.5) & (mx <= width - 0.5) & (my >= -0.5) & (my <= height - 0.5)
    if on.sum() < _SECTORS // 4:
        return 0.0
    k = (np.floor(np.mod(np.arctan2(dy, dx), 2 * np.pi) / (2 * np.pi / _SECTORS)).astype(np.int64)) % _SECTORS
    hit = np.zeros(_SECTORS, dtype=bool)
    hit[k] = True
    return float(np.count_nonzero(hit & on) / on.sum())


def score_circles(
    circles: list[tuple[float, float, float, np.ndarray]],
    ex: np.ndarray,
    ey: np.ndarray,
    kalman: ConstantVelocityKalman | None,
    config: SunEConfig,
    geo: Geometry,
    sensor: tuple[int, int],
) -> list[Candidate]:
    """Score circles against the window's events at (ex, ey) [px] (both polarities, ``ex`` sorted
    ascending), eq. 6–9, and sunsim's gate and Sun-like test. ``kalman``: the predicted filter, or
    None / uninitialised."""
    n = ex.size
    state = kalman is not None and kalman.initialised
    predicted = kalman.position if state else None
    delta = geo.arc_width
    out = []
    for cx, cy, r, pts in circles:
        npts = len(pts)
        reach = r + delta  # every count below lies within this of the centre
        a, b = int(np.searchsorted(ex, cx - reach, "left")), int(np.searchsorted(ex, cx + reach, "right"))
        dx, dy = ex[a:b] - cx, ey[a:b] - cy
        d2 = dx * dx + dy * dy
        inside = int(np.count_nonzero(d2 <= r * r))
        centre = int(np.count_nonzero(d2 <= (config.epsilon * r) ** 2))
        lo = max(r - delta, 0.0)
        in_arc = (d2 >= lo * lo) & (d2 <= (r + delta) ** 2)
        arc = int(np.count_nonzero(in_arc))
        density = inside / n if n else 0.0
        if predicted is None:
            p, maha = 1.0, math.inf
        else:
            dist2 = ((cx - predicted[0]) ** 2 + (cy - predicted[1]) ** 2) / geo.sun_radius**2
            p = math.exp(-config.gamma * dist2)
            maha = kalman.mahalanobis((cx, cy))
        raw = arc - config.suppression * centre
        score = raw * p
        centre_area = math.pi * (config.epsilon * r) ** 2
        arc_area = math.pi * ((r + delta) ** 2 - lo * lo)
        ratio = (centre / centre_area) / (arc / arc_area) if arc else math.inf
        cover = _coverage(dx[in_arc], dy[in_arc], cx, cy, r, *sensor) if arc else 0.0
        valid = density >= config.density_threshold and raw > 0
        sun_like = (
            valid
            and geo.sun_radius_lo <= r <= geo.sun_radius_hi
            and ratio <= config.sun_max_centre_ratio
            and cover >= config.sun_min_arc_coverage
            and arc >= config.sun_min_arc_events
        )
        out.append(Candidate(cx, cy, r, npts, density, centre, arc, p, score, raw, maha, cover, ratio, valid,
                             state and maha <= config.gate, sun_like))
    return out


class SunETracker:
    """Stateful Sun-E tracker over consecutive windows of one sensor (``width`` × ``height`` px).

    ``sun_radius_px``: R, the radius [px] of the Sun's image (from the camera's K, see
    :func:`~sunsim.benchmarks.scale.camera_sun_radius_px`); default: the Sun-E rig binned to
    ``width`` columns.
    """

    name = "sun-e"

    def __init__(self, width: int, height: int, config: SunEConfig | None = None, sun_radius_px: float | None = None):
        self.width, self.height = width, height
        self.config = config or SunEConfig()
        if sun_radius_px is None:
            sun_radius_px = rig_sun_radius_px(width, self.config.sun_angular_radius_deg)
        self.geometry = Geometry.of(self.config, sun_radius_px)
        self.kalman = ConstantVelocityKalman(self.config.kalman, scale=self.geometry.sun_radius)
        self.misses = 0
        self.radius = math.nan
        self.wins = 0
        """Consecutive windows in which an out-of-gate Sun-like challenger beat the gated winner."""
        self.challenger: tuple[float, float] | None = None
        self.starts = 0
        """Number of track starts and re-initialisations so far."""
        self.candidates: list[Candidate] = []
        """Candidates of the last window (for inspection)."""
        self._frame = np.zeros((height, width), dtype=np.uint8)

    def candidates_of(self, events: np.ndarray) -> list[Candidate]:
        """Score the contours of one window's events against the current prediction (no update)."""
        on = events[events["p"] == 1] if self.config.frame_polarity == "on" else events
        if on.size < 3:
            return []
        px, py, cnt = pixel_counts(on["x"], on["y"], self.width)
        circles = []
        for k in self.config.frame_min_events:
            keep = cnt >= k
            x, y = px[keep], py[keep]
            if x.size < 3:
                continue
            frame = event_frame(x, y, self.width, self.height, out=self._frame)
            try:
                circles += contour_circles(frame, self.config, self.geometry)
            finally:
                frame[np.minimum(y, self.height - 1), np.minimum(x, self.width - 1)] = 0
        if not circles:
            return []
        order = np.argsort(events["x"], kind="stable")
        ex = events["x"][order].astype(np.float64)
        ey = events["y"][order].astype(np.float64)
        sensor = (self.width, self.height)
        cands = score_circles(circles, ex, ey, self.kalman, self.config, self.geometry, sensor)
        if not self.config.refine:
            return cands
        keep = [c for c, cand in zip(circles, cands, strict=True) if cand.valid]
        rest = [cand for cand in cands if not cand.valid]
        return score_circles(refined(keep, self.geometry), ex, ey, self.kalman, self.config, self.geometry, sensor) + rest

    def _start(self, c: Candidate) -> Estimate:
        self.kalman.reset()
        self.kalman.initialise((c.cx, c.cy))
        self.misses, self.wins, self.challenger = 0, 0, None
        self.radius = c.r
        self.starts += 1
        return Estimate(True, c.cx, c.cy, c.r)

    def _challenge(self, challenger: Candidate | None, winner: Candidate | None) -> bool:
        """Count the consecutive windows in which an out-of-gate Sun-like challenger, at a consistent
        position, beats the gated winner (or there is none); True: re-initialise on it."""
        beats = challenger is not None and (winner is None or challenger.raw_score > winner.raw_score)
        if not beats:
            self.wins, self.challenger = 0, None
            return False
        near = self.challenger is not None and math.hypot(
            challenger.cx - self.challenger[0], challenger.cy - self.challenger[1]
        ) <= 0.5 * self.geometry.sun_radius
        self.wins = self.wins + 1 if near else 1
        self.challenger = (challenger.cx, challenger.cy)
        return self.wins >= self.config.reacquire_wins

    def step(self, window: Window) -> Estimate:
        """Algorithm 1 for one window: predict, score candidates, update with the best one."""
        self.kalman.predict(window.duration_s)
        self.candidates = self.candidates_of(window.events)
        sun_like = [c for c in self.candidates if c.sun_like]
        if not self.kalman.initialised:
            if sun_like:
                return self._start(max(sun_like, key=lambda c: c.raw_score))
            return Estimate(False, math.nan, math.nan, math.nan)
        accepted = [c for c in self.candidates if c.accepted]
        best = max(accepted, key=lambda c: c.score) if accepted else None
        px, py = self.kalman.position
        far = self.geometry.sun_radius
        outside = [c for c in sun_like if not c.gated and math.hypot(c.cx - px, c.cy - py) > far]
        challenger = max(outside, key=lambda c: c.raw_score) if outside else None
        if self._challenge(challenger, best):
            return self._start(challenger)
        if best is not None:
            self.kalman.update((best.cx, best.cy))
            self.misses = 0
            self.radius = best.r
            x, y = self.kalman.position
            return Estimate(True, x, y, best.r)
        self.misses += 1
        if self.misses >= self.config.drop_after:
            self.kalman.reset()
            self.radius = math.nan
            self.wins, self.challenger = 0, None
        x, y = self.kalman.position
        return Estimate(False, x, y, self.radius if self.kalman.initialised else math.nan)
