"""v2e's HDF5 event output (``v2e --dvs_h5 NAME``): a root dataset ``events`` of shape (N, 4).

Format source: v2e's ``EventEmulator`` (``v2ecore/emulator.py``, https://github.com/SensorsINI/v2e),
read for this reader: the file holds ``events``, created with ``shape=(0, 4)``,
``maxshape=(None, 4)``, ``dtype="uint32"``, gzip compression, and grown by one block of rows
per input frame. The columns are **t, x, y, p**: ``t`` is the event time [µs] (v2e's float32
time in seconds × 1e6 in float32, cast to uint32, i.e. truncated), ``x``/``y`` the pixel
column/row [px], ``p`` 1 = ON, 0 = OFF (v2e's -1 mapped to 0). v2e's ``--ddd_output`` adds
``frame`` (n_frames, height, width) uint8, ``frame_ts`` (uint32 µs) and ``frame_idx`` (uint64:
events written up to each frame). The file records no sensor size: it is taken from ``frame``
when present, else from the largest coordinate (see
:attr:`EventSource.resolution`).

Limits of the layout itself (said here and in the messages): uint32 µs end at 2³² µs
(4294.97 s); float32 seconds quantise times past 2²⁴ µs (16.8 s) to 2 µs or coarser.
The reader checks the layout (2-D, 4 columns, integer type), polarity 0/1 and time order.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack

ROWS = 1 << 20
"""Rows read at a time (16 MiB of uint32)."""
UINT32_SPAN_US = 1 << 32


def is_v2e_h5(f: h5py.File) -> bool:
    """True when an open HDF5 file has v2e's root ``events`` dataset (2-D), sunsim's attribute
    ``format`` absent; the column count and type are checked by :class:`V2eH5Source`."""
    ds = f.get("events")
    return isinstance(ds, h5py.Dataset) and ds.ndim == 2 and "format" not in f.attrs


class V2eH5Source(EventSource):
    """Events of a v2e ``--dvs_h5`` file; ``metadata`` says the layout, the time unit and the
    frames v2e stored with ``--ddd_output`` (their count, first and last time [µs])."""

    format = "v2e-h5"

    def __init__(self, path: str | Path):
        path = Path(path)
        meta: dict = {"layout": "v2e dvs_h5: events (N, 4) t, x, y, p", "time_unit": "us"}
        res = None
        try:
            with h5py.File(path, "r") as f:
                if not is_v2e_h5(f):
                    raise SunsimError(f"{path}: no v2e 'events' dataset (N, 4) in this HDF5 file")
                ds = f["events"]
                if ds.shape[1] != 4:
                    raise SunsimError(f"{path}: v2e 'events' has shape {ds.shape}; v2e writes (N, 4) columns t, x, y, p")
                if ds.dtype.kind not in "iu":
                    raise SunsimError(f"{path}: v2e 'events' is {ds.dtype}; v2e writes uint32 (t [µs], x, y, p)")
                self._n = int(ds.shape[0])
                meta["n_events"] = self._n
                frame = f.get("frame")
                if isinstance(frame, h5py.Dataset) and frame.ndim == 3 and frame.shape[1] and frame.shape[2]:
                    res = (int(frame.shape[2]), int(frame.shape[1]))
                    meta["frames"] = int(frame.shape[0])
                ts = f.get("frame_ts")
                if isinstance(ts, h5py.Dataset) and ts.ndim == 1 and ts.shape[0]:
                    meta["frame_ts_us"] = [int(ts[0]), int(ts[-1])]
        except OSError as exc:
            raise SunsimError(f"{path}: unreadable HDF5 file ({exc})") from exc
        super().__init__(path, res, meta)

    def _batches(self) -> Iterator[np.ndarray]:
        last = None
        with h5py.File(self.path, "r") as f:
            ds = f["events"]
            for lo in range(0, self._n, ROWS):
                rows = ds[lo : lo + ROWS]
                t = rows[:, 0].astype(np.int64)
                self._check_order(t, last, lo)
                if t.size:
                    last = int(t[-1])
                p = rows[:, 3]
                if p.size and int(p.max()) > 1:
                    i = int(np.argmax(p > 1))
                    raise SunsimError(f"{self.path}: v2e event {lo + i} has polarity {int(p[i])} (v2e writes 1 = ON, 0 = OFF)")
                yield pack(rows[:, 1], rows[:, 2], t, p)

    def _check_order(self, t: np.ndarray, last: int | None, offset: int) -> None:
        prev = np.concatenate(([last], t[:-1])) if last is not None else t[:-1]
        cur = t if last is not None else t[1:]
        bad = np.flatnonzero(cur < prev)
        if not bad.size:
            return
        i = int(bad[0])
        before, at = int(prev[i]), int(cur[i])
        index = offset + i + (0 if last is not None else 1)
        why = (" (v2e's uint32 µs wrapped: times past 4294.97 s do not fit its layout)"
               if before - at > UINT32_SPAN_US // 2 else "; the file is damaged or not in time order")
        raise SunsimError(f"{self.path}: v2e event {index} at t = {at} µs comes after {before} µs{why}")
