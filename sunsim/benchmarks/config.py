"""Benchmark parameters: the Sun-E method (Algorithm 1, eq. 4–9) and the maskless TFS adaptation.

A benchmark config is plain data, validated into frozen models; every field has a default, so an
empty file (or ``BenchmarkConfig()``) is the reference setting. File layout::

    window = "10 ms"            # the interval 𝕋 shared by all methods

    [sun_e]
    epsilon = 0.5               # eq. 7: central region radius, fraction of r
    arc_width = 3.0             # eq. 8: δ [px]
    gamma = 0.002               # Kalman consistency p = exp(−γ δ_j²) [1/px²]
    suppression = 1.0           # eq. 9: λ
    density_threshold = 0.02    # Algorithm 1 input ρ: minimum ρ_j (eq. 6)

    [sun_e.kalman]
    process_noise = 1e4         # white-acceleration spectral density [px²/s³]
    measurement_noise = 1.5     # σ of a fitted centre [px]

    [tfs]
    top_pixels = 256

Defaults were chosen for the Sun-E rig (IMX636, 4.86 µm pixels, 40 mm lens: the Sun's image has a
radius of ≈ 38 px and moves at ≈ 144 px/s for the gimbal's 1°/s) and are justified field by field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from sunsim.config.base import StrictModel, Time, load_config


class KalmanConfig(StrictModel):
    """Constant-velocity Kalman filter on the centroid, state (x, y, vx, vy) in px and px/s."""

    process_noise: float = Field(default=1.0e4, gt=0, description="px²/s³")
    """Spectral density q of the white acceleration driving the velocity [px²/s³]. 1e4 lets the
    velocity wander by √(q·𝕋) = 10 px/s per 10 ms window: enough to follow a gimbal start, stop or
    reversal (≈ 144 px/s) within a few tenths of a second, small against the motion itself."""
    measurement_noise: float = Field(default=1.5, gt=0, description="px")
    """Standard deviation of one fitted circle centre [px]. The algebraic fit of a 38-px ring
    blurred by ≈ 1.5 px of motion per window and a few outlier pixels scatters by about 1 px."""
    initial_velocity_sigma: float = Field(default=200.0, gt=0, description="px/s")
    """Standard deviation of the velocity when the filter starts at rest [px/s]; covers the
    Sun-E gimbal's 1°/s (≈ 144 px/s) with margin."""


class SunEConfig(StrictModel):
    """Parameters of the Sun-E tracker (Algorithm 1 and eq. 4–9 of the paper)."""

    epsilon: float = Field(default=0.5, gt=0, lt=1)
    """ε of eq. 7: radius of the central region, as a fraction of the candidate radius r. The
    saturated "black sun" fills the disk up to a ring a few pixels wide, so 0.5 r (≈ 19 px) lies
    well inside it even for a centre that is a few pixels off."""
    arc_width: float = Field(default=3.0, gt=0, description="px")
    """δ of eq. 8 [px]: half-width of the band around the fitted circle whose events count as arc
    events. The edge moves ≈ 1.4 px per 10 ms and is blurred by 1–2 px."""
    gamma: float = Field(default=2.0e-3, ge=0, description="1/px²")
    """γ of the consistency penalty p_j = exp(−γ δ_j²) [1/px²]: p = 0.82 at 10 px, 0.45 at 20 px,
    0.04 at 40 px from the predicted centre."""
    suppression: float = Field(default=1.0, ge=0)
    """λ of eq. 9. A uniformly filled disk has n·π(εr)² events in its central region and n·2πrδ
    in the inner half of the arc band, so it scores negative for r > 2δ/(λε²) = 24 px with the
    defaults (the Sun: ≈ 38 px); a black-sun ring, with an empty centre, keeps its arc count."""
    density_threshold: float = Field(default=0.02, ge=0, le=1)
    """Sun density threshold ρ (Algorithm 1 input): a candidate needs ρ_j ≥ this fraction of the
    window's events inside its circle (eq. 6). The Sun's ring holds tens of percent of a window's
    events; 0.02 only rejects circles fitted to specks of noise or to faint ghosts."""
    min_consistency: float = Field(default=0.01, gt=0, le=1)
    """Consistency check: candidates with p_j below this are rejected (Algorithm 1 then only
    predicts). 0.01 with the default γ is a gate of √(ln 100 / γ) ≈ 48 px around the prediction."""
    min_contour_points: int = Field(default=20, ge=3)
    """Minimum number of boundary pixels of a contour to be fitted: a 20-px arc is 30° of the
    Sun's 38-px image; isolated noise pixels have 1–8."""
    min_radius: float = Field(default=10.0, gt=0, description="px")
    """Smallest accepted fitted radius [px] (the Sun's image: ≈ 38 px). Short fragments of a
    sparse ring and clusters of noise fit to circles of a few pixels."""
    max_radius: float = Field(default=150.0, gt=0, description="px")
    """Largest accepted fitted radius [px]; rejects near-straight flare edges, whose algebraic fit
    diverges."""
    close_px: int = Field(default=2, ge=0)
    """Radius [px] of a morphological closing (disk of 2·close_px + 1) of the binary frame before
    contour extraction (0: none, the frame as the paper builds it). Bridges the gaps of a sparse
    ring so that it stays one contour: on the synthetic benchmark at 100 kev/s the centroid error
    is 0.19 px with 2 and 3.8 px with 1 (fragments give short arcs with poor fits); at 833 kev/s
    the two agree (0.03 px). Below ≈ 50 kev/s of ring events use a longer window 𝕋."""
    contour_mode: Literal["list", "external"] = "list"
    """OpenCV retrieval mode: ``list`` keeps inner boundaries (the hole of a closed ring, i.e. the
    black sun's edge) as candidates, ``external`` only outer ones."""
    reacquire_after: int = Field(default=50, ge=1)
    """After this many consecutive windows without an accepted candidate (0.5 s at 10 ms) the
    filter is dropped and re-initialised from the next best candidate."""
    kalman: KalmanConfig = KalmanConfig()

    @model_validator(mode="after")
    def _radius_range(self) -> SunEConfig:
        if self.min_radius >= self.max_radius:
            raise ValueError(f"min_radius ({self.min_radius}) must be below max_radius ({self.max_radius})")
        return self


class TFSConfig(StrictModel):
    """TFS adapted to a maskless camera: weighted centroid of the most active pixels, then a Hough
    circle search in the region around it."""

    polarity: Literal["all", "on"] = "all"
    """Events counted for pixel activity: both polarities (TFS counts pixel firings) or ON only."""
    top_pixels: int = Field(default=256, ge=1)
    """Number of most active pixels (highest event count in the window) in the weighted centroid.
    The Sun's ring covers ≈ 500 pixels per 10 ms window; 256 keeps its busiest half."""
    min_events: int = Field(default=30, ge=1)
    """Windows with fewer events are not searched (no detection)."""
    min_pixel_events: int = Field(default=2, ge=1)
    """A pixel is *active* with at least this many events in the window; only active pixels enter
    the centroid and the Hough image. A background pixel (≲ 1 % chance of an event per 10 ms)
    almost never fires twice, a pixel on the Sun's edge ≈ 10 times, so 2 removes the noise floor
    that otherwise lets the Hough transform find circles in pure noise."""
    roi_half_size: int = Field(default=100, ge=8, description="px")
    """Half side of the square region around the weighted centroid searched by the Hough
    transform [px]. Covers the whole 38-px disk even when the activity is a one-sided crescent,
    whose centroid is offset from the centre by ≈ 2r/π ≈ 24 px."""
    blur_sigma: float = Field(default=1.5, ge=0, description="px")
    """Gaussian blur of the event-count image before the Hough transform [px] (0: none)."""
    canny_threshold: float = Field(default=60.0, gt=0)
    """Upper Canny threshold of cv2.HoughCircles (``param1``), on the count image scaled to 0–255."""
    accumulator_threshold: float = Field(default=12.0, gt=0)
    """Accumulator threshold of cv2.HoughCircles (``param2``): minimum votes of a centre."""
    min_radius: int = Field(default=10, ge=1, description="px")
    """Smallest circle radius searched [px]."""
    max_radius: int = Field(default=80, ge=2, description="px")
    """Largest circle radius searched [px]."""

    @model_validator(mode="after")
    def _radius_range(self) -> TFSConfig:
        if self.min_radius >= self.max_radius:
            raise ValueError(f"min_radius ({self.min_radius}) must be below max_radius ({self.max_radius})")
        if self.roi_half_size < self.max_radius:
            raise ValueError(f"roi_half_size ({self.roi_half_size}) must be at least max_radius ({self.max_radius})")
        return self


class BenchmarkConfig(StrictModel):
    """All benchmark parameters: the shared window 𝕋 and one section per method."""

    window: Time = Field(default=0.01, gt=0, le=10.0, description="s")
    """Interval 𝕋 [s] (Sun-E's event frames accumulate 10 ms). Windows are aligned to t = 0 µs:
    window k covers [k𝕋, (k+1)𝕋)."""
    sun_e: SunEConfig = SunEConfig()
    tfs: TFSConfig = TFSConfig()

    @property
    def window_us(self) -> int:
        """The window 𝕋 in whole microseconds (at least 1)."""
        return max(1, int(round(self.window * 1e6)))

    def with_window(self, window: float | str) -> BenchmarkConfig:
        """A copy with another window (seconds, or a string such as ``"10 ms"``), validated."""
        return type(self).model_validate({**self.model_dump(), "window": window})


def load_benchmark_config(path: str | Path) -> BenchmarkConfig:
    """Read and validate a benchmark TOML file; problems raise :class:`~sunsim.core.errors.ConfigError`."""
    return load_config(BenchmarkConfig, path)
