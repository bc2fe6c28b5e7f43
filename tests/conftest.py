"""Shared fixtures. tests/ is put on sys.path so test modules can import ``sunsim_testpaths``."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sequences import make_sequence  # noqa: E402
from sunsim_testpaths import scene_path  # noqa: E402


@pytest.fixture(scope="session")
def scene1():
    """Scene 1, loaded once."""
    import sunsim

    return sunsim.load_scene(scene_path(1))


@pytest.fixture(scope="session")
def sequence():
    """The default synthetic sequence (2 s, 640×480, black sun, ghost)."""
    return make_sequence(ghost=True)


@pytest.fixture(scope="session")
def make():
    """The generator :func:`make_sequence`, for tests that need variants."""
    return make_sequence
