"""Shared machinery of the typed TOML configs (sensor, lens, scene).

A config is plain data (a TOML file) validated into frozen pydantic models. Every problem is
reported as a :class:`~sunsim.core.errors.ConfigError` naming the file, the dotted key and what was
expected; nothing else escapes from loading a config.

Dimensioned fields use the annotated types below (``Length``, ``Time``, ``Angle`` ...): they accept
a bare number in the canonical unit or a ``"<number> <unit>"`` string (see :mod:`sunsim.core.units`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    ValidationError,
    ValidationInfo,
)

from sunsim.core.errors import ConfigError
from sunsim.core.units import parse_quantity


def _quantity(dimension: str) -> BeforeValidator:
    return BeforeValidator(lambda v: parse_quantity(v, dimension))


Length = Annotated[float, _quantity("length")]
"""A length [mm]."""
Time = Annotated[float, _quantity("time")]
"""A time [s]."""
Angle = Annotated[float, _quantity("angle")]
"""An angle [deg]."""
AngularRate = Annotated[float, _quantity("angular_rate")]
"""An angular rate [deg/s]."""
Frequency = Annotated[float, _quantity("frequency")]
"""A frequency [Hz]."""
Wavelength = Annotated[float, _quantity("wavelength")]
"""A wavelength [nm]."""
Irradiance = Annotated[float, _quantity("irradiance")]
"""An irradiance [W/m²]."""


class StrictModel(BaseModel):
    """Base of every config model: unknown keys are errors, instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


M = TypeVar("M", bound=BaseModel)


def resolve_path(value: str | Path, info: ValidationInfo, what: str) -> Path:
    """Resolve a file reference relative to the referring config file and check it exists.

    Used in field validators; the validation context must hold ``base_dir`` (the directory of
    the config file being validated).
    """
    base = Path((info.context or {}).get("base_dir", "."))
    path = Path(value)
    if not path.is_absolute():
        path = base / path
    path = path.resolve()
    if not path.is_file():
        raise ValueError(f"{what} file {str(value)!r} not found (looked for {path})")
    return path


def spectrum_reference(value: str, info: ValidationInfo) -> str:
    """A spectrum config value: a built-in name (``"am0"``) as is, else a CSV path resolved
    relative to the config file and checked to exist (for field validators)."""
    from sunsim.core.spectrum import BUILTIN_SPECTRA

    if value in BUILTIN_SPECTRA:
        return value
    return str(resolve_path(value, info, "spectrum"))


def _key(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _message(err: dict[str, Any], model: type[BaseModel]) -> str:
    kind = err["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    msg = str(err["msg"])
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix) :]
    if "input" in err and kind not in ("value_error", "assertion_error") and not isinstance(err["input"], dict):
        msg += f" (got {err['input']!r})"
    return msg


def errors_from_validation(exc: ValidationError, model: type[BaseModel]) -> list[tuple[str, str]]:
    """Turn a pydantic ``ValidationError`` into ``(dotted key, message)`` pairs."""
    problems = []
    for err in exc.errors(include_url=False):
        loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-")))
        problems.append((_key(loc), _message(err, model)))
    return problems


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or a syntax error becomes a :class:`ConfigError`."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(path, [("", "file not found")])
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(path, [("", f"not valid TOML: {exc}")]) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(path, [("", f"not UTF-8 text: {exc}")]) from None


def validate(model: type[M], data: dict[str, Any], file: str | Path | None, **context: Any) -> M:
    """Validate ``data`` into ``model``; problems become one :class:`ConfigError` naming ``file``.

    ``context`` is passed to validators (``base_dir`` defaults to the file's directory).
    """
    if file is not None:
        context.setdefault("base_dir", Path(file).resolve().parent)
    try:
        return model.model_validate(data, context=context)
    except ValidationError as exc:
        raise ConfigError(file, errors_from_validation(exc, model)) from None


def load_config(model: type[M], path: str | Path, **context: Any) -> M:
    """Read the TOML file at ``path`` and validate it into ``model``."""
    return validate(model, read_toml(path), path, **context)
