"""The pipeline: scene → irradiance source → IMX636 pixel model → event chunks → file.

Scripting API::

    from sunsim.pipeline import RunOptions, run, simulate, write
    r = run(scene, start=29, duration=1, resolution_scale=0.25)     # prepared, nothing computed
    for chunk in r:                     # Chunk: events (EVENT_DTYPE), t_end_s, ghost annotations
        ...
    summary = simulate(scene, "scene.h5", start=29, duration=1, resolution_scale=0.25,
                       options=RunOptions(source="no-scatter"))    # = write(run(...), path)

Modules: :mod:`~.options` (:class:`RunOptions`, the static-tolerance defaults),
:mod:`~.sources` (irradiance sources by name), :mod:`~.events` (the pixel-model stage shared with
frames given by the user), :mod:`~.run` (:class:`Run`, :class:`Chunk`), :mod:`~.write` (the
HDF5 consumer, :class:`SimulationSummary`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sunsim.pipeline.options import RIPPLE_MARGIN, STATIC_TOLERANCE, RunOptions, default_static_tolerance
from sunsim.pipeline.run import Chunk, Run, RunStats, ghost_table, run
from sunsim.pipeline.sources import (Source, SourceContext, build_source, register_source,
                                     source_names)
from sunsim.pipeline.write import Progress, SimulationSummary, write


def simulate(scene: Any, path: str | Path, *, start: float = 0.0, duration: float | None = None,
             resolution_scale: float = 1.0, options: RunOptions | None = None, resume: bool = False,
             progress: Progress | None = None) -> SimulationSummary:
    """Simulate ``scene`` from ``start`` for ``duration`` seconds (default: to the end) into
    ``path`` (sunsim HDF5): ``write(run(scene, …), path, resume=…, progress=…)``.

    ``resolution_scale`` < 1 simulates a binned preview (e.g. 0.25: 320×180 samples of the
    irradiance, each pixel behaving like one real IMX636 pixel at that irradiance), for tests
    and quick looks; 1 is the real 1280×720 IMX636. ``options`` (:class:`RunOptions`) chooses
    the irradiance source, pixel overrides and the accuracy settings (default: the full physics
    at the documented tolerances; ``RunOptions.exact()`` the exact pipeline)."""
    r = run(scene, start=start, duration=duration, resolution_scale=resolution_scale, options=options)
    return write(r, path, resume=resume, progress=progress)


__all__ = ["RIPPLE_MARGIN", "STATIC_TOLERANCE", "Chunk", "Progress", "Run", "RunOptions", "RunStats",
           "SimulationSummary", "Source", "SourceContext", "build_source", "default_static_tolerance", "ghost_table",
           "register_source", "run", "simulate", "source_names", "write"]
