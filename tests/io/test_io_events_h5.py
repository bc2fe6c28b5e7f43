"""sunsim HDF5 event files: lossless streaming round trip, windows, tables, memory, kill-and-resume."""

from __future__ import annotations

import signal
import subprocess
import sys
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sunsim.core.errors import SunsimError
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.io import events_h5 as E

HERE = Path(__file__).parent


def random_chunks(
    sizes: list[int], seed: int, width: int = 1280, height: int = 720, gap_us: int = 3000
) -> list[np.ndarray]:
    """Sorted event chunks of the given sizes (0 allowed), consecutive in time."""
    rng = np.random.default_rng(seed)
    out, t0 = [], int(rng.integers(0, 10**7))
    for n in sizes:
        ev = np.empty(n, EVENT_DTYPE)
        ev["t"] = np.sort(rng.integers(t0, t0 + gap_us, n))
        ev["x"], ev["y"] = rng.integers(0, width, n), rng.integers(0, height, n)
        ev["p"] = rng.integers(0, 2, n)
        out.append(ev)
        t0 += gap_us
    return out


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    sizes=st.lists(st.integers(0, 300), max_size=12),
    chunk=st.sampled_from([1, 7, 64, 1000]),
    seed=st.integers(0, 2**32 - 1),
    compression=st.sampled_from(["gzip", "lzf"]),
)
def test_round_trip_is_lossless(tmp_path, sizes, chunk, seed, compression):
    chunks = random_chunks(sizes, seed)
    ref = np.concatenate(chunks) if chunks else np.zeros(0, EVENT_DTYPE)
    path = tmp_path / f"rt-{seed}-{chunk}.h5"
    E.write_events(path, chunks, chunk_events=chunk, compression=compression)
    back = E.read_events(path)
    assert back.dtype == EVENT_DTYPE and np.array_equal(back, ref)
    assert np.array_equal(np.concatenate(list(E.iter_chunks(path, 5)) or [back[:0]]), ref)
    stats = E.read_metadata(path)["stats"]
    assert (stats["n_events"], stats["n_on"], stats["n_off"]) == (
        ref.size,
        int((ref["p"] == 1).sum()),
        int((ref["p"] == 0).sum()),
    )
    if ref.size:  # windows through the ms index equal a plain filter
        rng = np.random.default_rng(seed)
        for t0, t1 in rng.integers(ref["t"][0] - 500, ref["t"][-1] + 500, (4, 2)):
            t0, t1 = sorted((int(t0), int(t1)))
            want = ref[(ref["t"] >= t0) & (ref["t"] < t1)]
            assert np.array_equal(E.read_events(path, t0, t1), want)
            assert np.array_equal(E.read_events(path, t0_us=t0), ref[ref["t"] >= t0])


def test_metadata_tables_config_and_plain_h5py(tmp_path):
    from sunsim.scene.telemetry import Telemetry

    n = 5
    tel = Telemetry(**{f: np.linspace(0, 1, n) for f in Telemetry.__dataclass_fields__})
    ghosts = {
        "t": np.array([0.1, 0.2]),
        "ghost_id": np.array([1, 1]),
        "surface_a": np.array([2, 2]),
        "surface_b": np.array([5, 5]),
        "x": np.array([900.0, 901.0]),
        "y": np.array([300.0, 301.5]),
        "radius": np.array([40.0, 41.0]),
        "relative_intensity": np.array([1e-3, 1.1e-3]),
    }
    K = np.array([[8230.0, 0, 639.5], [0, 8230.0, 359.5], [0, 0, 1]])
    meta = {
        "bias_set": "default",
        "biases": {"bias_diff_on": 0, "bias_refr": 100},
        "temperature_c": 24.5,
        "solar_constants": 1.0,
        "irradiance_w_m2": 1361.0,
        "focal_length_mm": 40.0,
        "K": K,
    }
    path = tmp_path / "m.h5"
    with E.EventWriter(path, metadata=meta, duration_s=2.0) as w:
        w.write(random_chunks([1000], 1)[0])
        w.set_telemetry(tel)
        w.set_ghosts(ghosts)
        w.set_config(scene="[scene]\nname = 'x'\n", lens="[lens]\n", sensor="[sensor]\n")
    m = E.read_metadata(path)
    assert m["format"] == "sunsim-events" and m["resolution"] == [1280, 720] and m["complete"] is True
    assert m["sunsim_version"]
    assert m["metadata"]["biases"] == {"bias_diff_on": 0, "bias_refr": 100}
    assert np.allclose(m["metadata"]["K"], K) and m["metadata"]["temperature_c"] == 24.5
    assert m["stats"]["mean_rate_ev_s"] == pytest.approx(500.0) and m["stats"]["duration_s"] == 2.0
    assert m["config"]["scene"].startswith("[scene]") and m["telemetry_units"]["alpha"] == "deg"
    cols, units = E.read_table(path, "telemetry")
    assert set(cols) == set(tel.columns) and units["irradiance"] == "W/m^2"
    g, gu = E.read_table(path, "ghosts")
    assert np.array_equal(g["x"], ghosts["x"]) and gu["radius"] == "px"
    rate, ru = E.read_table(path, "stats/rate")
    assert rate["on"].sum() + rate["off"].sum() == 1000 and ru["rate_ev_s"] == "1/s"
    with h5py.File(path, "r") as f:  # plain h5py, no plugin: built-in filters only
        assert f["events"].compression == "gzip" and f["events"][:].dtype == EVENT_DTYPE
        assert f["events_index"][-1] == 1000


def test_scene_metadata_and_config_texts(scene1, tmp_path):
    meta = E.scene_metadata(scene1, temperature_c=25.0)
    assert meta["bias_set"] == "default" and meta["K"].shape == (3, 3) and meta["solar_constants"] == pytest.approx(1.0)
    texts = E.scene_config_texts(scene1)
    assert {"scene", "lens", "sensor", "scene_resolved_json"} <= set(texts)
    with E.EventWriter(tmp_path / "s.h5", metadata=meta) as w:
        w.set_config(**texts)
    assert E.read_metadata(tmp_path / "s.h5")["metadata"]["focal_length_mm"] == pytest.approx(meta["focal_length_mm"])


def test_a_writer_creates_the_output_directory(tmp_path):
    """An output in a directory that does not exist yet (``validate --paper``'s out/paper on a
    fresh checkout): the lock and the file are created there, as atomic_path does elsewhere."""
    path = tmp_path / "new" / "deeper" / "run.h5"
    ev = random_chunks([10], 2, 64, 48)[0]
    with E.EventWriter(path, (64, 48)) as w:
        w.write(ev)
    assert E.read_events(path).size == ev.size
    assert not list(path.parent.glob(".*.lock"))


def test_bad_input_is_rejected(tmp_path):
    w = E.EventWriter(tmp_path / "bad.h5", (64, 48))
    ev = random_chunks([10], 2, 64, 48)[0]
    w.write(ev)
    with pytest.raises(ValueError, match="sorted"):
        w.write(ev[::-1].copy())
    with pytest.raises(ValueError, match="outside"):
        big = ev.copy()
        big["x"] = 64
        w.write(big)
    with pytest.raises(ValueError, match="fields"):
        w.write(np.zeros(3))
    later = ev.copy()
    later["t"] += int(ev["t"].max()) + 10
    inside = later.copy()
    inside["t"][[3, 4]] = inside["t"][[4, 3]] if inside["t"][3] != inside["t"][4] else (inside["t"][3] + 1, inside["t"][3])
    with pytest.raises(ValueError, match="sorted"):  # unsorted within a chunk that starts in order
        w.write(inside)
    for bad in (2, -1):
        wrong = later.copy()
        wrong["p"][5] = bad
        with pytest.raises(ValueError, match="polarity"):
            w.write(wrong)
    w.write(later)  # the chunk itself is fine
    w.abort()
    assert not (tmp_path / "bad.h5").exists() and not E.partial_path(tmp_path / "bad.h5").exists()


def test_atomic_nothing_at_target_until_close(tmp_path):
    path = tmp_path / "a.h5"
    with pytest.raises(RuntimeError), E.EventWriter(path, chunk_events=16) as w:
        w.write(random_chunks([100], 3)[0])
        raise RuntimeError("simulated crash")
    assert not path.exists() and E.partial_path(path).exists()  # kept for resume=True


def test_not_a_sunsim_file(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all")
    for name in ("other.h5", "junk.h5", "missing.h5"):
        with pytest.raises(SunsimError):
            E.read_events(tmp_path / name)


def test_streaming_writer_memory_is_bounded(tmp_path):
    """4 M events (52 MB of records) through the writer; Python-side peak stays at a few chunks."""
    rng = np.random.default_rng(0)
    per, n_chunks = 200_000, 20
    tracemalloc.start()
    with E.EventWriter(tmp_path / "mem.h5") as w:
        for i in range(n_chunks):
            ev = np.empty(per, EVENT_DTYPE)
            ev["t"] = i * 100_000 + np.sort(rng.integers(0, 100_000, per))
            ev["x"], ev["y"], ev["p"] = rng.integers(0, 1280, per), rng.integers(0, 720, per), rng.integers(0, 2, per)
            w.write(ev)
            del ev
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    total = per * n_chunks * EVENT_DTYPE.itemsize
    assert E.read_metadata(tmp_path / "mem.h5")["stats"]["n_events"] == per * n_chunks
    assert peak < 20e6 < total, f"peak {peak / 1e6:.1f} MB for a {total / 1e6:.0f} MB stream"


def _run_writer(path: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(HERE / "kill_writer.py"), str(path), "300", *args], stdout=subprocess.PIPE, text=True
    )


@pytest.mark.parametrize("kill_after", [[40], [25, 170]])
def test_kill_and_resume_loses_and_duplicates_nothing(tmp_path, kill_after):
    ref = tmp_path / "ref.h5"
    assert _run_writer(ref).wait() == 0
    out = tmp_path / "killed.h5"
    for n in kill_after:
        proc = _run_writer(out, "resume", "0.003")  # 3 ms per chunk: the kill lands mid-run
        for line in proc.stdout:
            if line.startswith("wrote") and int(line.split()[1]) >= n:
                break
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert not out.exists() and E.partial_path(out).exists()
    proc = _run_writer(out, "resume")
    first = proc.stdout.readline()
    proc.communicate()
    assert proc.returncode == 0 and int(first.split()[1]) > 0  # it did resume from committed events
    assert np.array_equal(E.read_events(out), E.read_events(ref))
    got, want = E.read_metadata(out), E.read_metadata(ref)
    assert got["stats"] == want["stats"] and got["telemetry_units"] == want["telemetry_units"]
    with h5py.File(out) as a, h5py.File(ref) as b:
        assert np.array_equal(a["events_index"][:], b["events_index"][:])


def test_resume_without_replay_and_short_replay(tmp_path):
    chunks = random_chunks([50, 70, 90], 5)
    path = tmp_path / "r.h5"
    w = E.EventWriter(path, chunk_events=32)
    w.write(chunks[0])
    w.write(chunks[1])  # 120 events: 96 committed, 24 buffered
    w._f.close()  # simulate a crash: nothing after the last commit survives, the lock goes
    w._lock.release()
    w2 = E.EventWriter(path, chunk_events=32, resume=True, replay=False)
    assert w2.resumed_events == 96
    w2.write(np.concatenate(chunks)[96:])
    w2.close()
    assert np.array_equal(E.read_events(path), np.concatenate(chunks))
    w3 = E.EventWriter(path, resume=True)  # no partial file: starts afresh
    assert w3.resumed_events == 0
    w3.abort()
    w4 = E.EventWriter(path, chunk_events=32)
    w4.write(np.concatenate(chunks))
    w4._f.close()
    w4._lock.release()
    w5 = E.EventWriter(path, chunk_events=32, resume=True)  # replay that stops short of the commit point
    w5.write(chunks[0])
    with pytest.raises(ValueError, match="before the committed point"):
        w5.close()
    w5.abort()
    E.partial_path(path).write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)  # damaged beyond repair
    with pytest.raises(SunsimError, match="cannot resume"):
        E.EventWriter(path, resume=True)
