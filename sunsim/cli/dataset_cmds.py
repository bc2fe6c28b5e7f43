"""``dataset``: many scenes, one event file each, serially, on a process pool or a Dask cluster."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import (
    SOURCE_HELP,
    app,
    console,
    err_console,
    number_option,
    scale_option,
    source_option,
    time_option,
    user_errors,
)


@app.command()
@user_errors
def dataset(
    scenes: Annotated[list[str], typer.Argument(metavar="SCENE...", help="scene files, shipped scene names (sun-e-01) or sweep files")],
    output: Annotated[Path, typer.Option("-o", "--output", help="output directory: one <scene>.h5 each, manifest.csv/json")],
    scale: Annotated[float | None, typer.Option(help="resolution scale, 1/64 .. 1 (default 1 = 1280x720; a sweep's own)")] = None,
    start: Annotated[str | None, typer.Option(help="window start in each scene, e.g. 29 or '29 s' (default 0)")] = None,
    duration: Annotated[str | None, typer.Option(help="window length, e.g. '2 s' (default: to the scene's end)")] = None,
    centre: Annotated[str | None, typer.Option("--centre", help="instead of --start: a window this long centred on each scene's centre crossing, e.g. '2 s'")] = None,
    workers: Annotated[int, typer.Option(help="local worker processes (1 = serial)")] = 1,
    scheduler: Annotated[str | None, typer.Option(help="Dask distributed scheduler address, e.g. tcp://host:8786 (OUTDIR shared with the workers)")] = None,
    force: Annotated[bool, typer.Option(help="replace results of a different run found in OUTDIR")] = False,
    source: Annotated[str, typer.Option(help=SOURCE_HELP)] = "full",
) -> None:
    """Simulate every scene into OUTDIR/<scene>.h5 and write manifest.csv/json (scene, file,
    events, wall time, status). Finished scenes are kept and interrupted ones resumed when their
    fingerprint (scene, lens, sensor, window, scale, options, version) matches: rerun after Ctrl-C."""
    from rich.markup import escape
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from sunsim.experiments.dataset import run_dataset, scene_specs

    number_option(float(workers), "--workers", ge=1)
    options = source_option(source)
    specs = scene_specs(scenes, start=time_option(start, "--start"), duration=time_option(duration, "--duration"),
                        centre=time_option(centre, "--centre"),
                        resolution_scale=None if scale is None else scale_option(scale))
    simulated = sum(s.duration for s in specs)
    console.print(
        f"dataset: {len(specs)} scene{'s' if len(specs) > 1 else ''}, {simulated:g} s of scene in all, "
        f"scale {', '.join(sorted({f'{s.resolution_scale:g}' for s in specs}))}, into {output}, "
        + (f"Dask at {scheduler}" if scheduler else f"{workers} worker{'s' if workers > 1 else ''}")
    )
    counts: dict[str, int] = {}
    bar = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                   TimeElapsedColumn(), console=err_console)
    overall = bar.add_task("[bold]dataset[/]", total=len(specs), info="")
    rows_of: dict[str, int] = {}
    lock = threading.Lock()

    def scene_bar(name: str, total: float) -> int:
        with lock:  # the display starts with the first report: a refusal before any work prints alone
            if not bar.live.is_started:
                bar.start()
            if name not in rows_of:
                rows_of[name] = bar.add_task(f"  {name}", total=total, info="")
            return rows_of[name]

    def stop() -> None:
        with lock:
            if bar.live.is_started:
                bar.stop()

    def on_progress(name: str, t_done: float, total: float, events: int) -> None:
        bar.update(scene_bar(name, total), completed=t_done, info=f"{t_done:.2f}/{total:.2f} s, {events:,} events")

    def on_scene(row: dict) -> None:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        task = scene_bar(row["scene"], row["duration_s"])
        ev = "" if row["events"] is None else f"{row['events']:,} events"
        wall = "" if row["wall_s"] is None else f", {row['wall_s']:.1f} s wall"
        bar.update(task, completed=row["duration_s"], info=f"{row['status']}: {ev}{wall}")
        bar.update(overall, advance=1, info=", ".join(f"{n} {k}" for k, n in counts.items()))

    try:
        rows = run_dataset(specs, output, workers=workers, scheduler=scheduler, force=force, options=options,
                           on_scene=on_scene, on_progress=on_progress)
    except KeyboardInterrupt:
        stop()
        done = sum(counts.get(k, 0) for k in ("simulated", "resumed", "kept"))
        err_console.print(f"interrupted: {done} of {len(specs)} scenes are complete in {output} "
                          "(the manifest lists the rest as pending); run again to resume")
        raise typer.Exit(130) from None
    finally:
        stop()
    from sunsim.experiments.dataset_files import read_manifest

    wall = read_manifest(output).get("wall_s")
    console.print(
        f"wrote {output / 'manifest.csv'}: {len(rows)} scenes ("
        + ", ".join(f"{n} {k}" for k, n in counts.items()) + f"), {sum(r['events'] or 0 for r in rows):,} events"
        + (f", wall {wall:.1f} s" if wall is not None else "")
    )
    failed = [r for r in rows if r["status"] == "failed"]
    for r in failed:
        err_console.print(f"[bold red]failed:[/] {escape(r['scene'])}: {escape(str(r['error']))}", highlight=False,
                          soft_wrap=True)
    if failed:
        raise typer.Exit(1)
