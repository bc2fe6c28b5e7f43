"""Scene-stage commands: ``telemetry``, ``check``, ``doctor``."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from sunsim.cli.common import (
    FORCE_HELP,
    app,
    config_arg,
    console,
    guard,
    number_option,
    scene_arg,
    scene_inputs,
    time_option,
    user_errors,
)


@app.command()
@user_errors
def telemetry(
    scene: Annotated[Path, typer.Argument(help="scene TOML file (e.g. scenes/sun-e-01.toml) or a shipped scene's name (sun-e-01)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="CSV file to write")],
    plot: Annotated[Path | None, typer.Option("--plot", help="also save the sun-spot path as PNG")] = None,
    interval: Annotated[str | None, typer.Option(help="sample interval, e.g. '0.1 s' (default: the scene's)")] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
) -> None:
    """Write the ground truth of a scene at 0.1 s: gimbal angles, α, β, centroid, sun vector."""
    from sunsim.io.telemetry_csv import write_telemetry_csv
    from sunsim.scene import load_scene
    from sunsim.scene.telemetry import sample_times
    from sunsim.scene.telemetry import telemetry as compute

    sc = load_scene(scene_arg(scene))
    guard([(output, "csv", "--output"), (plot, "png", "--plot")], scene_inputs(sc), force)
    step = sc.config.scene.telemetry_interval
    if interval is not None:
        step = number_option(time_option(interval, "--interval"), "--interval", gt=0, le=sc.duration)
    tel = compute(sc, sample_times(sc.duration, step))
    cam = sc.camera
    from sunsim.core.version import __version__

    write_telemetry_csv(
        tel,
        output,
        {
            "scene": str(scene),
            "sunsim": __version__,
            "focal_length_mm": f"{cam.focal_length_mm:.6g}",
            "K": json.dumps(cam.K.round(6).tolist()),
            "frames": "camera x right, y down, z optical axis; pixel centres at integers",
        },
    )
    console.print(f"wrote {output} ({len(tel)} samples, {tel.t[-1]:.1f} s)")
    if plot is not None:
        from sunsim.io.figures import plot_sun_path

        radius = cam.focal_px * math.tan(math.radians(sc.config.sun.angular_diameter / 2))
        plot_sun_path(tel, cam.width, cam.height, radius, sc.name, plot)
        console.print(f"wrote {plot}")


def _kind(data: dict[str, Any]) -> str:
    if "scene" in data:
        return "scene"
    if "surfaces" in data or "lens" in data:
        return "lens"
    if "sensor" in data:
        return "sensor"
    return "unknown"


@app.command()
@user_errors
def check(files: Annotated[list[Path], typer.Argument(help="scene, lens or sensor TOML files, or shipped names (sun-e-01, sun-e-40mm, imx636)")]) -> None:
    """Validate config files and print what they describe (exit 2 on the first bad file)."""
    from sunsim.config.base import read_toml
    from sunsim.config.sensor import load_sensor
    from sunsim.core.errors import ConfigError
    from sunsim.optics import load_lens
    from sunsim.scene import load_scene
    from sunsim.scene.telemetry import telemetry as compute

    table = Table("file", "kind", "summary")
    for path in map(config_arg, files):
        kind = _kind(read_toml(path))
        if kind == "scene":
            sc = load_scene(path)
            cam = sc.camera
            fov = cam.field_of_view_deg
            tel = compute(sc)
            on = float((tel.spot_fraction > 0).mean() * tel.t[-1]) if len(tel) else 0.0
            summary = (
                f"{sc.name}: {sc.duration:g} s, f/{sc.config.camera.f_number:g}, EFL {cam.focal_length_mm:.3f} mm, "
                f"FOV {fov[0]:.2f}°×{fov[1]:.2f}°, Sun on sensor ~{on:.1f} s"
            )
        elif kind == "lens":
            lens = load_lens(path)
            summary = f"{lens.name}: EFL {lens.efl_mm:.3f} mm, fastest f/{lens.min_f_number:.3g}"
        elif kind == "sensor":
            geo = load_sensor(path).sensor
            summary = f"{geo.name}: {geo.width}×{geo.height} px, {geo.pixel_pitch * 1000:g} µm"
        else:
            raise ConfigError(path, [("", "not a scene, lens or sensor file (no [scene], [lens]/[[surfaces]] or [sensor])")])
        table.add_row(str(path), kind, summary)
    console.print(table)


@app.command()
@user_errors
def doctor() -> None:
    """Report the libLLVM, Mitsuba variant and package versions sunsim would use."""
    from sunsim._llvm import find_llvm_libraries, select_llvm
    from sunsim.backend import choose_variant, mitsuba
    from sunsim.core.version import __version__

    console.print(f"sunsim {__version__}, Python {sys.version.split()[0]}")
    for lib in find_llvm_libraries():
        console.print(f"  found {lib.path} (LLVM {lib.major})")
    variant = choose_variant()
    if variant.startswith("llvm"):
        console.print(f"  selected libLLVM: {select_llvm().path}")
    mi = mitsuba()
    import drjit as dr

    console.print(f"  Mitsuba {mi.__version__}, Dr.Jit {dr.__version__}, variant {mi.variant()}")
