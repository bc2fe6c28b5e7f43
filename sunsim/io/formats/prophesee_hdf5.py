"""Prophesee HDF5 event files (Metavision ``.hdf5``): read any, write gzip-compressed ones.

Format source: Prophesee, "HDF5 Event File Format"
(https://docs.prophesee.ai/stable/data/file_formats/hdf5.html) and the layout Metavision
writes: root attributes ``version`` ("1.0"), ``geometry`` ("WxH"), ...; group ``CD`` with
``events`` (x u2, y u2, p i2, t i8 [µs]; 16-byte records, 16384-event chunks) and ``indexes``
(id u8, ts i8: one entry per 2 ms, the first one (0, -1), attribute ``offset`` = -first t);
group ``EXT_TRIGGER`` alike (p i2, t i8, id i2).

Metavision compresses ``CD/events`` with its ECF codec (HDF5 filter 0x8ECF = 36559). That filter
is not in ``hdf5plugin`` (checked: 7.1.0 ships bitshuffle, blosc, blosc2, bzip2, fcidecomp,
htj2k, lz4, sperr, sz, sz3, zfp, zstd) and no PyPI package registers it with h5py, so reading
an ECF file needs Prophesee's ``hdf5_ecf`` plugin on ``HDF5_PLUGIN_PATH``. sunsim writes this
layout with gzip (built into every HDF5), which h5py and any HDF5 tool read.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack, parse_geometry
from sunsim.io.formats.h5tree import to_jsonable

ECF_FILTER = 0x8ECF
CD_DTYPE = np.dtype(
    {"names": ["x", "y", "p", "t"], "formats": ["<u2", "<u2", "<i2", "<i8"], "offsets": [0, 2, 4, 8], "itemsize": 16}
)
TRIGGER_DTYPE = np.dtype(
    {"names": ["p", "t", "id"], "formats": ["<i2", "<i8", "<i2"], "offsets": [0, 8, 16], "itemsize": 24}
)
INDEX_DTYPE = np.dtype([("id", "<u8"), ("ts", "<i8")])
INDEX_PERIOD_US = 2000
CHUNK = 16384
CACHE_BYTES = 64 << 20
"""Chunk cache of the writer [bytes]: holds a whole batch of 1 M events (16 MB) until its flush."""


def _load_plugins() -> None:
    with contextlib.suppress(ImportError):  # registers blosc/zstd/lz4/... filters other tools may have used
        import hdf5plugin  # noqa: F401


def is_prophesee_hdf5(f: h5py.File) -> bool:
    """True when an open HDF5 file has the ``CD/events`` dataset."""
    return isinstance(f.get("CD"), h5py.Group) and "events" in f["CD"]


class PropheseeHdf5Source(EventSource):
    """Events of a Prophesee HDF5 file; ``metadata`` holds the root attributes."""

    format = "prophesee-hdf5"

    def __init__(self, path: str | Path):
        _load_plugins()
        try:
            with h5py.File(path, "r") as f:
                if not is_prophesee_hdf5(f):
                    raise SunsimError(f"{path}: HDF5 file without a CD/events dataset (not a Prophesee event file)")
                ds = f["CD/events"]
                if not {"x", "y", "p", "t"} <= set(ds.dtype.names or ()):
                    raise SunsimError(f"{path}: CD/events has fields {ds.dtype.names}, expected x, y, p, t")
                self._check_filters(path, ds)
                attrs = {k: to_jsonable(v) for k, v in f.attrs.items()}
                self._n = ds.shape[0]
        except OSError as exc:
            raise SunsimError(f"{path}: unreadable HDF5 file ({exc})") from exc
        super().__init__(path, parse_geometry(attrs.get("geometry", "")), attrs)

    @staticmethod
    def _check_filters(path: str | Path, ds: h5py.Dataset) -> None:
        plist = ds.id.get_create_plist()
        for i in range(plist.get_nfilters()):
            code, _, _, name = plist.get_filter(i)
            if not h5py.h5z.filter_avail(code):
                hint = (
                    (
                        " (Prophesee's ECF codec: install the hdf5_ecf plugin and set HDF5_PLUGIN_PATH, "
                        "or convert the file with metavision_file_to_hdf5/metavision_file_to_raw)"
                    )
                    if code == ECF_FILTER
                    else ""
                )
                raise SunsimError(
                    f"{path}: CD/events is compressed with HDF5 filter {code} ({name.decode(errors='replace')}), "
                    f"which this HDF5 installation cannot decode{hint}"
                )

    def _batches(self) -> Iterator[np.ndarray]:
        with h5py.File(self.path, "r") as f:
            ds = f["CD/events"]
            for lo in range(0, ds.shape[0], 1 << 20):
                raw = ds[lo : lo + (1 << 20)]
                yield pack(raw["x"], raw["y"], raw["t"], raw["p"])

    def read(self, t0_us: int | None = None, t1_us: int | None = None) -> np.ndarray:
        """Events with ``t0_us <= t < t1_us`` [µs]; the sorted ``t`` column is binary-searched."""
        with h5py.File(self.path, "r") as f:
            ds = f["CD/events"]
            t = ds.fields("t")
            lo = 0 if t0_us is None else _search(t, ds.shape[0], t0_us)
            hi = ds.shape[0] if t1_us is None else _search(t, ds.shape[0], t1_us)
            raw = ds[lo : max(lo, hi)]
        return pack(raw["x"], raw["y"], raw["t"], raw["p"])


def _search(t: Any, n: int, value: int) -> int:
    """First index with t >= value in a sorted on-disk column, reading O(log n) chunks."""
    lo, hi = 0, n
    while hi - lo > CHUNK:
        mid = (lo + hi) // 2
        if int(t[mid : mid + 1][0]) < value:
            lo = mid + 1
        else:
            hi = mid
    return lo + int(np.searchsorted(t[lo:hi], value, side="left"))


def write_prophesee_hdf5(
    chunks: Iterator[np.ndarray], dst: Path, resolution: tuple[int, int], attrs: dict[str, str] | None = None
) -> dict[str, Any]:
    """Write EVENT_DTYPE chunks (sorted by t [µs]) in the Prophesee HDF5 layout (gzip instead of
    ECF), streaming; ``attrs``: extra root attributes (strings). Returns ``{"n_events": ...}``.
    A failed write (full disk, file-size limit) closes the file without a crash and re-raises."""
    from sunsim.io.lock import GuardedFile

    # HDF5 writes through a GuardedFile: a failed write (full disk, file-size limit) is recorded
    # there instead of failing inside HDF5 (which would end in a crash); checked after each batch
    raw = GuardedFile(dst, "w+b")
    try:
        with h5py.File(raw, "w", rdcc_nbytes=CACHE_BYTES, rdcc_nslots=4099) as f:
            n = _fill(f, chunks, resolution, attrs, raw)
    finally:
        raw.close()
    if raw.error is not None:
        raise raw.error
    return {"n_events": n}


def _fill(f: h5py.File, chunks: Iterator[np.ndarray], resolution: tuple[int, int], attrs: dict[str, str] | None,
          raw: Any) -> int:
    """The body of :func:`write_prophesee_hdf5`: fill an open file; returns the event count."""
    for k, v in {
        "version": "1.0",
        "geometry": f"{resolution[0]}x{resolution[1]}",
        "format": "gzip",
        **(attrs or {}),
    }.items():
        f.attrs[k] = str(v).encode("ascii", "replace")
    cd = f.create_group("CD", track_order=True)
    ev_ds = cd.create_dataset(
        "events", shape=(0,), maxshape=(None,), chunks=(CHUNK,), dtype=CD_DTYPE, compression="gzip", shuffle=True
    )
    idx_ds = cd.create_dataset("indexes", shape=(0,), maxshape=(None,), chunks=(CHUNK,), dtype=INDEX_DTYPE)
    trig = f.create_group("EXT_TRIGGER", track_order=True)
    trig.create_dataset("events", shape=(0,), maxshape=(None,), chunks=(CHUNK,), dtype=TRIGGER_DTYPE)
    trig.create_dataset("indexes", shape=(0,), maxshape=(None,), chunks=(CHUNK,), dtype=INDEX_DTYPE)
    n, first, next_k, last_t = 0, None, 0, None
    for ev in chunks:
        if ev.size == 0:
            continue
        t = ev["t"].astype(np.int64)
        if (last_t is not None and t[0] < last_t) or bool((np.diff(t) < 0).any()):
            raise SunsimError("Prophesee HDF5 export needs events sorted by t")
        last_t = int(t[-1])
        if first is None:
            first = int(t[0])
            idx_ds.attrs["offset"] = str(-first).encode("ascii")
            _append(idx_ds, np.array([(0, -1)], INDEX_DTYPE))
        rec = np.zeros(ev.size, CD_DTYPE)
        rec["x"], rec["y"], rec["p"], rec["t"] = ev["x"], ev["y"], ev["p"], t
        _append(ev_ds, rec)
        # index entry k: first event with t >= first + k·2 ms (its id and relative ts)
        last_k = (last_t - first) // INDEX_PERIOD_US
        if last_k >= next_k:
            ks = np.arange(next_k, last_k + 1)
            pos = np.searchsorted(t, first + ks * INDEX_PERIOD_US, side="left")
            entries = np.empty(ks.size, INDEX_DTYPE)
            entries["id"] = n + pos
            entries["ts"] = t[np.minimum(pos, t.size - 1)] - first
            _append(idx_ds, entries)
            next_k = last_k + 1
        n += ev.size
        f.flush()
        if raw.error is not None:
            raise raw.error
    return n


def _append(ds: h5py.Dataset, rows: np.ndarray) -> None:
    n0 = ds.shape[0]
    ds.resize((n0 + rows.size,))
    ds[n0:] = rows
