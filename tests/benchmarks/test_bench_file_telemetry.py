"""benchmark_file's telemetry: a full-resolution telemetry CSV on a binned preview is converted
to the preview's pixels (same metrics as the file's own table) or refused when its frame cannot
be matched; exports take their table from the ground-truth sidecar."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from sunsim.benchmarks.files import benchmark_file
from sunsim.benchmarks.synthetic import (
    bin_events,
    binned_camera,
    moving_ring_stream,
    moving_ring_truth,
)
from sunsim.cli import app
from sunsim.core.errors import SunsimError
from sunsim.core.geometry import binned_coordinate
from sunsim.io.events_h5 import EventWriter
from sunsim.io.telemetry_csv import header
from sunsim.scene.camera import CameraModel

CAM = CameraModel.centred(1280, 720, 0.00486, 40.0)
FACTOR = 4
DURATION = 1.0


def _write_csv(path, tel: dict, k: np.ndarray | None) -> None:
    with open(path, "w", newline="") as fh:
        fh.write("# scene: synthetic ring\n")
        if k is not None:
            fh.write(f"# K: {json.dumps(np.round(k, 6).tolist())}\n")
        names = list(tel)
        w = csv.writer(fh)
        w.writerow([header(n) for n in names])
        for i in range(len(tel["t"])):
            w.writerow([int(tel[n][i]) if n == "on_sensor" else f"{float(tel[n][i]):.9g}" for n in names])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A 0.25-scale preview sunsim file (own binned telemetry) and the full-resolution CSV."""
    d = tmp_path_factory.mktemp("tel")
    pc = binned_camera(CAM, FACTOR)
    full = moving_ring_truth(DURATION, CAM)
    binned = {**full, "x": binned_coordinate(full["x"], 1 / FACTOR), "y": binned_coordinate(full["y"], 1 / FACTOR)}
    h5 = d / "preview.h5"
    meta = {"K": pc.K.tolist(), "pixel_pitch_mm": pc.pixel_pitch_mm, "resolution_scale": 1 / FACTOR,
            "start_s": 0.0, "end_s": DURATION}
    w = EventWriter(h5, (pc.width, pc.height), metadata=meta, duration_s=DURATION)
    w.set_telemetry(binned)
    for ev in moving_ring_stream(DURATION, rate=120_000, camera=CAM, chunk=0.25, seed=3):
        w.write(bin_events(ev, FACTOR))
    w.close()
    _write_csv(d / "full.csv", full, CAM.K)
    return d, h5, full


def _metrics(fb):
    return fb.result.methods["sun-e"].metrics


def test_full_resolution_csv_converted_to_preview_pixels(files):
    d, h5, _ = files
    own = benchmark_file(h5, methods="sun-e")
    got = benchmark_file(h5, methods="sun-e", telemetry=d / "full.csv")
    assert own.has_telemetry and got.has_telemetry and not own.notes
    assert len(got.notes) == 1 and "converted from full-resolution pixels" in got.notes[0]
    a, b = _metrics(own), _metrics(got)
    assert a.centroid_error_px < 1.0  # preview pixels: the ring is tracked
    assert b.centroid_error_px == pytest.approx(a.centroid_error_px, rel=1e-6, abs=1e-9)
    assert b.alpha_error_deg == pytest.approx(a.alpha_error_deg, rel=1e-4)  # the CSV keeps 9 digits


def test_preview_csv_used_as_is(files, tmp_path):
    _, h5, full = files
    pc = binned_camera(CAM, FACTOR)
    binned = {**full, "x": binned_coordinate(full["x"], 1 / FACTOR), "y": binned_coordinate(full["y"], 1 / FACTOR)}
    _write_csv(tmp_path / "prev.csv", binned, pc.K)
    got = benchmark_file(h5, methods="sun-e", telemetry=tmp_path / "prev.csv")
    assert not got.notes and _metrics(got).centroid_error_px == pytest.approx(_metrics(benchmark_file(h5, methods="sun-e")).centroid_error_px)


@pytest.mark.parametrize(
    "kind, match",
    [("other-lens", "matches neither this file's pixels"), ("no-K", "records no K"), ("garbage", "not a readable telemetry CSV")],
)
def test_unmatchable_csv_refused(files, tmp_path, kind, match):
    _, h5, full = files
    path = tmp_path / f"{kind}.csv"
    if kind == "other-lens":
        k = CAM.K.copy()
        k[0, 0] = k[1, 1] = k[0, 0] * 1.25
        _write_csv(path, full, k)
    elif kind == "no-K":
        _write_csv(path, full, None)
    else:
        path.write_text("a,b\n1,2\n")
    with pytest.raises(SunsimError, match=match):
        benchmark_file(h5, methods="sun-e", telemetry=path)


def test_csv_for_another_sensor_refused_without_k(files, tmp_path):
    """A file without K or scale (intrinsics assumed): a 1280x720 CSV cannot be a 320x180 file's."""
    from sunsim.io.formats import open_events
    from sunsim.io.formats.npz import write_npz

    _, h5, full = files

    bare = tmp_path / "bare.npz"
    write_npz(open_events(h5).chunks(), bare, (320, 180))
    _write_csv(tmp_path / "nok.csv", full, None)
    with pytest.raises(SunsimError, match="outside this file's 320x180 px sensor"):
        benchmark_file(bare, methods="sun-e", telemetry=tmp_path / "nok.csv")


def test_export_takes_the_sidecar_table(files, tmp_path):
    from sunsim.io.formats.export import export

    _, h5, _ = files
    out = tmp_path / "preview.npz"
    export(h5, out)
    fb = benchmark_file(out, methods="sun-e")
    assert fb.has_telemetry and not fb.intrinsics_assumed
    assert _metrics(fb).centroid_error_px == pytest.approx(_metrics(benchmark_file(h5, methods="sun-e")).centroid_error_px)


def test_cli_prints_the_conversion(files):
    d, h5, _ = files
    res = CliRunner().invoke(app, ["benchmark", str(h5), "--method", "sun-e", "--telemetry", str(d / "full.csv")])
    assert res.exit_code == 0, res.output
    assert "converted from full-resolution pixels" in res.output
