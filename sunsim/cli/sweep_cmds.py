"""``sweep``: ablations — run a sweep file's points, write the table and figures, resume."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import (
    app,
    console,
    err_console,
    guard,
    number_option,
    user_errors,
)


@app.command()
@user_errors
def sweep(
    config: Annotated[Path, typer.Argument(help="sweep TOML file, e.g. validation/sweeps/fnumber.toml")],
    output: Annotated[Path | None, typer.Option("-o", "--output", help="output directory (default: out/sweeps/<file stem>)")] = None,
    workers: Annotated[int, typer.Option(help="local worker processes (1 = serial)")] = 1,
    scheduler: Annotated[str | None, typer.Option(help="Dask distributed scheduler address, e.g. tcp://host:8786")] = None,
    figures: Annotated[bool, typer.Option(help="write one PNG of the metrics per axis")] = True,
) -> None:
    """Run every point of a sweep (base scene × axes) into OUTDIR: one HDF5 and row per point,
    sweep.csv and a figure per axis. Finished points are kept: rerun to resume after Ctrl-C."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from sunsim.experiments.sweep import load_sweep
    from sunsim.experiments.sweep_run import run_sweep

    outdir = output or Path("out/sweeps") / config.stem
    number_option(float(workers), "--workers", ge=1)  # before any work: load_sweep writes lens files
    guard([(outdir, "dir", "--output")], [config])
    sw = load_sweep(config, lens_dir=outdir / "lenses")
    start, duration, scale = sw.window
    span = "to the end" if duration is None else f"{duration:g} s"
    console.print(
        f"{sw.config.sweep.name}: {len(sw.points)} points ({' × '.join(f'{a} {len(v)}' for a, v in sw.axes)}), "
        f"window {start:g} s + {span} at scale {scale:g}, "
        + (f"Dask at {scheduler}" if scheduler else f"{workers} worker{'s' if workers > 1 else ''}")
    )
    done = {"new": 0, "kept": 0}
    with Progress(
        TextColumn("[bold]sweep[/]"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(), TimeRemainingColumn(), console=err_console,
    ) as bar:
        task = bar.add_task("points", total=len(sw.points), last="")

        def on_point(row: dict, skipped: bool) -> None:
            done["kept" if skipped else "new"] += 1
            bar.update(task, advance=1, last=f"{row['key']}{' (kept)' if skipped else ''}")

        try:
            rows = run_sweep(sw, outdir, workers=workers, scheduler=scheduler, on_point=on_point, figures=figures)
        except KeyboardInterrupt:
            bar.stop()
            n = done["new"] + done["kept"]
            err_console.print(f"interrupted: {n} of {len(sw.points)} points are kept in {outdir}; run again to resume")
            raise typer.Exit(130) from None
    console.print(
        f"wrote {outdir / 'sweep.csv'}: {len(rows)} points ({done['new']} simulated, {done['kept']} kept from an earlier run)"
    )
    if figures:
        for a, _ in sw.axes:
            if (outdir / f"{a}.png").exists():
                console.print(f"wrote {outdir / f'{a}.png'}")
