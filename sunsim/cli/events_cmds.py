"""``sunsim events``: sunsim's IMX636 pixel model on a frame stack, image folder or video."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import (
    FORCE_HELP,
    app,
    console,
    err_console,
    guard,
    number_option,
    user_errors,
)


def _v2e_options(run_input: str, dtype, scale: float, gain: float, dark: float, **given: float | None) -> dict:
    """PixelParams overrides of the v2e-named options given (None: not given)."""
    from sunsim.io.frames_in import full_scale
    from sunsim.pipeline.frames import v2e_overrides

    chosen = {k: v for k, v in given.items() if v is not None}
    if not chosen:
        return {}
    # v2e's cutoff is its 3 dB frequency at white: 255 for 8-bit (its --hdr log input: ln 255)
    white = 255.0 if run_input == "log" else full_scale(dtype)
    return v2e_overrides(white_irradiance=white * scale, gain=gain, dark_current=dark, **chosen)


@app.command()
@user_errors
def events(
    source: Annotated[Path, typer.Argument(help="frames: .npy/.npz/.h5 stack (N, H, W[, C]), a folder of images, or a video file")],
    output: Annotated[Path, typer.Option("-o", "--output", help="sunsim HDF5 event file to write")],
    fps: Annotated[float | None, typer.Option(help="frame rate [frames/s] (frame k at k/fps)")] = None,
    times: Annotated[Path | None, typer.Option(help=".npy of the frame times [s], one per frame")] = None,
    input: Annotated[str | None, typer.Option("--input", help="pixel values are: irradiance (linear), luminance "
                                              "(sRGB-encoded) or log (ln of linear); default irradiance for "
                                              "npy/npz/h5 stacks, luminance for images and video")] = None,
    scale: Annotated[float, typer.Option(help="W/m² of sensor-plane irradiance per unit of linear pixel value")] = 1.0,
    sensor: Annotated[Path | None, typer.Option(help="sensor TOML (default: sensors/imx636.toml of this sunsim)")] = None,
    bias_set: Annotated[str, typer.Option("--bias-set", help="bias set of the sensor file")] = "default",
    seed: Annotated[int, typer.Option(help="seed of mismatch, hot pixels and noise")] = 0,
    fit: Annotated[str, typer.Option(help="sensor: the sensor's size or a preview of its aspect; resize: resample "
                                     "to the sensor; frames: a pixel array of the frames' size")] = "sensor",
    static_tolerance: Annotated[float | None, typer.Option("--static-tolerance", help="relative input change a pixel "
                                                           "may ignore (default 0.01 x threshold; 0: exact)")] = None,
    hot_pixel_filter: Annotated[bool, typer.Option("--hot-pixel-filter/--no-hot-pixel-filter",
                                                   help="Sun-E's online hot-pixel filter")] = True,
    pos_thres: Annotated[float | None, typer.Option("--pos-thres", help="v2e: ON threshold [ln]", rich_help_panel="v2e options")] = None,
    neg_thres: Annotated[float | None, typer.Option("--neg-thres", help="v2e: OFF threshold [ln]", rich_help_panel="v2e options")] = None,
    sigma_thres: Annotated[float | None, typer.Option("--sigma-thres", help="v2e: threshold sigma [ln]", rich_help_panel="v2e options")] = None,
    cutoff_hz: Annotated[float | None, typer.Option("--cutoff-hz", help="v2e: photoreceptor 3 dB frequency at white [Hz] (0: none)",
                                                    rich_help_panel="v2e options")] = None,
    leak_rate_hz: Annotated[float | None, typer.Option("--leak-rate-hz", help="v2e: leak (ON) events per pixel [Hz]",
                                                       rich_help_panel="v2e options")] = None,
    shot_noise_rate_hz: Annotated[float | None, typer.Option("--shot-noise-rate-hz", help="v2e: shot-noise ON+OFF events per "
                                                             "pixel in the dark [Hz]", rich_help_panel="v2e options")] = None,
    refractory_period: Annotated[float | None, typer.Option("--refractory-period", help="v2e: refractory period [s]",
                                                            rich_help_panel="v2e options")] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
) -> None:
    """Run sunsim's IMX636 pixel model on frames (v2e-style input) into a sunsim HDF5 event file."""
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from sunsim.core.data import find_config
    from sunsim.events.biases import pixel_params_from
    from sunsim.io.events_h5 import EventWriter
    from sunsim.io.frames_in import open_frames
    from sunsim.pipeline.frames import (
        default_sensor,
        events_from_frames,
        sensor_and_bias,
    )
    from sunsim.pipeline.options import RunOptions

    sensor_file = find_config(sensor, "sensors") if sensor is not None else default_sensor()
    guard([(output, "events", "--output")], [source, times, sensor_file], force=force)
    number_option(fps, "--fps", gt=0)
    number_option(scale, "--scale", gt=0)
    number_option(static_tolerance, "--static-tolerance", ge=0)
    number_option(float(seed), "--seed", ge=0)
    for value, name in ((pos_thres, "--pos-thres"), (neg_thres, "--neg-thres")):
        number_option(value, name, gt=0)
    for value, name in ((sigma_thres, "--sigma-thres"), (cutoff_hz, "--cutoff-hz"), (leak_rate_hz, "--leak-rate-hz"),
                        (shot_noise_rate_hz, "--shot-noise-rate-hz"), (refractory_period, "--refractory-period")):
        number_option(value, name, ge=0)
    frames = open_frames(source)
    run_input = input or ("irradiance" if frames.kind in ("npy", "npz", "hdf5") else "luminance")
    cfg, bias, pitch, _, _ = sensor_and_bias(sensor, bias_set)
    unit = pixel_params_from(cfg, bias, 1, 1, pitch)
    given = {"pos_thres": pos_thres, "neg_thres": neg_thres, "sigma_thres": sigma_thres, "cutoff_hz": cutoff_hz,
             "leak_rate_hz": leak_rate_hz, "shot_noise_rate_hz": shot_noise_rate_hz, "refractory_period_s": refractory_period}
    overrides = _v2e_options(run_input, frames.dtype, scale, unit.gain, unit.dark_current, **given)
    options = RunOptions(pixel_overrides=overrides, static_tolerance=static_tolerance, hot_pixel_filter=hot_pixel_filter)
    run = events_from_frames(frames, times, fps=fps, sensor=sensor, bias_set=bias_set, seed=seed, input=run_input,
                             scale=scale, fit=fit, options=options)
    meta = {**run.describe(), "v2e_options": {k: v for k, v in given.items() if v is not None}}
    wall0 = time.perf_counter()
    span = run.t_end - run.t_start
    writer = EventWriter(output, (run.width, run.height), metadata=meta, duration_s=span)
    try:
        if sensor_file is not None and sensor_file.is_file():
            writer.set_config(sensor=sensor_file.read_text())
        with Progress(TextColumn(f"[bold]{source.name}[/]"), BarColumn(), TextColumn("{task.fields[frames]:,}/{task.fields[n]:,} frames"),
                      TextColumn("{task.fields[events]:,} events"), TimeElapsedColumn(), TimeRemainingColumn(),
                      console=err_console) as bar:
            task = bar.add_task("events", total=span, frames=0, n=run.n_frames, events=0)
            for i, chunk in enumerate(run):
                writer.write(chunk)
                t_now = min(run.t_end, run.t_start + (i + 1) * run.chunk)
                bar.update(task, completed=t_now - run.t_start, frames=run.frames_read, events=writer.n_events)
    except BaseException:
        writer.abort()  # bad input found in a later frame, or Ctrl-C: no output file
        raise
    writer.close()
    wall = time.perf_counter() - wall0
    st = writer.stats
    console.print(f"wrote {output}: {st.n_events:,} events ({st.n_on:,} ON) from {run.n_frames:,} frames "
                  f"({run.width}x{run.height}, {span:g} s); wall {wall:.1f} s, {run.n_frames / max(wall, 1e-9):.1f} frames/s")
