"""How the statistics of one event sequence are measured (windows, radii, cell sizes).

:class:`AnalysisConfig` is a typed config (TOML, validated into a frozen
:class:`~sunsim.config.base.StrictModel`). Every field has a default, so ``AnalysisConfig()`` is
the reference setting; a TOML file may override any of them (:func:`load_analysis_config`).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, model_validator

from sunsim.config.base import StrictModel, Time, load_config


class AnalysisConfig(StrictModel):
    """How the statistics of one sequence are measured (defaults tuned for the Sun-E rig:
    1280×720 IMX636, 40 mm lens, Sun image radius ≈ 38 px, moving ≈ 144 px/s)."""

    window: Time = Field(default=0.01, gt=0, le=1.0, description="s")
    """Analysis window 𝕋 [s]: the unit of the centroid, radial, ghost and benchmark passes
    (the Sun-E paper's event frames and benchmark use 10 ms)."""
    rate_bin: Time = Field(default=0.001, gt=0, le=1.0, description="s")
    """Finest bin of the event-rate curve [s] (used for time alignment); bins double in width
    when a stream would need more than ``rate_max_bins``."""
    rate_max_bins: int = Field(default=65536, ge=64)
    """Largest number of rate bins kept (memory: 16 bytes each)."""
    block_max_bins: int = Field(default=256, ge=8)
    """Time bins kept for the block bootstrap (their width doubles as the stream grows)."""
    bootstrap_blocks: int = Field(default=32, ge=2)
    """Blocks the bootstrap resamples (consecutive time bins merged into this many)."""
    bootstrap_resamples: int = Field(default=200, ge=20)
    """Bootstrap resamples per statistic; σ is the standard deviation over them."""
    seed: int = 0
    """Seed of the bootstrap's random generator (results are reproducible)."""
    radial_max: float = Field(default=200.0, gt=0, description="px")
    """Outer radius of the radial profile around the sun centroid [px] (≈ 5 Sun radii)."""
    radial_bin: float = Field(default=1.0, gt=0, description="px")
    """Radial bin width [px]."""
    sun_zone: float = Field(default=80.0, gt=0, description="px")
    """Radius of the sun zone around the centroid [px] (≈ 2 Sun radii: disk, ring and blur);
    excluded from noise, flare and ghost-background measurements."""
    far_from_sun: float = Field(default=200.0, gt=0, description="px")
    """Noise is measured only in cells farther than this from the centroid [px]."""
    background_window: Time = Field(default=0.5, gt=0, description="s")
    """Window of the flare and noise analysis [s]: counts are pooled over this long. The Sun
    moves ≈ 70 px in 0.5 s; flare regions shift more slowly (paper §3, Figure 5)."""
    cell: int = Field(default=8, ge=1, description="px")
    """Side of the square cells the flare and noise analysis pools pixels into [px]."""
    flare_sigma: float = Field(default=5.0, gt=0)
    """A cell is *hot* for one polarity when its count exceeds the background median b by
    ``flare_sigma``·√(b + 1) ..."""
    flare_contrast: float = Field(default=3.0, ge=1)
    """... and is at least ``flare_contrast``·(b + 1)."""
    flare_min_cells: int = Field(default=2, ge=1)
    """Smallest flare region (8-connected hot cells of one polarity) counted [cells]."""
    ghost_margin: float = Field(default=0.0, ge=0, description="px")
    """Margin added to each annotated ghost radius when counting events inside ghosts [px]."""
    ghost_min_relative_intensity: float = Field(default=0.0, ge=0)
    """Ghost annotations fainter than this (relative to the direct sun image) are ignored."""
    iei_min: Time = Field(default=1e-6, gt=0, description="s")
    """Lower edge of the logarithmic inter-event-interval histogram [s] (below: one bin)."""
    iei_max: Time = Field(default=1000.0, gt=0, description="s")
    """Upper edge of that histogram [s] (above: clipped into the last bin)."""
    iei_bins_per_decade: int = Field(default=20, ge=2)
    """Logarithmic bins per decade of the interval histogram."""
    align_min_correlation: float = Field(default=0.3, ge=-1, le=1)
    """Weakest rate cross-correlation peak accepted as a time alignment; below it the two
    sequences are aligned on their first events instead (with a note)."""
    align_max_offset: Time | None = Field(default=None, gt=0, description="s")
    """Largest offset searched [s], measured from the first-event alignment (None: any)."""
    snapshots: int = Field(default=4, ge=1, le=16)
    """Event frames kept for figures (evenly spread over the stream)."""
    frame_windows: tuple[Time, ...] = (0.001, 0.01, 0.1)
    """Windows [s] of the event-frame distances (the paper's frames use 10 ms)."""
    frame_cell: int = Field(default=4, ge=1, description="px")
    """Pooling cell of the event-frame histograms [px]."""
    frame_max_pairs: int = Field(default=600, ge=1)
    """Frame pairs compared per window length (evenly strided over the overlap)."""
    focal_length_mm: float = Field(default=40.0, gt=0, description="mm")
    """Lens EFL for files without intrinsics (Sun-E: 40 mm), for the benchmarks."""
    pixel_pitch_mm: float = Field(default=0.00486, gt=0, description="mm")
    """Pixel pitch for files without intrinsics (IMX636: 4.86 µm), for the benchmarks."""

    @model_validator(mode="after")
    def _ranges(self) -> AnalysisConfig:
        if self.iei_min >= self.iei_max:
            raise ValueError("iei_min must be below iei_max")
        if self.far_from_sun < self.sun_zone:
            raise ValueError("far_from_sun must be at least sun_zone")
        if not self.frame_windows or any(w <= 0 for w in self.frame_windows):
            raise ValueError("frame_windows must be positive times")
        return self

    @property
    def window_us(self) -> int:
        """The analysis window in whole microseconds."""
        return max(1, int(round(self.window * 1e6)))

    @property
    def background_window_us(self) -> int:
        """The background window [µs], a whole number (≥ 1) of analysis windows."""
        return max(1, int(round(self.background_window / self.window))) * self.window_us


def load_analysis_config(path: str | Path) -> AnalysisConfig:
    """Read and validate an analysis TOML file; problems raise :class:`~sunsim.core.errors.ConfigError`."""
    return load_config(AnalysisConfig, path)
