"""The Typer app and what every command shares: consoles and the user-error wrapper."""

from __future__ import annotations

import functools
from collections.abc import Callable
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


def time_option(text: str | None, what: str) -> float | None:
    """A time option such as ``"5"``, ``"5 s"`` or ``"10ms"`` in seconds (None stays None);
    a bad value is a SunsimError naming the option."""
    from sunsim.core.units import parse_quantity

    if text is None:
        return None
    try:
        return parse_quantity(text, "time")
    except ValueError as exc:
        raise SunsimError(f"{what}: {exc}") from None
