"""Flare regions and the noise rate: cell counts pooled over background windows.

Per background window (``background_window``, default 0.5 s) the events are counted per
polarity in square cells of ``cell`` px. Cells near the Sun (within ``sun_zone`` of any
centroid of the window's analysis windows) and inside annotated ghosts are *excluded*. For each
polarity the background level b is the median per-pixel count of the remaining cells; a cell
with expected background e = b·(its pixels) is *hot* when its count c satisfies
c > e + ``flare_sigma``·√(e + 1) and c ≥ ``flare_contrast``·(e + 1).

- Flare regions (our definition of the paper's off-axis "regions of both positive and negative
  event activity", §3 and Figure 5): 8-connected groups of at least ``flare_min_cells`` hot
  cells of one polarity. Per window: number, area [px²] and events of ON and of OFF regions.
- Noise rate far from the sun [ev/px/s]: events in cells that are not excluded, not hot, and
  farther than ``far_from_sun`` from every centroid, divided by their pixels × the window
  length. Its σ is Poisson (√N / exposure), exact for a Poisson background.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

REGION_FIELDS = ("t_s", "polarity", "area_px", "events", "x", "y")
"""Columns of the flare-region table (time [s], 1 = ON / 0 = OFF, area [px²], events, centroid [px])."""
WINDOW_FIELDS = (
    "duration_s",
    "events",
    "on_regions",
    "off_regions",
    "on_area_px",
    "off_area_px",
    "region_events",
    "noise_events",
    "noise_exposure_px_s",
)
"""Columns of the per-background-window table."""


@dataclass
class _Open:
    index: int
    counts: np.ndarray  # (2, ny, nx): OFF, ON
    duration_s: float
    events: int
    centres: list
    ghosts: list


class BackgroundAccumulator:
    """Collects analysis windows into background windows and analyses each (module docstring)."""

    def __init__(
        self,
        width: int,
        height: int,
        start_us: int,
        window_us: int,
        cell: int,
        sun_zone: float,
        far_from_sun: float,
        sigma: float,
        contrast: float,
        min_cells: int,
        ghost_margin: float,
        max_regions: int = 5000,
    ):
        self.width, self.height, self.cell = width, height, cell
        self.nx, self.ny = math.ceil(width / cell), math.ceil(height / cell)
        self.start_us, self.window_us = start_us, window_us
        self.sun_zone, self.far, self.sigma, self.contrast = sun_zone, far_from_sun, sigma, contrast
        self.min_cells, self.ghost_margin, self.max_regions = min_cells, ghost_margin, max_regions
        px_x = np.minimum(cell, width - np.arange(self.nx) * cell)
        px_y = np.minimum(cell, height - np.arange(self.ny) * cell)
        self.pixels = (px_y[:, None] * px_x[None, :]).astype(np.float64)
        self.cx = np.arange(self.nx) * cell + (px_x - 1) / 2
        self.cy = np.arange(self.ny) * cell + (px_y - 1) / 2
        self.half_diag = cell / math.sqrt(2)
        self.rows: list[list[float]] = []
        self.regions: list[list[float]] = []
        self.hot_maps = np.zeros((2, self.ny, self.nx), dtype=np.int32)
        self._open: _Open | None = None

    def add(
        self,
        events: np.ndarray,
        t_start_us: int,
        duration_s: float,
        centre: tuple[float, float] | None,
        ghosts: list[tuple[float, float, float]],
    ) -> None:
        """Add one analysis window (events, start [µs], covered duration [s], centroid [px] or
        None, ghosts (x, y, r) [px])."""
        k = (t_start_us - self.start_us) // self.window_us
        if self._open is None or self._open.index != k:
            self.finish()
            self._open = _Open(k, np.zeros((2, self.ny, self.nx)), 0.0, 0, [], [])
        o = self._open
        if events.size:
            lin = (events["p"].astype(np.int64) * self.ny + events["y"] // self.cell) * self.nx + events[
                "x"
            ] // self.cell
            o.counts += np.bincount(lin, minlength=2 * self.ny * self.nx).reshape(2, self.ny, self.nx)
        o.duration_s += duration_s
        o.events += int(events.size)
        if centre is not None:
            o.centres.append(centre)
        o.ghosts.extend(ghosts)

    def _near(self, points: list[tuple[float, float]], radii: list[float]) -> np.ndarray:
        """Cells whose centre lies within radius (+ half a cell diagonal) of any point."""
        mask = np.zeros((self.ny, self.nx), dtype=bool)
        for (px, py), r in zip(points, radii, strict=True):
            rr = r + self.half_diag
            mask |= (self.cx[None, :] - px) ** 2 + (self.cy[:, None] - py) ** 2 <= rr * rr
        return mask

    def finish(self) -> None:
        """Analyse the open background window (call once after the last analysis window)."""
        o, self._open = self._open, None
        if o is None or o.duration_s <= 0:
            return
        sun = self._near(o.centres, [self.sun_zone] * len(o.centres))
        ghost = self._near([(g[0], g[1]) for g in o.ghosts], [g[2] + self.ghost_margin for g in o.ghosts])
        eligible = ~sun & ~ghost
        far = eligible & ~self._near(o.centres, [self.far] * len(o.centres))
        hot = np.zeros((2, self.ny, self.nx), dtype=bool)
        if eligible.any():
            for pol in (0, 1):
                c = o.counts[pol]
                b = float(np.median(c[eligible] / self.pixels[eligible]))
                e = b * self.pixels
                hot[pol] = eligible & (c > e + self.sigma * np.sqrt(e + 1.0)) & (c >= self.contrast * (e + 1.0))
        quiet = far & ~hot[0] & ~hot[1]
        noise_events = float(o.counts[:, quiet].sum())
        noise_exposure = float(self.pixels[quiet].sum()) * o.duration_s
        t_s = (self.start_us + (o.index + 0.5) * self.window_us) * 1e-6
        n_reg, area, reg_events = [0, 0], [0.0, 0.0], 0.0
        for pol in (1, 0):
            labels, n = ndimage.label(hot[pol], structure=np.ones((3, 3), dtype=bool))
            if n == 0:
                continue
            idx = np.arange(1, n + 1)
            cells = ndimage.sum_labels(np.ones_like(labels), labels, idx)
            px = ndimage.sum_labels(self.pixels, labels, idx)
            ev = ndimage.sum_labels(o.counts[pol], labels, idx)
            ys, xs = (
                ndimage.sum_labels(w * o.counts[pol], labels, idx)
                for w in (
                    np.broadcast_to(self.cy[:, None], labels.shape),
                    np.broadcast_to(self.cx[None, :], labels.shape),
                )
            )
            for j in np.flatnonzero(cells >= self.min_cells):
                n_reg[pol] += 1
                area[pol] += float(px[j])
                reg_events += float(ev[j])
                self.hot_maps[pol][labels == idx[j]] += 1
                if len(self.regions) < self.max_regions and ev[j] > 0:
                    self.regions.append(
                        [t_s, pol, float(px[j]), float(ev[j]), float(xs[j] / ev[j]), float(ys[j] / ev[j])]
                    )
        self.rows.append(
            [
                o.duration_s,
                float(o.events),
                n_reg[1],
                n_reg[0],
                area[1],
                area[0],
                reg_events,
                noise_events,
                noise_exposure,
            ]
        )

    def table(self) -> np.ndarray:
        """Per-background-window rows (columns :data:`WINDOW_FIELDS`), shape (n, 9)."""
        return np.asarray(self.rows, dtype=np.float64).reshape(-1, len(WINDOW_FIELDS))

    def region_table(self) -> np.ndarray:
        """Flare regions (columns :data:`REGION_FIELDS`), shape (n, 6)."""
        return np.asarray(self.regions, dtype=np.float64).reshape(-1, len(REGION_FIELDS))
