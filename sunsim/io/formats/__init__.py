"""Event files of every supported format behind one entry point, :func:`open_events`.

Formats (reader module → format source named in its docstring):

=================  ==========================  ==========================================
format             extensions / magic          reader
=================  ==========================  ==========================================
sunsim-h5          .h5/.hdf5, attr format      :mod:`sunsim.io.events_h5` (h5py)
prophesee-hdf5     .h5/.hdf5 with CD/events    :mod:`.prophesee_hdf5` (h5py)
v2e-h5             .h5 with events (N, 4)      :mod:`.v2e_h5` (h5py; ``v2e --dvs_h5``)
evt3 / evt2       .raw, ``%`` header          :mod:`.prophesee_raw` (evt3 / faery)
dat                .dat, ``%`` header          :mod:`.dat` (faery)
aedat4             .aedat4, ``#!AER-DAT4.0``   :mod:`.aedat4` (aedat)
npz / npy          .npz / .npy                 :mod:`.npz` (numpy)
csv                .csv/.txt                   :mod:`.text` (numpy)
=================  ==========================  ==========================================

Every reader returns EVENT_DTYPE arrays (x, y [px], t [µs], p 1 = ON / 0 = OFF).
"""

from __future__ import annotations

import importlib
from pathlib import Path

import h5py

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource

READERS = {
    "sunsim-h5": "sunsim.io.formats.sunsim_h5:SunsimH5Source",
    "prophesee-hdf5": "sunsim.io.formats.prophesee_hdf5:PropheseeHdf5Source",
    "v2e-h5": "sunsim.io.formats.v2e_h5:V2eH5Source",
    "evt3": "sunsim.io.formats.prophesee_raw:RawSource",
    "evt2": "sunsim.io.formats.prophesee_raw:RawSource",
    "evt2.1": "sunsim.io.formats.prophesee_raw:RawSource",  # refuses with a clear message
    "dat": "sunsim.io.formats.dat:DatSource",
    "aedat4": "sunsim.io.formats.aedat4:Aedat4Source",
    "npz": "sunsim.io.formats.npz:NumpySource",
    "npy": "sunsim.io.formats.npz:NumpySource",
    "csv": "sunsim.io.formats.text:TextSource",
}
"""Reader class of each format (``module:Class``, imported on first use)."""

HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
ZIP_MAGIC = b"PK\x03\x04"
NPY_MAGIC = b"\x93NUMPY"


def detect_format(path: str | Path) -> str:
    """The format name of an event file, from its magic bytes, header and extension.

    Raises SunsimError for a missing file or one no reader recognises.
    """
    path = Path(path)
    if not path.is_file():
        raise SunsimError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(64)
    ext = path.suffix.lower()
    if head.startswith(HDF5_MAGIC):
        from sunsim.io.formats.prophesee_hdf5 import is_prophesee_hdf5
        from sunsim.io.formats.v2e_h5 import is_v2e_h5

        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("format") == "sunsim-events":
                    return "sunsim-h5"
                if is_prophesee_hdf5(f):
                    return "prophesee-hdf5"
                if is_v2e_h5(f):
                    return "v2e-h5"
        except OSError as exc:
            raise SunsimError(f"{path}: damaged HDF5 file ({exc})") from exc
        raise SunsimError(f"{path}: HDF5 file of an unknown layout (neither sunsim, Prophesee CD/events nor v2e events (N, 4))")
    if head.startswith(b"#!AER-DAT4"):
        return "aedat4"
    if head.startswith(b"#!AER-DAT"):
        version = head.split(b"\r")[0].decode(errors="replace")
        raise SunsimError(f"{path}: {version} files are not supported (only AEDAT 4.0)")
    if head.startswith(ZIP_MAGIC) or head.startswith(NPY_MAGIC):
        return "npy" if head.startswith(NPY_MAGIC) else "npz"
    if head.startswith(b"%"):
        from sunsim.io.formats.prophesee_raw import header_encoding, read_header

        fields, _ = read_header(path)
        if ext == ".dat" or (header_encoding(fields) is None and "Version" in fields):
            return "dat"
        enc = header_encoding(fields)
        if enc is None:
            raise SunsimError(f"{path}: '%' header names no EVT encoding and the file is not .dat")
        return enc
    if ext in (".raw", ".dat"):
        raise SunsimError(f"{path}: no Prophesee '%' header (not a RAW/DAT file, or its header was stripped)")
    if ext in (".csv", ".txt", ".tsv") and head and all(32 <= b < 127 or b in (9, 10, 13) for b in head):
        return "csv"
    if not head:
        raise SunsimError(f"{path}: empty file")
    raise SunsimError(
        f"{path}: unknown event file format (supported: .h5/.hdf5, .raw, .dat, .aedat4, .npz, .npy, .csv, .txt)"
    )


def open_events(path: str | Path) -> EventSource:
    """Open an event file of any supported format (detected from its content and extension).

    Returns an :class:`EventSource` with ``.resolution`` (width, height) [px], ``.metadata``,
    ``.chunks(n)`` and ``.read(t0_us, t1_us)``. Raises SunsimError for an unknown, damaged
    or unsupported file.
    """
    fmt = detect_format(path)
    module, name = READERS[fmt].split(":")
    src = getattr(importlib.import_module(module), name)(path)
    if fmt != "sunsim-h5":
        src.attach_ground_truth()  # an export's NAME.sunsim.json: K, scale, window, telemetry
    return src


__all__ = ["READERS", "EventSource", "detect_format", "open_events"]
