"""Where sunsim's shipped data lives: the Sun-E scenes, lens models, sensors and validation targets.

One lookup for every stage (:func:`data_dir`), in this order:

1. an explicit root: :func:`set_data_root` (the CLI's ``--data DIR``) or ``$SUNSIM_DATA``;
2. the copy installed with the package (``sunsim/_data/``, found with ``importlib.resources``;
   a wheel or ``pip install .`` puts it there, see ``setup.py``);
3. the source checkout the package runs from (the repository's top-level ``scenes/``,
   ``lens_models/``, ``sensors/``, ``validation/``: an editable install or a plain checkout).

A root holds the four folders side by side, so that a scene's relative ``../lens_models/...``
references resolve in all three.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from sunsim.core.errors import SunsimError

KINDS = ("scenes", "lens_models", "sensors", "validation")
"""The data folders a root holds."""
ENV = "SUNSIM_DATA"
_explicit: Path | None = None


def set_data_root(path: str | Path | None) -> None:
    """Use ``path`` (a folder holding scenes/, lens_models/, sensors/, validation/) as the data
    root; None goes back to the default lookup. A folder without any of them is a SunsimError."""
    global _explicit
    if path is None:
        _explicit = None
        return
    root = Path(path).expanduser()
    if not any((root / k).is_dir() for k in KINDS):
        raise SunsimError(f"--data {path}: not a sunsim data folder (no {', '.join(KINDS)} inside)")
    _explicit = root


def _installed() -> Path | None:
    try:
        root = resources.files("sunsim") / "_data"
    except (ModuleNotFoundError, TypeError):
        return None
    return Path(str(root)) if root.is_dir() else None


def _checkout() -> Path | None:
    root = Path(__file__).resolve().parents[2]
    return root if (root / "scenes").is_dir() and (root / "pyproject.toml").is_file() else None


def data_root() -> Path:
    """The data root in use (see the module docstring); SunsimError when none is found."""
    if _explicit is not None:
        return _explicit
    env = os.environ.get(ENV)
    if env:
        root = Path(env).expanduser()
        if not any((root / k).is_dir() for k in KINDS):
            raise SunsimError(f"${ENV}={env}: not a sunsim data folder (no {', '.join(KINDS)} inside)")
        return root
    for root in (_installed(), _checkout()):
        if root is not None:
            return root
    raise SunsimError("sunsim's data files (scenes, lens models, sensors, validation) are not installed; "
                      f"reinstall the package or point --data / ${ENV} at a folder holding them")


def data_dir(kind: str) -> Path:
    """The folder of one kind of shipped data (one of :data:`KINDS`)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return data_root() / kind


def data_file(kind: str, name: str) -> Path:
    """A shipped file, e.g. ``data_file("validation", "tolerances.toml")``; SunsimError if missing."""
    path = data_dir(kind) / name
    if not path.is_file():
        raise SunsimError(f"{path}: shipped data file not found (data root {data_root()})")
    return path


def find_config(name: str | Path, kind: str = "scenes") -> Path:
    """A config file given by path, or by the name of a shipped one (``sun-e-01`` or
    ``sun-e-01.toml`` for a scene; ``sun-e-40mm`` with ``kind="lens_models"``, ...).

    An existing path wins; otherwise a bare name (no folder part) is looked up in
    :func:`data_dir`. Returns the path unchanged when neither exists (the loader then reports it).
    """
    path = Path(name)
    if path.exists() or len(path.parts) != 1:
        return path
    try:
        folder = data_dir(kind)
    except SunsimError:
        return path
    for candidate in (folder / path.name, folder / f"{path.name}.toml"):
        if candidate.is_file():
            return candidate
    return path


def shipped_names(kind: str = "scenes") -> list[str]:
    """Names of the shipped config files of one kind (without ``.toml``), sorted."""
    try:
        return sorted(p.stem for p in data_dir(kind).glob("*.toml"))
    except SunsimError:
        return []
