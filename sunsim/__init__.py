"""sunsim: a physics-based event-camera simulator with stray-light modelling for sun sensing.

The pipeline runs one way: scene → optics → events → io → benchmarks / validation. The scripting
API mirrors the CLI::

    import sunsim
    scene = sunsim.load_scene("scenes/sun-e-01.toml")
    gt = sunsim.telemetry(scene)          # α, β, centroid, sun vector at 0.1 s

Importing sunsim does not import Mitsuba/Dr.Jit; :mod:`sunsim.backend` does that when a stage
needs it (after checking libLLVM).
"""

from sunsim.core.errors import ConfigError, SunsimError
from sunsim.scene import load_scene, telemetry

try:
    from importlib.metadata import PackageNotFoundError, version

    __version__ = version("sunsim")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = ["ConfigError", "SunsimError", "__version__", "load_scene", "telemetry"]
