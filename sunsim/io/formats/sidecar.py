"""The ground-truth sidecar of an exported event file: ``NAME.sunsim.json`` beside it.

Formats other than sunsim HDF5 have no place for sunsim's ground truth, so an export writes it
next to the file (JSON): ``format = "sunsim-ground-truth"``, ``format_version``, the source's
sunsim metadata tree (K [px], pixel_pitch_mm, resolution_scale, start_s/end_s [s], biases, ...),
the telemetry table (columns as lists, units in ``telemetry_units``) and ``t_offset_us``: what
was subtracted from the timestamps in the file (EVT 3.0's multiple of 2^24 µs; 0 otherwise);
sunsim adds it back, other readers see times that are sunsim's minus ``t_offset_us``.
"""

from __future__ import annotations

from pathlib import Path

SIDECAR_SUFFIX = ".sunsim.json"
SIDECAR_FORMAT = "sunsim-ground-truth"


def sidecar_path(path: str | Path) -> Path:
    """The ground-truth sidecar of an event file: ``NAME.sunsim.json`` beside it."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)
