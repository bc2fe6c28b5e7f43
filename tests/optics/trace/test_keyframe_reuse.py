"""Keyframes on revisited directions (:func:`sunsim.optics.trace.motion.keyframe_plan`): a gimbal
going back and forth renders each direction once, every keyframe stays on the sun's path, and a
reused keyframe's frames are those of a render at its direction."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.optics.trace.motion import keyframe_plan


def _sweep(amplitude_deg: float = 2.0, rate_deg_s: float = 1.0, wobble_deg: float = 0.0):
    """Sun vectors of a triangle-wave azimuth sweep (±amplitude at rate), with an optional
    sinusoidal elevation wobble, as a vectorised callable of time [s]."""
    period = 4 * amplitude_deg / rate_deg_s

    def sun(t):
        t = np.asarray(t, dtype=np.float64)
        phase = np.mod(t, period) / period
        az = np.radians(amplitude_deg * (4 * np.abs(phase - 0.5) - 1))
        el = np.radians(wobble_deg * np.sin(2 * np.pi * t / 3.7) + 0.3)
        return np.stack([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)], axis=-1)

    return sun


def _angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def test_without_reuse_the_plan_is_the_spacing_rule():
    sun = _sweep()
    plan = keyframe_plan(sun, 20.0, 0.25, reuse_deg=0.0)
    assert np.array_equal(plan.source, np.arange(plan.times.size))
    v = sun(plan.times)
    assert np.allclose(plan.sun, v / np.linalg.norm(v, axis=1, keepdims=True), atol=1e-15)
    turn = _angle_deg(v[1:], v[:-1])
    assert turn[:-1].max() < 0.25 + 0.006 and np.median(turn) == pytest.approx(0.25, abs=0.006)


@pytest.mark.parametrize("wobble", [0.0, 0.004])
def test_a_back_and_forth_sweep_renders_each_direction_once(wobble):
    sun = _sweep(wobble_deg=wobble)
    plain = keyframe_plan(sun, 40.0, 0.25, reuse_deg=0.0)
    plan = keyframe_plan(sun, 40.0, 0.25, reuse_deg=0.02)
    one_leg = 4.0 / 0.25  # a leg turns 4 deg
    assert plain.n_rendered > 9 * one_leg
    assert plan.n_rendered <= 1.3 * one_leg + 2, plan.n_rendered
    # about as many keyframes as the plain rule (no cluster of cheap ones)
    assert plan.times.size <= 1.06 * plain.times.size
    # every keyframe's direction is its source's, within the reuse radius of the path there
    src = plan.source
    assert np.all(src <= np.arange(src.size)) and np.all(src[src] == src)
    assert np.array_equal(plan.sun, plan.sun[src])
    assert _angle_deg(plan.sun, sun(plan.times)).max() <= 0.02 + 1e-9
    # the directions of consecutive keyframes stay about the spacing apart
    assert _angle_deg(plan.sun[1:], plan.sun[:-1]).max() <= 0.25 + 2 * 0.02 + 0.006
    last = plan.last_use
    assert np.all(last[src == np.arange(src.size)] >= np.flatnonzero(src == np.arange(src.size)))


def test_a_one_way_sweep_reuses_nothing():
    sun = _sweep(amplitude_deg=10.0)
    plan = keyframe_plan(sun, 15.0, 0.25, reuse_deg=0.02)  # 15 deg of a 20 deg leg
    assert plan.n_rendered == plan.times.size
    with pytest.raises(ValueError, match="reuse_deg"):
        keyframe_plan(sun, 1.0, 0.25, reuse_deg=-1.0)


def test_reused_keyframes_are_renders_at_their_direction(preview_renderer):
    r = preview_renderer.variant(keyframe_reuse_deg=0.02)
    plan = r.keyframe_plan
    reused = np.flatnonzero(plan.source != np.arange(plan.source.size))
    assert reused.size > 0.5 * plan.source.size  # scene 4 goes back and forth
    k = int(reused[len(reused) // 2])
    kf = r.keyframe(k)
    assert kf.t_s == plan.times[k]
    fresh = r.variant()  # empty caches: renders the source direction itself
    direct = fresh.images(kf.sun)
    assert [im.name for im in kf.images] == [im.name for im in direct]
    for a, b in zip(kf.images, direct):
        assert np.array_equal(a.data, b.data) and (a.x0, a.y0) == (b.x0, b.y0)
    # a frame next to the reused keyframe matches a direct render as closely as the blend
    # between keyframes allows (tests/optics/trace/test_temporal.py)
    t = float(plan.times[k]) + 0.3 * float(plan.times[k + 1] - plan.times[k])
    moved = r.irradiance_at(t).irradiance.astype(np.float64)
    exact = r.render(r.rig.sun_vector(t), float(r.rig.irradiance(t))).irradiance.astype(np.float64)
    assert np.abs(moved - exact).sum() / exact.sum() < 0.035


def test_a_pass_renders_only_the_planned_keyframes(preview_renderer, monkeypatch):
    r = preview_renderer.variant(keyframe_reuse_deg=0.02)
    plan = r.keyframe_plan
    renders = []
    original = type(r).images
    monkeypatch.setattr(type(r), "images", lambda self, sun: renders.append(1) or original(self, sun))
    n = min(plan.times.size, 140)  # more than a round trip of scene 4
    for k in range(n - 1):
        r.keyframe(k), r.keyframe(k + 1)
    assert len(renders) == int(np.count_nonzero(plan.source[:n] == np.arange(n)))
    assert len(renders) < 0.6 * n
    small = preview_renderer.variant(keyframe_reuse_deg=0.02, cache_size=2)  # evicted renders are redone
    renders.clear()
    for k in range(n - 1):
        small.keyframe(k), small.keyframe(k + 1)
    assert len(r._packed) <= 48 and len(small._packed) <= 2 and len(small._cache) <= 6
    assert len(renders) > int(np.count_nonzero(plan.source[:n] == np.arange(n)))


def test_packing_is_lossless_and_halves_a_keyframe(preview_renderer):
    from sunsim.optics.trace.packing import pack, unpack

    images = preview_renderer.keyframe(3).images
    packed = pack(images)
    back = unpack(packed)
    assert [im.name for im in back] == [im.name for im in images]
    for a, b in zip(images, back):
        assert a.data.shape == b.data.shape and a.data.tobytes() == b.data.tobytes()
        assert (a.x0, a.y0, a.level, a.power_w) == (b.x0, b.y0, b.level, b.power_w)
        assert np.array_equal(a.jacobian, b.jacobian)
    assert packed.nbytes < 0.75 * sum(im.data.nbytes for im in images)
    odd = [images[0].__class__(**{**images[0].__dict__, "data": np.array([[-0.0, np.inf, 1e-45], [np.nan, 3.5, 0.0]], np.float32)})]
    assert unpack(pack(odd))[0].data.tobytes() == odd[0].data.tobytes()
