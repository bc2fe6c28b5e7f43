"""The Sun-E method (Algorithm 1) on synthetic event clouds with a known black-sun ring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.benchmarks.config import SunEConfig
from sunsim.benchmarks.kalman import ConstantVelocityKalman
from sunsim.benchmarks.sun_e import SunETracker
from sunsim.benchmarks.synthetic import (
    disk_events,
    merge_events,
    noise_events,
    ring_events,
)
from sunsim.events.stream.windows import Window

W, H = 1280, 720


def _window(ev, k=0, w_us=10_000):
    return Window(k, k * w_us, (k + 1) * w_us, ev)


def _detect(ev, config=None):
    return SunETracker(W, H, config).step(_window(ev))


def test_finds_ring_among_ghost_disk_and_noise():
    rng = np.random.default_rng(1)
    ev = merge_events(
        ring_events(rng, (400.3, 300.7), 38, 6000),
        ring_events(rng, (900.0, 420.0), 60, 800),  # faint ghost
        disk_events(rng, (200.0, 520.0), 40, 3000),  # lit flare patch
        noise_events(rng, 1500),
    )
    est = _detect(ev)
    assert est.detected
    assert math.hypot(est.x - 400.3, est.y - 300.7) < 0.5
    assert est.r == pytest.approx(38, abs=2)


def test_partial_arc_at_sensor_edge():
    """The Sun half off the left edge: only an arc (and a straight cut) is on the sensor."""
    rng = np.random.default_rng(2)
    ev = merge_events(ring_events(rng, (-8.0, 350.0), 38, 5000), noise_events(rng, 1500))
    est = _detect(ev)
    assert est.detected
    assert math.hypot(est.x + 8.0, est.y - 350.0) < 1.5


def test_central_suppression_prefers_ring_over_filled_disk():
    """A bright filled disk has more arc events than the ring; only λ·ρ_center rejects it, and
    sunsim's Sun-like start (empty centre) never starts on it."""
    rng = np.random.default_rng(3)
    ev = merge_events(
        ring_events(rng, (300.0, 300.0), 38, 3000),
        disk_events(rng, (900.0, 400.0), 40, 30_000),
        noise_events(rng, 500),
    )
    est = _detect(ev)
    assert math.hypot(est.x - 300.0, est.y - 300.0) < 1.0
    cands = SunETracker(W, H).candidates_of(ev)
    disk = min(cands, key=lambda c: math.hypot(c.cx - 900, c.cy - 400))
    assert disk.centre_count > disk.arc_count and not disk.valid and not disk.sun_like
    free = SunETracker(W, H, SunEConfig(suppression=0.0)).candidates_of(ev)
    best = max(free, key=lambda c: c.raw_score)  # without λ the disk scores highest ...
    assert math.hypot(best.cx - 900, best.cy - 400) < 5.0 and best.valid and not best.sun_like
    without = _detect(ev, SunEConfig(suppression=0.0))  # ... but is not Sun-like
    assert math.hypot(without.x - 300.0, without.y - 300.0) < 1.0


def test_no_events_or_noise_only_gives_no_detection():
    rng = np.random.default_rng(4)
    tr = SunETracker(W, H)
    assert not tr.step(_window(noise_events(rng, 0))).detected
    assert not tr.step(_window(noise_events(rng, 3000), 1)).detected
    assert math.isnan(tr.step(_window(noise_events(rng, 3000), 2)).x)  # never initialised


def _moving(rng, k, x0=200.0, v=1.0, jump_at=None, jump=(200.0, 0.0)):
    x, y = x0 + v * k, 360.0
    if jump_at is not None and k >= jump_at:
        x, y = x + jump[0], y + jump[1]
    span = (k * 10_000, (k + 1) * 10_000)
    return merge_events(ring_events(rng, (x, y), 38, 4000, t_us=span), noise_events(rng, 800, span))


def test_tracks_moving_ring_and_learns_velocity():
    rng = np.random.default_rng(5)
    tr = SunETracker(W, H)
    for k in range(60):
        est = tr.step(_window(_moving(rng, k), k))
        assert est.detected
    assert abs(est.x - (200.0 + 59)) < 0.5
    assert tr.kalman.x[2] == pytest.approx(100.0, abs=10.0)  # 1 px per 10 ms = 100 px/s


def test_innovation_gate_rejects_a_jump_then_reacquires():
    """The ring jumps 200 px (≈ 5 R): outside the innovation gate, the filter coasts on its
    prediction until the Sun-like challenger has won ``reacquire_wins`` consecutive windows."""
    rng = np.random.default_rng(6)
    config = SunEConfig(reacquire_wins=3)
    tr = SunETracker(W, H, config)
    for k in range(30):
        tr.step(_window(_moving(rng, k, jump_at=30), k))
    assert tr.starts == 1
    for k in range(30, 32):
        est = tr.step(_window(_moving(rng, k, jump_at=30), k))
        assert not est.detected
        assert abs(est.x - (200.0 + k)) < 1.0  # the filter coasts on its prediction
        assert any(c.sun_like and not c.gated and c.mahalanobis > config.gate for c in tr.candidates)
        assert tr.wins == k - 29
    est = tr.step(_window(_moving(rng, 32, jump_at=30), 32))  # third consecutive win: re-initialised
    assert est.detected and abs(est.x - (400.0 + 32)) < 0.5 and tr.starts == 2
    for k in range(33, 40):
        est = tr.step(_window(_moving(rng, k, jump_at=30), k))
        assert est.detected and abs(est.x - (400.0 + k)) < 0.5


def test_track_dropped_after_misses():
    rng = np.random.default_rng(16)
    tr = SunETracker(W, H, SunEConfig(drop_after=5))
    for k in range(10):
        tr.step(_window(_moving(rng, k), k))
    for k in range(10, 14):
        est = tr.step(_window(noise_events(rng, 800, (k * 10_000, (k + 1) * 10_000)), k))
        assert not est.detected and math.isfinite(est.x)
    est = tr.step(_window(noise_events(rng, 800, (140_000, 150_000)), 14))
    assert not est.detected and math.isnan(est.x) and not tr.kalman.initialised


def test_gate_is_the_innovation_covariance():
    """The Mahalanobis distance of a candidate uses S = P_xy + σ² (σ = 0.04 R, ≥ 1 px)."""
    kf = ConstantVelocityKalman(SunEConfig().kalman, scale=38.0)
    kf.initialise((100.0, 100.0))
    s = kf.innovation_covariance()
    assert s == pytest.approx(np.eye(2) * 2 * (0.04 * 38.0) ** 2)
    assert kf.mahalanobis((100.0 + math.sqrt(2) * 0.04 * 38.0 * 3, 100.0)) == pytest.approx(3.0)
    kf.predict(0.5)  # coasting: the gate widens
    assert kf.mahalanobis((110.0, 100.0)) < 3.0
    tiny = ConstantVelocityKalman(SunEConfig().kalman, scale=5.0)
    assert tiny.sigma_z == 1.0  # pixel floor


def test_density_threshold_gates_candidates():
    """A clean ring beside a burst of 200 000 events on a 3×3 hot patch: ρ_j of the ring < 2 %."""
    rng = np.random.default_rng(7)
    hot = disk_events(rng, (100.0, 100.0), 1.0, 200_000)
    ev = merge_events(ring_events(rng, (600.0, 300.0), 38, 3000), hot)
    cands = SunETracker(W, H).candidates_of(ev)
    ring = min(cands, key=lambda c: math.hypot(c.cx - 600, c.cy - 300))
    assert ring.density < 0.02 and not ring.accepted
    assert _detect(ev, SunEConfig(density_threshold=0.001)).detected


def test_scores_follow_equations_6_to_9():
    """Hand-placed events: 4 in the centre, 8 on the arc, 2 just outside the band."""
    rng = np.random.default_rng(8)
    ring = ring_events(rng, (500.0, 400.0), 30, 3000, sigma=0.3)
    extra = np.zeros(14, dtype=ring.dtype)
    extra["x"] = [500, 501, 499, 500] + [530, 470, 500, 500, 531, 469, 500, 500] + [536, 464]
    extra["y"] = [400, 400, 400, 401] + [400, 400, 430, 370, 400, 400, 431, 369] + [400, 400]
    ev = merge_events(ring, extra)
    tr = SunETracker(W, H)
    (best,) = [c for c in tr.candidates_of(ev) if c.valid and abs(c.r - 30) < 1.5][:1]
    d = np.hypot(ev["x"] - best.cx, ev["y"] - best.cy)
    delta = tr.geometry.arc_width
    assert delta == pytest.approx(0.08 * tr.geometry.sun_radius)
    assert best.density == pytest.approx(np.mean(d <= best.r))
    assert best.centre_count == np.count_nonzero(d <= 0.5 * best.r) == 4
    assert best.arc_count == np.count_nonzero(np.abs(d - best.r) <= delta)
    assert best.score == pytest.approx(best.arc_count - best.centre_count)  # p = 1 without a state
    tr.step(_window(ev))  # with a state, S_j = (ρ_arc − λ ρ_center) · exp(−γ (δ_j/R)²)
    moved = [c for c in tr.candidates_of(ev) if c.valid and abs(c.r - 30) < 1.5][0]
    px, py = tr.kalman.position
    dist2 = ((moved.cx - px) ** 2 + (moved.cy - py) ** 2) / tr.geometry.sun_radius**2
    assert moved.score == pytest.approx(moved.raw_score * math.exp(-3.0 * dist2))


def test_constant_velocity_kalman():
    kf = ConstantVelocityKalman()
    assert math.isnan(kf.position[0])
    kf.predict(0.01)  # no state yet: nothing happens
    assert not kf.initialised
    for k in range(200):
        if k:
            kf.predict(0.01)
        kf.update((10.0 + 0.5 * k, 20.0 - 0.25 * k))
    assert kf.x[2:] == pytest.approx([50.0, -25.0], abs=0.5)
    kf.predict(0.1)
    assert kf.position == pytest.approx((10.0 + 0.5 * 199 + 5.0, 20.0 - 0.25 * 199 - 2.5), abs=0.1)
    kf.reset()
    assert not kf.initialised
