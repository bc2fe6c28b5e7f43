"""Simulation commands: ``render`` (one irradiance frame) and ``simulate`` (a whole event file)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import (
    FORCE_HELP,
    SOURCE_HELP,
    app,
    console,
    err_console,
    guard,
    number_option,
    scale_option,
    scene_arg,
    scene_inputs,
    source_option,
    time_option,
    user_errors,
)


@app.command()
@user_errors
def render(
    scene: Annotated[Path, typer.Argument(help="scene TOML file or a shipped scene's name (sun-e-01)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="npz with irradiance, direct, ghosts, scatter, ghost_annotations")],
    at: Annotated[str, typer.Option("--time", help="scene time, e.g. 5 or '5 s'")] = "0 s",
    png: Annotated[bool, typer.Option("--png", help="also save a log-irradiance picture next to the npz")] = False,
    scale: Annotated[float, typer.Option(help="resolution scale, 1/64 .. 1 (1 = 1280x720, 0.25 = 320x180 preview)")] = 1.0,
    f_number: Annotated[float | None, typer.Option("--f-number", help="override the scene's f/#")] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    reference: Annotated[bool, typer.Option("--reference", help="also write the converged Mitsuba reference (lens mechanics included) as OUTPUT.reference.npz; with --png a comparison figure OUTPUT.reference.png")] = False,
    rays: Annotated[int, typer.Option("--rays", help="--reference: rays per path class")] = 40_000,
    mechanics: Annotated[bool, typer.Option("--mechanics", help="render with the lens mechanics: each path's clipping and the flare from the Mitsuba-traced tables (the 'mechanics' source; minutes on first use, cached)")] = False,
) -> None:
    """Render the sensor irradiance [W/m²] of a scene at one time: direct image, every ghost, flare."""
    from sunsim.core.errors import SunsimError
    from sunsim.io.irradiance_files import save_npz, save_png
    from sunsim.optics.render import MECHANICS_SETTINGS, Renderer
    from sunsim.scene import load_scene

    sc = load_scene(scene_arg(scene))
    ref_npz = output.with_suffix(".reference.npz") if reference else None
    ref_png = output.with_suffix(".reference.png") if reference and png else None
    guard([(output, "npz", "--output"), (output.with_suffix(".png") if png else None, "png", "--png"),
           (ref_npz, "npz", "--reference"), (ref_png, "png", "--reference")], scene_inputs(sc), force)
    if reference:
        number_option(rays, "--rays", gt=0)
    t = time_option(at, "--time")
    if not 0 <= t <= sc.duration:
        raise SunsimError(f"--time {t:g} s is outside the scene (0 .. {sc.duration:g} s)")
    scale = scale_option(scale)
    if f_number is not None:
        number_option(f_number, "--f-number", gt=0)
        sc.lens.stop_radius_for(f_number, file=scene, key="--f-number")
    renderer = Renderer(sc, scale, f_number=f_number, **(MECHANICS_SETTINGS if mechanics else {}))
    result = renderer.irradiance_at(t)
    save_npz(result, output)
    console.print(f"wrote {output}")
    if png:
        pic = output.with_suffix(".png")
        save_png(result, pic)
        console.print(f"wrote {pic}")
    if reference:
        from sunsim.optics.reference_frame import comparison_figure, reference_frame, save_reference_npz

        frame = reference_frame(renderer, result, rays=int(rays), progress=True)
        save_reference_npz(frame, ref_npz)
        console.print(f"wrote {ref_npz}")
        if ref_png is not None:
            comparison_figure(result, frame, ref_png, f"{scene.stem} t = {t:g} s")
            console.print(f"wrote {ref_png}")


def _window(scene, start: float, duration: float | None) -> tuple[float, float | None]:
    """--start/--duration checked against the scene (no silent clipping)."""
    from sunsim.core.errors import SunsimError

    if not 0 <= start < scene.duration:
        raise SunsimError(f"--start {start:g} s is outside the scene (0 .. {scene.duration:g} s)")
    if duration is not None:
        if not duration > 0:
            raise SunsimError(f"--duration {duration:g} s: must be > 0")
        if start + duration > scene.duration + 1e-9:
            raise SunsimError(f"--start {start:g} s + --duration {duration:g} s ends after the scene's "
                              f"{scene.duration:g} s (at most --duration {scene.duration - start:g} s)")
    return start, duration


def _guard_result(output: Path, inputs: list[Path], resume: bool, force: bool) -> None:
    """The output guard for a simulation result: never an input; an existing complete file only
    with --force; --resume needs the partial file of an interrupted run."""
    from sunsim.core.errors import SunsimError
    from sunsim.io.events_h5 import partial_path

    partial = partial_path(output)
    if resume:
        guard([(output, "events", "--output"), (partial, "events", "--output")], inputs, force=True)
        if not partial.exists():
            if output.exists():
                raise SunsimError(f"--resume: {output} is complete, nothing to resume (--force without --resume runs it again)")
            err_console.print(f"--resume: no interrupted run of {output} found; starting from the beginning")
        return
    guard([(output, "events", "--output")], inputs, force=force)
    if partial.exists():
        err_console.print(f"note: {partial.name} of an interrupted run is replaced (--resume would continue it)")


def run_simulation(scene, output: Path, start: float, duration: float | None, scale: float, resume: bool, options=None):
    """Simulate with a rich progress bar (Ctrl-C keeps the committed part for --resume)."""
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from sunsim.pipeline import simulate

    end = scene.duration if duration is None else min(scene.duration, start + duration)
    with Progress(
        TextColumn(f"[bold]{scene.name}[/]"), BarColumn(), TextColumn("{task.completed:.2f}/{task.total:.2f} s"),
        TextColumn("{task.fields[events]:,} events"), TimeElapsedColumn(), TimeRemainingColumn(), console=err_console,
    ) as bar:
        task = bar.add_task("simulating", total=end - start, events=0)

        def progress(t_done: float, n_events: int) -> None:
            bar.update(task, completed=t_done, events=n_events)

        return simulate(scene, output, start=start, duration=end - start, resolution_scale=scale, options=options,
                        resume=resume, progress=progress)


@app.command()
@user_errors
def simulate(
    scene: Annotated[Path, typer.Argument(help="scene TOML file or a shipped scene's name (sun-e-01)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="sunsim HDF5 file to write")],
    start: Annotated[str, typer.Option(help="start time in the scene, e.g. 25 or '25 s'")] = "0 s",
    duration: Annotated[str | None, typer.Option(help="simulate only this long, e.g. 2 or '2 s' (default: to the end)")] = None,
    scale: Annotated[float, typer.Option(help="resolution scale, 1/64 .. 1 (1 = 1280x720; < 1: binned preview)")] = 1.0,
    resume: Annotated[bool, typer.Option(help="continue an interrupted run into the same file (same scene and options)")] = False,
    force: Annotated[bool, typer.Option(help="replace an existing result (never an input)")] = False,
    source: Annotated[str, typer.Option(help=SOURCE_HELP)] = "full",
) -> None:
    """Simulate a scene into a Sun-E-layout HDF5 event file (optics → pixel model → file)."""
    from sunsim.scene import load_scene

    sc = load_scene(scene_arg(scene))
    t0, span = _window(sc, time_option(start, "--start"), time_option(duration, "--duration"))
    scale = scale_option(scale)
    options = source_option(source)
    _guard_result(output, scene_inputs(sc), resume, force)
    summary = run_simulation(sc, output, t0, span, scale, resume, options)
    span = summary.t_end - summary.t_start
    console.print(
        f"wrote {summary.path}: {summary.n_events:,} events ({summary.n_on:,} ON) in {span:g} s of scene, "
        f"mean rate {summary.mean_rate_ev_s / 1e3:.1f} kev/s; wall {summary.wall_s:.1f} s "
        f"({summary.realtime_ratio:.2f}× real time: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in summary.stage_s.items()) + ")"
    )
