"""Events inside ghost annotations versus outside (the paper's lens ghosts, §3 and Figure 4).

Per analysis window with annotated ghosts: the *ghost region* is the union of the annotated
disks (radius + ``ghost_margin``) minus the sun zone; the *outside* is the rest of the sensor
minus the sun zone. Counting events and exposure [px²·s] in both gives

- ghost contrast = (events/exposure inside) / (events/exposure outside) — above 1 where the
  ghosts produce events (a visible ghost), ≈ 1 for annotations of ghosts too faint to fire;
- ghost event fraction = events inside / all events of those windows.

Areas are counted on a 2-px sampling grid over each disk's bounding box (exact to a few
percent for radii ≥ 10 px).
"""

from __future__ import annotations

import math

import numpy as np

from sunsim.analysis.blocks import TimeBins

GHOST_FIELDS = ("inside_events", "inside_exposure", "outside_events", "outside_exposure", "events")
"""Payload of a time block: events and exposure [px²·s] inside and outside ghosts, all events."""


def _grid(
    x0: float, x1: float, y0: float, y1: float, width: int, height: int, step: float
) -> tuple[np.ndarray, np.ndarray]:
    xs = np.arange(max(0.0, math.floor(x0)), min(width - 1.0, math.ceil(x1)) + 1e-9, step)
    ys = np.arange(max(0.0, math.floor(y0)), min(height - 1.0, math.ceil(y1)) + 1e-9, step)
    return np.meshgrid(xs, ys)


class GhostAccumulator:
    """Inside/outside counts per time block (module docstring)."""

    def __init__(
        self, width: int, height: int, sun_zone: float, margin: float, origin_us: int, block_us: int, max_bins: int
    ):
        self.width, self.height, self.sun_zone, self.margin = width, height, sun_zone, margin
        self.bins = TimeBins(origin_us, block_us, max_bins, (len(GHOST_FIELDS),))
        self.windows = 0

    def _areas(
        self, ghosts: list[tuple[float, float, float]], centre: tuple[float, float] | None
    ) -> tuple[float, float]:
        """(ghost-region area, sun-zone area on the sensor) [px²]."""
        step = 2.0
        sun_area = 0.0
        if centre is not None:
            gx, gy = _grid(
                centre[0] - self.sun_zone,
                centre[0] + self.sun_zone,
                centre[1] - self.sun_zone,
                centre[1] + self.sun_zone,
                self.width,
                self.height,
                1.0,
            )
            sun_area = float(np.count_nonzero(np.hypot(gx - centre[0], gy - centre[1]) <= self.sun_zone))
        x0 = min(g[0] - g[2] for g in ghosts) - self.margin
        x1 = max(g[0] + g[2] for g in ghosts) + self.margin
        y0 = min(g[1] - g[2] for g in ghosts) - self.margin
        y1 = max(g[1] + g[2] for g in ghosts) + self.margin
        gx, gy = _grid(x0, x1, y0, y1, self.width, self.height, step)
        inside = np.zeros(gx.shape, dtype=bool)
        for x, y, r in ghosts:
            inside |= np.hypot(gx - x, gy - y) <= r + self.margin
        if centre is not None:
            inside &= np.hypot(gx - centre[0], gy - centre[1]) > self.sun_zone
        return float(np.count_nonzero(inside)) * step * step, sun_area

    def add(
        self,
        events: np.ndarray,
        ghosts: list[tuple[float, float, float]],
        centre: tuple[float, float] | None,
        cx: np.ndarray | float | None,
        cy: np.ndarray | float | None,
        duration_s: float,
        t_us: int,
    ) -> None:
        """Add one window: its events, ghosts (x, y, r) [px], window centroid and per-event
        centroid [px] (None: unknown), covered duration [s], time [µs]. No ghosts: ignored."""
        if not ghosts or duration_s <= 0:
            return
        g_area, s_area = self._areas(ghosts, centre)
        out_area = max(self.width * self.height - g_area - s_area, 0.0)
        n_in = n_out = 0
        if events.size:
            x, y = events["x"].astype(np.float64), events["y"].astype(np.float64)
            in_ghost = np.zeros(events.size, dtype=bool)
            for gx, gy, r in ghosts:
                in_ghost |= np.hypot(x - gx, y - gy) <= r + self.margin
            in_sun = np.hypot(x - cx, y - cy) <= self.sun_zone if centre is not None else np.zeros(events.size, bool)
            n_in = int(np.count_nonzero(in_ghost & ~in_sun))
            n_out = int(np.count_nonzero(~in_ghost & ~in_sun))
        payload = np.array([n_in, g_area * duration_s, n_out, out_area * duration_s, events.size], dtype=np.float64)
        self.bins.add(t_us, payload)
        self.windows += 1


def ghost_contrast(total: np.ndarray) -> float | None:
    """Inside / outside density of summed :data:`GHOST_FIELDS` payloads (None if undefined)."""
    n_in, e_in, n_out, e_out, _ = total
    if e_in <= 0 or e_out <= 0 or n_out <= 0:
        return None
    return float((n_in / e_in) / (n_out / e_out))


def ghost_event_fraction(total: np.ndarray) -> float | None:
    """Events inside ghosts / all events of the annotated windows (None if no events)."""
    return float(total[0] / total[4]) if total[4] > 0 else None
