"""Inputs of the validator: event files of any format, opened sources, or in-memory arrays.

Also finds a sequence's own telemetry and ghost tables (sunsim HDF5 files carry them).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.events.dtype import to_event_array
from sunsim.io.formats import EventSource, open_events

SourceLike = str | Path | EventSource | np.ndarray
"""What the validator accepts as a sequence."""


class ArraySource(EventSource):
    """An in-memory event array (EVENT_DTYPE fields, sorted by t [µs]) as an EventSource;
    ``resolution`` (width, height) [px] defaults to the largest coordinates + 1."""

    format = "array"

    def __init__(
        self,
        events: np.ndarray,
        resolution: tuple[int, int] | None = None,
        name: str = "array",
        metadata: dict[str, Any] | None = None,
    ):
        try:
            ev = to_event_array(events)
        except ValueError as exc:
            raise SunsimError(str(exc)) from None
        self._events = ev if ev is not events else ev.copy()
        super().__init__(Path(name), resolution, metadata)

    def _batches(self) -> Iterator[np.ndarray]:
        for lo in range(0, self._events.size, 1 << 20):
            yield self._events[lo : lo + (1 << 20)]


def as_source(obj: SourceLike, resolution: tuple[int, int] | None = None) -> EventSource:
    """An EventSource for a path (any format :func:`~sunsim.io.formats.open_events` reads), an
    opened source (returned as is) or an event array; raises SunsimError otherwise."""
    if isinstance(obj, EventSource):
        return obj
    if isinstance(obj, np.ndarray):
        return ArraySource(obj, resolution)
    if isinstance(obj, (str, Path)):
        return open_events(obj)
    raise SunsimError(f"cannot read events from a {type(obj).__name__}")


def resolve_table(value: Any, src: EventSource, name: str) -> Any:
    """A telemetry/ghost table: ``value`` if it is a table, read from a CSV path (telemetry),
    or the file's own table when ``value`` is None; ``False`` means none."""
    if value is False:
        return None
    if value is None:
        return src.table(name)  # a sunsim file's own table, or an export's ground-truth sidecar
    if isinstance(value, (str, Path)):
        if name != "telemetry":
            raise SunsimError(f"{value}: ghost annotations can only come from a sunsim file or a mapping")
        from sunsim.io.telemetry_csv import read_telemetry_csv

        return read_telemetry_csv(value)
    if isinstance(value, Mapping) or hasattr(value, "t"):
        return value
    raise SunsimError(f"unusable {name} table of type {type(value).__name__}")
