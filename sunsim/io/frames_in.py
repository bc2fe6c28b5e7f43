"""Frame stacks in: readers of npy / npz / HDF5 stacks, folders of images and video files, and
the mappings from pixel values to sensor-plane irradiance [W/m²].

Every reader is a :class:`FrameSource`: the number of frames, the shape and dtype of one frame,
the frame times a file carries (if any) and an iterator over the raw frames, one at a time, so a
long stack or video never sits in memory:

- ``.npy``: memory-mapped (``np.load(mmap_mode="r")``);
- ``.npz``: the ``frames`` member (or the only 3-D/4-D one) read frame by frame from the zip
  stream (compressed or not); a ``times`` member [s] gives the frame times;
- ``.h5``/``.hdf5``: the ``frames`` dataset (or the only 3-D/4-D one), one frame per read;
  a ``times`` dataset [s] gives the frame times;
- a folder of images (png, jpg, tif, bmp, exr, …, in natural name order) read with OpenCV,
  8/16-bit or float, grey or colour;
- any other file: a video through OpenCV's ``cv2.VideoCapture`` (frame rate from the container;
  the frame count by a first pass of ``grab()``, since containers often state it wrongly).

Frames are (H, W) or (H, W, C) arrays, row = y; colour is RGB(A) (OpenCV's BGR is converted).

Pixel value → irradiance (:func:`to_irradiance`; ``scale`` in W/m² per unit of linear pixel
value):

- ``irradiance``: E = scale · v (the values are linear; e.g. sunsim's own rendered frames with
  scale 1);
- ``luminance``: the values are sRGB-encoded (8-bit video, PNG/JPEG): v is normalised by the
  full scale of its dtype (255, 65535; 1 for floats), decoded with the sRGB transfer curve
  (IEC 61966-2-1) and scaled back, then E = scale · v_linear;
- ``log``: the values are ln of a linear value (v2e's ``--hdr`` convention): E = scale · exp(v).

Colour frames become one channel by the Rec. 709 luminance weights on the linear values
(``log`` input must be grey). Bad frames (wrong shape, NaN/inf, negative irradiance) raise one
:class:`~sunsim.core.errors.SunsimError` naming the frame.
"""

from __future__ import annotations

import re
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError

INPUTS = ("irradiance", "luminance", "log")
"""The pixel-value mappings of :func:`to_irradiance`."""
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".exr", ".pgm", ".ppm", ".webp")
REC709 = np.array([0.2126, 0.7152, 0.0722])
"""Rec. 709 / sRGB luminance weights of linear R, G, B."""


class FrameSource:
    """A stack of frames read one at a time. ``n_frames``; ``frame_shape`` (H, W) or (H, W, C);
    ``dtype``; ``times`` [s] stored with the frames (or None); ``fps`` of a video (or None)."""

    kind = "frames"

    def __init__(self, name: str, n_frames: int, frame_shape: tuple[int, ...], dtype: Any,
                 times: np.ndarray | None = None, fps: float | None = None):
        self.name, self.n_frames = name, int(n_frames)
        self.frame_shape, self.dtype = tuple(int(v) for v in frame_shape), np.dtype(dtype)
        self.times, self.fps = times, fps
        _check_frame_shape(self.frame_shape, name)
        if self.n_frames < 2:
            raise SunsimError(f"{name}: need at least 2 frames, got {self.n_frames}")

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) [px] of one frame."""
        return self.frame_shape[1], self.frame_shape[0]

    def frames(self) -> Iterator[np.ndarray]:
        """The raw frames in order, one array at a time."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """JSON-able summary for file metadata."""
        return {"input_path": self.name, "input_kind": self.kind, "n_frames": self.n_frames,
                "frame_shape": list(self.frame_shape), "frame_dtype": str(self.dtype)}


def _check_frame_shape(shape: tuple[int, ...], name: str) -> None:
    ok = (len(shape) == 2 or (len(shape) == 3 and shape[2] in (1, 3, 4))) and min(shape[:2], default=0) > 0
    if not ok:
        raise SunsimError(f"{name}: a frame must be (H, W) or (H, W, 1|3|4), got shape {shape}")


class ArrayFrames(FrameSource):
    """Frames of an array (N, H, W[, C]) in memory or memory-mapped, or of a sequence of arrays."""

    kind = "array"

    def __init__(self, frames: Any, name: str = "frames", times: np.ndarray | None = None):
        if isinstance(frames, np.ndarray):
            if frames.ndim not in (3, 4):
                raise SunsimError(f"{name}: a frame stack must be (N, H, W) or (N, H, W, C), got shape {frames.shape}")
            first_shape, dtype = frames.shape[1:], frames.dtype
        else:
            frames = list(frames)
            if not frames:
                raise SunsimError(f"{name}: no frames")
            first = np.asarray(frames[0])
            first_shape, dtype = first.shape, first.dtype
        self._frames = frames
        super().__init__(name, len(frames), first_shape, dtype, times)

    def frames(self) -> Iterator[np.ndarray]:
        for f in self._frames:
            yield np.asarray(f)


class StreamFrames(FrameSource):
    """Frames of any iterable (e.g. a generator) whose length is known (``n_frames``)."""

    kind = "stream"

    def __init__(self, frames: Iterable[Any], n_frames: int, name: str = "frames"):
        self._it = iter(frames)
        try:
            self._first = np.asarray(next(self._it))
        except StopIteration:
            raise SunsimError(f"{name}: no frames") from None
        super().__init__(name, n_frames, self._first.shape, self._first.dtype)

    def frames(self) -> Iterator[np.ndarray]:
        if self._first is None:
            raise SunsimError(f"{self.name}: a stream of frames can be read only once")
        first, self._first = self._first, None
        yield first
        for f in self._it:
            yield np.asarray(f)


class NpyFrames(ArrayFrames):
    """A ``.npy`` stack, memory-mapped."""

    kind = "npy"

    def __init__(self, path: Path):
        try:
            arr = np.load(path, mmap_mode="r", allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise SunsimError(f"{path}: not a readable .npy array ({exc})") from None
        super().__init__(arr, str(path))


class NpzFrames(FrameSource):
    """The frame member of an ``.npz``, streamed from the zip member frame by frame."""

    kind = "npz"

    def __init__(self, path: Path):
        self.path = path
        try:
            with zipfile.ZipFile(path) as z:
                headers = {}
                for member in z.namelist():
                    if member.endswith(".npy"):
                        with z.open(member) as fh:
                            headers[member[:-4]] = _npy_header(fh)
                times = None
                if "times" in headers:
                    with z.open("times.npy") as fh:
                        times = np.lib.format.read_array(fh, allow_pickle=False)
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise SunsimError(f"{path}: not a readable .npz archive ({exc})") from None
        self.member = _frame_member({k: h[0] for k, h in headers.items()}, str(path), "member")
        shape, self._fortran, dtype = headers[self.member]
        super().__init__(str(path), shape[0], shape[1:], dtype, times)

    def frames(self) -> Iterator[np.ndarray]:
        if self._fortran:  # a column-major member cannot be streamed by frame: read it whole
            with np.load(self.path, allow_pickle=False) as z:
                yield from z[self.member]
            return
        n_bytes = int(np.prod(self.frame_shape)) * self.dtype.itemsize
        with zipfile.ZipFile(self.path) as z, z.open(self.member + ".npy") as fh:
            _npy_header(fh)
            for k in range(self.n_frames):
                buf = fh.read(n_bytes)
                if len(buf) != n_bytes:
                    raise SunsimError(f"{self.path}: member {self.member!r} ends after {k} of {self.n_frames} frames")
                yield np.frombuffer(buf, dtype=self.dtype).reshape(self.frame_shape)


def _npy_header(fh: Any) -> tuple[tuple[int, ...], bool, np.dtype]:
    version = np.lib.format.read_magic(fh)
    reader = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    shape, fortran, dtype = reader(fh)
    return tuple(shape), bool(fortran), np.dtype(dtype)


def _frame_member(shapes: dict[str, tuple[int, ...]], name: str, what: str) -> str:
    """``frames`` if present, else the only member of 3 or 4 dimensions."""
    if "frames" in shapes:
        return "frames"
    stacks = [k for k, s in shapes.items() if len(s) in (3, 4)]
    if len(stacks) != 1:
        raise SunsimError(f"{name}: no {what} 'frames' and {len(stacks)} (not one) 3-D/4-D {what}s "
                          f"({', '.join(sorted(shapes)) or 'none'})")
    return stacks[0]


class Hdf5Frames(FrameSource):
    """The ``frames`` dataset (or the only 3-D/4-D one) of an HDF5 file, one frame per read."""

    kind = "hdf5"

    def __init__(self, path: Path):
        import h5py

        self.path = path
        try:
            with h5py.File(path, "r") as f:
                shapes: dict[str, tuple[int, ...]] = {}
                f.visititems(lambda k, v: shapes.__setitem__(k, v.shape) if isinstance(v, h5py.Dataset) else None)
                self.dataset = _frame_member(shapes, str(path), "dataset")
                ds = f[self.dataset]
                times = np.asarray(f["times"][()], dtype=np.float64) if "times" in f else None
                shape, dtype = ds.shape, ds.dtype
        except OSError as exc:
            raise SunsimError(f"{path}: not a readable HDF5 file ({exc})") from None
        super().__init__(str(path), shape[0], shape[1:], dtype, times)

    def frames(self) -> Iterator[np.ndarray]:
        import h5py

        with h5py.File(self.path, "r") as f:
            ds = f[self.dataset]
            for k in range(self.n_frames):
                yield ds[k]


def _natural_key(path: Path) -> list[Any]:
    return [int(s) if s.isdigit() else s.lower() for s in re.split(r"(\d+)", path.name)]


def _cv2() -> Any:
    try:
        import cv2
    except ImportError as exc:
        raise SunsimError(f"reading images and videos needs OpenCV (pip install opencv-python-headless): {exc}") from None
    return cv2


def _rgb(cv2: Any, img: np.ndarray) -> np.ndarray:
    if img.ndim == 3 and img.shape[2] == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    if img.ndim == 3 and img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2RGBA)
    return img


class ImageFolder(FrameSource):
    """A folder of image files (natural name order), read with ``cv2.imread(IMREAD_UNCHANGED)``."""

    kind = "images"

    def __init__(self, path: Path):
        self.files = sorted((p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_natural_key)
        if not self.files:
            raise SunsimError(f"{path}: no image files ({', '.join(IMAGE_SUFFIXES)})")
        first = self._read(self.files[0])
        super().__init__(str(path), len(self.files), first.shape, first.dtype)

    def _read(self, file: Path) -> np.ndarray:
        cv2 = _cv2()
        img = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise SunsimError(f"{file}: not a readable image")
        return _rgb(cv2, img)

    def frames(self) -> Iterator[np.ndarray]:
        for file in self.files:
            img = self._read(file)
            if img.shape != self.frame_shape:
                raise SunsimError(f"{file}: shape {img.shape} differs from the first image's {self.frame_shape}")
            yield img


class VideoFrames(FrameSource):
    """A video file through ``cv2.VideoCapture`` (its frame rate; frames counted by ``grab()``)."""

    kind = "video"

    def __init__(self, path: Path):
        cv2 = _cv2()
        self.path = path
        cap = cv2.VideoCapture(str(path))
        try:
            ok, first = cap.read() if cap.isOpened() else (False, None)
            if not ok or first is None:
                raise SunsimError(f"{path}: not a readable video (OpenCV could not decode a frame)")
            fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
            n = 1
            while cap.grab():
                n += 1
        finally:
            cap.release()
        first = _rgb(cv2, first)
        super().__init__(str(path), n, first.shape, first.dtype, fps=fps if fps > 0 else None)

    def frames(self) -> Iterator[np.ndarray]:
        cv2 = _cv2()
        cap = cv2.VideoCapture(str(self.path))
        try:
            for k in range(self.n_frames):
                ok, img = cap.read()
                if not ok:
                    raise SunsimError(f"{self.path}: the video ends after {k} of {self.n_frames} frames")
                yield _rgb(cv2, img)
        finally:
            cap.release()


def open_frames(path: str | Path) -> FrameSource:
    """The :class:`FrameSource` of a file or folder (by suffix; anything else is read as video)."""
    path = Path(path)
    if not path.exists():
        raise SunsimError(f"{path}: no such file or folder")
    if path.is_dir():
        return ImageFolder(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return NpyFrames(path)
    if suffix == ".npz":
        return NpzFrames(path)
    if suffix in (".h5", ".hdf5"):
        return Hdf5Frames(path)
    if suffix in IMAGE_SUFFIXES:
        raise SunsimError(f"{path}: one image is not a frame sequence; give the folder of images")
    return VideoFrames(path)


def frame_times(source: FrameSource, times: Any = None, fps: float | None = None, t0: float = 0.0) -> np.ndarray:
    """The frame times [s]: ``times`` (array or .npy path), else ``t0 + k / fps``, else the times
    stored with the frames, else the video's frame rate. Checked: one per frame, finite, ≥ 0,
    strictly increasing."""
    if times is not None and fps is not None:
        raise SunsimError("give the frame times or a frame rate, not both")
    if times is not None:
        if isinstance(times, (str, Path)):
            try:
                times = np.load(times, allow_pickle=False)
            except (OSError, ValueError) as exc:
                raise SunsimError(f"{times}: not a readable .npy array of frame times ({exc})") from None
        t = np.asarray(times, dtype=np.float64).reshape(-1)
    elif fps is not None or source.times is None:
        rate = fps if fps is not None else source.fps
        if rate is None:
            raise SunsimError(f"{source.name}: no frame times: give a frame rate (--fps) or a times file (--times)")
        if not (np.isfinite(rate) and rate > 0):
            raise SunsimError(f"frame rate must be > 0 frames/s, got {rate}")
        t = t0 + np.arange(source.n_frames) / float(rate)
    else:
        t = np.asarray(source.times, dtype=np.float64).reshape(-1)
    if t.size != source.n_frames:
        raise SunsimError(f"{t.size} frame times for {source.n_frames} frames of {source.name}")
    if not np.isfinite(t).all():
        raise SunsimError("frame times must be finite (no NaN or inf)")
    if t[0] < 0:
        raise SunsimError(f"frame times must be >= 0 s, the first is {t[0]:g} s")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0])
        raise SunsimError(f"frame times must increase strictly: frame {k + 1} at {t[k + 1]:.9g} s "
                          f"is not after frame {k} at {t[k]:.9g} s")
    return t


def srgb_decode(v: np.ndarray) -> np.ndarray:
    """The sRGB transfer curve (IEC 61966-2-1): encoded values in [0, 1] → linear (float64);
    above 1 the power law continues."""
    v = np.asarray(v, dtype=np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def full_scale(dtype: Any) -> float:
    """The pixel value of white: the integer maximum (255, 65535, …), 1 for floats."""
    dtype = np.dtype(dtype)
    return float(np.iinfo(dtype).max) if dtype.kind in "ui" else 1.0


def to_irradiance(frame: np.ndarray, input: str = "irradiance", scale: float = 1.0, index: int | None = None) -> np.ndarray:
    """Sensor-plane irradiance [W/m²] (float32, H × W) of one frame of pixel values (see the
    module docstring for the three mappings; ``scale`` in W/m² per unit of linear value)."""
    where = f"frame {index}" if index is not None else "frame"
    if input not in INPUTS:
        raise SunsimError(f"input must be one of {', '.join(INPUTS)}, got {input!r}")
    if not (np.isfinite(scale) and scale > 0):
        raise SunsimError(f"scale must be > 0 W/m² per unit, got {scale}")
    raw = np.asarray(frame)
    _check_frame_shape(raw.shape, where)
    if raw.dtype.kind not in "uif" and raw.dtype != np.bool_:
        raise SunsimError(f"{where}: pixel values must be numbers, got dtype {raw.dtype}")
    v = raw.astype(np.float64)
    if not np.isfinite(v).all():
        raise SunsimError(f"{where}: {int((~np.isfinite(v)).sum())} pixels are not finite (NaN or inf)")
    if v.ndim == 3 and v.shape[2] == 4:
        v = v[:, :, :3]
    if input == "log":
        if v.ndim == 3 and v.shape[2] == 3:
            raise SunsimError(f"{where}: log input must be one channel (grey), got 3 channels")
        lin = np.exp(v.reshape(v.shape[:2]))
    else:
        if input == "luminance":
            top = full_scale(raw.dtype)
            v = srgb_decode(v / top) * top
        lin = v @ REC709 if v.ndim == 3 and v.shape[2] == 3 else v.reshape(v.shape[:2])
    e = scale * lin
    if (e < 0).any():
        raise SunsimError(f"{where}: negative irradiance at {int((e < 0).sum())} pixels (min {float(e.min()):.3g})")
    out = e.astype(np.float32)
    if not np.isfinite(out).all():
        raise SunsimError(f"{where}: irradiance overflows float32 (scale {scale:g} too large?)")
    return out
