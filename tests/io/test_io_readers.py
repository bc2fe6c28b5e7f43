"""Readers on the shared real recordings (cross-checked against spec-literal decoders) and on
small files written by each ecosystem's own writer; damaged files raise SunsimError."""

from __future__ import annotations

import numpy as np
import pytest
from io_spec_decoders import (
    decode_dat,
    decode_evt2,
    decode_evt3,
    inivation_events,
    same_events,
)
from sunsim_testpaths import REAL_DATA

from sunsim.core.errors import SunsimError
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.io.formats import detect_format, open_events

faery = pytest.importorskip("faery")


def real(name: str):
    path = REAL_DATA / name
    if not path.exists():
        pytest.skip(f"shared recording {name} not present")
    return path


# name, format, resolution, events, span [µs] (from the spec-literal decoders)
RECORDINGS = [
    ("street-gen41-1280x720.evt3.raw", "evt3", (1280, 720), 219_596, 8_801, decode_evt3),
    ("indoor-640x480.evt3.raw", "evt3", (640, 480), 343_474, 2_078_178, decode_evt3),
    ("bright-spot-gen3-640x480.evt2.raw", "evt2", (640, 480), 539_481, 50_000, decode_evt2),
    ("sparklers-gen3-640x480.evt2.raw", "evt2", (640, 480), 521_252, 95_871, decode_evt2),
]


@pytest.mark.parametrize("name, fmt, res, n, span, spec", RECORDINGS, ids=[r[0] for r in RECORDINGS])
def test_prophesee_raw_matches_spec_decoder(name, fmt, res, n, span, spec):
    src = open_events(real(name))
    assert (src.format, src.resolution) == (fmt, res)
    ev = src.read()
    assert ev.dtype == EVENT_DTYPE and ev.size == n and int(ev["t"][-1] - ev["t"][0]) == span
    ok, why = same_events(ev, spec(src.path))
    assert ok, why
    assert np.array_equal(np.concatenate(list(src.chunks(50_000))), ev)  # chunking keeps decoder state
    mid = int(ev["t"][0]) + span // 2
    assert np.array_equal(src.read(mid, mid + 1000), ev[(ev["t"] >= mid) & (ev["t"] < mid + 1000)])


def test_aedat4_recording():
    src = open_events(real("dvxplorer-320x240.aedat4"))
    ev = src.read()
    assert (src.format, src.resolution, ev.size) == ("aedat4", (320, 240), 111_954)
    assert 0.58e6 < ev["t"][-1] - ev["t"][0] < 0.6e6 and not (np.diff(ev["t"]) < 0).any()
    assert 0.4 < ev["p"].mean() < 0.6


def test_aedat4_matches_inivation_reader():
    path = real("dvxplorer-320x240.aedat4")
    ok, why = same_events(open_events(path).read(), inivation_events(path))
    assert ok, why


def test_aedat4_written_by_inivation_writer(tmp_path):
    dv = pytest.importorskip("dv_processing", reason="iniVation's dv-processing not installed")
    rng = np.random.default_rng(8)
    n = 2000
    t = np.sort(rng.integers(1_600_000_000_000_000, 1_600_000_002_000_000, n))
    x, y, p = rng.integers(0, 320, n), rng.integers(0, 240, n), rng.integers(0, 2, n)
    store = dv.EventStore()
    for row in zip(t.tolist(), x.tolist(), y.tolist(), p.tolist(), strict=True):
        store.push_back(row[0], row[1], row[2], bool(row[3]))
    path = tmp_path / "dv.aedat4"
    writer = dv.io.MonoCameraWriter(str(path), dv.io.MonoCameraWriter.EventOnlyConfig("DVXplorer_test", (320, 240)))
    writer.writeEvents(store)
    del writer  # closes the file
    src = open_events(path)
    ok, why = same_events(src.read(), {"x": x, "y": y, "t": t, "p": p})
    assert src.resolution == (320, 240) and ok, why


def _faery_events(n: int, res: tuple[int, int], seed: int = 0, t_max: int = 40_000_000) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ev = np.zeros(n, faery.EVENTS_DTYPE)
    ev["t"] = np.sort(rng.integers(0, t_max, n))
    ev["t"][: n // 4] = np.sort(rng.integers(0, 200, n // 4))  # many events sharing a timestamp
    ev["t"].sort()
    ev["x"], ev["y"], ev["on"] = rng.integers(0, res[0], n), rng.integers(0, res[1], n), rng.integers(0, 2, n)
    return ev


def _same_as_faery(got: np.ndarray, ev: np.ndarray) -> bool:
    return (
        got.size == ev.size
        and np.array_equal(got["t"], ev["t"].astype(np.int64))
        and np.array_equal(got["x"], ev["x"])
        and np.array_equal(got["y"], ev["y"])
        and np.array_equal(got["p"], ev["on"].astype(np.int8))
    )


@pytest.mark.parametrize("version, spec", [("evt3", decode_evt3), ("evt2", decode_evt2)])
def test_raw_written_by_faery(tmp_path, version, spec):
    """Files from faery's encoder (40 s: EVT 3.0's 24-bit time wraps twice)."""
    res = (1280, 720)
    ev = _faery_events(20_000, res, seed=len(version))
    path = tmp_path / f"f.{version}.raw"
    with faery.evt.Encoder(path, version, False, res, True) as enc:
        for lo in range(0, ev.size, 7000):
            enc.write({"events": ev[lo : lo + 7000]})
    src = open_events(path)
    assert (src.format, src.resolution) == (version, res)
    got = src.read()
    assert _same_as_faery(got, ev)
    ok, why = same_events(got, spec(path))
    assert ok, why


def test_dat_written_by_faery(tmp_path):
    res = (640, 480)
    ev = _faery_events(5000, res, t_max=3_000_000)
    rec = np.zeros(ev.size, [("t", "<u8"), ("x", "<u2"), ("y", "<u2"), ("payload", "u1")])
    rec["t"], rec["x"], rec["y"], rec["payload"] = ev["t"], ev["x"], ev["y"], ev["on"]
    path = tmp_path / "f.dat"
    with faery.dat.Encoder(path, "dat2", "cd", False, res) as enc:
        enc.write(rec)
    src = open_events(path)
    got = src.read()
    assert (src.format, src.resolution) == ("dat", res) and _same_as_faery(got, ev)
    ok, why = same_events(got, decode_dat(path))
    assert ok, why


def test_csv_written_by_faery_and_v2e_text(tmp_path):
    res = (640, 480)
    ev = _faery_events(3000, res, t_max=2_000_000)
    path = tmp_path / "f.csv"
    with faery.csv.Encoder(path, ord(","), True, res, True) as enc:
        enc.write(ev)
    src = open_events(path)
    assert src.resolution == res and src.metadata["time_unit"] == "us" and _same_as_faery(src.read(), ev)
    # v2e's DVS text output: '#' header, then "t x y p" with t in float seconds (Python's str())
    lines = [
        "#!events.txt",
        "# This is a text DVS created by v2e",
        "# Format is time (float s), x, y, polarity (0=off, 1=on)",
    ]
    lines += [f"{t / 1e6} {x} {y} {int(p)}" for t, x, y, p in zip(ev["t"], ev["x"], ev["y"], ev["on"], strict=True)]
    txt = tmp_path / "dvs-v2e.txt"
    txt.write_text("\n".join(lines) + "\n")
    src = open_events(txt)
    assert src.metadata["time_unit"] == "s" and _same_as_faery(src.read(), ev)
    assert src.resolution == (int(ev["x"].max()) + 1, int(ev["y"].max()) + 1)  # inferred
    tsv = tmp_path / "ms.csv"  # header with a unit, columns reordered, -1/+1 polarity
    tsv.write_text("x;y;p;t_ms\n3;4;-1;1.5\n5;6;1;2.25\n")
    got = open_events(tsv).read()
    assert got["t"].tolist() == [1500, 2250] and got["p"].tolist() == [0, 1] and got["x"].tolist() == [3, 5]


def test_npz_and_npy_layouts(tmp_path):
    rng = np.random.default_rng(3)
    n = 1000
    t_s = np.sort(rng.uniform(0, 2, n))
    x, y, p = rng.integers(0, 346, n), rng.integers(0, 260, n), rng.choice([-1, 1], n)
    np.savez(tmp_path / "v2e.npz", x=x, y=y, timestamp=t_s, polarity=p, sensor_size=np.array([346, 260, 2]))
    src = open_events(tmp_path / "v2e.npz")
    ev = src.read()
    assert src.resolution == (346, 260) and np.array_equal(ev["t"], np.rint(t_s * 1e6).astype(np.int64))
    assert np.array_equal(ev["p"], (p > 0).astype(np.int8)) and np.array_equal(ev["x"], x)
    tonic = np.zeros(n, [("x", "<i2"), ("y", "<i2"), ("t", "<i8"), ("p", "u1")])
    tonic["x"], tonic["y"], tonic["t"], tonic["p"] = x, y, np.arange(n), p > 0
    np.save(tmp_path / "tonic.npy", tonic)
    got = open_events(tmp_path / "tonic.npy").read()
    assert np.array_equal(got["t"], np.arange(n)) and np.array_equal(got["y"], y)


def test_prophesee_hdf5_metavision_layout(tmp_path):
    """A file in the exact layout Metavision writes (no ECF here: h5py cannot make it)."""
    import h5py

    from sunsim.io.formats.prophesee_hdf5 import CD_DTYPE, INDEX_DTYPE, TRIGGER_DTYPE

    rng = np.random.default_rng(4)
    n = 50_000
    cd = np.zeros(n, CD_DTYPE)
    cd["t"], cd["x"], cd["y"], cd["p"] = (
        np.sort(rng.integers(10**6, 4 * 10**6, n)),
        rng.integers(0, 1280, n),
        rng.integers(0, 720, n),
        rng.integers(0, 2, n),
    )
    path = tmp_path / "mv.hdf5"
    with h5py.File(path, "w") as f:
        f.attrs["version"], f.attrs["geometry"], f.attrs["format"] = b"1.0", b"1280x720", b"ECF"
        g = f.create_group("CD")
        g.create_dataset("events", data=cd, chunks=(16384,), maxshape=(None,), compression="gzip")
        g.create_dataset("indexes", data=np.zeros(2, INDEX_DTYPE))
        f.create_group("EXT_TRIGGER").create_dataset(
            "events", data=np.zeros(0, TRIGGER_DTYPE), maxshape=(None,), chunks=(16,)
        )
    src = open_events(path)
    ev = src.read()
    assert (src.format, src.resolution, ev.size) == ("prophesee-hdf5", (1280, 720), n)
    assert np.array_equal(ev["t"], cd["t"]) and np.array_equal(ev["p"], cd["p"].astype(np.int8))
    t0, t1 = 2_000_000, 2_000_500
    assert np.array_equal(src.read(t0, t1), ev[(ev["t"] >= t0) & (ev["t"] < t1)])


def test_prophesee_hdf5_ecf_is_a_clear_error(tmp_path):
    import h5py

    from sunsim.io.formats.prophesee_hdf5 import CD_DTYPE, ECF_FILTER

    path = tmp_path / "ecf.hdf5"
    with h5py.File(path, "w") as f:  # an optional filter h5py lacks is recorded, data stay raw
        g = f.create_group("CD")
        space = h5py.h5s.create_simple((16,), (h5py.h5s.UNLIMITED,))
        dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        dcpl.set_chunk((16,))
        dcpl.set_filter(ECF_FILTER, h5py.h5z.FLAG_OPTIONAL)
        h5py.h5d.create(g.id, b"events", h5py.h5t.py_create(CD_DTYPE), space, dcpl=dcpl)
    if h5py.h5z.filter_avail(ECF_FILTER):
        pytest.skip("an ECF plugin is installed here")
    with pytest.raises(SunsimError, match="ECF"):
        open_events(path)


@pytest.mark.parametrize(
    "name, data",
    [
        ("g.raw", b"\x17" * 4000),  # no header
        ("g3.raw", b"% evt 3.0\n% geometry 1280x720\n% end\n" + bytes(range(256)) * 200),
        ("g2.raw", b"% evt 2.0\n% geometry 640x480\n% end\n" + bytes(range(256)) * 200),
        ("h.raw", b"% date today\n% end\n" + b"\0" * 64),  # header without an encoding
        ("e21.raw", b"% evt 2.1\n% geometry 1280x720\n% end\n" + b"\0" * 64),  # unsupported, refused
        ("t.h5", b"\x89HDF\r\n\x1a\n" + b"\0" * 200),
        ("g.npz", b"PK\x03\x04" + b"\1" * 300),
        ("g.dat", b"% Version 2\n% Width 640\n% Height 480\n\x0c\x08" + bytes(range(256)) * 64),
        ("bad.csv", b"1,2,3,4\n5,6,x,8\n"),
        ("empty.aedat4", b""),
        ("g.bin", bytes(range(256))),
        ("old.aedat", b"#!AER-DAT3.1\r\n"),
    ],
)
def test_damaged_or_unknown_files_raise_sunsim_error(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(SunsimError):
        open_events(path).read()


def test_truncated_real_files_raise_sunsim_error(tmp_path):
    for name, cut in (("street-gen41-1280x720.evt3.raw", 300_001), ("dvxplorer-320x240.aedat4", 400_000)):
        path = tmp_path / name
        path.write_bytes(real(name).read_bytes()[:cut])
        with pytest.raises(SunsimError):
            open_events(path).read()
    with pytest.raises(SunsimError, match="no such file"):
        detect_format(tmp_path / "missing.raw")
