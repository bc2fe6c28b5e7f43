"""sunsim's own HDF5 event files as an :class:`EventSource` (layout: :mod:`sunsim.io.events_h5`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sunsim.io import events_h5
from sunsim.io.formats.base import EventSource


class SunsimH5Source(EventSource):
    """Events of a sunsim HDF5 file; ``metadata`` is :func:`sunsim.io.events_h5.read_metadata`
    without the config texts (read those with ``read_metadata``)."""

    format = "sunsim-h5"

    def __init__(self, path: str | Path):
        meta = events_h5.read_metadata(path)
        meta.pop("config", None)
        super().__init__(path, tuple(meta["resolution"]), meta)

    def _batches(self) -> Iterator[np.ndarray]:
        return events_h5.iter_chunks(self.path, 1 << 20)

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
