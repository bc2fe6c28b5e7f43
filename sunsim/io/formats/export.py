"""Convert any readable event file into npz, AEDAT 4.0, EVT 3.0, Prophesee HDF5 or sunsim HDF5.

Writers: faery for AEDAT 4.0 and EVT 3.0 (:mod:`.aedat4`, :mod:`.prophesee_raw`), h5py for the
HDF5 layouts (:mod:`.prophesee_hdf5`, :mod:`sunsim.io.events_h5`), numpy for npz
(:mod:`.npz`). All stream chunk by chunk except npz (NumPy holds whole arrays); the output
appears atomically (temporary file, then rename). Each writer is checked in tests/io by
reading its output back with a reader independent of the writer.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.core.version import __version__
from sunsim.io.atomic import atomic_path
from sunsim.io.formats import open_events
from sunsim.io.formats.h5tree import to_jsonable

WRITERS = {
    "npz": "sunsim.io.formats.npz:write_npz",
    "aedat4": "sunsim.io.formats.aedat4:write_aedat4",
    "evt3": "sunsim.io.formats.prophesee_raw:write_evt3",
    "prophesee-hdf5": "sunsim.io.formats.prophesee_hdf5:write_prophesee_hdf5",
    "sunsim-h5": "sunsim.io.formats.export:write_sunsim_h5",
}
"""Writer of each export format (``module:function``, imported on first use)."""
EXTENSIONS = {".npz": "npz", ".aedat4": "aedat4", ".raw": "evt3", ".hdf5": "prophesee-hdf5", ".h5": "sunsim-h5"}
"""Export format implied by the destination's extension when none is given."""


def write_sunsim_h5(
    chunks: Iterable[np.ndarray], dst: Path, resolution: tuple[int, int], metadata: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write chunks as a sunsim HDF5 file (:class:`sunsim.io.events_h5.EventWriter`)."""
    from sunsim.io.events_h5 import EventWriter

    w = EventWriter(dst, resolution, metadata={"source": metadata or {}})
    try:
        for ev in chunks:
            w.write(ev)
    except BaseException:
        w.abort()  # an export is not resumable: leave no partial file behind
        raise
    w.close()
    return {"n_events": w.n_events}


def export(
    src_path: str | Path, dst_path: str | Path, format: str | None = None, chunk_size: int = 1_000_000
) -> dict[str, Any]:
    """Convert the event file ``src_path`` (any format :func:`open_events` reads) to ``dst_path``.

    ``format``: one of :data:`WRITERS` (default: from the extension, :data:`EXTENSIONS`);
    ``chunk_size``: events per chunk [events]. Timestamps [µs] are kept as they are, except
    that EVT 3.0 (24-bit time) stores a multiple of 2^24 µs as ``% sunsim_t_offset_us`` in its
    header. Returns a JSON-ready summary (format, paths, n_events, resolution, writer extras).
    Raises SunsimError for an unknown format or an unreadable source.
    """
    dst = Path(dst_path)
    fmt = format or EXTENSIONS.get(dst.suffix.lower())
    if fmt not in WRITERS:
        raise SunsimError(f"unknown export format {format or dst.suffix!r}; choose one of {', '.join(WRITERS)}")
    src = open_events(src_path)
    if Path(src_path).resolve() == dst.resolve():
        raise SunsimError(f"{dst}: export would overwrite its own source")
    module, name = WRITERS[fmt].split(":")
    writer = getattr(importlib.import_module(module), name)
    provenance = {"sunsim_version": __version__, "source_format": src.format, "source_file": Path(src_path).name}
    extra: dict[str, Any] = {
        "npz": {"metadata": to_jsonable({**provenance, "source_metadata": src.metadata})},
        "evt3": {"extra_header": provenance},
        "prophesee-hdf5": {"attrs": provenance},
        "sunsim-h5": {"metadata": to_jsonable({**provenance, **_flat(src.metadata)})},
        "aedat4": {},
    }[fmt]
    resolution = src.resolution
    with atomic_path(dst) as tmp:
        result = writer(src.chunks(chunk_size), tmp, resolution, **extra)
    return to_jsonable(
        {"format": fmt, "source": str(src_path), "path": str(dst), "resolution": list(resolution), **result}
    )


def _flat(meta: dict[str, Any]) -> dict[str, Any]:
    """Metadata safe to store as an HDF5 tree (drop lists of mappings)."""
    return {k: v for k, v in meta.items() if not (isinstance(v, list) and v and isinstance(v[0], dict))}
