"""``benchmark``: run the Sun-E and TFS sun-sensing methods on event files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import FORCE_HELP, app, console, err_console, guard, number_option, user_errors


@app.command()
@user_errors
def benchmark(
    files: Annotated[list[Path], typer.Argument(help="event files in any supported format")],
    method: Annotated[str, typer.Option(help="sun-e | tfs | all")] = "all",
    window: Annotated[str, typer.Option(help="integration window 𝕋, e.g. 10ms")] = "10ms",
    telemetry: Annotated[Path | None, typer.Option(help="telemetry CSV (default: the file's own table, if any)")] = None,
    config: Annotated[Path | None, typer.Option(help="benchmark parameters (TOML)")] = None,
    json_out: Annotated[Path | None, typer.Option("--json", help="write metrics and tracks as JSON")] = None,
    figure: Annotated[Path | None, typer.Option(help="track figure (PNG; one file: this name, several: NAME-<stem>.png)")] = None,
    focal_length: Annotated[float, typer.Option(help="lens EFL [mm] for files without K")] = 40.0,
    pixel_pitch: Annotated[float, typer.Option(help="pixel pitch [µm] for files without K")] = 4.86,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    beta: Annotated[str | None, typer.Option(help="β of the metrics: atan2 | eq2 (the paper's eq. 2 as written; default: the config's, atan2)")] = None,
) -> None:
    """Track the Sun with the Sun-E method and/or TFS; print D, α/β errors per file (+ averages)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from sunsim.benchmarks import BenchmarkConfig, load_benchmark_config, result_table, summarize_sequences
    from sunsim.benchmarks.files import benchmark_file
    from sunsim.core.errors import SunsimError
    from sunsim.io.atomic import atomic_path

    figures = [figure] if len(files) == 1 or figure is None else [
        figure.with_name(f"{figure.stem}-{p.stem}{figure.suffix}") for p in files]
    guard([(json_out, "json", "--json"), *((f, "png", "--figure") for f in figures if f is not None)],
          [*files, telemetry, config], force)
    number_option(focal_length, "--focal-length", gt=0)
    number_option(pixel_pitch, "--pixel-pitch", gt=0)
    if method not in ("sun-e", "tfs", "all"):
        raise SunsimError(f"--method {method!r}: expected sun-e, tfs or all")
    if telemetry is not None and len(files) > 1:
        raise SunsimError("--telemetry applies to one file; benchmark several files one by one or use their own tables")
    cfg = load_benchmark_config(config) if config is not None else BenchmarkConfig()
    try:
        cfg = cfg.with_window(window)
    except ValueError as exc:
        raise SunsimError(f"--window: {exc}") from None
    if beta is not None:
        if beta not in ("atan2", "eq2"):
            raise SunsimError(f"--beta {beta!r}: expected atan2 or eq2")
        cfg = cfg.with_options(beta=beta)
    results, out_json = [], {}
    for path in files:
        with Progress(TextColumn(f"{path.name}"), BarColumn(), TextColumn("{task.fields[t]:.1f} s"), TimeRemainingColumn(), console=err_console, transient=True) as bar:
            task = bar.add_task("tracking", total=None, t=0.0)

            def progress(n_events: int, t_s: float) -> None:
                bar.update(task, t=t_s)

            fb = benchmark_file(path, methods=method, config=cfg, telemetry=telemetry, focal_length_mm=focal_length,
                                pixel_pitch_mm=pixel_pitch * 1e-3, progress=progress)
        for note in fb.notes:
            err_console.print(note, highlight=False, soft_wrap=True, markup=False)
        if fb.intrinsics_assumed:
            err_console.print(f"{path}: no intrinsics in the file; assumed a {focal_length:g} mm lens, {pixel_pitch:g} µm pixels")
        result, alignment = fb.result, fb.alignment
        name = path.stem
        results.append((name, alignment, result))
        console.print(result_table(result, title=f"{path}  (telemetry: {'yes' if fb.has_telemetry else 'none: metrics unavailable'})"))
        out_json[str(path)] = result.to_json()
        if figure is not None:
            fig_path = figure if len(files) == 1 else figure.with_name(f"{figure.stem}-{name}{figure.suffix}")
            result.figure(fig_path, title=name)
            console.print(f"wrote {fig_path}")
    if len(files) > 1:
        summary = summarize_sequences(results)
        console.print(summary.table())
        out_json["summary"] = summary.to_json()
    if json_out is not None:
        with atomic_path(json_out) as tmp:
            tmp.write_text(json.dumps(out_json if len(files) > 1 else out_json[str(files[0])], indent=1))
        console.print(f"wrote {json_out}")
