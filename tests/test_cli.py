"""The CLI: help, telemetry output, user errors exit 2 with no traceback and write nothing."""

import subprocess
import sys

import pytest
from sunsim_testpaths import scene_path
from typer.testing import CliRunner

from sunsim.cli import app

runner = CliRunner()


def test_help_lists_the_commands():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for cmd in ("telemetry", "check", "doctor"):
        assert cmd in result.output


@pytest.mark.parametrize("i", range(1, 10))
def test_telemetry_works_for_all_nine_scenes(tmp_path, i):
    out = tmp_path / "t.csv"
    args = ["telemetry", str(scene_path(i)), "-o", str(out)]
    if i == 1:
        args += ["--plot", str(tmp_path / "p.png")]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    lines = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")]
    assert lines[0].startswith("t_s,azimuth_cmd_deg")
    if i == 1:
        assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_config_exits_2_without_traceback_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(scene_path(1).read_text().replace('duration = "60 s"', 'duration = "60 deg"'))
    out = tmp_path / "t.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "sunsim.cli", "telemetry", str(bad), "-o", str(out), "--plot", str(tmp_path / "p.png")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "scene.duration" in proc.stderr and "not a time" in proc.stderr
    assert list(tmp_path.iterdir()) == [bad]


def test_check_validates_scene_lens_and_sensor_files():
    root = scene_path(1).parents[1]
    result = runner.invoke(app, ["check", str(scene_path(4)), str(root / "sensors" / "imx636.toml")])
    assert result.exit_code == 0, result.output
    assert "Sun-E scene 4" in result.output and "1280×720" in result.output


def test_info_export_and_benchmark_on_a_real_recording(tmp_path):
    import json

    from sunsim_testpaths import REAL_DATA

    raw = REAL_DATA / "street-gen41-1280x720.evt3.raw"
    if not raw.is_file():
        pytest.skip("shared real data not present")
    result = runner.invoke(app, ["info", str(raw), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["n_events"] == 219596
    out = tmp_path / "street.npz"
    result = runner.invoke(app, ["export", str(raw), "-o", str(out)])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["info", str(out), "--json"])
    assert json.loads(result.output)["n_events"] == 219596
    js = tmp_path / "b.json"
    result = runner.invoke(app, ["benchmark", str(out), "--method", "all", "--window", "2ms", "--json", str(js)])
    assert result.exit_code == 0, result.output
    data = json.loads(js.read_text())
    assert set(data["methods"]) == {"sun-e", "tfs"}
    assert data["methods"]["sun-e"]["metrics"]["detection_rate"] is None  # no telemetry
    assert len(data["methods"]["tfs"]["track"]) >= 4


def test_benchmark_rejects_an_unknown_method(tmp_path):
    result = runner.invoke(app, ["benchmark", str(tmp_path / "x.npz"), "--method", "magic"])
    assert result.exit_code == 2
