"""The interface every event-file reader implements: :class:`EventSource`.

A reader yields batches of EVENT_DTYPE events (:mod:`sunsim.events.dtype`: x, y [px], t [µs],
p 1 = ON / 0 = OFF) in file order; this base class re-batches them, checks them against the
resolution and turns a library's decoding error into a :class:`~sunsim.core.errors.SunsimError`.
Timestamps are those stored in the file (sensor or Unix time, not shifted to zero).
"""

from __future__ import annotations

import abc
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.events.dtype import EVENT_DTYPE, as_events

DECODE_ERRORS = (RuntimeError, OSError, ValueError, KeyError, IndexError, EOFError)
"""What the decoding libraries raise on damaged input (re-raised as SunsimError)."""


class EventSource(abc.ABC):
    """An opened event file.

    ``format``: format name (e.g. ``"evt3"``); ``resolution``: (width, height) [px];
    ``metadata``: JSON-ready dict of what the file says about itself (header, camera, ...).
    """

    format: str = "?"

    def __init__(self, path: str | Path, resolution: tuple[int, int] | None, metadata: dict[str, Any] | None = None):
        self.path = Path(path)
        self._resolution = resolution
        self.metadata: dict[str, Any] = dict(metadata or {})

    @property
    def resolution(self) -> tuple[int, int]:
        """Sensor (width, height) [px]; from the file, or the largest coordinate + 1 when the
        file does not say (``metadata['resolution_inferred']`` is then True)."""
        if self._resolution is None:
            w = h = 0
            for ev in self.chunks():
                if ev.size:
                    w, h = max(w, int(ev["x"].max()) + 1), max(h, int(ev["y"].max()) + 1)
            self._resolution = (w, h)
            self.metadata["resolution_inferred"] = True
        return self._resolution

    @abc.abstractmethod
    def _batches(self) -> Iterator[np.ndarray]:
        """Yield EVENT_DTYPE arrays of any size, in file order."""

    def chunks(self, n: int = 1_000_000) -> Iterator[np.ndarray]:
        """Yield the file's events as EVENT_DTYPE arrays of ``n`` events (the last may be
        shorter); memory stays at about one chunk plus the decoder's buffer."""
        if n <= 0:
            raise ValueError("chunk size must be positive")
        pending: list[np.ndarray] = []
        count = 0
        for batch in self._checked_batches():
            pos = 0
            while batch.size - pos:
                take = batch[pos : pos + n - count]
                pending.append(take)
                count += take.size
                pos += take.size
                if count == n:
                    yield pending[0] if len(pending) == 1 else np.concatenate(pending)
                    pending, count = [], 0
        if count:
            yield pending[0] if len(pending) == 1 else np.concatenate(pending)

    def _checked_batches(self) -> Iterator[np.ndarray]:
        res = self._resolution
        try:
            for batch in self._batches():
                if (
                    batch.size
                    and res is not None
                    and (int(batch["x"].max()) >= res[0] or int(batch["y"].max()) >= res[1])
                ):
                    raise SunsimError(
                        f"{self.path}: corrupt {self.format} data: event at x={int(batch['x'].max())}, "
                        f"y={int(batch['y'].max())} outside the {res[0]}x{res[1]} sensor"
                    )
                yield batch
        except SunsimError:
            raise
        except DECODE_ERRORS as exc:
            raise SunsimError(f"{self.path}: corrupt or unreadable {self.format} file: {exc}") from exc
        except BaseException as exc:  # a Rust decoder's panic arrives as pyo3's PanicException
            if type(exc).__name__ != "PanicException":
                raise
            raise SunsimError(f"{self.path}: {self.format} decoder failed on this file: {exc}") from exc

    def table(self, name: str) -> dict[str, np.ndarray] | None:
        """A ground-truth table (``"telemetry"``) of the file: from its ground-truth sidecar
        (``NAME.sunsim.json``, written by sunsim's exports), else None. Columns as arrays."""
        truth = self.metadata.get("ground_truth_table", {}).get(name)
        if not truth:
            return None
        return {k: np.asarray(v, dtype=bool if k == "on_sensor" else np.float64) for k, v in truth.items()}

    def attach_ground_truth(self) -> None:
        """Read the file's ground-truth sidecar, if any: its sunsim metadata tree becomes
        ``metadata['metadata']`` (K, scale, window: what benchmarks and validation use), its
        tables are served by :meth:`table`. A damaged sidecar is a SunsimError."""
        import json

        from sunsim.io.formats.sidecar import SIDECAR_FORMAT, sidecar_path

        side = sidecar_path(self.path)
        if not side.is_file():
            return
        try:
            data = json.loads(side.read_text())
        except (OSError, ValueError) as exc:
            raise SunsimError(f"{side}: unreadable ground-truth sidecar ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != SIDECAR_FORMAT:
            raise SunsimError(f"{side}: not a sunsim ground-truth sidecar (format {data.get('format')!r})")
        self.metadata["metadata"] = data.get("metadata") or {}
        self.metadata["ground_truth"] = side.name
        self.metadata["ground_truth_table"] = {"telemetry": data.get("telemetry")} if data.get("telemetry") else {}
        self.metadata["ground_truth_units"] = data.get("telemetry_units")

    def first_t_us(self) -> int | None:
        """Timestamp [µs] of the file's first event (None for an empty file); reads one event."""
        first = next((c for c in self.chunks(1) if c.size), None)
        return None if first is None else int(first["t"][0])

    def read(self, t0_us: int | None = None, t1_us: int | None = None) -> np.ndarray:
        """All events with ``t0_us <= t < t1_us`` [µs] (``None``: open end), in file order."""
        parts = []
        for ev in self.chunks():
            if t0_us is not None or t1_us is not None:
                keep = np.ones(ev.size, bool)
                if t0_us is not None:
                    keep &= ev["t"] >= t0_us
                if t1_us is not None:
                    keep &= ev["t"] < t1_us
                ev = ev[keep]
            parts.append(ev)
        return np.concatenate(parts) if parts else np.zeros(0, EVENT_DTYPE)

    def __repr__(self) -> str:
        res = "x".join(map(str, self._resolution)) if self._resolution else "?"
        return f"<{type(self).__name__} {self.format} {res} {self.path}>"


def pack(x: np.ndarray, y: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Build an EVENT_DTYPE array from columns (x, y [px], t [µs]; p: positive/True = ON);
    ValueError for coordinates that do not fit (a sign of a damaged file)."""
    return as_events(x, y, t, np.asarray(p) > 0)


def parse_geometry(text: str) -> tuple[int, int] | None:
    """``"1280x720"`` → (1280, 720); None when it does not parse."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
        return (w, h) if w > 0 and h > 0 else None
    except ValueError:
        return None
