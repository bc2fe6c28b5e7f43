"""Benchmark an event file: its intrinsics, telemetry and time origin read from the file itself.

:func:`benchmark_file` is what ``sunsim benchmark FILE`` and ``sunsim.benchmark(FILE)`` run: it
opens any supported format, takes K from the file's metadata (or assumes a lens and pitch, and
says so), the telemetry from the file's own table (or a CSV), aligns the windows to the file's
simulated start time (or to its first event) so that they line up with the 0.1 s telemetry, and
runs the chosen methods in one pass.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sunsim.benchmarks.config import BenchmarkConfig
from sunsim.benchmarks.runner import BenchmarkResult, run_benchmarks
from sunsim.core.errors import SunsimError


@dataclass(frozen=True)
class FileBenchmark:
    """A file's benchmark: the result, what the file provided, and its alignment label."""

    path: Path
    result: BenchmarkResult
    has_telemetry: bool
    intrinsics_assumed: bool
    alignment: str
    notes: tuple[str, ...] = ()
    """What was done to the inputs (e.g. a telemetry CSV converted to a preview's pixels)."""


def window_origin_us(src: Any, metadata: dict[str, Any], window_us: int) -> int:
    """Where the windows of an event source start [µs]: a simulated file's start time, else its
    first event, rounded down to a whole number of windows (so that windows line up with 0.1 s
    telemetry)."""
    start_s = (metadata.get("metadata") or {}).get("start_s")
    t0 = int(round(float(start_s) * 1e6)) if start_s is not None else (src.first_t_us() or 0)
    return (t0 // window_us) * window_us


def benchmark_file(path: str | Path, *, methods: str = "all", config: BenchmarkConfig | None = None,
                   telemetry: str | Path | None = None, focal_length_mm: float = 40.0, pixel_pitch_mm: float = 4.86e-3,
                   progress: Callable[[int, float], None] | None = None) -> FileBenchmark:
    """Run the sun-sensing ``methods`` (``sun-e``, ``tfs`` or ``all``) over the events of ``path``.

    ``config``: the methods' parameters (default :class:`BenchmarkConfig`); ``telemetry``: a
    telemetry CSV (default: the file's own table — a sunsim file's, or an export's ground-truth
    sidecar — if any; metrics need one), brought into the file's pixels or refused by
    :func:`sunsim.benchmarks.telemetry_frame.telemetry_in_file_pixels`;
    ``focal_length_mm``, ``pixel_pitch_mm``: the camera assumed for a file without K;
    ``progress(events so far, stream time [s])``.
    """
    from sunsim.io.formats import open_events
    from sunsim.io.formats.scene_meta import camera_from_metadata
    from sunsim.io.telemetry_csv import read_telemetry_csv

    path = Path(path)
    cfg = config or BenchmarkConfig()
    src = open_events(path)
    meta = src.metadata or {}
    cam, assumed = camera_from_metadata(meta, src.resolution, focal_length_mm, pixel_pitch_mm)
    notes: list[str] = []
    if telemetry is not None:
        from sunsim.benchmarks.telemetry_frame import telemetry_in_file_pixels
        from sunsim.io.formats.scene_meta import sunsim_fields

        try:
            tel = read_telemetry_csv(telemetry)
        except (OSError, KeyError, ValueError, StopIteration) as exc:
            raise SunsimError(f"--telemetry {telemetry}: not a readable telemetry CSV ({exc!r})") from None
        tel, note = telemetry_in_file_pixels(tel, telemetry, cam, assumed, sunsim_fields(meta).get("resolution_scale"))
        notes += [note] if note else []
    else:
        tel = src.table("telemetry")  # a sunsim file's own table, or an export's sidecar
    result = run_benchmarks(src.chunks(), cam, tel, methods=methods, config=cfg, progress=progress,
                            start_us=window_origin_us(src, meta, cfg.window_us))
    alignment = (meta.get("metadata") or {}).get("alignment") or "unknown"
    return FileBenchmark(path, result, tel is not None, assumed, str(alignment), tuple(notes))
