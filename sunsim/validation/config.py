"""How much two sequences may differ: :class:`Tolerances`, a typed config (TOML, validated into a
frozen :class:`~sunsim.config.base.StrictModel`) giving, per statistic, the allowed difference
between a sequence and the reference and, per whole-stream distance, its largest passing value.
The shipped defaults are ``validation/tolerances.toml`` (:func:`load_tolerances` with no path).
How each statistic is measured is :class:`sunsim.analysis.config.AnalysisConfig`.

A statistic passes when ``|value − reference| ≤ max(abs, rel·|reference|) + sigma·σ``, with
σ = √(σ_ref² + σ_value²) the combined uncertainty of the two measurements (0 where unknown).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from sunsim.config.base import StrictModel, load_config

def _validation_dir() -> Path:
    from sunsim.core.data import data_dir

    return data_dir("validation")


VALIDATION_DIR = _validation_dir()
"""The shipped ``validation/`` folder (installed package data, or the checkout's; see
:mod:`sunsim.core.data`): tolerances and the Sun-E targets. Loaders look it up again when
called, so that ``--data DIR`` set after import is honoured."""
DEFAULT_TOLERANCES = VALIDATION_DIR / "tolerances.toml"
"""The default tolerances file."""


class Tolerance(StrictModel):
    """Allowed difference of one statistic: ``max(abs, rel·|reference|) + sigma·σ``."""

    rel: float = Field(default=0.0, ge=0)
    """Relative part, as a fraction of the reference value."""
    abs: float = Field(default=0.0, ge=0)
    """Absolute part, in the statistic's unit."""
    sigma: float = Field(default=0.0, ge=0)
    """Multiple of the combined uncertainty σ added to the allowance."""
    required: bool = True
    """False: shown, but its failure does not fail the comparison."""


class DistanceTolerance(StrictModel):
    """Largest passing value of one whole-stream distance."""

    max: float = Field(ge=0)
    required: bool = True


class Tolerances(StrictModel):
    """Per-statistic and per-distance tolerances (see the module docstring)."""

    statistics: dict[str, Tolerance] = {}
    distances: dict[str, DistanceTolerance] = {}


def load_tolerances(path: str | Path | None = None) -> Tolerances:
    """Read tolerances from ``path`` (None: the shipped ``validation/tolerances.toml``);
    problems raise :class:`~sunsim.core.errors.ConfigError`."""
    return load_config(Tolerances, _validation_dir() / "tolerances.toml" if path is None else path)
