"""Synthetic event clouds with a known sun spot, for tests and throughput benchmarks.

Not a simulation of the optics: a black-sun ring is a set of events scattered around a circle
with a Gaussian radial spread; background noise is uniform over the sensor. Everything is drawn
from an explicit ``numpy.random.Generator``, and coordinates are rounded to pixel centres
(events off the sensor are dropped).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from sunsim.events.dtype import EVENT_DTYPE
from sunsim.scene.camera import CameraModel


def _pack(x: np.ndarray, y: np.ndarray, t: np.ndarray, p: np.ndarray, width: int, height: int) -> np.ndarray:
    xi, yi = np.rint(x), np.rint(y)
    keep = (xi >= 0) & (xi < width) & (yi >= 0) & (yi < height)
    ev = np.empty(int(keep.sum()), dtype=EVENT_DTYPE)
    ev["x"], ev["y"], ev["t"], ev["p"] = xi[keep], yi[keep], t[keep], p[keep]
    return ev


def _times(rng: np.random.Generator, n: int, t0_us: int, t1_us: int) -> np.ndarray:
    return rng.integers(t0_us, max(t1_us, t0_us + 1), size=n, dtype=np.int64)


def _polar(rng, centre, rr, th, t_us, p_on, sensor) -> np.ndarray:
    """Events at polar offsets (rr [px], th [rad]) from ``centre``, uniform times over ``t_us``
    [µs], a fraction ``p_on`` ON (draws the times, then the polarities, as before)."""
    n = rr.size
    return _pack(
        centre[0] + rr * np.cos(th),
        centre[1] + rr * np.sin(th),
        _times(rng, n, *t_us),
        (rng.random(n) < p_on).astype(np.int8),
        *sensor,
    )


def ring_events(
    rng: np.random.Generator,
    centre: tuple[float, float],
    radius: float,
    n: int,
    t_us: tuple[int, int] = (0, 10_000),
    sensor: tuple[int, int] = (1280, 720),
    sigma: float = 0.7,
    p_on: float = 0.6,
    arc: tuple[float, float] = (0.0, 2 * np.pi),
) -> np.ndarray:
    """``n`` events on a ring of ``radius`` [px] about ``centre`` [px], radial spread ``sigma`` [px].

    Angles are uniform over ``arc`` [rad]; times uniform over ``t_us`` [µs]; a fraction ``p_on``
    is ON. Returns an unsorted event array (events off the ``sensor`` (width, height) dropped).
    """
    th = rng.uniform(arc[0], arc[1], n)
    rr = radius + sigma * rng.standard_normal(n)
    return _polar(rng, centre, rr, th, t_us, p_on, sensor)


def disk_events(
    rng: np.random.Generator,
    centre: tuple[float, float],
    radius: float,
    n: int,
    t_us: tuple[int, int] = (0, 10_000),
    sensor: tuple[int, int] = (1280, 720),
    p_on: float = 0.6,
) -> np.ndarray:
    """``n`` events uniform over a filled disk of ``radius`` [px] (area-uniform), like a lit patch."""
    th = rng.uniform(0, 2 * np.pi, n)
    rr = radius * np.sqrt(rng.random(n))
    return _polar(rng, centre, rr, th, t_us, p_on, sensor)


def noise_events(
    rng: np.random.Generator, n: int, t_us: tuple[int, int] = (0, 10_000), sensor: tuple[int, int] = (1280, 720)
) -> np.ndarray:
    """``n`` background events uniform over the sensor and ``t_us`` [µs], polarity 50/50."""
    w, h = sensor
    return _pack(
        rng.integers(0, w, n).astype(np.float64),
        rng.integers(0, h, n).astype(np.float64),
        _times(rng, n, *t_us),
        rng.integers(0, 2, n).astype(np.int8),
        w,
        h,
    )


def merge_events(*parts: np.ndarray) -> np.ndarray:
    """Concatenate event arrays and sort them by t (stable)."""
    ev = np.concatenate(parts)
    return ev[np.argsort(ev["t"], kind="stable")]


def bouncing_centre(t: np.ndarray, sensor: tuple[int, int], speed: float, margin: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """Centre (x, y) [px] at times ``t`` [s] of a spot sweeping left and right at ``speed`` [px/s].

    It moves along the middle row between ``margin`` and width − ``margin``, reversing at the ends.
    """
    w, h = sensor
    span = w - 2 * margin
    phase = np.mod(np.asarray(t, dtype=np.float64) * speed, 2 * span)
    x = margin + np.where(phase < span, phase, 2 * span - phase)
    return x, np.full_like(x, (h - 1) / 2)


def moving_ring_stream(
    duration: float,
    rate: float = 833_000.0,
    camera: CameraModel | None = None,
    speed: float = 100.0,
    radius: float = 38.0,
    noise_fraction: float = 0.2,
    ghost_fraction: float = 0.05,
    chunk: float = 0.5,
    seed: int = 0,
) -> Iterator[np.ndarray]:
    """Chunks (sorted by t) of a ring moving over the sensor for ``duration`` [s] at ``rate`` [ev/s].

    The ring (radius [px], spread 0.7 px) follows :func:`bouncing_centre` at ``speed`` [px/s]; a
    fainter ghost ring of 1.6× the radius sits at the centre's mirror image through the principal
    point; ``noise_fraction`` of the events are uniform background. Chunks span ``chunk`` [s].
    """
    cam = camera or CameraModel.centred(1280, 720, 0.00486, 40.0)
    sensor = (cam.width, cam.height)
    rng = np.random.default_rng(seed)
    n_chunks = int(np.ceil(duration / chunk))
    for i in range(n_chunks):
        t0, t1 = i * chunk, min((i + 1) * chunk, duration)
        n = int(rng.poisson(rate * (t1 - t0)))
        n_noise = int(n * noise_fraction)
        t_us = (int(round(t0 * 1e6)), int(round(t1 * 1e6)))
        ring_t = np.sort(_times(rng, n - n_noise, *t_us))
        ghost = rng.random(ring_t.size) < ghost_fraction / max(1.0 - noise_fraction, 1e-9)
        cx, cy = bouncing_centre(ring_t * 1e-6, sensor, speed)
        cx = np.where(ghost, 2 * cam.cx - cx, cx)
        cy = np.where(ghost, 2 * cam.cy - cy, cy)
        th = rng.uniform(0, 2 * np.pi, ring_t.size)
        rr = np.where(ghost, 1.6 * radius, radius) + 0.7 * rng.standard_normal(ring_t.size)
        p = (rng.random(ring_t.size) < 0.6).astype(np.int8)
        ring = _pack(cx + rr * np.cos(th), cy + rr * np.sin(th), ring_t, p, *sensor)
        yield merge_events(ring, noise_events(rng, n_noise, t_us, sensor))


def moving_ring_truth(
    duration: float, camera: CameraModel | None = None, speed: float = 100.0, interval: float = 0.1
) -> dict[str, np.ndarray]:
    """Ground truth of :func:`moving_ring_stream` every ``interval`` [s], as telemetry columns."""
    cam = camera or CameraModel.centred(1280, 720, 0.00486, 40.0)
    t = np.arange(int(np.floor(duration / interval + 1e-9)) + 1) * interval
    x, y = bouncing_centre(t, (cam.width, cam.height), speed)
    v = cam.unproject(x, y)
    alpha, beta = cam.alpha_beta_of_vector(v)
    return {
        "t": t, "x": x, "y": y, "alpha": alpha, "beta": beta,
        "sun_x": v[:, 0], "sun_y": v[:, 1], "sun_z": v[:, 2], "on_sensor": cam.on_sensor(x, y),
    }


def scripted_windows(
    seed: int,
    centres: np.ndarray,
    radius: float,
    sun_events: np.ndarray | int,
    ghosts: tuple[tuple[float, float, float, int], ...] = (),
    noise: int = 1000,
    sensor: tuple[int, int] = (1280, 720),
    window_us: int = 10_000,
) -> list[np.ndarray]:
    """One sorted event array per window k = 0 … len(centres) − 1, covering [k·w, (k+1)·w) [µs].

    ``centres`` (N, 2) [px]: the Sun's ring centre per window (NaN: the Sun is away; centres off
    the sensor give the on-sensor part of the ring); ``sun_events``: its events per window (one
    number or one per window); ``ghosts``: fixed rings (x, y, radius [px], events per window);
    ``noise``: uniform background events per window. A stand-in for the Sun entering, leaving
    and coming back with ghosts present, not a simulation of the optics.
    """
    rng = np.random.default_rng(seed)
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    n_sun = np.broadcast_to(np.asarray(sun_events, dtype=np.int64), (centres.shape[0],))
    out = []
    for k, (cx, cy) in enumerate(centres):
        span = (k * window_us, (k + 1) * window_us)
        parts = [noise_events(rng, noise, span, sensor)]
        parts += [ring_events(rng, (gx, gy), gr, gn, span, sensor) for gx, gy, gr, gn in ghosts]
        if np.isfinite(cx) and np.isfinite(cy):
            parts.append(ring_events(rng, (cx, cy), radius, int(n_sun[k]), span, sensor))
        out.append(merge_events(*parts))
    return out


def bin_events(events: np.ndarray, factor: int) -> np.ndarray:
    """The same events on a sensor binned ``factor`` × ``factor`` (x, y → x // f, y // f)."""
    out = events.copy()
    out["x"] //= factor
    out["y"] //= factor
    return out


def binned_camera(camera: CameraModel, factor: int) -> CameraModel:
    """The camera of a sensor binned ``factor`` × ``factor``: pitch × f, the principal point moved
    to binned pixel coordinates ((c + 0.5)/f − 0.5), the same lens."""
    from dataclasses import replace

    return replace(camera, width=camera.width // factor, height=camera.height // factor,
                   pixel_pitch_mm=camera.pixel_pitch_mm * factor,
                   cx=(camera.cx + 0.5) / factor - 0.5, cy=(camera.cy + 0.5) / factor - 0.5)
