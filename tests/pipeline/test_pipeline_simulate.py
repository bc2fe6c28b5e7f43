"""The whole pipeline at preview size: simulate → file → info/show/benchmark; resume after a kill."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from sunsim_testpaths import scene_path
from typer.testing import CliRunner

from sunsim.cli import app
from sunsim.io.events_h5 import read_events, read_metadata, read_table

runner = CliRunner()
ARGS = ["--start", "29.0", "--duration", "0.06", "--scale", "0.125"]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "s1.h5"
    result = runner.invoke(app, ["simulate", str(scene_path(1)), "-o", str(out), *ARGS])
    assert result.exit_code == 0, result.output
    return out


def test_simulated_file_has_events_metadata_telemetry_and_ghosts(simulated):
    ev = read_events(simulated)
    assert ev.size > 100
    assert np.all(np.diff(ev["t"]) >= 0)
    assert ev["t"][0] >= 29_000_000 and ev["t"][-1] < 29_060_000
    meta = read_metadata(simulated)
    assert meta["resolution"] == [160, 90]
    assert meta["metadata"]["f_number"] == 5.0
    assert set(meta["config"]) >= {"scene", "lens", "sensor"}
    tel = read_table(simulated, "telemetry")[0]
    assert tel["t"].size == 601
    ghosts = read_table(simulated, "ghosts")[0]
    assert ghosts["t"].size > 0 and np.all(ghosts["t"] >= 29.0)


def test_black_sun_no_events_in_the_saturated_core(simulated):
    ev = read_events(simulated)
    tel = read_table(simulated, "telemetry")[0]
    x = np.interp(ev["t"] * 1e-6, tel["t"], tel["x"])
    y = np.interp(ev["t"] * 1e-6, tel["t"], tel["y"])
    r = np.hypot(ev["x"] - x, ev["y"] - y)
    spot_r = 38.3 / 8  # sun radius at scale 1/8 [px]
    assert np.count_nonzero(r < 0.5 * spot_r) == 0
    assert np.count_nonzero((r > 0.8 * spot_r) & (r < 3 * spot_r)) > 50


def test_same_seed_same_file(simulated, tmp_path):
    again = tmp_path / "again.h5"
    result = runner.invoke(app, ["simulate", str(scene_path(1)), "-o", str(again), *ARGS])
    assert result.exit_code == 0, result.output
    np.testing.assert_array_equal(read_events(again), read_events(simulated))


def test_show_info_and_benchmark_on_the_simulated_file(simulated, tmp_path):
    png = tmp_path / "frame.png"
    result = runner.invoke(app, ["show", str(simulated), "--t0", "29.02", "--window", "10ms", "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:4] == b"\x89PNG"
    result = runner.invoke(app, ["benchmark", str(simulated), "--window", "10ms", "--json", str(tmp_path / "b.json")])
    assert result.exit_code == 0, result.output
    assert "sun-e" in result.output


def test_render_command_writes_the_parts(tmp_path):
    out = tmp_path / "frame.npz"
    result = runner.invoke(app, ["render", str(scene_path(4)), "--time", "30.5", "-o", str(out), "--scale", "0.125", "--png"])
    assert result.exit_code == 0, result.output
    with np.load(out) as z:
        parts = z["direct"] + z["ghosts"] + z["scatter"]
        np.testing.assert_allclose(parts, z["irradiance"], rtol=1e-5, atol=1e-6)
        assert z["irradiance"].shape == (90, 160)
        assert len(z["ghost_annotations"]) > 0
    assert out.with_suffix(".png").is_file()


def test_killed_simulation_resumes_to_the_identical_file(simulated, tmp_path):
    out = tmp_path / "killed.h5"
    cmd = [sys.executable, "-m", "sunsim.cli", "simulate", str(scene_path(1)), "-o", str(out), *ARGS]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    partial = out.with_name(f".{out.name}.partial")
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if partial.exists() and partial.stat().st_size > 40_000:
            break
        time.sleep(0.05)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    if out.exists():
        pytest.skip("the run finished before it could be killed")
    result = runner.invoke(app, ["simulate", str(scene_path(1)), "-o", str(out), *ARGS, "--resume"])
    assert result.exit_code == 0, result.output
    np.testing.assert_array_equal(read_events(out), read_events(simulated))


def test_render_ahead_changes_nothing_but_the_speed(simulated, tmp_path):
    """The renderer working one frame ahead on a second thread (the default), with the ghost
    annotations reading the same renderer between chunks, writes the file a serial run writes."""
    import sunsim
    from sunsim.pipeline import RunOptions, simulate

    serial = tmp_path / "serial.h5"
    s = simulate(sunsim.load_scene(scene_path(1)), serial, start=29.0, duration=0.06, resolution_scale=0.125,
                 options=RunOptions(render_ahead=False))
    ev, ref = read_events(serial), read_events(simulated)
    assert ev.size > 100 and np.array_equal(ev, ref)
    for name in ("ghosts", "telemetry"):
        a, b = read_table(serial, name)[0], read_table(simulated, name)[0]
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert read_metadata(serial)["metadata"] == read_metadata(simulated)["metadata"]
    # serial: the run waits for every frame as long as the renderer works on it
    assert s.stage_s["optics"] == pytest.approx(s.optics_busy_s, rel=0.02) and s.optics_busy_s > 0
