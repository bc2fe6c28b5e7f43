"""The Typer app and what every command shares: consoles, the user-error wrapper, option checks
(times, numbers), the output guard (:func:`guard`) and config lookup by shipped name."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from sunsim.core.errors import SunsimError

app = typer.Typer(
    help="sunsim: physics-based event-camera simulation of the Sun-E sun-sensor rig.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain help text: rich markup would swallow the bracketed units ("EFL [mm]")
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)
console = Console()
err_console = Console(stderr=True)


def user_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn SunsimError into exit status 2 with a one-line message, and Ctrl-C into status 130."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SunsimError as exc:
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            raise typer.Exit(2) from None
        except KeyboardInterrupt:
            err_console.print("interrupted; nothing was written")
            raise typer.Exit(130) from None

    return wrapper


def _version(value: bool) -> None:
    if value:
        from sunsim.core.version import __version__

        console.print(f"sunsim {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_version, help="print the version and exit"),
    data: Path | None = typer.Option(None, "--data", metavar="DIR",
                                     help="folder with scenes/, lens_models/, sensors/, validation/ (default: the installed ones)"),
) -> None:
    """sunsim: physics-based event-camera simulation of the Sun-E sun-sensor rig."""
    from sunsim.core.data import set_data_root

    try:
        set_data_root(data)
    except SunsimError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        raise typer.Exit(2) from None


def number_option(value: float | None, what: str, *, gt: float | None = None, ge: float | None = None,
                  le: float | None = None, lt: float | None = None) -> float | None:
    """``value`` checked to be finite and inside the given bounds (None stays None); otherwise a
    SunsimError naming the option and the allowed range."""
    if value is None:
        return None
    bounds = [f"> {gt:g}" if gt is not None else "", f">= {ge:g}" if ge is not None else "",
              f"<= {le:g}" if le is not None else "", f"< {lt:g}" if lt is not None else ""]
    allowed = " and ".join(b for b in bounds if b) or "finite"
    bad = (not math.isfinite(value) or (gt is not None and not value > gt) or (ge is not None and not value >= ge)
           or (le is not None and not value <= le) or (lt is not None and not value < lt))
    if bad:
        raise SunsimError(f"{what} {value:g}: must be {allowed}")
    return value


SCALE_MIN = 1 / 64
"""Smallest resolution scale (1280×720 → 20×11 px): below it the preview has too few pixels."""


def scale_option(value: float, what: str = "--scale") -> float:
    """A resolution scale: 1/64 ≤ scale ≤ 1 (1 = the real 1280×720 sensor, < 1 a binned preview)."""
    from sunsim.core.errors import SunsimError

    if not (math.isfinite(value) and SCALE_MIN <= value <= 1.0):
        raise SunsimError(f"{what} {value:g}: must be between 1/64 and 1 (1 = the 1280x720 sensor, < 1 a binned preview)")
    return value


SOURCE_HELP = ("irradiance source: full (default: fast tracer, barrel flare), mechanics (the lens mechanics' clipping "
               "and flare from Mitsuba-traced tables, minutes on first use, cached), no-scatter, direct-only, v2e-style")


def source_option(name: str):
    """:class:`~sunsim.pipeline.RunOptions` with the irradiance source ``name`` (checked)."""
    from sunsim.core.errors import SunsimError
    from sunsim.pipeline import RunOptions, source_names

    if name not in source_names():
        raise SunsimError(f"--source {name!r}: unknown; known: {', '.join(source_names())}")
    return RunOptions(source=name)


def scene_arg(name: Path) -> Path:
    """A scene argument: a path, or the name of a shipped scene (``sun-e-01``)."""
    from sunsim.core.data import find_config

    return find_config(name, "scenes")


def config_arg(name: Path) -> Path:
    """A scene, lens or sensor argument of ``check``: a path or a shipped name."""
    from sunsim.core.data import find_config

    for kind in ("scenes", "lens_models", "sensors"):
        path = find_config(name, kind)
        if path.exists():
            return path
    return name


def scene_inputs(scene: Any) -> list[Path]:
    """The files a loaded scene was read from: the scene, its lens and its sensor file."""
    cam = scene.config.camera
    return [Path(p) for p in (scene.path, cam.lens, cam.sensor) if p is not None]


def guard(outputs: Iterable[tuple[Path | None, str, str]], inputs: Iterable[Path | None], force: bool = False) -> None:
    """The output guard (:func:`sunsim.io.guard.check_outputs`): ``outputs`` as (path, kind,
    option) with kind events/png/json/csv/npz/dir; run before any work."""
    from sunsim.io.guard import check_outputs

    check_outputs(outputs, inputs, force=force)


FORCE_HELP = "replace an existing output (never an input)"


def time_option(text: str | None, what: str) -> float | None:
    """A time option such as ``"5"``, ``"5 s"`` or ``"10ms"`` in seconds (None stays None);
    a bad value is a SunsimError naming the option."""
    from sunsim.core.units import parse_quantity

    if text is None:
        return None
    try:
        value = parse_quantity(text, "time")
    except ValueError as exc:
        raise SunsimError(f"{what}: {exc}") from None
    return number_option(value, what)
