"""Sun-E targets on hand-made statistics, and the shipped config files."""

from __future__ import annotations

import csv

import pytest
from sunsim_testpaths import SHARED

from sunsim.analysis import Stats
from sunsim.analysis.stats import STATISTICS
from sunsim.core.errors import ConfigError
from sunsim.validation import check_targets, load_targets, load_tolerances
from sunsim.validation.config import DEFAULT_TOLERANCES

TABLE1 = SHARED / "reference" / "sun-e-table1.csv"


def _scene_stats(mer: float, duration: float, ghosts: bool, **over) -> Stats:
    values = {
        "mean_rate_full_kev_s": (mer, 5.0),
        "duration_s": duration,
        "black_sun_contrast": 0.1,
        "black_sun_radius_px": 33.0,
        "ghost_contrast": 3.0 if ghosts else None,
        "flare_window_fraction": 0.6,
        "flare_bipolar_fraction": 0.3,
        "off_fraction": 0.45,
        "iei_p05_us": 200.0,
    }
    values.update(over)
    return Stats.from_values(values)


def _matching() -> dict[int, Stats]:
    tg = load_targets()
    out = {}
    for sc in tg.scene:
        extra = {}
        if sc.id == 9:
            extra = {"off_fraction": 0.35, "iei_p05_us": 400.0}
        out[sc.id] = _scene_stats(sc.mean_event_rate_kev_s, sc.duration_s, sc.ghosts, **extra)
    return out


def _by_name(results):
    return {r.target: r for r in results}


def test_targets_copy_table_1():
    tg = load_targets()
    rows = list(csv.DictReader(TABLE1.open())) if TABLE1.is_file() else []
    if not rows:
        pytest.skip("Table 1 CSV not present")
    scenes = tg.scenes()
    assert sorted(scenes) == [int(r["id"]) for r in rows]
    for r in rows:
        s = scenes[int(r["id"])]
        assert s.mean_event_rate_kev_s == float(r["mean_event_rate_kev_s"])
        assert s.duration_s == float(r["duration_s"]) and s.f_number == float(r["f_number"])
        assert s.ghosts == (r["ghosts"] == "yes") and s.flares == (r["flares"] == "yes")
        assert (s.alignment, s.direction, s.biases) == (r["alignment"], r["direction"], r["biases"])


def test_matching_scenes_pass_every_target():
    results = check_targets(_matching())
    assert all(r.passed for r in results), [r for r in results if not r.passed]
    names = _by_name(results)
    assert names["mer_f8_over_f5"].expected == pytest.approx(1224.7 / 832.3)
    assert names["mer_upper_over_lower"].expected == pytest.approx((750.4 + 699.1) / (784.7 + 782.1))
    assert names["mer_scene9_over_scene7"].simulated == pytest.approx(802.2 / 784.7)
    assert {f"ghosts.scene{i}" for i in range(1, 10)} <= set(names)
    assert "flares.scene5.highlight" in names


def test_deviations_fail_the_right_targets():
    stats = _matching()
    stats[4] = _scene_stats(830.0, 58, True)  # f/8 no brighter than f/5
    stats[2] = _scene_stats(649.6, 20, False, ghost_contrast=4.0)  # a ghost where Table 1 has none
    stats[3] = _scene_stats(654.0, 30, False, black_sun_contrast=1.2)  # no black sun
    stats[5] = _scene_stats(750.4, 58, False, flare_bipolar_fraction=0.05)  # Figure 5's ± regions weak
    stats[9] = _scene_stats(802.2, 58, False, off_fraction=0.5, iei_p05_us=400.0)  # more OFF than scene 7
    names = _by_name(check_targets(stats))
    failed = {k for k, r in names.items() if r.passed is False}
    assert failed == {
        "mer.scene4",
        "mer_f8_over_f5",
        "ghosts.scene2",
        "black_sun.scene3",
        "flares.scene5.highlight",
        "off_fraction_scene9_below_scene7",
    }
    assert names["mer.scene4"].ratio == pytest.approx(830.0 / 1224.7)


def test_missing_scenes_are_not_checkable():
    stats = _matching()
    del stats[7]
    stats[1] = _scene_stats(832.3, 60, True, ghost_contrast=None)
    names = _by_name(check_targets(stats))
    assert names["mer.scene7"].passed is None and "not given" in names["mer.scene7"].note
    assert names["mer_upper_over_lower"].passed is None
    assert names["off_fraction_scene9_below_scene7"].passed is None
    assert names["ghosts.scene1"].passed is None  # ghosts expected, none measured
    assert names["mer.scene1"].passed


def test_shipped_tolerances_cover_every_statistic():
    tol = load_tolerances()
    assert DEFAULT_TOLERANCES.is_file()
    assert set(STATISTICS) <= set(tol.statistics)
    assert {"frame_hellinger_10ms", "iei_wasserstein_decades"} <= set(tol.distances)


def test_bad_tolerance_file_is_a_config_error(tmp_path):
    bad = tmp_path / "t.toml"
    bad.write_text("[statistics.mean_rate_kev_s]\nrell = 0.1\n")
    with pytest.raises(ConfigError, match="rell"):
        load_tolerances(bad)
