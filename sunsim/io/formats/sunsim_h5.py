"""sunsim's own HDF5 event files as an :class:`EventSource` (layout: :mod:`sunsim.io.events_h5`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sunsim.io import events_h5
from sunsim.io.formats.base import EventSource


def _check_sorted(path: Path, t: np.ndarray, last: int | None, offset: int) -> None:
    from sunsim.core.errors import SunsimError

    if t.size and last is not None and int(t[0]) < last:
        raise SunsimError(f"{path}: events are not sorted by time (event {offset} at t = {int(t[0])} µs comes after "
                          f"{last} µs); the file is damaged or was not written by sunsim")
    if t.size > 1:
        bad = np.flatnonzero(np.diff(t) < 0)
        if bad.size:
            i = int(bad[0]) + 1
            raise SunsimError(f"{path}: events are not sorted by time (event {offset + i} at t = {int(t[i])} µs comes "
                              f"after {int(t[i - 1])} µs); the file is damaged or was not written by sunsim")


class SunsimH5Source(EventSource):
    """Events of a sunsim HDF5 file; ``metadata`` is :func:`sunsim.io.events_h5.read_metadata`
    without the config texts (read those with ``read_metadata``)."""

    format = "sunsim-h5"

    def __init__(self, path: str | Path):
        meta = events_h5.read_metadata(path)
        meta.pop("config", None)
        super().__init__(path, tuple(meta["resolution"]), meta)

    def _batches(self) -> Iterator[np.ndarray]:
        last = None
        for i, ev in enumerate(events_h5.iter_chunks(self.path, 1 << 20)):
            _check_sorted(self.path, ev["t"], last, i << 20)
            if ev.size:
                last = int(ev["t"][-1])
            yield ev

    def verify_sorted(self) -> bool:
        """Read the time column (8 bytes per event) and raise SunsimError at the first event out
        of time order; True otherwise (the stored ``sorted`` flag is not trusted)."""
        import h5py

        with h5py.File(self.path, "r") as f:
            ds = f["events"]
            n = ds.shape[0] if f.attrs.get("complete") else int(ds.attrs["committed"])
            last, step = None, 1 << 22
            for lo in range(0, n, step):
                t = ds.fields("t")[lo : min(lo + step, n)]
                _check_sorted(self.path, t, last, lo)
                if t.size:
                    last = int(t[-1])
        return True

    def table(self, name: str) -> dict[str, np.ndarray] | None:
        """The file's own ``telemetry`` / ``ghosts`` table (None when it has none)."""
        from sunsim.core.errors import SunsimError

        try:
            cols, _ = events_h5.read_table(self.path, name)
        except SunsimError:
            return None
        return cols if cols and any(np.asarray(v).size for v in cols.values()) else None

    def read(self, t0_us: int | None = None, t1_us: int | None = None) -> np.ndarray:
        """Events with ``t0_us <= t < t1_us`` [µs], located with the file's time index."""
        return events_h5.read_events(self.path, t0_us, t1_us)
