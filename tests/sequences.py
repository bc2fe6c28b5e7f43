"""Synthetic Sun-E-like sequences for the analysis and validation tests, generated with numpy.

A sun ring (radius 38 px, radial spread 1 px, 60 % ON) moves along the middle row at 100 px/s
with a rate modulated in time (so rate curves have structure to align on), over uniform Poisson
background noise. With ``black_sun`` the background is suppressed inside the disk (the
saturated centre fires no events). Optionally a fainter ghost ring at the centre's mirror
image with 0.1 s annotations, and t_0 offsets of the clock.
"""

from __future__ import annotations

import numpy as np

from sunsim.events.dtype import EVENT_DTYPE
from sunsim.scene.camera import CameraModel

WIDTH, HEIGHT = 640, 480


def _pack(x, y, t, p, width, height):
    xi, yi = np.rint(x), np.rint(y)
    keep = (xi >= 0) & (xi < width) & (yi >= 0) & (yi < height)
    ev = np.empty(int(keep.sum()), dtype=EVENT_DTYPE)
    ev["x"], ev["y"], ev["t"], ev["p"] = xi[keep], yi[keep], t[keep], p[keep]
    return ev


def centre_at(t_s, width=WIDTH, height=HEIGHT, speed=100.0, x0=150.0):
    """Sun centroid (x, y) [px] at times t [s]."""
    t_s = np.asarray(t_s, dtype=np.float64)
    return x0 + speed * t_s, np.full_like(t_s, (height - 1) / 2)


def make_sequence(
    duration=2.0,
    ring_rate=60_000.0,
    noise_hz_px=0.3,
    seed=0,
    black_sun=True,
    ghost=False,
    radius=38.0,
    width=WIDTH,
    height=HEIGHT,
):
    """(events sorted by t [µs], telemetry columns, ghost annotations or None)."""
    rng = np.random.default_rng(seed)
    # ring: inhomogeneous Poisson by thinning, rate ∝ 1 + 0.6 sin(2π t / 0.37 s)
    n = rng.poisson(ring_rate * duration * 1.6)
    t = rng.uniform(0, duration, n)
    t = t[rng.random(n) < (1 + 0.6 * np.sin(2 * np.pi * t / 0.37)) / 1.6]
    cx, cy = centre_at(t, width, height)
    th = rng.uniform(0, 2 * np.pi, t.size)
    rr = radius + rng.standard_normal(t.size)
    parts = [
        _pack(
            cx + rr * np.cos(th),
            cy + rr * np.sin(th),
            np.rint(t * 1e6),
            (rng.random(t.size) < 0.6).astype(np.int8),
            width,
            height,
        )
    ]
    # background noise
    m = rng.poisson(noise_hz_px * width * height * duration)
    nt = rng.uniform(0, duration, m)
    nx, ny = rng.integers(0, width, m).astype(float), rng.integers(0, height, m).astype(float)
    if black_sun:
        ccx, ccy = centre_at(nt, width, height)
        keep = np.hypot(nx - ccx, ny - ccy) > radius - 3
        nt, nx, ny = nt[keep], nx[keep], ny[keep]
    parts.append(_pack(nx, ny, np.rint(nt * 1e6), rng.integers(0, 2, nt.size).astype(np.int8), width, height))
    gh = None
    if ghost:
        k = rng.poisson(0.15 * ring_rate * duration)
        gt = rng.uniform(0, duration, k)
        gx, gy = centre_at(gt, width, height)
        gx, gy = (width - 1) - gx, (height - 1) - gy
        th = rng.uniform(0, 2 * np.pi, k)
        gr = 1.6 * radius + rng.standard_normal(k)
        parts.append(
            _pack(
                gx + gr * np.cos(th),
                gy + gr * np.sin(th),
                np.rint(gt * 1e6),
                (rng.random(k) < 0.5).astype(np.int8),
                width,
                height,
            )
        )
        ta = np.arange(0, duration + 1e-9, 0.1)
        ax, ay = centre_at(ta, width, height)
        gh = {
            "t": ta,
            "ghost_id": np.zeros(ta.size, int),
            "surface_a": np.ones(ta.size, int),
            "surface_b": np.full(ta.size, 2),
            "x": (width - 1) - ax,
            "y": (height - 1) - ay,
            "radius": np.full(ta.size, 1.6 * radius + 4),
            "relative_intensity": np.full(ta.size, 0.01),
        }
    ev = np.concatenate(parts)
    ev = ev[np.argsort(ev["t"], kind="stable")]
    ts = np.arange(0, duration + 1e-9, 0.1)
    x, y = centre_at(ts, width, height)
    cam = CameraModel.centred(width, height, 0.00486, 40.0)
    alpha, beta = cam.alpha_beta(x, y)
    tel = {"t": ts, "x": x, "y": y, "alpha": alpha, "beta": beta, "on_sensor": cam.on_sensor(x, y)}
    return ev, tel, gh
