"""Exports (npz, AEDAT 4.0, EVT 3.0, Prophesee HDF5, sunsim HDF5) read back by a reader that is
independent of the writer give the same events; ``info`` works on every format."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
from io_spec_decoders import decode_evt3, inivation_events, same_events
from sunsim_testpaths import REAL_DATA

from sunsim.core.errors import SunsimError
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.io import events_h5
from sunsim.io.formats import open_events
from sunsim.io.formats.export import WRITERS, export
from sunsim.io.info import info

pytest.importorskip("faery")


def _columns(ev: np.ndarray) -> dict[str, np.ndarray]:
    return {k: ev[k].astype(np.int64) for k in ("x", "y", "t", "p")}


@pytest.fixture(scope="module")
def sim_file(tmp_path_factory):
    """A 40 s sunsim file (EVT 3.0's 24-bit time wraps twice), with bursts sharing timestamps."""
    rng = np.random.default_rng(11)
    n = 30_000
    ev = np.empty(n, EVENT_DTYPE)
    ev["t"] = np.sort(
        np.concatenate([rng.integers(0, 40_000_000, n - 5000), np.repeat(rng.integers(0, 40_000_000, 50), 100)])
    )
    ev["x"], ev["y"], ev["p"] = rng.integers(0, 1280, n), rng.integers(0, 720, n), rng.integers(0, 2, n)
    path = tmp_path_factory.mktemp("sim") / "sim.h5"
    events_h5.write_events(path, [ev[:10_000], ev[10_000:]], metadata={"bias_set": "default"}, duration_s=40.0)
    return path, ev


def test_npz_export_reads_back_with_numpy(sim_file, tmp_path):
    src, ev = sim_file
    out = export(src, tmp_path / "e.npz")
    z = np.load(tmp_path / "e.npz")
    assert out["n_events"] == ev.size and z["resolution"].tolist() == [1280, 720]
    assert all(np.array_equal(z[k], ev[k]) for k in ("x", "y", "t", "p"))
    assert json.loads(str(z["metadata_json"]))["source_format"] == "sunsim-h5"


def test_aedat4_export_reads_back_with_aedat(sim_file, tmp_path):
    import aedat

    src, ev = sim_file
    export(src, tmp_path / "e.aedat4")
    dec = aedat.Decoder(str(tmp_path / "e.aedat4"))
    assert dec.id_to_stream()[0]["width"] == 1280
    back = np.concatenate([p["events"] for p in dec if "events" in p])
    ok, why = same_events(ev, {"x": back["x"], "y": back["y"], "t": back["t"], "p": back["on"].astype(np.int64)})
    assert ok, why
    assert np.array_equal(open_events(tmp_path / "e.aedat4").read(), ev)
    ok, why = same_events(ev, inivation_events(tmp_path / "e.aedat4"))  # iniVation's own reader
    assert ok, why


def test_evt3_export_reads_back_with_evt3_and_spec_decoder(sim_file, tmp_path):
    import evt3

    src, ev = sim_file
    out = export(src, tmp_path / "e.raw")
    assert out["t_offset_us"] == 0
    back = evt3.decode_file(str(tmp_path / "e.raw"))
    ok, why = same_events(
        ev, {"x": back.x, "y": back.y, "t": back.timestamp.astype(np.int64), "p": back.polarity.astype(np.int64)}
    )
    assert ok, why
    ok, why = same_events(ev, decode_evt3(tmp_path / "e.raw"))
    assert ok, why
    src_raw = open_events(tmp_path / "e.raw")
    assert src_raw.resolution == (1280, 720) and src_raw.metadata["header"]["sunsim_version"]


def test_prophesee_hdf5_export_reads_back_with_h5py(sim_file, tmp_path):
    src, ev = sim_file
    export(src, tmp_path / "e.hdf5", "prophesee-hdf5")
    with h5py.File(tmp_path / "e.hdf5", "r") as f:
        text = {k: v.decode() if isinstance(v, bytes) else str(v) for k, v in f.attrs.items()}
        assert text["geometry"] == "1280x720" and text["version"] == "1.0"
        cd, idx = f["CD/events"][:], f["CD/indexes"][:]
        assert "EXT_TRIGGER/events" in f and cd.dtype.itemsize == 16
        offset = int(f["CD/indexes"].attrs["offset"])
    ok, why = same_events(ev, {k: cd[k].astype(np.int64) for k in ("x", "y", "t", "p")})
    assert ok, why
    first = int(ev["t"][0])
    assert offset == -first and tuple(idx[0]) == (0, -1)
    k = np.arange(idx.size - 1)  # entry k+1: first event at or after first + k·2 ms
    assert np.array_equal(idx["id"][1:], np.searchsorted(ev["t"], first + k * 2000))
    t0, t1 = 12_345_678, 12_400_000
    assert np.array_equal(open_events(tmp_path / "e.hdf5").read(t0, t1), ev[(ev["t"] >= t0) & (ev["t"] < t1)])


def test_real_recordings_survive_every_export(tmp_path):
    for name in ("street-gen41-1280x720.evt3.raw", "dvxplorer-320x240.aedat4"):
        path = REAL_DATA / name
        if not path.exists():
            pytest.skip(f"shared recording {name} not present")
        ref = open_events(path).read()
        for fmt in WRITERS:
            dst = tmp_path / f"{name}.{fmt}.out"
            out = export(path, dst, fmt)
            back = open_events(dst)
            assert back.resolution == open_events(path).resolution and np.array_equal(back.read(), ref), (name, fmt)
            if fmt == "evt3" and name.endswith("aedat4"):  # Unix µs: shifted by a multiple of 2^24 µs
                assert out["t_offset_us"] > 0 and out["t_offset_us"] % (1 << 24) == 0


def test_export_errors(sim_file, tmp_path):
    src, _ = sim_file
    with pytest.raises(SunsimError, match="unknown export format"):
        export(src, tmp_path / "x.mp4")
    with pytest.raises(SunsimError, match="overwrite"):
        export(src, src, "sunsim-h5")
    unsorted = tmp_path / "u.npz"
    np.savez(unsorted, x=[1, 2], y=[1, 2], t=[5, 3], p=[0, 1])
    for fmt in ("evt3", "prophesee-hdf5", "sunsim-h5"):
        with pytest.raises((SunsimError, ValueError)):
            export(unsorted, tmp_path / f"u.{fmt}", fmt)
        assert not (tmp_path / f"u.{fmt}").exists()
    assert not list(tmp_path.glob(".*")), "no temporary or partial files left behind"


def test_info_on_every_format(sim_file, tmp_path):
    src, ev = sim_file
    n_on = int((ev["p"] == 1).sum())
    files = [src] + [tmp_path / f"i.{fmt}" for fmt in WRITERS if fmt != "sunsim-h5"]
    for dst in files[1:]:
        export(src, dst, dst.suffix[1:])
    for path in files:
        d = info(path)
        json.dumps(d)
        assert (d["n_events"], d["n_on"], d["n_off"]) == (ev.size, n_on, ev.size - n_on), path
        assert (
            d["resolution"] == [1280, 720] and d["t_first_us"] == int(ev["t"][0]) and d["t_last_us"] == int(ev["t"][-1])
        )
        assert d["mean_rate_ev_s"] > 0 and d["sorted"] is True
    assert info(src)["duration_s"] == 40.0 and info(src)["metadata"]["metadata"]["bias_set"] == "default"
    for name in ("indoor-640x480.evt3.raw", "sparklers-gen3-640x480.evt2.raw", "dvxplorer-320x240.aedat4"):
        if (REAL_DATA / name).exists():
            d = info(REAL_DATA / name)
            json.dumps(d)
            assert d["n_events"] == d["n_on"] + d["n_off"] > 100_000 and d["span_s"] > 0.05
