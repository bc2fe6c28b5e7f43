"""Sun-sensing benchmarks: the Sun-E method (Algorithm 1) and TFS adapted to a maskless camera.

Scripting API (the CLI's ``sunsim benchmark`` is a thin layer over it)::

    from sunsim.benchmarks import BenchmarkConfig, run_benchmarks
    result = run_benchmarks(chunks, camera, telemetry, methods="all", config=BenchmarkConfig())
    result.to_json()        # metrics + track records per method
    result_table(result)    # rich table
    result.figure("out.png")

Windows and event frames come from :mod:`sunsim.events.stream`. Modules: :mod:`~.config` (parameters),
:mod:`~.circle_fit`, :mod:`~.kalman`, :mod:`~.sun_e`, :mod:`~.tfs`, :mod:`~.track`,
:mod:`~.metrics`, :mod:`~.runner`, :mod:`~.report`, :mod:`~.figures`, :mod:`~.synthetic`.
"""

from sunsim.benchmarks.circle_fit import fit_circle
from sunsim.benchmarks.config import (
    BenchmarkConfig,
    KalmanConfig,
    SunEConfig,
    TFSConfig,
    load_benchmark_config,
)
from sunsim.benchmarks.metrics import GroundTruth, Metrics, compute_metrics
from sunsim.benchmarks.report import SequenceSummary, result_table, summarize_sequences
from sunsim.benchmarks.runner import (
    TRACKERS,
    BenchmarkResult,
    BenchmarkRunner,
    MethodResult,
    run_benchmarks,
)
from sunsim.benchmarks.sun_e import SunETracker
from sunsim.benchmarks.tfs import TFSTracker
from sunsim.benchmarks.track import Estimate, Track

__all__ = [
    "TRACKERS",
    "BenchmarkConfig",
    "BenchmarkResult",
    "BenchmarkRunner",
    "Estimate",
    "GroundTruth",
    "KalmanConfig",
    "MethodResult",
    "Metrics",
    "SequenceSummary",
    "SunEConfig",
    "SunETracker",
    "TFSConfig",
    "TFSTracker",
    "result_table",
    "Track",
    "compute_metrics",
    "fit_circle",
    "load_benchmark_config",
    "run_benchmarks",
    "summarize_sequences",
]
