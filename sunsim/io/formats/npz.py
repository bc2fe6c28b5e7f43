"""NumPy event files: ``.npz`` (sunsim's export, v2e/tonic-style column arrays) and ``.npy``.

Format source: NumPy, "NEP 1 — A simple file format for NumPy arrays"
(https://numpy.org/neps/nep-0001-npy-format.html); ``.npz`` is a zip of ``.npy`` members.
Accepted layouts: columns ``x``, ``y``, ``t`` (or ``ts``/``timestamp``), ``p`` (or
``pol``/``polarity``), or one structured array (``events``, or the only member) with such fields.
Float timestamps are seconds, integer ones µs; polarity -1/+1, 0/1 or bool. sunsim's export
adds ``resolution`` (width, height) and ``metadata_json``.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack

_NAMES = {
    "x": ("x",),
    "y": ("y",),
    "t": ("t", "ts", "timestamp", "timestamps", "time"),
    "p": ("p", "pol", "polarity", "polarities"),
}


def _columns(table: Any, names: list[str], path: Path) -> dict[str, np.ndarray]:
    """The x, y, t, p columns of ``table`` (a structured array or an npz), found by name."""
    out = {}
    for key, options in _NAMES.items():
        hit = next((n for n in options if n in names), None)
        if hit is None:
            raise SunsimError(
                f"{path}: no {key!r} array (looked for {', '.join(options)}; file has {', '.join(names)})"
            )
        out[key] = np.asarray(table[hit])
    return out


def _to_us(t: np.ndarray) -> np.ndarray:
    """Float seconds → integer µs (rounded); integers are taken as µs."""
    t = np.asarray(t)
    return np.rint(t * 1e6).astype(np.int64) if t.dtype.kind == "f" else t.astype(np.int64)


class NumpySource(EventSource):
    """Events of a ``.npz`` or ``.npy`` file (``.npy`` is memory-mapped and streamed)."""

    def __init__(self, path: str | Path):
        path = Path(path)
        meta: dict[str, Any] = {}
        res = None
        try:
            if path.suffix.lower() == ".npy":
                self.format = "npy"
                arr = np.load(path, mmap_mode="r", allow_pickle=False)
                if not arr.dtype.names:
                    raise SunsimError(f"{path}: .npy event files must hold a structured array (fields x, y, t, p)")
                self._cols = _columns(arr, list(arr.dtype.names), path)
            else:
                self.format = "npz"
                z = np.load(path, allow_pickle=False)
                names = list(z.files)
                if "events" in names or len(names) == 1:
                    arr = z["events" if "events" in names else names[0]]
                    if not arr.dtype.names:
                        raise SunsimError(f"{path}: member {names[0]!r} is not a structured event array")
                    self._cols = _columns(arr, list(arr.dtype.names), path)
                else:
                    self._cols = _columns(z, names, path)
                if "resolution" in names:
                    res = tuple(int(v) for v in z["resolution"][:2])
                elif "sensor_size" in names:
                    res = tuple(int(v) for v in z["sensor_size"][:2])
                if "metadata_json" in names:
                    meta = json.loads(str(z["metadata_json"]))
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise SunsimError(f"{path}: unreadable NumPy file ({exc})") from exc
        super().__init__(path, res, meta)

    def _batches(self) -> Iterator[np.ndarray]:
        c = self._cols
        n = len(c["t"])
        for lo in range(0, n, 1 << 20):
            sl = slice(lo, lo + (1 << 20))
            yield pack(c["x"][sl], c["y"][sl], _to_us(c["t"][sl]), c["p"][sl])


def write_npz(
    chunks: Iterator[np.ndarray], dst: Path, resolution: tuple[int, int], metadata: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write events as an ``.npz`` of columns x, y (u2, px), t (i8, µs), p (i1, 1 = ON), plus
    ``resolution`` and ``metadata_json``. NumPy's format holds each array whole, so this
    collects the stream in memory (about 13 bytes per event); use HDF5 for long streams."""
    parts = [ev for ev in chunks if ev.size]
    ev = (
        np.concatenate(parts)
        if parts
        else np.zeros(0, np.dtype([("x", "<u2"), ("y", "<u2"), ("t", "<i8"), ("p", "i1")]))
    )
    with open(dst, "wb") as fh:
        np.savez_compressed(
            fh,
            x=ev["x"],
            y=ev["y"],
            t=ev["t"],
            p=ev["p"],
            resolution=np.asarray(resolution, np.int64),
            metadata_json=np.asarray(json.dumps(metadata or {})),
        )
    return {"n_events": int(ev.size)}
