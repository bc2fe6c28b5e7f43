"""The forward tracer and the ray-grid renderer of the lens (Dr.Jit; llvm by default, cuda when the backend chose it).

Light from the sun simulator is traced analytically through the lens's spherical surfaces, one
sequential path at a time — the direct path and every two-reflection ghost — with refraction,
Fresnel/coating weights and clipping by apertures and barrel; light that meets the barrel wall
is scattered towards the sensor. Modules, in pipeline order:

* :mod:`~sunsim.optics.trace.bands` — wavelength bands and their share of the sun's irradiance;
* :mod:`~sunsim.optics.trace.lens_data` — :class:`TraceLens`, the lens as arrays and tables;
* :mod:`~sunsim.optics.trace.paths` — the paths as event lists;
* :mod:`~sunsim.optics.trace.sampling` — sun directions, disk strips, ray lattices;
* :mod:`~sunsim.optics.trace.kernel` — the Dr.Jit tracer;
* :mod:`~sunsim.optics.trace.ledger` — energy bookkeeping;
* :mod:`~sunsim.optics.trace.raster`, :mod:`~sunsim.optics.trace.convolve` — ray cells to
  images, the solar disk as a blur;
* :mod:`~sunsim.optics.trace.frame` — path images for one sun direction;
* :mod:`~sunsim.optics.trace.scatter` — barrel scatter (flare);
* :mod:`~sunsim.optics.trace.images` — path images on the sensor, shifting and adding;
* :mod:`~sunsim.optics.trace.annotate` — ghost annotations;
* :mod:`~sunsim.optics.trace.motion` — keyframes and motion between them.

:class:`sunsim.optics.render.Renderer` puts them together.
"""

from sunsim.optics.trace.bands import DEFAULT_BAND_EDGES_NM, Bands
from sunsim.optics.trace.frame import (
    PathSet,
    Quality,
    build_path_set,
    probe_paths,
    render_paths,
)
from sunsim.optics.trace.images import PathImage, SensorGrid, compose
from sunsim.optics.trace.kernel import PackedLens, PathTable, Rays, TraceResult, trace
from sunsim.optics.trace.ledger import Ledger, energy_ledger
from sunsim.optics.trace.lens_data import TraceLens
from sunsim.optics.trace.paths import (
    Mode,
    Path,
    bundle_path,
    direct_path,
    ghost_path,
    ghost_paths,
    scatter_path,
)

__all__ = [
    "DEFAULT_BAND_EDGES_NM", "Bands", "Ledger", "Mode", "PackedLens", "Path", "PathImage", "PathSet", "PathTable",
    "Quality", "Rays", "SensorGrid", "TraceLens", "TraceResult", "build_path_set", "bundle_path", "compose",
    "direct_path", "energy_ledger", "ghost_path", "ghost_paths", "probe_paths", "render_paths", "scatter_path", "trace",
]
