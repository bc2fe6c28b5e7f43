"""End to end: run_benchmarks over a chunked synthetic stream, JSON, table, figure, config files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rich.console import Console

from sunsim.benchmarks import (
    BenchmarkConfig,
    BenchmarkRunner,
    load_benchmark_config,
    run_benchmarks,
)
from sunsim.benchmarks.report import result_table
from sunsim.benchmarks.runner import resolve_methods
from sunsim.benchmarks.synthetic import moving_ring_stream, moving_ring_truth
from sunsim.core.errors import ConfigError
from sunsim.scene.camera import CameraModel

CAM = CameraModel.centred(1280, 720, 0.00486, 40.0)
DURATION = 1.0


@pytest.fixture(scope="module")
def stream():
    """1 s of the moving ring (≈ 210 000 events) in 0.13 s chunks, and its truth."""
    chunks = list(moving_ring_stream(DURATION, rate=210_000, camera=CAM, chunk=0.13, seed=3))
    return chunks, moving_ring_truth(DURATION, CAM)


@pytest.fixture(scope="module")
def result(stream):
    chunks, truth = stream
    return run_benchmarks(iter(chunks), CAM, truth, methods="all")


def test_both_methods_track_the_ring(result):
    assert list(result.methods) == ["sun-e", "tfs"]
    sun_e, tfs = result.methods["sun-e"].metrics, result.methods["tfs"].metrics
    assert result.methods["sun-e"].track.t.size == 100
    assert sun_e.eligible == 10  # samples 0.0 … 0.9 s; the one at 1.0 s is past the last window
    assert sun_e.detection_rate == 1.0 and tfs.detection_rate == 1.0
    assert sun_e.centroid_error_px < 0.6  # a sparse ring: 1.4 ON events per rim pixel
    assert sun_e.on_sun_rate == 1.0 and sun_e.detection_rate_on_sensor == 1.0
    assert tfs.centroid_error_px < 3.0
    assert sun_e.alpha_error_deg < 0.01 and sun_e.beta_error_deg < 1.0
    assert result.n_events == sum(c.size for c in moving_ring_stream(DURATION, rate=210_000, camera=CAM, chunk=0.13, seed=3))


def test_single_array_gives_the_same_track(stream, result):
    chunks, truth = stream
    whole = run_benchmarks(np.concatenate(chunks), CAM, truth, methods="sun-e")
    a, b = whole.methods["sun-e"].track, result.methods["sun-e"].track
    assert np.array_equal(a.detected, b.detected)
    assert np.allclose(a.x, b.x) and np.allclose(a.y, b.y)


def test_json_is_serialisable_and_complete(result):
    out = result.to_json()
    text = json.dumps(out, allow_nan=False)
    back = json.loads(text)
    assert back["window_s"] == 0.01 and back["telemetry"] is True
    rec = back["methods"]["sun-e"]["track"][0]
    assert set(rec) == {"t", "detected", "x", "y", "r"} and rec["t"] == pytest.approx(0.005)
    assert back["methods"]["tfs"]["metrics"]["detection_rate"] == 1.0
    assert back["methods"]["tfs"]["timing"]["events_per_s"] > 0
    assert "track" not in result.to_json(include_track=False)["methods"]["tfs"]


def test_without_telemetry_metrics_are_none(stream):
    chunks, _ = stream
    res = run_benchmarks(chunks[:3], CAM, None, methods=["tfs"])
    m = res.methods["tfs"].metrics
    assert m.detection_rate is None and m.alpha_error_deg is None
    assert m.window_detection_fraction > 0.9
    json.dumps(res.to_json(), allow_nan=False)
    console = Console(record=True, width=160)
    console.print(result_table(res))
    assert "no telemetry" in console.export_text()


def test_table_and_figure(result, tmp_path):
    console = Console(record=True, width=160)
    console.print(result_table(result, title="synthetic"))
    text = console.export_text()
    assert "sun-e" in text and "tfs" in text and "100.0" in text
    png = result.figure(tmp_path / "track.png", "synthetic")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_runner_keeps_partial_results(stream):
    chunks, truth = stream
    runner = BenchmarkRunner(CAM, "sun-e")
    seen = []
    runner.feed(chunks[0], lambda n, t: seen.append(t))
    runner.feed(chunks[1])
    res = runner.result(truth, interrupted=True)  # e.g. after a KeyboardInterrupt
    assert res.interrupted and len(res.methods["sun-e"].track) == 25  # window 25 (0.25–0.26 s) is still open
    assert seen[-1] == pytest.approx(0.12)  # windows 0–11 closed by the first chunk
    assert res.methods["sun-e"].metrics.eligible == 3


def test_method_names():
    assert resolve_methods("all") == ["sun-e", "tfs"]
    assert resolve_methods(["tfs", "tfs"]) == ["tfs"]
    with pytest.raises(ValueError, match="unknown method"):
        resolve_methods("hough")


def test_config_defaults_file_and_errors(tmp_path):
    cfg = BenchmarkConfig()
    assert cfg.window_us == 10_000 and cfg.sun_e.epsilon == 0.5 and cfg.tfs.top_pixels == 0.175
    assert cfg.tfs.min_pixel_events == 1 and cfg.beta == "atan2"  # the paper's TFS and sunsim's β
    assert cfg.with_options(beta="eq2").beta == "eq2"
    assert cfg.with_window("5 ms").window_us == 5_000
    good = tmp_path / "bench.toml"
    good.write_text('window = "20 ms"\n[sun_e]\ngamma = 0.001\n[sun_e.kalman]\nmeasurement_noise = 2.0\n[tfs]\npolarity = "on"\n')
    loaded = load_benchmark_config(good)
    assert loaded.window == pytest.approx(0.02) and loaded.sun_e.gamma == 0.001
    assert loaded.sun_e.kalman.measurement_noise == 2.0 and loaded.tfs.polarity == "on"
    bad = tmp_path / "bad.toml"
    bad.write_text('window = "20 kg"\n[sun_e]\nepsilon = 2\nlambda = 1\n[tfs]\nmin_radius = 90\n')
    with pytest.raises(ConfigError) as exc:
        load_benchmark_config(bad)
    msg = str(exc.value)
    assert "bad.toml" in msg and "window" in msg and "sun_e.epsilon" in msg and "sun_e.lambda: unknown key" in msg
    assert "min_radius" in msg


def test_scene_telemetry_object_and_csv(scene1, tmp_path):
    """Ground truth from sunsim's own telemetry (the dataclass and its CSV round trip)."""
    from sunsim.benchmarks.synthetic import merge_events, ring_events
    from sunsim.io.telemetry_csv import read_telemetry_csv, write_telemetry_csv
    from sunsim.scene.telemetry import telemetry

    tel = telemetry(scene1)
    cam = scene1.camera
    on = np.flatnonzero(tel.on_sensor & (tel.x > 60) & (tel.x < cam.width - 60))
    t_a = float(tel.t[on[0]])
    rng = np.random.default_rng(9)
    chunks = []
    for k in range(int(round(t_a / 0.01)), int(round(t_a / 0.01)) + 100):  # 1 s of events
        t = (k + 0.5) * 0.01
        c = (float(np.interp(t, tel.t, tel.x)), float(np.interp(t, tel.t, tel.y)))
        chunks.append(merge_events(ring_events(rng, c, 38, 2000, t_us=(k * 10_000, (k + 1) * 10_000))))
    csv = read_telemetry_csv(write_telemetry_csv(tel, tmp_path / "telemetry.csv"))
    for truth in (tel, csv):
        m = run_benchmarks(chunks, cam, truth, methods="sun-e").methods["sun-e"].metrics
        assert m.detected == 10  # the samples in the second with events (earlier ones: Sun at the edge, no events)
        assert m.centroid_error_px < 0.3 and m.alpha_error_deg < 1e-3
