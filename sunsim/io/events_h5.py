"""sunsim's event file: HDF5 in the Sun-E layout, written as a stream, atomic and resumable.

What a Sun-E file holds follows the Sun-E paper §3 (/work/shared/reference/sun-e-paper.md:
events plus camera biases, temperature, solar intensity, event-rate statistics, focal length and
intrinsic matrix K); sunsim adds the telemetry and ghost tables, the configs and its version.
Layout (``format = "sunsim-events"``, ``format_version = 1``; plain h5py reads it, only the
built-in gzip/lzf and shuffle filters are used)::

    /                 attrs: format, format_version, sunsim_version, width, height [px], complete
    /events           (N,) x u2, y u2 [px], t i8 [µs], p i1 (1 = ON); chunked, compressed;
                      attr committed: events durably written (the resume point)
    /events_index     (K+1,) i8: offsets[k] = number of events with t < origin_us + k·period_us
    /stats            attrs: n_events, n_on, n_off, t_first_us, t_last_us, duration_s,
                      mean_rate_ev_s, ...; datasets t0_s, on, off, rate_ev_s per 0.1 s bin
    /metadata         free-form tree (see :func:`scene_metadata`): biases, temperature_c, K, ...
    /telemetry, /ghosts   one dataset per column, each with a ``units`` attribute
    /config           TOML texts of the scene, lens and sensor files (string datasets)

Writing goes to a hidden ``.NAME.partial`` file beside the target, renamed over it on
:meth:`EventWriter.close`, under an exclusive lock (``.NAME.lock``, :mod:`sunsim.io.lock`): a
second writer of the same output is refused before it touches anything. The partial records the
run's fingerprint (:mod:`sunsim.io.fingerprint`); resuming with a different one is refused. A
write that fails (full disk, file-size limit, permissions) becomes one SunsimError and removes
the partial file. Events are committed one full HDF5 chunk at a time (each chunk is
written once, never rewritten), the file is flushed and the ``committed`` attribute advanced; a
killed run reopens the partial file with ``resume=True``, truncates to ``committed`` and goes on.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.core.version import __version__
from sunsim.events.dtype import EVENT_DTYPE, as_events
from sunsim.io.atomic import write_error
from sunsim.io.formats.h5tree import (
    STR,
    get_table,
    get_tree,
    put_table,
    put_tree,
    to_jsonable,
)
from sunsim.io.formats.scene_meta import scene_config_texts, scene_metadata
from sunsim.io.formats.stats import StreamStats
from sunsim.io.lock import GuardedFile, OutputLock
from sunsim.io.telemetry_csv import UNITS as TELEMETRY_UNITS

__all__ = ["GHOST_UNITS", "EventWriter", "is_sunsim_h5", "iter_chunks", "partial_path", "read_events", "read_metadata",
           "read_table", "scene_config_texts", "scene_metadata", "write_events"]  # fmt: skip

FORMAT = "sunsim-events"
FORMAT_VERSION = 1
CHUNK_EVENTS = 1 << 16
"""Events per HDF5 chunk, the commit unit (65 536 events, 852 KB uncompressed)."""
GHOST_UNITS = {
    "t": "s",
    "ghost_id": "1",
    "surface_a": "1",
    "surface_b": "1",
    "x": "px",
    "y": "px",
    "radius": "px",
    "relative_intensity": "1",
}
"""Units of the ghost-annotation columns: time, ghost id and the surface pair that forms it,
centroid, radius (90 % of its power) and peak irradiance relative to the beam at the camera."""


def partial_path(path: str | Path) -> Path:
    """The hidden temporary file that :class:`EventWriter` writes before renaming it to ``path``."""
    path = Path(path)
    return path.with_name(f".{path.name}.partial")


class EventWriter:
    """Stream events into a sunsim HDF5 file; use as a context manager or call :meth:`close`.

    ``resolution``: (width, height) [px]. ``metadata``: tree stored under ``/metadata``.
    ``duration_s``: recording length [s] for the mean rate (default: the event span).
    ``compression``: ``"gzip"`` (any HDF5 tool) or ``"lzf"`` (h5py only, faster).
    ``resume``: reopen an interrupted partial file and continue after its last committed chunk;
    with ``replay=True`` the caller feeds the stream again from its start and the first
    :attr:`resumed_events` events are dropped, with ``replay=False`` it continues right after them.
    ``fingerprint``: digest of what the run depends on (:func:`sunsim.io.fingerprint.fingerprint`
    of the scene, lens and sensor texts, options, window, scale, seed, code version), recorded in
    the file; a resume whose fingerprint differs from the partial's is refused (SunsimError)
    before anything is changed. Without one, the digest of ``resolution``, ``metadata`` and
    ``duration_s`` is used (:func:`default_fingerprint`) when ``metadata`` is given.
    The output is locked while the writer is open (SunsimError if another process holds it).
    Memory use is about two chunks plus the rate/index counters (8 bytes per ms of stream).
    """

    def __init__(
        self,
        path: str | Path,
        resolution: tuple[int, int] = (1280, 720),
        *,
        metadata: Mapping[str, Any] | None = None,
        duration_s: float | None = None,
        compression: str = "gzip",
        chunk_events: int = CHUNK_EVENTS,
        resume: bool = False,
        replay: bool = True,
        fingerprint: str | None = None,
    ):
        self.path = Path(path)
        self.partial = partial_path(self.path)
        self._f = None
        self._ds = None
        self._raw: GuardedFile | None = None
        if fingerprint is None and metadata is not None:
            fingerprint = default_fingerprint(resolution, metadata, duration_s)
        self.fingerprint = fingerprint
        self.duration_s = duration_s
        self.stats = StreamStats()
        self._buf: list[np.ndarray] = []
        self._buf_n = 0
        self._skip = 0
        self._last_t = -(2**63)
        self.resumed_events = 0
        self._lock = OutputLock(self.path).acquire()
        try:
            if resume and self.partial.exists():
                self._reopen(replay)
            else:
                self._guarded(self._create, resolution, compression, chunk_events)
            if metadata:
                self.set_metadata(metadata)
        except BaseException:
            self._close_h5()
            self._lock.release()
            raise

    # -- opening -----------------------------------------------------------------------------
    def _create(self, resolution: tuple[int, int], compression: str, chunk_events: int) -> None:
        if compression not in ("gzip", "lzf"):
            raise ValueError(f"compression must be 'gzip' or 'lzf', got {compression!r}")
        # libver='earliest': a version-0 superblock has no "open for writing" flag, so a file
        # whose writer was killed can be reopened by plain HDF5 without h5clear.
        try:
            self.partial.parent.mkdir(parents=True, exist_ok=True)
            f = self._f = self._open_h5("w")
        except OSError as exc:
            raise write_error(self.path, exc) from None
        self.width, self.height = (int(v) for v in resolution)
        f.attrs.update(
            {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "width": self.width,
                "height": self.height,
                "complete": False,
            }
        )
        f.attrs.create("sunsim_version", __version__, dtype=STR)
        if self.fingerprint is not None:
            f.attrs.create("fingerprint", self.fingerprint, dtype=STR)
        opts = {"compression_opts": 4} if compression == "gzip" else {}
        ds = f.create_dataset(
            "events",
            shape=(0,),
            maxshape=(None,),
            dtype=EVENT_DTYPE,
            chunks=(chunk_events,),
            compression=compression,
            shuffle=True,
            **opts,
        )
        ds.attrs.create("units", "x, y: px; t: us; p: 1 = ON, 0 = OFF", dtype=STR)
        ds.attrs["committed"] = 0
        f.flush()
        self._ds, self.chunk_events = ds, chunk_events

    def _reopen(self, replay: bool) -> None:
        try:
            f = self._open_h5("r+")
        except OSError as exc:
            raise SunsimError(f"cannot resume: {self.partial} is damaged ({exc}); delete it and run again") from exc
        self._f = f
        if f.attrs.get("format") != FORMAT or "events" not in f:
            self._close_h5()
            raise SunsimError(f"cannot resume: {self.partial} is not a sunsim event file")
        recorded = to_jsonable(f.attrs.get("fingerprint"))
        if self.fingerprint is not None and recorded != self.fingerprint:
            self._close_h5()
            why = "records no fingerprint" if recorded is None else "was started by a different run"
            raise SunsimError(
                f"cannot resume {self.path}: the partial file {self.partial.name} {why} (the scene, lens, sensor, "
                "options or sunsim version differ); run again without --resume to start over"
            )
        ds = self._ds = f["events"]
        self.width, self.height = int(f.attrs["width"]), int(f.attrs["height"])
        self.chunk_events = ds.chunks[0]
        committed = int(ds.attrs["committed"])
        try:
            ds.resize((committed,))  # drop whatever the killed run wrote after its last commit
            for lo in range(0, committed, self.chunk_events):  # re-derive the statistics, chunk by chunk
                self.stats.add(ds[lo : lo + self.chunk_events])
            f.flush()
        except (OSError, RuntimeError, ValueError) as exc:
            self._close_h5()
            raise SunsimError(f"cannot resume: {self.partial} is damaged ({exc}); delete it and run again") from exc
        self.resumed_events = committed
        self._skip = committed if replay else 0
        if committed:
            self._last_t = int(self.stats.t_last_us)

    # -- events ------------------------------------------------------------------------------
    @property
    def n_events(self) -> int:
        """Events accepted so far (committed, buffered, and those found when resuming)."""
        return self.stats.n_events + self._buf_n

    def write(self, events: np.ndarray) -> None:
        """Append a chunk of events (EVENT_DTYPE fields, sorted by t [µs], not before the last
        chunk, inside the resolution); raises ValueError otherwise. Empty chunks are fine."""
        ev = _checked(events, self.width, self.height)
        if self._skip:
            drop = min(self._skip, ev.size)
            ev, self._skip = ev[drop:], self._skip - drop
        if ev.size == 0:
            return
        t = ev["t"]
        if t[0] < self._last_t or (ev.size > 1 and bool((t[1:] < t[:-1]).any())):
            raise ValueError("events must be sorted by t across and within chunks")
        self._last_t = int(t[-1])
        c, pos = self.chunk_events, 0
        if self._buf_n:
            take = ev[: c - self._buf_n]
            self._buf.append(take)
            self._buf_n += take.size
            pos = take.size
            if self._buf_n == c:
                self._commit(np.concatenate(self._buf))
                self._buf, self._buf_n = [], 0
        while ev.size - pos >= c:
            self._commit(ev[pos : pos + c])
            pos += c
        if pos < ev.size:
            self._buf.append(ev[pos:].copy())
            self._buf_n += ev.size - pos

    def _open_h5(self, mode: str) -> h5py.File:
        """The partial file through a :class:`~sunsim.io.lock.GuardedFile` (HDF5 never sees a
        failed write: the writer checks for one after each step)."""
        self._raw = GuardedFile(self.partial, "w+b" if mode == "w" else "r+b")
        try:
            return h5py.File(self._raw, mode, libver="earliest") if mode == "w" else h5py.File(self._raw, mode)
        except BaseException:
            self._raw.close()
            self._raw = None
            raise

    def _close_h5(self) -> OSError | None:
        """Close the HDF5 file and the file under it; returns the first failed write, if any."""
        self._ds = None
        if self._f is not None:
            try:
                self._f.close()
            except (OSError, RuntimeError):
                pass
            self._f = None
        error = None
        if self._raw is not None:
            error = self._raw.error
            self._raw.close()
            self._raw = None
        return error

    def _guarded(self, func: Any, *args: Any) -> Any:
        """Run a writing step; a failed write gives up the file (see :meth:`_fail`)."""
        try:
            out = func(*args)
        except (OSError, RuntimeError) as exc:
            self._fail(self._raw.error if self._raw is not None and self._raw.error else exc)
        if self._raw is not None and self._raw.error is not None:
            self._fail(self._raw.error)
        return out

    def _fail(self, exc: BaseException) -> None:
        """A write failed: close the file (later writes are dropped), delete it, release the lock
        and raise one SunsimError naming the output."""
        self._close_h5()
        self.partial.unlink(missing_ok=True)
        self._lock.release()
        raise write_error(self.path, exc) from None

    def _commit(self, block: np.ndarray) -> None:
        self._guarded(self._commit_block, block)

    def _commit_block(self, block: np.ndarray) -> None:
        n0 = self._ds.shape[0]
        self._ds.resize((n0 + block.size,))
        self._ds[n0:] = block
        self.stats.add(block)
        self._f.flush()  # the chunk and the new extent are on disk ...
        self._ds.attrs["committed"] = n0 + block.size
        self._f.flush()  # ... before the resume point moves past them

    # -- tables and metadata -----------------------------------------------------------------
    def set_metadata(self, metadata: Mapping[str, Any]) -> None:
        """Store (merge) a metadata tree under ``/metadata`` (see :func:`scene_metadata`)."""
        self._guarded(lambda: put_tree(self._f.require_group("metadata"), metadata))

    def set_telemetry(self, table: Any, units: Mapping[str, str] | None = None, period_s: float | None = 0.1) -> None:
        """Store the telemetry table (mapping of arrays, dataclass such as
        :class:`sunsim.scene.telemetry.Telemetry`, or structured array); units default to
        :data:`sunsim.io.telemetry_csv.UNITS`; ``period_s``: sample interval [s]."""
        self._guarded(lambda: put_table(self._f.require_group("telemetry"), table, {**TELEMETRY_UNITS, **(units or {})},
                                        period_s=period_s))

    def set_ghosts(self, table: Any, units: Mapping[str, str] | None = None) -> None:
        """Store ghost annotations, one row per ghost and time (columns and units:
        :data:`GHOST_UNITS`; extra columns need ``units``)."""
        self._guarded(lambda: put_table(self._f.require_group("ghosts"), table, {**GHOST_UNITS, **(units or {})}))

    def set_config(self, **texts: str) -> None:
        """Store config file texts, e.g. ``scene=..., lens=..., sensor=...`` (TOML), under ``/config``."""
        def put() -> None:
            g = self._f.require_group("config")
            for name, text in texts.items():
                if name in g:
                    del g[name]
                g.create_dataset(name, data=text, dtype=STR)

        self._guarded(put)

    # -- closing -----------------------------------------------------------------------------
    def close(self) -> Path:
        """Write the remaining events, statistics and index; rename the file into place.

        Returns the final path. Raises ValueError if a resumed replay fed fewer events than
        the partial file already held.
        """
        if self._f is None:
            return self.path
        if self._skip:
            raise ValueError(f"resumed replay ended {self._skip} events before the committed point")
        if self._buf_n:
            self._commit(np.concatenate(self._buf))
            self._buf, self._buf_n = [], 0
        self._guarded(self._finish)
        self._lock.release()
        return self.path

    def _finish(self) -> None:
        f = self._f
        origin, period, offsets = self.stats.time_index()
        if "events_index" in f:
            del f["events_index"]
        idx = f.create_dataset("events_index", data=offsets, compression="gzip", shuffle=True)
        idx.attrs.update({"origin_us": origin, "period_us": period})
        idx.attrs.create("units", "offsets[k] = events with t < origin_us + k*period_us", dtype=STR)
        if "stats" in f:
            del f["stats"]
        g = f.create_group("stats")
        put_tree(g, self.stats.summary(self.duration_s))
        rb = self.stats.rate_bins()
        bin_s = rb["bin_us"] * 1e-6
        put_table(
            g.create_group("rate"),
            {"t0_s": rb["t0_us"] * 1e-6, "on": rb["on"], "off": rb["off"], "rate_ev_s": (rb["on"] + rb["off"]) / bin_s},
            {"t0_s": "s", "on": "events", "off": "events", "rate_ev_s": "1/s"},
            bin_s=bin_s,
        )
        f.attrs["complete"] = True
        f.flush()
        self._ds = None
        f.close()
        self._f = None
        if self._raw.error is None:
            os.fsync(self._raw.fileno())
        error = self._close_h5()
        if error is not None:
            raise error
        os.replace(self.partial, self.path)

    def abort(self) -> None:
        """Stop writing and delete the partial file (nothing is written to the target)."""
        self._close_h5()
        self.partial.unlink(missing_ok=True)
        self._lock.release()

    def __enter__(self) -> EventWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
            return
        if self._f is not None and self._close_h5() is not None:  # keep the committed part for resume=True,
            self.partial.unlink(missing_ok=True)  # unless the file could not be written
        self._lock.release()


def default_fingerprint(resolution: tuple[int, int], metadata: Mapping[str, Any], duration_s: float | None) -> str:
    """The fingerprint of a run known only by its file's resolution [px], metadata tree and
    duration [s], plus the code version (used when the caller gives none)."""
    from sunsim.io.fingerprint import fingerprint

    return fingerprint({"resolution": [int(v) for v in resolution], "metadata": to_jsonable(dict(metadata)),
                        "duration_s": duration_s, "sunsim_version": __version__})


def _checked(events: np.ndarray, width: int, height: int) -> np.ndarray:
    names = getattr(getattr(events, "dtype", None), "names", None) or ()
    if not set(EVENT_DTYPE.names) <= set(names):
        raise ValueError(f"events must be a structured array with fields x, y, t, p; got {names}")
    if events.dtype == EVENT_DTYPE:
        ev = events
        if ev.size and int(ev["p"].view(np.uint8).max()) > 1:  # (no temporary of the chunk's size)
            raise ValueError("polarity must be 0 (OFF) or 1 (ON)")
    else:
        ev = as_events(events["x"], events["y"], events["t"], events["p"])
    if ev.size and (int(ev["x"].max()) >= width or int(ev["y"].max()) >= height):
        raise ValueError(f"event coordinates outside the {width}x{height} sensor")
    return ev


def write_events(
    path: str | Path,
    chunks: np.ndarray | Iterable[np.ndarray],
    resolution: tuple[int, int] = (1280, 720),
    **kwargs: Any,
) -> Path:
    """Write one event array or an iterable of chunks (t [µs]) to ``path``; ``kwargs`` go to
    :class:`EventWriter`. Returns the path."""
    with EventWriter(path, resolution, **kwargs) as w:
        for chunk in [chunks] if isinstance(chunks, np.ndarray) else chunks:
            w.write(chunk)
    return w.path


# -- reading -------------------------------------------------------------------------------
def _open(path: str | Path) -> h5py.File:
    try:
        f = h5py.File(path, "r")
    except FileNotFoundError as exc:
        raise SunsimError(f"{path}: no such file") from exc
    except OSError as exc:
        raise SunsimError(f"{path}: not a readable HDF5 file ({exc})") from exc
    if f.attrs.get("format") != FORMAT or "events" not in f:
        f.close()
        raise SunsimError(f"{path}: not a sunsim event file (no format='{FORMAT}' attribute)")
    return f


def _event_range(f: h5py.File, t0_us: int | None, t1_us: int | None) -> tuple[int, int]:
    """Index range [lo, hi) of the events with t0 <= t < t1 (events are sorted)."""
    ds = f["events"]
    n = ds.shape[0] if f.attrs.get("complete") else int(ds.attrs["committed"])

    def bound(t: int | None, default: int) -> int:
        if t is None:
            return default
        if "events_index" in f:
            idx = f["events_index"]
            origin, period = int(idx.attrs["origin_us"]), int(idx.attrs["period_us"])
            k = min(max((int(t) - origin) // period, 0), idx.shape[0] - 1)
            lo, hi = int(idx[k]), int(idx[min(k + 1, idx.shape[0] - 1)])
        else:
            lo, hi = 0, n
        return lo + int(np.searchsorted(ds.fields("t")[lo:hi], t, side="left"))

    lo, hi = bound(t0_us, 0), bound(t1_us, n)
    return lo, max(lo, hi)


def read_events(path: str | Path, t0_us: int | None = None, t1_us: int | None = None) -> np.ndarray:
    """Events with ``t0_us <= t < t1_us`` [µs] (``None``: open end) as an EVENT_DTYPE array;
    uses the time index, so a window costs only its own events."""
    with _open(path) as f:
        lo, hi = _event_range(f, t0_us, t1_us)
        return f["events"][lo:hi]


def iter_chunks(
    path: str | Path, chunk_size: int = 1_000_000, t0_us: int | None = None, t1_us: int | None = None
) -> Iterator[np.ndarray]:
    """Yield the events (optionally of a window [t0_us, t1_us) [µs]) in arrays of at most
    ``chunk_size`` events, reading one chunk at a time."""
    with _open(path) as f:
        lo, hi = _event_range(f, t0_us, t1_us)
        ds = f["events"]
        for i in range(lo, hi, chunk_size):
            yield ds[i : min(i + chunk_size, hi)]


def read_metadata(path: str | Path) -> dict[str, Any]:
    """Everything but the events, JSON-ready: format, sunsim_version, resolution [px],
    ``stats`` (counts, span, mean rate; per-0.1 s rates under ``stats['rate']``), ``metadata``,
    ``config`` (texts), and the telemetry/ghost column units."""
    with _open(path) as f:
        out: dict[str, Any] = {k: to_jsonable(v) for k, v in f.attrs.items()}
        out["resolution"] = [int(f.attrs["width"]), int(f.attrs["height"])]
        for name in ("stats", "metadata"):
            out[name] = get_tree(f[name]) if name in f else {}
        out["config"] = {k: v.asstr()[()] for k, v in f["config"].items()} if "config" in f else {}
        for name in ("telemetry", "ghosts"):
            if name in f:
                out[f"{name}_units"] = {k: to_jsonable(d.attrs.get("units", "")) for k, d in f[name].items()}
        return out


def read_table(path: str | Path, name: str) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """A column table (``"telemetry"``, ``"ghosts"`` or ``"stats/rate"``): ``(columns, units)``."""
    with _open(path) as f:
        if name not in f:
            raise SunsimError(f"{path}: has no {name!r} table")
        return get_table(f[name])


def is_sunsim_h5(path: str | Path) -> bool:
    """True when ``path`` is an HDF5 file carrying ``format = "sunsim-events"``."""
    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("format") == FORMAT
    except OSError:
        return False
