"""Pixel-grid geometry shared by every stage."""

from __future__ import annotations

from typing import TypeVar

import numpy as np

T = TypeVar("T", float, np.ndarray)


def binned_coordinate(c: T, scale: float) -> T:
    """A pixel coordinate [px] of the full sensor on a grid binned by ``scale`` (< 1: preview).

    Pixel centres sit at integer coordinates, so pixel edges at c ± 0.5 scale about the sensor's
    corner: c' = (c + 0.5)·scale − 0.5 (the corner −0.5 stays at −0.5).
    """
    return (c + 0.5) * scale - 0.5
