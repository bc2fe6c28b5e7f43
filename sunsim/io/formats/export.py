"""Convert any readable event file into npz, AEDAT 4.0, EVT 3.0, Prophesee HDF5 or sunsim HDF5.

Writers: faery for AEDAT 4.0 and EVT 3.0 (:mod:`.aedat4`, :mod:`.prophesee_raw`), h5py for the
HDF5 layouts (:mod:`.prophesee_hdf5`, :mod:`sunsim.io.events_h5`), numpy for npz
(:mod:`.npz`). All stream chunk by chunk except npz (NumPy holds whole arrays); the output
appears atomically (temporary file, then rename). Each writer is checked in tests/io by
reading its output back with a reader independent of the writer.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.core.version import __version__
from sunsim.io.atomic import atomic_path
from sunsim.io.formats import open_events
from sunsim.io.formats.h5tree import to_jsonable
from sunsim.io.formats.sidecar import SIDECAR_FORMAT, sidecar_path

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


def ground_truth(src: Any) -> dict[str, Any] | None:
    """What an export keeps of its source's ground truth (None when the source has none): the
    sunsim metadata tree (K, pixel pitch, resolution_scale, start_s/end_s, biases, ...), the
    telemetry table with units, and ``t_offset_us`` (0 here; an EVT 3.0 export sets it)."""
    from sunsim.io.formats.scene_meta import sunsim_fields

    meta = sunsim_fields(src.metadata)
    tel = src.table("telemetry") if hasattr(src, "table") else None
    if not meta and tel is None:
        return None
    return to_jsonable({
        "format": SIDECAR_FORMAT, "format_version": 1, "sunsim_version": __version__,
        "source_file": src.path.name, "source_format": src.format, "resolution": list(src.resolution),
        "t_offset_us": 0, "metadata": meta, "telemetry": tel,
        "telemetry_units": (src.metadata or {}).get("telemetry_units") or (src.metadata or {}).get("ground_truth_units"),
    })


def write_sunsim_h5(
    chunks: Iterable[np.ndarray], dst: Path, resolution: tuple[int, int], metadata: dict[str, Any] | None = None,
    telemetry: dict[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """Write chunks as a sunsim HDF5 file (:class:`sunsim.io.events_h5.EventWriter`); the
    source's sunsim metadata (K, scale, window) stays at the top of ``/metadata``, everything
    else under ``/metadata/source``; ``telemetry``: the ground-truth table, if any."""
    from sunsim.io.events_h5 import EventWriter

    meta = dict(metadata or {})
    keep = {k: meta.pop(k) for k in list(meta) if k in _SUNSIM_KEYS}
    w = EventWriter(dst, resolution, metadata={**keep, "source": meta})
    try:
        if telemetry:
            w.set_telemetry(telemetry)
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
    header (other EVT 3.0 readers ignore that line: their times are sunsim's minus the offset).
    Formats other than sunsim HDF5 get the source's ground truth (:func:`ground_truth`) in a
    sidecar ``NAME.sunsim.json`` (with ``t_offset_us``), which :func:`open_events` reads back.
    Returns a JSON-ready summary (format, paths, n_events, resolution, writer extras).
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
    truth = ground_truth(src) if fmt != "sunsim-h5" else None
    if fmt == "sunsim-h5":
        tel = src.table("telemetry") if hasattr(src, "table") else None
        extra["metadata"] = to_jsonable({**provenance, **_flat(sunsim_fields_or_all(src.metadata))})
        extra["telemetry"] = tel
    from sunsim.io.lock import OutputLock

    with OutputLock(dst), atomic_path(dst) as tmp:  # the lock: no other sunsim writer of dst meanwhile
        result = writer(src.chunks(chunk_size), tmp, resolution, **extra)
        if truth is not None:  # written before the rename, removed with it on failure
            truth["t_offset_us"] = int(result.get("t_offset_us", 0))
            with atomic_path(sidecar_path(dst)) as side:
                side.write_text(json.dumps(truth, separators=(",", ":")))
    if truth is None:
        sidecar_path(dst).unlink(missing_ok=True)  # a stale one would describe other events
    return to_jsonable(
        {"format": fmt, "source": str(src_path), "path": str(dst), "resolution": list(resolution), **result,
         **({"ground_truth": str(sidecar_path(dst))} if truth is not None else {})}
    )


def sunsim_fields_or_all(meta: dict[str, Any]) -> dict[str, Any]:
    """A sunsim source's metadata tree (K, scale, window, ...) merged over its other fields."""
    from sunsim.io.formats.scene_meta import sunsim_fields

    inner = sunsim_fields(meta) if isinstance((meta or {}).get("metadata"), dict) else {}
    return {**{k: v for k, v in (meta or {}).items() if k not in ("metadata", "stats", "config")}, **inner}


_SUNSIM_KEYS = ("K", "pixel_pitch_mm", "focal_length_mm", "resolution_scale", "start_s", "end_s", "scene_name",
                "sun_e_id", "alignment", "seed", "duration_s", "f_number", "biases", "bias_set", "irradiance_w_m2",
                "solar_constants", "sensor", "temperature_c")
"""Metadata a sunsim HDF5 export keeps at the top of ``/metadata`` (what readers of K and the window use)."""


def _flat(meta: dict[str, Any]) -> dict[str, Any]:
    """Metadata safe to store as an HDF5 tree (drop lists of mappings)."""
    return {k: v for k, v in meta.items() if not (isinstance(v, list) and v and isinstance(v[0], dict))}
