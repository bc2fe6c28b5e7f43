"""Frame readers (npy, npz, HDF5, image folders, video) and the pixel value → irradiance mappings."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from sunsim.core.errors import SunsimError
from sunsim.io.frames_in import (
    ArrayFrames,
    frame_times,
    open_frames,
    srgb_decode,
    to_irradiance,
)


def _stack(n=5, h=6, w=8, dtype=np.float32):
    rng = np.random.default_rng(1)
    return (rng.random((n, h, w)) * 200).astype(dtype)


def _read_all(src):
    return np.stack(list(src.frames()))


def test_npy_is_memory_mapped_and_read_frame_by_frame(tmp_path):
    a = _stack()
    np.save(tmp_path / "f.npy", a)
    src = open_frames(tmp_path / "f.npy")
    assert (src.kind, src.n_frames, src.frame_shape, src.size) == ("npy", 5, (6, 8), (8, 6))
    assert isinstance(src._frames, np.memmap)
    assert np.array_equal(_read_all(src), a)


@pytest.mark.parametrize("compressed", [False, True])
def test_npz_streams_its_frames_member_and_carries_times(tmp_path, compressed):
    a = _stack(dtype=np.uint16)
    t = np.linspace(0.5, 0.9, 5)
    (np.savez_compressed if compressed else np.savez)(tmp_path / "f.npz", frames=a, times=t, other=np.zeros(3))
    src = open_frames(tmp_path / "f.npz")
    assert src.kind == "npz" and src.dtype == np.uint16 and np.array_equal(src.times, t)
    assert np.array_equal(_read_all(src), a)
    assert np.array_equal(frame_times(src), t)


def test_npz_with_one_unnamed_stack_and_fortran_order(tmp_path):
    a = np.asfortranarray(_stack())
    np.savez(tmp_path / "f.npz", video=a)
    src = open_frames(tmp_path / "f.npz")
    assert np.array_equal(_read_all(src), a)


def test_npz_without_a_frame_stack_is_an_error(tmp_path):
    np.savez(tmp_path / "f.npz", a=np.zeros((2, 3)), b=np.zeros(4))
    with pytest.raises(SunsimError, match="not one"):
        open_frames(tmp_path / "f.npz")


def test_hdf5_frames_dataset_and_times(tmp_path):
    a = _stack()
    with h5py.File(tmp_path / "f.h5", "w") as f:
        f["frames"] = a
        f["times"] = np.arange(5) * 0.01
    src = open_frames(tmp_path / "f.h5")
    assert src.kind == "hdf5" and np.array_equal(_read_all(src), a)
    assert np.allclose(frame_times(src), np.arange(5) * 0.01)


def test_image_folder_in_natural_order_16_bit_and_colour(tmp_path):
    cv2 = pytest.importorskip("cv2")
    a = (np.arange(12)[:, None, None] * 5000 + np.zeros((12, 4, 6))).astype(np.uint16)
    for k in range(12):
        cv2.imwrite(str(tmp_path / f"frame_{k}.png"), a[k])
    src = open_frames(tmp_path)
    assert src.kind == "images" and src.n_frames == 12 and src.dtype == np.uint16
    assert np.array_equal(_read_all(src), a)  # frame_10 after frame_9
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[..., 0] = 200  # red
    folder = tmp_path / "rgb"
    folder.mkdir()
    for k in range(2):
        cv2.imwrite(str(folder / f"{k}.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    first = next(open_frames(folder).frames())
    assert first.shape == (4, 6, 3) and (first[..., 0] == 200).all() and (first[..., 2] == 0).all()


def test_video_frame_count_and_rate(tmp_path):
    cv2 = pytest.importorskip("cv2")
    path = tmp_path / "v.avi"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (32, 16))
    for k in range(17):
        vw.write(np.full((16, 32, 3), 10 * k, np.uint8))
    vw.release()
    src = open_frames(path)
    assert src.kind == "video" and src.n_frames == 17 and src.frame_shape == (16, 32, 3)
    assert src.fps == pytest.approx(25.0)
    frames = _read_all(src)
    assert frames.shape == (17, 16, 32, 3) and abs(float(frames[5].mean()) - 50) < 3
    assert np.allclose(frame_times(src), np.arange(17) / 25.0)


def test_unreadable_video_and_missing_input(tmp_path):
    pytest.importorskip("cv2")
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"not a video at all" * 100)
    with pytest.raises(SunsimError, match="not a readable video"):
        open_frames(bad)
    with pytest.raises(SunsimError, match="no such file"):
        open_frames(tmp_path / "missing.npy")


def test_frame_times_from_rate_file_and_errors(tmp_path):
    src = ArrayFrames(_stack())
    assert np.allclose(frame_times(src, fps=100.0), np.arange(5) / 100)
    np.save(tmp_path / "t.npy", np.array([1.0, 1.1, 1.2, 1.3, 1.4]))
    assert frame_times(src, tmp_path / "t.npy")[0] == 1.0
    with pytest.raises(SunsimError, match="give a frame rate"):
        frame_times(src)
    with pytest.raises(SunsimError, match="increase strictly: frame 3"):
        frame_times(src, [0.0, 0.1, 0.2, 0.2, 0.3])
    with pytest.raises(SunsimError, match="4 frame times for 5 frames"):
        frame_times(src, [0.0, 0.1, 0.2, 0.3])
    with pytest.raises(SunsimError, match=">= 0 s"):
        frame_times(src, [-1.0, 0.1, 0.2, 0.3, 0.4])
    with pytest.raises(SunsimError, match="finite"):
        frame_times(src, [0.0, np.nan, 0.2, 0.3, 0.4])
    with pytest.raises(SunsimError, match="not both"):
        frame_times(src, [0.0, 0.1, 0.2, 0.3, 0.4], fps=10)
    with pytest.raises(SunsimError, match="at least 2 frames"):
        ArrayFrames(_stack(n=1))


def test_mappings_linear_srgb_log_and_colour():
    v = np.array([[0, 128, 255]], np.uint8)
    assert np.allclose(to_irradiance(v, "irradiance", 0.5), [[0, 64, 127.5]])
    lum = to_irradiance(v, "luminance", 1.0)
    assert lum[0, 0] == 0 and lum[0, 2] == pytest.approx(255) and lum[0, 1] == pytest.approx(0.21586 * 255, rel=1e-3)
    assert srgb_decode(np.array([0.04045]))[0] == pytest.approx(0.04045 / 12.92)
    assert np.allclose(to_irradiance(np.log(np.array([[1.0, 10.0]])), "log", 2.0), [[2.0, 20.0]], rtol=1e-6)
    rgb = np.zeros((1, 2, 3), np.float32)
    rgb[0, 0] = (1, 0, 0)
    rgb[0, 1] = (0, 0, 1)
    assert np.allclose(to_irradiance(rgb, "irradiance", 10.0), [[2.126, 0.722]], rtol=1e-5)


def test_bad_frames_give_one_clear_error():
    with pytest.raises(SunsimError, match="frame 7: 1 pixels are not finite"):
        to_irradiance(np.array([[1.0, np.nan]]), index=7)
    with pytest.raises(SunsimError, match="negative irradiance"):
        to_irradiance(np.array([[1.0, -2.0]]))
    with pytest.raises(SunsimError, match=r"\(H, W\)"):
        to_irradiance(np.zeros(5))
    with pytest.raises(SunsimError, match="one channel"):
        to_irradiance(np.zeros((2, 2, 3)), "log")
    with pytest.raises(SunsimError, match="input must be one of"):
        to_irradiance(np.zeros((2, 2)), "gamma")
    with pytest.raises(SunsimError, match="stack must be"):
        ArrayFrames(np.zeros((4, 5)))
