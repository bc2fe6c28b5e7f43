"""compare(): self-comparison, time-shifted copies, doubled noise, reports and JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sunsim.analysis import AnalysisConfig, summarize
from sunsim.validation import (
    Tolerances,
    compare,
    comparison_table,
    estimate_alignment,
    write_report,
)

RES = (640, 480)


@pytest.fixture(scope="module")
def self_comparison(sequence):
    ev, tel, gh = sequence
    return compare([ev, ev.copy()], labels=["ref", "copy"], telemetry=tel, ghosts=gh, resolution=RES)


def test_self_comparison_has_zero_distance_and_passes(self_comparison):
    comp = self_comparison
    assert comp.passed
    (p,) = comp.pairings
    assert abs(p.alignment.offset_s) < 1e-4
    judged = [d for d in p.differences if d.delta is not None]
    assert len(judged) >= 20  # rates, polarity, radial, ghosts, flares, intervals, noise, benchmarks
    assert all(d.delta == 0 for d in judged)
    assert all(d.passed is not False for d in p.differences)
    values = {d.name: d.value for d in p.distances}
    assert set(values) >= {
        "frame_hellinger_1ms",
        "frame_hellinger_10ms",
        "frame_hellinger_100ms",
        "density_map_hellinger",
        "iei_wasserstein_decades",
        "rate_curve_l1",
    }
    assert all(v == pytest.approx(0.0, abs=1e-9) for v in values.values())
    assert all(d.n > 0 for d in p.distances)


def test_statistics_cover_the_brief(self_comparison):
    st = self_comparison.stats[0]
    for name in (
        "mean_rate_kev_s",
        "on_fraction",
        "black_sun_radius_px",
        "ring_width_px",
        "ghost_contrast",
        "flare_window_fraction",
        "iei_p01_us",
        "noise_rate_hz_px",
        "bench_sun-e_detection_rate",
        "bench_tfs_detection_rate",
    ):
        assert st.value(name) is not None, name
    assert st.get("mean_rate_kev_s").sigma > 0 and st.get("mean_rate_kev_s").method == "bootstrap"
    assert st.get("noise_rate_hz_px").method == "poisson"
    assert st.value("noise_rate_hz_px") == pytest.approx(0.3, rel=0.05)  # the generated background
    assert st.value("ghost_contrast") > 1.5  # the ghost ring is annotated and fires events
    assert st.centroid_source == "telemetry"


def test_time_shifted_copy_offset_is_recovered(sequence):
    ev, tel, _ = sequence
    shift_us = 321_700
    shifted = ev.copy()
    shifted["t"] += shift_us
    comp = compare(
        [ev, shifted], telemetry=[tel, {**tel, "t": tel["t"] + shift_us * 1e-6}], resolution=RES, benchmarks=False
    )
    al = comp.pairings[0].alignment
    assert al.method.startswith("rate cross-correlation")
    assert al.offset_s == pytest.approx(shift_us * 1e-6, abs=1e-3)
    assert al.correlation > 0.8  # 1 ms bins, shifted by a fraction of a bin
    assert comp.passed
    dist = {d.name: d.value for d in comp.pairings[0].distances}
    assert dist["frame_hellinger_100ms"] < 0.1  # aligned to within the sub-millisecond residual
    # with the offset given exactly the copy is identical frame by frame
    exact = compare([ev, shifted], resolution=RES, offset_s=shift_us * 1e-6, telemetry=False, benchmarks=False)
    assert exact.pairings[0].alignment.method == "given"
    assert all(d.value == pytest.approx(0.0, abs=1e-9) for d in exact.pairings[0].distances)


def test_drift_is_estimated(make):
    ev, _, _ = make(duration=3.0, seed=3, black_sun=False)
    cfg = AnalysisConfig(bootstrap_resamples=20)
    a = summarize(ev, telemetry=False, config=cfg, benchmarks=False, resolution=RES)
    stretched = ev.copy()
    drift, offset = 2e-3, 0.05
    stretched["t"] = np.rint(ev["t"] * (1 + drift) + offset * 1e6).astype(np.int64)
    b = summarize(stretched, telemetry=False, config=cfg, benchmarks=False, resolution=RES)
    al = estimate_alignment(a, b, drift=True)
    assert al.drift == pytest.approx(drift, abs=5e-4)
    assert al.offset_s == pytest.approx(offset, abs=2e-3)


def test_doubled_noise_fails_the_noise_statistic(make):
    ev, tel, _ = make(seed=1, noise_hz_px=0.3)
    rng = np.random.default_rng(9)
    extra = make(seed=2, ring_rate=1.0, noise_hz_px=0.3, black_sun=False)[0]  # same noise again, no ring
    noisy = np.concatenate([ev, extra[rng.permutation(extra.size)]])
    noisy = noisy[np.argsort(noisy["t"], kind="stable")]
    comp = compare([ev, noisy], telemetry=tel, resolution=RES, benchmarks=False)
    (p,) = comp.pairings
    d = next(d for d in p.differences if d.name == "noise_rate_hz_px")
    assert d.passed is False and d.required
    assert d.rel_delta == pytest.approx(1.0, abs=0.15)
    assert "noise_rate_hz_px" in p.failures()
    assert not comp.passed
    # the ring itself is unchanged
    for name in ("ring_peak_radius_px", "bench_sun-e_detection_rate"):
        dd = next((x for x in p.differences if x.name == name), None)
        assert dd is None or dd.passed is not False


def test_tolerances_decide(self_comparison, sequence):
    ev, tel, gh = sequence
    strict = Tolerances.model_validate({"statistics": {"mean_rate_kev_s": {"rel": 0.0}}})
    fewer = ev[np.random.default_rng(4).random(ev.size) < 0.9]
    comp = compare([ev, fewer], telemetry=tel, tolerances=strict, resolution=RES, benchmarks=False)
    d = next(d for d in comp.pairings[0].differences if d.name == "mean_rate_kev_s")
    assert d.passed is False and d.rel_delta == pytest.approx(-0.1, abs=0.01)
    untouched = next(d for d in comp.pairings[0].differences if d.name == "on_fraction")
    assert untouched.passed is None and untouched.note == "no tolerance"


def test_json_table_and_report(self_comparison, tmp_path):
    comp = self_comparison
    text = json.dumps(comp.to_json(include_series=True))
    assert '"passed": true' in text
    from rich.console import Console

    console = Console(record=True, width=200)
    console.print(comparison_table(comp))
    assert "noise_rate_hz_px" in console.export_text()
    path = write_report(comp, tmp_path / "report")
    html = path.read_text()
    assert path.name == "report.html" and "data:image/png;base64," in html
    assert "PASSED" in html and "noise_rate_hz_px" in html
    pngs = sorted(p.name for p in path.parent.glob("*.png"))
    assert {"frames_1.png", "rates.png", "radial.png", "intervals.png", "density.png", "flares.png"} <= set(pngs)
    assert json.loads((path.parent / "comparison.json").read_text())["passed"] is True
