"""Numeric options of ``sweep`` and ``events`` are range-checked before any work: one
``error: --option …`` line, exit 2, nothing written (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest
from sunsim_testpaths import REPO
from typer.testing import CliRunner

from sunsim.cli import app

runner = CliRunner()
SWEEP = REPO / "validation" / "sweeps" / "fnumber.toml"


@pytest.mark.parametrize("workers", ["0", "-3"])
def test_sweep_workers_checked_before_any_work(tmp_path, workers):
    out = tmp_path / "sweep"
    res = runner.invoke(app, ["sweep", str(SWEEP), "-o", str(out), "--workers", workers])
    assert res.exit_code == 2, res.output
    assert "--workers" in res.output and "must be >= 1" in res.output
    assert not out.exists()  # not even the sweep's lens files


def test_sweep_output_that_is_a_file_refused(tmp_path):
    out = tmp_path / "sweep"
    out.write_text("mine")
    res = runner.invoke(app, ["sweep", str(SWEEP), "-o", str(out)])
    assert res.exit_code == 2 and "is a file, not a directory" in res.output
    assert out.read_text() == "mine"


@pytest.mark.parametrize(
    "option, value, bound",
    [
        ("--seed", "-1", ">= 0"),
        ("--pos-thres", "0", "> 0"),
        ("--neg-thres", "-0.2", "> 0"),
        ("--sigma-thres", "nan", ">= 0"),
        ("--cutoff-hz", "-5", ">= 0"),
        ("--leak-rate-hz", "inf", ">= 0"),
        ("--shot-noise-rate-hz", "-1", ">= 0"),
        ("--refractory-period", "-0.001", ">= 0"),
        ("--fps", "0", "> 0"),
        ("--scale", "-1", "> 0"),
        ("--static-tolerance", "-0.1", ">= 0"),
    ],
)
def test_events_options_checked_before_any_work(tmp_path, option, value, bound):
    frames = tmp_path / "frames.npy"
    np.save(frames, np.ones((3, 8, 12), np.float32))
    out = tmp_path / "ev.h5"
    res = runner.invoke(app, ["events", str(frames), "-o", str(out), "--fps", "100", option, value])
    assert res.exit_code == 2, res.output
    assert f"error: {option}" in res.output and f"must be {bound}" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames.npy"]


def test_events_output_guarded(tmp_path):
    frames = tmp_path / "frames.npy"
    np.save(frames, np.ones((3, 8, 12), np.float32))
    res = runner.invoke(app, ["events", str(frames), "-o", str(frames), "--fps", "100"])
    assert res.exit_code == 2 and "is an input of this command" in res.output
    existing = tmp_path / "old.h5"
    existing.write_bytes(b"precious")
    res = runner.invoke(app, ["events", str(frames), "-o", str(existing), "--fps", "100"])
    assert res.exit_code == 2 and "--force" in res.output and existing.read_bytes() == b"precious"


@pytest.mark.parametrize("command", ["simulate", "dataset"])
def test_unknown_source_refused_before_any_work(tmp_path, command):
    out = tmp_path / ("a.h5" if command == "simulate" else "ds")
    res = runner.invoke(app, [command, "sun-e-01", "-o", str(out), "--source", "barrel", "--scale", "0.0625"])
    assert res.exit_code == 2, res.output
    assert "--source 'barrel'" in res.output and "mechanics" in res.output
    assert not out.exists()
