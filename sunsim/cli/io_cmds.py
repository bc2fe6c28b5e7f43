"""File commands: ``info`` and ``export`` (any supported event format)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from sunsim.cli.common import FORCE_HELP, app, console, guard, number_option, time_option, user_errors

EXPORT_FORMATS = ("npz", "aedat4", "evt3", "prophesee-hdf5", "sunsim-h5")


@app.command()
@user_errors
def info(
    files: Annotated[list[Path], typer.Argument(help="event files: sunsim HDF5, EVT2/EVT3 raw, Prophesee HDF5, DAT, AEDAT4, npz, CSV")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
) -> None:
    """Resolution, event count, ON/OFF counts, time span, mean rate and metadata of event files."""
    from sunsim.io.info import info as file_info

    infos = [file_info(f) for f in files]
    if as_json:
        console.print_json(json.dumps(infos[0] if len(infos) == 1 else infos))
        return
    for f, d in zip(files, infos):
        table = Table(title=str(f), show_header=False)
        for key, value in d.items():
            if isinstance(value, (dict, list)):
                value = json.dumps(value)[:200]
            table.add_row(key, str(value))
        console.print(table)


@app.command()
@user_errors
def export(
    source: Annotated[Path, typer.Argument(help="event file to convert")],
    output: Annotated[Path, typer.Option("-o", "--output", help="file to write")],
    fmt: Annotated[str | None, typer.Option("--format", help=f"one of {', '.join(EXPORT_FORMATS)} (default: from the extension)")] = None,
    force: Annotated[bool, typer.Option(help="replace an existing file (never the source)")] = False,
) -> None:
    """Convert an event file to npz, AEDAT4, EVT3, Prophesee HDF5 or sunsim HDF5 (streaming where possible)."""
    from sunsim.core.errors import SunsimError
    from sunsim.io.formats.export import export as do_export

    if fmt is not None and fmt not in EXPORT_FORMATS:
        raise SunsimError(f"--format {fmt!r}: expected one of {', '.join(EXPORT_FORMATS)}")
    from sunsim.io.formats.sidecar import sidecar_path

    guard([(output, "events", "--output"), (sidecar_path(output), "json", "--output's ground-truth sidecar")],
          [source, sidecar_path(source)], force)
    summary = do_export(source, output, fmt)
    console.print(f"wrote {output}: " + ", ".join(f"{k} {v}" for k, v in summary.items() if not isinstance(v, (dict, list))))


def _check_window(src, origin_us: int, a_us: int, b_us: int) -> None:
    """A SunsimError when the window [a, b) [µs] lies outside what the file covers (its recorded
    start..end for sunsim files, else its first..last event)."""
    from sunsim.core.errors import SunsimError

    meta = (src.metadata or {}).get("metadata") or {}
    stats = (src.metadata or {}).get("stats") or {}
    if meta.get("start_s") is not None and meta.get("end_s") is not None:
        lo, hi = int(round(float(meta["start_s"]) * 1e6)), int(round(float(meta["end_s"]) * 1e6))
    elif stats.get("t_first_us") is not None:
        lo, hi = int(stats["t_first_us"]), int(stats["t_last_us"]) + 1
    else:
        first = src.first_t_us()
        if first is None:
            raise SunsimError(f"{src.path}: the file holds no events")
        lo, hi = first, None
    if b_us <= lo or (hi is not None and a_us >= hi):
        span = f"{(lo - origin_us) / 1e6:g} .. {(hi - origin_us) / 1e6:g} s" if hi is not None else f"from {(lo - origin_us) / 1e6:g} s"
        raise SunsimError(f"--t0: the window {(a_us - origin_us) / 1e6:g} s + {(b_us - a_us) / 1e3:g} ms is outside the file ({span})")


@app.command()
@user_errors
def show(
    file: Annotated[Path, typer.Argument(help="event file (any supported format)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write")],
    t0: Annotated[str, typer.Option("--t0", help="window start, e.g. 29.5 or '29.5 s': scene time for sunsim files, "
                                                 "time from the first event for other formats")] = "0 s",
    window: Annotated[str, typer.Option(help="accumulation time, e.g. 10ms")] = "10 ms",
    ghost_floor: Annotated[float, typer.Option(help="draw ghosts whose peak is at least this fraction of the beam")] = 1e-3,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
) -> None:
    """Draw an event frame (ON and OFF in two colours) with the true centroid and ghost annotations."""
    import math

    from sunsim.core.errors import SunsimError
    from sunsim.io.figures import plot_event_frame
    from sunsim.io.formats import open_events

    guard([(output, "png", "--output")], [file], force)
    start_s, width_s = time_option(t0, "--t0"), time_option(window, "--window")
    number_option(width_s, "--window", gt=0)
    number_option(ghost_floor, "--ghost-floor", ge=0)
    src = open_events(file)
    origin = 0 if src.format == "sunsim-h5" else (src.first_t_us() or 0)  # sunsim files: scene time
    a = origin + int(round(start_s * 1e6))
    _check_window(src, origin, a, a + int(round(width_s * 1e6)))
    events = src.read(a, a + int(round(width_s * 1e6)))
    w, h = src.resolution
    centroid, ghosts, radius = None, [], None
    if src.format == "sunsim-h5":
        from sunsim.io.events_h5 import read_table

        mid = start_s + width_s / 2
        try:
            tel = read_table(file, "telemetry")[0]
            centroid = (float(np.interp(mid, tel["t"], tel["x"])), float(np.interp(mid, tel["t"], tel["y"])))
            meta = (src.metadata or {}).get("metadata", {})
            if meta.get("K") is not None:
                radius = float(meta["K"][0][0]) * math.tan(math.radians(0.533 / 2))
        except SunsimError:
            pass
        try:
            g = read_table(file, "ghosts")[0]
            if g["t"].size:
                near = np.abs(g["t"] - mid) <= max(np.min(np.abs(g["t"] - mid)), 1e-9) + 1e-9
                near &= (g["relative_intensity"] >= ghost_floor) & (g["radius"] <= max(w, h) / 2)
                ghosts = [(float(x), float(y), float(r)) for x, y, r in zip(g["x"][near], g["y"][near], g["radius"][near])]
        except SunsimError:
            pass
    title = f"{file.name}: t = {start_s:g} s, {width_s * 1e3:g} ms, {events.size} events"
    plot_event_frame(events, w, h, output, title, centroid, ghosts, radius)
    console.print(f"wrote {output} ({events.size} events)")
