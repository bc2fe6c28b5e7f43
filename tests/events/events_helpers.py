"""Helpers shared by the events-stage tests (a uniquely named module, importable from tests/events)."""

from __future__ import annotations

import numpy as np

from sunsim.events import PixelArray, PixelParams, numba_available
from sunsim.events.matching import match_events

BACKENDS = ["numpy"] + (["numba"] if numba_available() else [])


def quiet_params(width: int = 8, height: int = 4, **changes) -> PixelParams:
    """IMX636 defaults without noise, hot pixels, mismatch or high-pass (tests add what they need)."""
    base = dict(leak_rate=0.0, shot_rate=0.0, hot_pixel_fraction=0.0, threshold_sigma=0.0, hpf_cutoff=1e-9)
    base.update(changes)
    return PixelParams.nominal(width, height, **base)


def run_frames(arr: PixelArray, frame_at, times: np.ndarray) -> np.ndarray:
    """Reset at times[0] and step through ``times`` with ``frame_at(t)``; all events in one array."""
    arr.reset(frame_at(times[0]), float(times[0]))
    out = [arr.step(frame_at(t), float(t))[0] for t in times[1:]]
    return np.concatenate(out)


def run_checked_frames(arr: PixelArray, frames: list[np.ndarray], dt: float) -> tuple[np.ndarray, list[tuple]]:
    """Reset on frames[0], then check and step each later frame k at k·``dt`` [s]: all events in
    one array, and per step (change ratio, signal and noise events, ds_fire, t_safe, pixels
    updated) — what the GPU path's identity tests compare."""
    arr.reset(frames[0], 0.0)
    events, stats = [], []
    for k in range(1, len(frames)):
        change = arr.check(frames[k])
        ev, s = arr.step(frames[k], k * dt, checked=True)
        events.append(ev)
        stats.append((change, s.n_signal, s.n_noise, s.ds_fire, s.t_safe, s.pixels_updated))
    return np.concatenate(events), stats


def per_pixel(events: np.ndarray, width: int) -> dict[tuple[int, int], np.ndarray]:
    """Event times [µs] keyed by (pixel index, polarity), in time order."""
    key = events["y"].astype(np.int64) * width + events["x"]
    out: dict[tuple[int, int], np.ndarray] = {}
    for k in np.unique(np.stack([key, events["p"]], axis=1), axis=0):
        sel = (key == k[0]) & (events["p"] == k[1])
        out[(int(k[0]), int(k[1]))] = events["t"][sel]
    return out


def matched_timing_errors(ev_a: np.ndarray, ev_ref: np.ndarray, width: int, fast_gap_us: float = 2000.0):
    """Compare two event streams pixel by pixel (:func:`sunsim.events.matching.match_events`):
    (share of (pixel, polarity) keys with the same event count, |Δt| [µs] of matched events whose
    same-pixel interval in ``ev_ref`` is ≤ ``fast_gap_us`` (rim pixels), |Δt| of all matched events)."""
    m = match_events(ev_a, ev_ref, width, fast_gap_us)
    return m.share_same_count, m.rim_errors_us, m.errors_us
