"""Benchmark parameters: the Sun-E method (Algorithm 1, eq. 4–9) and the maskless TFS adaptation.

A benchmark config is plain data, validated into frozen models; every field has a default, so an
empty file (or ``BenchmarkConfig()``) is the reference setting. File layout::

    window = "10 ms"            # the interval 𝕋 shared by all methods
    beta = "atan2"              # β of the metrics: "atan2" (all quadrants) or "eq2" (arctan as written)

    [sun_e]
    epsilon = 0.5               # eq. 7: central region radius, fraction of r
    arc_width = 0.08            # eq. 8: δ [R]
    gamma = 3.0                 # consistency p = exp(−γ (δ_j/R)²) [1/R²]
    suppression = 1.0           # eq. 9: λ
    density_threshold = 0.02    # Algorithm 1 input ρ: minimum ρ_j (eq. 6)

    [sun_e.kalman]
    process_noise = 7.0         # white-acceleration spectral density [R²/s³]
    measurement_noise = 0.04    # σ of a fitted centre [R]

    [tfs]
    top_pixels = 0.175          # [R²]

**Scale-free units.** Every length is in units of R, the radius [px] of the Sun's image on the
sensor, derived from the camera's intrinsics K and the Sun's angular radius:
R = f_px · tan(0.2665°) (:mod:`sunsim.benchmarks.scale`): ≈ 38.3 px on the Sun-E rig (IMX636,
4.86 µm pixels, 40 mm lens), ≈ 9.6 px on the 320×180 preview. So a preview, a full-resolution
file and another lens use the same parameters. A few lengths have a floor in pixels where the
pixel grid itself sets the limit (named per field). Event counts are not scaled: binning keeps
every event. The defaults were chosen on the Sun-E rig (the Sun moves at ≈ 144 px/s = 3.8 R/s for
the gimbal's 1°/s) and are justified field by field; the paper gives none of these values.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from sunsim.benchmarks.scale import SUN_ANGULAR_RADIUS_DEG
from sunsim.config.base import StrictModel, Time, load_config


class KalmanConfig(StrictModel):
    """Constant-velocity Kalman filter on the centroid, state (x, y, vx, vy); noise in units of R."""

    process_noise: float = Field(default=7.0, gt=0, description="R²/s³")
    """Spectral density q of the white acceleration driving the velocity [R²/s³]. 7 (≈ 1e4 px²/s³
    on the rig) lets the velocity wander by √(q·𝕋) = 0.26 R/s (10 px/s) per 10 ms window: enough to
    follow a gimbal start, stop or reversal (3.8 R/s) within a few tenths of a second."""
    measurement_noise: float = Field(default=0.04, gt=0, description="R")
    """Standard deviation of one fitted circle centre [R] (0.04 R = 1.5 px on the rig): the fit of
    a ring blurred by ≈ 1.5 px of motion per window and a few outlier pixels scatters by ≈ 1 px.
    Floored at 1 px (pixel quantisation; :data:`sunsim.benchmarks.kalman.MIN_SIGMA_PX`)."""
    initial_velocity_sigma: float = Field(default=5.0, gt=0, description="R/s")
    """Standard deviation of the velocity when the filter starts at rest [R/s]; covers the gimbal's
    1°/s (3.8 R/s) with margin."""


class SunEConfig(StrictModel):
    """Parameters of the Sun-E tracker (Algorithm 1 and eq. 4–9 of the paper); lengths in R."""

    sun_angular_radius_deg: float = Field(default=SUN_ANGULAR_RADIUS_DEG, gt=0, le=5, description="deg")
    """Angular radius of the Sun [deg] that sets R = f_px · tan(this) (0.533° / 2 seen from Earth)."""
    epsilon: float = Field(default=0.5, gt=0, lt=1)
    """ε of eq. 7: radius of the central region, as a fraction of the candidate radius r. The
    saturated "black sun" fills the disk up to a ring a few pixels wide, so 0.5 r lies well inside
    it even for a centre that is a few pixels off."""
    arc_width: float = Field(default=0.08, gt=0, description="R")
    """δ of eq. 8 [R]: half-width of the band around the fitted circle whose events count as arc
    events (0.08 R = 3 px on the rig: the edge moves ≈ 1.4 px per 10 ms and is blurred by 1–2 px).
    Floored at 0.75 px, the half-diagonal of a pixel, so that a binned ring keeps its arc."""
    gamma: float = Field(default=3.0, ge=0, description="1/R²")
    """γ of the consistency penalty p_j = exp(−γ (δ_j/R)²) (eq. 9's p_j, with δ_j in units of R):
    p = 0.74 at 0.32 R (12 px on the rig), 0.05 at 1 R from the predicted centre."""
    suppression: float = Field(default=1.0, ge=0)
    """λ of eq. 9. A uniformly filled disk has n·π(εr)² events in its central region and n·2πrδ
    in the inner half of the arc band, so it scores negative for r > 2δ/(λε²) (0.64 R with the
    defaults; the Sun's ring ≈ 1–1.5 R); a black-sun ring, with an empty centre, keeps its arc count."""
    density_threshold: float = Field(default=0.02, ge=0, le=1)
    """Sun density threshold ρ (Algorithm 1 input): a candidate needs ρ_j ≥ this fraction of the
    window's events inside its circle (eq. 6). The Sun's ring holds tens of percent of a window's
    events; 0.02 only rejects circles fitted to specks of noise or to faint ghosts."""
    gate: float = Field(default=4.0, gt=0)
    """Consistency check (sunsim's): a candidate is consistent with the track when the Mahalanobis
    distance of its centre from the prediction, in the Kalman innovation covariance
    S = H P Hᵀ + R_meas, is at most this (4: a 2-D χ² tail of 3e-4). The gate widens by itself
    while the filter coasts without measurements, as P grows."""
    min_contour_points: float = Field(default=0.5, gt=0, description="R")
    """Minimum number of boundary pixels of a contour to be fitted, in units of R (0.5 R = 19
    pixels on the rig, a 30° arc of the Sun's image); floored at 6 pixels. Isolated noise pixels
    give contours of 1–8 points."""
    min_radius: float = Field(default=0.25, gt=0, description="R")
    """Smallest candidate radius [R] (10 px on the rig). Short fragments of a sparse ring and
    clusters of noise fit to circles of a few pixels."""
    max_radius: float = Field(default=4.0, gt=0, description="R")
    """Largest candidate radius [R] (150 px on the rig); rejects near-straight flare edges, whose
    algebraic fit diverges."""
    close: float = Field(default=0.05, ge=0, description="R")
    """Radius of a morphological closing (disk of 2c + 1 pixels, c = round(close · R)) of the binary
    frame before contour extraction (0: none, the frame as the paper builds it); 2 px on the rig,
    0 on the preview, whose ring is dense. Bridges the gaps of a sparse ring so that it stays one
    contour: on the synthetic benchmark at 100 kev/s the centroid error is 0.19 px with 2 px and
    3.8 px with 1 px (fragments give short arcs with poor fits)."""
    frame_polarity: Literal["on", "all"] = "on"
    """Events of the binary frame whose contours give the candidates: ``on`` (the paper) or
    ``all`` (both polarities)."""
    frame_min_events: tuple[int, ...] = (1, 2)
    """Binary ON frames whose contours give the candidates: for each entry k, the pixels with at
    least k ON events in the window ((1,): the paper's frame, any event). sunsim's default adds
    k = 2: around a simulated Sun the flare halo fires ON events over 35–100 px from the centre
    (≈ 0.2 per pixel per 10 ms), which fill the k = 1 frame into one blob whose contour mixes the
    black sun's edge with the halo's; the Sun's rim pixels fire ≈ 1–5 times, so the k = 2 frame
    keeps a clean leading arc. On 3 s of scene 2 the Sun has a contour within R/2 in 1 of 300
    windows with (1,), in 300 of 300 with (1, 2); a sparse ring (≲ 1 ON event per rim pixel) is
    found in the k = 1 frame. Counts: the preview's rim pixels fire about as often as
    full-resolution ones."""
    contour_mode: Literal["list", "external"] = "list"
    """OpenCV retrieval mode: ``list`` keeps inner boundaries (the hole of a closed ring, i.e. the
    black sun's edge) as candidates, ``external`` only outer ones."""
    refine: bool = True
    """Refine each algebraic circle fit by geometric least squares (the paper's fit "using a least
    squares initialization"); False keeps the algebraic fit alone."""
    sun_radius: tuple[float, float] = (0.7, 2.0)
    """Sun-like candidates (sunsim's track start and reacquisition): radius range [R]. The event
    ring lies on the edge of the blurred, saturated disk, at 1–1.6 R in sunsim's scenes."""
    sun_max_centre_ratio: float = Field(default=0.3, ge=0)
    """Sun-like: at most this ratio of the event density (per pixel²) within ε·r of the centre to
    the density in the arc band (the black sun: ≈ 0; a lit patch or flare: ≳ 1)."""
    sun_min_arc_coverage: float = Field(default=0.4, ge=0, le=1)
    """Sun-like: at least this fraction of the on-sensor part of the circle (32 sectors) holds arc
    events. A moving Sun fires along its leading (ON) and trailing (OFF) edges: ≈ 0.6–1."""
    sun_min_arc_events: int = Field(default=30, ge=1)
    """Sun-like: at least this many arc events (ρ_j^arc); a count, unchanged by binning."""
    reacquire_wins: int = Field(default=3, ge=1)
    """Reacquisition (sunsim's): a Sun-like candidate outside the gate and more than R from the
    prediction replaces the track when it beats the gated winner (in S without the penalty p), or
    there is none, in this many consecutive windows at a consistent position (within R/2 from one
    window to the next): 30 ms at 10 ms windows."""
    drop_after: int = Field(default=50, ge=1)
    """After this many consecutive windows without an accepted candidate (0.5 s at 10 ms) the
    filter is dropped and the track restarts on the next Sun-like candidate."""
    kalman: KalmanConfig = KalmanConfig()

    @model_validator(mode="after")
    def _ranges(self) -> SunEConfig:
        if self.min_radius >= self.max_radius:
            raise ValueError(f"min_radius ({self.min_radius}) must be below max_radius ({self.max_radius})")
        if not self.frame_min_events or min(self.frame_min_events) < 1:
            raise ValueError(f"frame_min_events {self.frame_min_events}: need one or more counts >= 1")
        lo, hi = self.sun_radius
        if not 0 < lo < hi:
            raise ValueError(f"sun_radius {self.sun_radius}: need 0 < low < high")
        return self


class TFSConfig(StrictModel):
    """TFS adapted to a maskless camera: weighted centroid of the most active pixels, then a Hough
    circle search in the region around it; lengths in units of R."""

    polarity: Literal["all", "on"] = "all"
    """Events counted for pixel activity: both polarities (TFS counts pixel firings) or ON only."""
    top_pixels: float = Field(default=0.175, gt=0, description="R²")
    """Number of most active pixels (highest event count in the window) in the weighted centroid,
    in units of R² (the area of the Sun's ring scales with it): 0.175 R² = 256 pixels on the rig,
    where the ring covers ≈ 500 pixels per 10 ms window; floored at 8 pixels."""
    min_events: int = Field(default=30, ge=1)
    """Windows with fewer events are not searched (no detection)."""
    min_pixel_events: int = Field(default=1, ge=1)
    """A pixel is *active* with at least this many events in the window; only active pixels enter
    the centroid and the Hough image. 1 (every event) is the paper's TFS; 2 is sunsim's option
    that removes the background floor (a background pixel almost never fires twice in 10 ms, a
    pixel on the Sun's edge ≈ 10 times), so that ghosts and flare stop giving circles while the
    Sun is off the sensor."""
    roi_half_size: float = Field(default=2.6, gt=0, description="R")
    """Half side of the square region around the weighted centroid searched by the Hough
    transform [R] (100 px on the rig). Covers the whole disk even when the activity is a one-sided
    crescent, whose centroid is offset from the centre by ≈ 2r/π."""
    blur_sigma: float = Field(default=0.04, ge=0, description="R")
    """Gaussian blur of the event-count image before the Hough transform [R] (1.5 px; 0: none)."""
    canny_threshold: float = Field(default=60.0, gt=0)
    """Upper Canny threshold of cv2.HoughCircles (``param1``), on the count image scaled to 0–255."""
    accumulator_threshold: float = Field(default=0.31, gt=0, description="R")
    """Accumulator threshold of cv2.HoughCircles (``param2``, minimum votes of a centre), in units
    of R as the votes grow with the circumference: 12 on the rig; floored at 4."""
    min_radius: float = Field(default=0.26, gt=0, description="R")
    """Smallest circle radius searched [R] (10 px on the rig); floored at 2 px."""
    max_radius: float = Field(default=2.1, gt=0, description="R")
    """Largest circle radius searched [R] (80 px on the rig)."""

    @model_validator(mode="after")
    def _radius_range(self) -> TFSConfig:
        if self.min_radius >= self.max_radius:
            raise ValueError(f"min_radius ({self.min_radius}) must be below max_radius ({self.max_radius})")
        if self.roi_half_size < self.max_radius:
            raise ValueError(f"roi_half_size ({self.roi_half_size}) must be at least max_radius ({self.max_radius})")
        return self


class BenchmarkConfig(StrictModel):
    """All benchmark parameters: the shared window 𝕋, the metrics' β, one section per method."""

    window: Time = Field(default=0.01, gt=0, le=10.0, description="s")
    """Interval 𝕋 [s] (Sun-E's event frames accumulate 10 ms). Windows are aligned to t = 0 µs:
    window k covers [k𝕋, (k+1)𝕋)."""
    beta: Literal["atan2", "eq2"] = "atan2"
    """Azimuth β of the metrics: ``atan2`` (two-argument, (−180°, 180°], errors wrapped) or
    ``eq2`` (the paper's eq. 2 as written, arctan of the ratio, (−90°, 90°), errors not wrapped);
    they differ for centroids left of the principal point and blow up alike near α = 0."""
    sun_e: SunEConfig = SunEConfig()
    tfs: TFSConfig = TFSConfig()

    @property
    def window_us(self) -> int:
        """The window 𝕋 in whole microseconds (at least 1)."""
        return max(1, int(round(self.window * 1e6)))

    def with_window(self, window: float | str) -> BenchmarkConfig:
        """A copy with another window (seconds, or a string such as ``"10 ms"``), validated."""
        return type(self).model_validate({**self.model_dump(), "window": window})

    def with_options(self, **fields: object) -> BenchmarkConfig:
        """A copy with top-level fields replaced (e.g. ``beta="eq2"``), validated."""
        return type(self).model_validate({**self.model_dump(), **fields})


def load_benchmark_config(path: str | Path) -> BenchmarkConfig:
    """Read and validate a benchmark TOML file; problems raise :class:`~sunsim.core.errors.ConfigError`."""
    return load_config(BenchmarkConfig, path)
