"""sunsim: a physics-based event-camera simulator with stray-light modelling for sun sensing.

The pipeline runs one way: scene → optics → events → io → benchmarks / analysis / validation.
The scripting API mirrors the CLI::

    import sunsim
    scene = sunsim.load_scene("scenes/sun-e-01.toml")
    gt = sunsim.telemetry(scene)                    # α, β, centroid, sun vector at 0.1 s
    frame = sunsim.render(scene, 29.5)              # W/m² on the sensor: direct + ghosts + flare
    sunsim.simulate(scene, "s.h5", start=29, duration=1, resolution_scale=0.25)
    events = sunsim.read_events("s.h5")             # any supported format → EVENT_DTYPE array
    result = sunsim.benchmark("s.h5")               # the Sun-E method and TFS, the paper's metrics
    comparison = sunsim.validate("real.h5", "s.h5") # statistic by statistic, the first is the reference

Importing sunsim loads the configs and the scene stage only; the other stages (and
Mitsuba/Dr.Jit, after the libLLVM check of :mod:`sunsim.backend`) load when one of these
functions is first used.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from sunsim.core.errors import ConfigError, SunsimError
from sunsim.core.version import __version__
from sunsim.scene import load_scene, telemetry

if TYPE_CHECKING:
    import numpy as np

    from sunsim.benchmarks.runner import BenchmarkResult
    from sunsim.optics.render import RenderResult
    from sunsim.scene.loader import Scene
    from sunsim.validation.compare import Comparison


def render(scene: Scene, t: float, *, resolution_scale: float = 1.0, **settings: Any) -> RenderResult:
    """The sensor irradiance [W/m²] of ``scene`` at scene time ``t`` [s]: ``irradiance``, its
    parts ``direct``, ``ghosts``, ``scatter`` and the tracer's ``ghost_annotations``.
    ``settings``: fields of :class:`~sunsim.optics.render.RenderOptions` (e.g. ``f_number=8``)."""
    from sunsim.optics.render import Renderer

    return Renderer(scene, resolution_scale, **settings).irradiance_at(float(t))


def read_events(path: str | Path) -> np.ndarray:
    """All events of a file in any supported format, as one EVENT_DTYPE array (x, y, t [µs], p)."""
    from sunsim.io.formats import open_events

    return open_events(path).read()


def benchmark(path: str | Path, *, methods: str = "all", window: str | float = "10 ms", **kwargs: Any) -> BenchmarkResult:
    """Run the Sun-E method and/or TFS (``methods``: ``sun-e``, ``tfs``, ``all``) on an event
    file with windows of ``window`` (e.g. ``"10 ms"``); intrinsics, telemetry and the time
    origin come from the file (see :func:`sunsim.benchmarks.files.benchmark_file`, which takes
    ``kwargs``)."""
    from sunsim.benchmarks import BenchmarkConfig
    from sunsim.benchmarks.files import benchmark_file

    config = kwargs.pop("config", None) or BenchmarkConfig()
    return benchmark_file(path, methods=methods, config=config.with_window(window), **kwargs).result


def validate(reference: Any, *others: Any, report: str | Path | None = None, **kwargs: Any) -> Comparison:
    """Compare sequences statistic by statistic against ``reference`` (paths in any format or
    event arrays); ``report``: also write the HTML report into that folder. ``kwargs`` go to
    :func:`sunsim.validation.compare`."""
    from sunsim.validation import compare, write_report

    comparison = compare([reference, *others], **kwargs)
    if report is not None:
        write_report(comparison, report)
    return comparison


_LAZY = {"simulate": "sunsim.pipeline", "run": "sunsim.pipeline", "RunOptions": "sunsim.pipeline",
         "events_from_frames": "sunsim.pipeline.frames"}
"""Names served from the pipeline on first use (``sunsim.pipeline.simulate`` etc. themselves),
so that importing sunsim does not load the pixel model and the renderer."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sunsim' has no attribute {name!r}")


__all__ = ["ConfigError", "RunOptions", "SunsimError", "__version__", "benchmark", "events_from_frames", "load_scene",
           "read_events", "render", "run", "simulate", "telemetry", "validate"]
