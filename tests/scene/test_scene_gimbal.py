"""Gimbal trajectories, backlash and vibration."""

import numpy as np
import pytest

from sunsim.config.base import validate
from sunsim.config.scene import GimbalSection
from sunsim.config.trajectory import plan_trajectory
from sunsim.core.errors import ConfigError
from sunsim.scene.gimbal import Gimbal


def gimbal(segments, seed=1, duration=100.0, **extra):
    cfg = validate(GimbalSection, {"segments": segments, **extra}, None)
    return Gimbal(cfg, seed, duration)


QUIET = {"vibration": {"enabled": False}, "backlash": {"amount": 0}}


def test_trajectory_hits_terminal_angles_at_the_right_time():
    g = gimbal(
        [
            {"axis": "azimuth", "start": "30 deg", "rate": "1 deg/s", "end": "-30 deg"},
            {"hold": "2 s"},
            {"axis": "elevation", "end": "5 deg", "rate": "0.5 deg/s"},
        ],
        **QUIET,
    )
    np.testing.assert_allclose(g.plan.t, [0, 60, 62, 72])
    az, el = g.commanded([0, 30, 60, 61, 62, 67, 72, 90])
    np.testing.assert_allclose(az, [30, 0, -30, -30, -30, -30, -30, -30])
    np.testing.assert_allclose(el, [0, 0, 0, 0, 0, 2.5, 5, 5])
    np.testing.assert_allclose(g.actual([0, 60, 72])[0], [30, -30, -30])


def test_segment_start_must_continue_the_path():
    with pytest.raises(ConfigError, match=r"segments\[1\]\.start = 5 deg does not continue from -30 deg"):
        validate(
            GimbalSection,
            {"segments": [{"axis": "azimuth", "start": 30, "rate": 1, "end": -30}, {"axis": "azimuth", "start": 5, "rate": 1, "end": 10}]},
            "x.toml",
        )


def test_direction_label_is_checked_against_the_motion():
    seg = [{"axis": "azimuth", "start": 30, "rate": 1, "end": -30}]
    assert validate(GimbalSection, {"segments": seg, "direction": "left"}, None)
    with pytest.raises(ConfigError, match="direction = 'right' means azimuth increasing"):
        validate(GimbalSection, {"segments": seg, "direction": "right"}, None)
    with pytest.raises(ConfigError, match="direction 'down' needs|elevation"):
        validate(GimbalSection, {"segments": seg, "direction": "down"}, None)


def test_backlash_without_compensation_lags_by_half_the_play_and_stalls_after_reversal():
    b = 0.2
    g = gimbal(
        [{"axis": "azimuth", "start": 0, "rate": 1, "end": 10}, {"axis": "azimuth", "rate": 1, "end": 0}],
        vibration={"enabled": False},
        backlash={"amount": b, "compensation": False},
    )
    t = np.array([0.0, 5.0, 10.0, 10.1, 10.2, 15.0, 20.0])
    out = g.geared(t, "azimuth")
    cmd = g.commanded(t)[0]
    np.testing.assert_allclose(out[:3], cmd[:3] - b / 2, atol=1e-12)  # lag while moving up
    np.testing.assert_allclose(out[3:5], 10 - b / 2, atol=1e-12)  # stalled while the play is taken up
    np.testing.assert_allclose(out[5:], cmd[5:] + b / 2, atol=1e-12)  # lag on the way back
    # Query order must not matter (the play operator is path dependent).
    perm = np.array([6, 2, 0, 4, 1, 5, 3])
    np.testing.assert_allclose(g.geared(t[perm], "azimuth"), out[perm])


def test_backlash_compensation_cancels_the_play():
    g = gimbal(
        [{"axis": "azimuth", "start": 0, "rate": 1, "end": 10}, {"axis": "azimuth", "rate": 2, "end": -4}],
        vibration={"enabled": False},
        backlash={"amount": 0.3, "compensation": True},
    )
    t = np.linspace(0, 20, 2001)
    np.testing.assert_allclose(g.geared(t, "azimuth"), g.commanded(t)[0], atol=1e-12)


def test_vibration_jitter_rms_and_jumps():
    seg = [{"hold": "100 s"}]
    g = gimbal(seg, duration=100.0, backlash={"amount": 0}, vibration={"jitter_rms": "0.001 deg", "jump_rate": 0})
    t = np.linspace(0, 100, 200_001)
    jit = g.vibration(t, "azimuth")
    assert jit.std() == pytest.approx(0.001, rel=0.15)
    # Jumps: Poisson count, a discontinuity at each jump time.
    g = gimbal(seg, duration=1000.0, backlash={"amount": 0}, vibration={"jitter_rms": 0, "jump_rate": "0.05 Hz", "jump_rms": "0.02 deg"})
    n = g.jump_times.size
    assert abs(n - 50) < 4 * np.sqrt(50)
    tj = g.jump_times[0]
    before, after = g.vibration(np.array([tj - 1e-6, tj + 1e-6]), "azimuth")
    assert abs(after - before) > 1e-5


def test_same_seed_same_motion_other_seed_other_motion():
    seg = [{"axis": "azimuth", "start": 30, "rate": 1, "end": -30}]
    t = np.linspace(0, 60, 6001)
    a1 = gimbal(seg, seed=7, duration=60).actual(t)
    a2 = gimbal(seg, seed=7, duration=60).actual(t)
    a3 = gimbal(seg, seed=8, duration=60).actual(t)
    np.testing.assert_array_equal(a1, a2)
    assert not np.allclose(a1[0], a3[0])


def test_plan_has_knots_for_each_segment():
    cfg = validate(GimbalSection, {"segments": [{"axis": "elevation", "start": 10, "rate": 1, "end": -10}]}, None)
    plan = plan_trajectory(cfg)
    assert plan.end_time == 20.0
    np.testing.assert_allclose(plan.elevation, [10, -10])


@pytest.mark.parametrize("name", ["sun-e-01.toml", "sun-e-02.toml", "alternatives/h0-sun-e-05.toml", "alternatives/h2-sun-e-04.toml"])
def test_one_time_gearbox_equals_the_sequence_form(name):
    """The gearbox at one time (the renderer asks per frame: played knots once, then one step)
    is the general sorted-sequence form for a one-element array, bit for bit, at random
    times, at the knots and just around them, before the first knot and after the last."""
    from sunsim_testpaths import REPO

    import sunsim

    g = sunsim.load_scene(REPO / "scenes" / name).rig().gimbal
    knots = g.plan.t
    rng = np.random.default_rng(3)
    times = np.concatenate([rng.uniform(-1.0, knots[-1] + 1.0, 200), knots, knots + 1e-9, knots - 1e-9])
    for axis in ("azimuth", "elevation"):
        if g._backlash_plan(axis) is None:
            continue
        for t in times:
            one = g.geared(float(t), axis)
            ref = g._geared_general(np.array([t]), axis)[0]
            assert float(one) == float(ref), (axis, t)
