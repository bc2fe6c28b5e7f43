"""v2e's ``--dvs_h5`` files: written here with h5py the way v2e's EventEmulator writes them
(root ``events`` (0, 4) uint32 gzip, grown per frame; t from float32 seconds; p -1 → 0), read
back event by event; damaged or foreign variants are one-line SunsimErrors."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from sunsim.core.errors import SunsimError
from sunsim.io.formats import detect_format, open_events

W, H = 346, 260


def _v2e_frames(rng: np.random.Generator, n_frames: int = 12, fps: float = 30.0):
    """Per-frame float32 event blocks [t (s), x, y, p ±1], as v2e's emulator hands them on."""
    blocks, t_prev = [], 0.0
    for k in range(1, n_frames + 1):
        t_frame = k / fps
        n = int(rng.integers(0, 400))
        if n == 0:
            blocks.append(None)  # a frame without events: v2e writes nothing
            continue
        iters = int(rng.integers(1, 4))  # v2e: linearly spaced times inside the frame interval
        ts = np.linspace(t_prev + (t_frame - t_prev) / iters, t_frame, iters, dtype=np.float32)
        ev = np.ones((n, 4), np.float32)
        ev[:, 0] = np.sort(rng.choice(ts, n))
        ev[:, 1], ev[:, 2] = rng.integers(0, W, n), rng.integers(0, H, n)
        ev[rng.random(n) < 0.5, 3] = -1
        blocks.append(ev)
        t_prev = t_frame
    return blocks


def _write_like_v2e(path, blocks, frames: bool = False) -> None:
    f = h5py.File(path, "w")
    ds = f.create_dataset(name="events", shape=(0, 4), maxshape=(None, 4), dtype="uint32", compression="gzip")
    if frames:  # --ddd_output
        n = len(blocks)
        fr = f.create_dataset(name="frame", shape=(n, H, W), dtype="uint8", compression="gzip")
        f.create_dataset(name="frame_ts", shape=(n,), dtype="uint32", compression="gzip",
                         data=(np.arange(1, n + 1, dtype=np.float32) / 30 * 1e6).astype(np.uint32))
        idx = f.create_dataset(name="frame_idx", shape=(n,), dtype="uint64", compression="gzip")
    for k, ev in enumerate(blocks):
        if frames:
            fr[k] = np.full((H, W), k, np.uint8)
        if ev is not None:
            tmp = np.array(ev, dtype=np.float32)
            tmp[:, 0] = tmp[:, 0] * 1e6
            tmp[tmp[:, 3] == -1, 3] = 0
            tmp = tmp.astype(np.uint32)
            ds.resize(ds.shape[0] + tmp.shape[0], axis=0)
            ds[-tmp.shape[0]:] = tmp
        if frames:
            idx[k] = ds.shape[0]
    f.close()


@pytest.mark.parametrize("frames", [False, True], ids=["dvs_h5", "ddd_output"])
def test_v2e_dvs_h5_read_event_by_event(tmp_path, frames):
    blocks = _v2e_frames(np.random.default_rng(16))
    path = tmp_path / "dvs.h5"
    _write_like_v2e(path, blocks, frames)
    assert detect_format(path) == "v2e-h5"
    src = open_events(path)
    got = src.read()
    expected = [row for ev in blocks if ev is not None for row in ev.tolist()]
    assert got.size == len(expected) > 1000
    for e, (t_s, x, y, p) in zip(got, expected, strict=True):
        assert int(e["t"]) == int(np.float32(np.float32(t_s) * np.float32(1e6)))  # truncated µs
        assert (int(e["x"]), int(e["y"]), int(e["p"])) == (int(x), int(y), 1 if p > 0 else 0)
    if frames:
        assert src.resolution == (W, H) and src.metadata["frames"] == len(blocks)
    else:
        assert src.resolution == (int(got["x"].max()) + 1, int(got["y"].max()) + 1)
        assert src.metadata["resolution_inferred"]
    assert np.array_equal(np.concatenate(list(src.chunks(333))), got)


def _damage(path, how: str) -> None:
    if how == "truncated":
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif how == "chunk":  # scribble over the first compressed chunk
        with h5py.File(path, "r") as f:
            info = f["events"].id.get_chunk_info(0)
        with open(path, "r+b") as fh:
            fh.seek(info.byte_offset + 8)
            fh.write(b"\xff\x00" * 16)


@pytest.mark.parametrize("how", ["truncated", "chunk"])
def test_damaged_v2e_file_is_a_clear_error(tmp_path, how):
    path = tmp_path / "dvs.h5"
    _write_like_v2e(path, _v2e_frames(np.random.default_rng(1), 40))
    _damage(path, how)
    with pytest.raises(SunsimError, match=r"dvs\.h5: .*(damaged|corrupt|unreadable)"):
        open_events(path).read()


@pytest.mark.parametrize(
    "rows, dtype, match",
    [
        ([[1, 2, 3]], "uint32", r"shape \(1, 3\)"),
        ([[1.0, 2, 3, 1]], "float64", "float64; v2e writes uint32"),
        ([[10, 2, 3, 1], [20, 2, 3, 2]], "uint32", "event 1 has polarity 2"),
        ([[10, 2, 3, 1], [5, 2, 3, 0]], "uint32", "event 1 at t = 5 µs comes after 10 µs"),
        ([[4_294_967_000, 2, 3, 1], [5, 2, 3, 0]], "uint32", "uint32 µs wrapped"),
    ],
    ids=["columns", "float", "polarity", "order", "wrap"],
)
def test_foreign_or_inconsistent_v2e_layout(tmp_path, rows, dtype, match):
    path = tmp_path / "odd.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("events", data=np.asarray(rows, dtype=dtype))
    with pytest.raises(SunsimError, match=match):
        open_events(path).read()


def test_v2e_export_keeps_events(tmp_path):
    """A v2e file converts like any other format (here to sunsim HDF5) with the same events."""
    from sunsim.io.formats.export import export

    path = tmp_path / "dvs.h5"
    _write_like_v2e(path, _v2e_frames(np.random.default_rng(2)), frames=True)
    out = export(path, tmp_path / "copy.h5")
    assert out["resolution"] == [W, H]
    assert np.array_equal(open_events(tmp_path / "copy.h5").read(), open_events(path).read())
