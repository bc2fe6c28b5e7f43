"""Shared fixtures of the tracer tests: the default lens, trace lenses, a low-resolution renderer."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from sunsim_testpaths import REPO, scene_path  # noqa: E402

LENS = REPO / "lens_models" / "sun-e-40mm.toml"


@pytest.fixture(scope="session")
def lens():
    """The default Sun-E 40 mm lens model."""
    from sunsim.optics import load_lens

    return load_lens(LENS)


@pytest.fixture(scope="session")
def trace_lens_f5(lens):
    """The default lens at f/5, one band at the design wavelength."""
    from sunsim.optics.trace import Bands, TraceLens

    return TraceLens.from_lens(lens, lens.stop_radius_for(5.0), Bands.single(lens.design_wavelength_nm))


@pytest.fixture(scope="session")
def scene4():
    """Sun-E scene 4 (center alignment, f/8)."""
    import sunsim

    return sunsim.load_scene(scene_path(4))


@pytest.fixture(scope="session")
def preview_renderer(scene4):
    """A quarter-resolution (320 × 180) renderer of scene 4 with reduced sampling."""
    from sunsim.optics.render import Renderer
    from sunsim.optics.trace import Quality

    return Renderer(scene4, 0.25, quality=Quality(probe_size=16, refine=4, max_rays=1024), keyframe_spacing_deg=0.25)

