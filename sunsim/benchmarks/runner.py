"""Running the benchmark methods over an event stream: one pass, every method on the same windows.

    result = run_benchmarks(chunks, camera, telemetry, methods=("sun-e", "tfs"))
    json.dump(result.to_json(), fh)
    rich.print(result_table(result))

``chunks`` is any iterable of event arrays sorted by t (a reader yielding chunks of a large file,
or a single array in a list); it is consumed once. To control the loop (progress display,
interruption, timing apart from reading) drive a :class:`BenchmarkRunner` directly: ``feed``
each chunk, ``finish``, then ``result``; after a KeyboardInterrupt ``result`` still holds every
window processed so far.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.benchmarks.config import BenchmarkConfig
from sunsim.benchmarks.metrics import GroundTruth, Metrics, compute_metrics
from sunsim.benchmarks.scale import camera_sun_radius_px
from sunsim.benchmarks.sun_e import SunETracker
from sunsim.benchmarks.tfs import TFSTracker
from sunsim.benchmarks.track import Track, TrackBuilder, Tracker
from sunsim.events.stream.windows import Window, Windower
from sunsim.scene.camera import CameraModel

TRACKERS: dict[str, Callable[[CameraModel, BenchmarkConfig], Tracker]] = {
    "sun-e": lambda cam, cfg: SunETracker(
        cam.width, cam.height, cfg.sun_e, camera_sun_radius_px(cam, cfg.sun_e.sun_angular_radius_deg)
    ),
    "tfs": lambda cam, cfg: TFSTracker(cam.width, cam.height, cfg.tfs,
                                       camera_sun_radius_px(cam, cfg.sun_e.sun_angular_radius_deg)),
}
"""Registered methods by name (the CLI's ``--method``; ``all`` means every one)."""


def resolve_methods(methods: str | Sequence[str]) -> list[str]:
    """Method names from ``"all"``, one name or a list; raises ValueError for an unknown name."""
    names = [methods] if isinstance(methods, str) else list(methods)
    if "all" in names:
        return list(TRACKERS)
    unknown = [n for n in names if n not in TRACKERS]
    if unknown or not names:
        raise ValueError(f"unknown method {', '.join(unknown) or '(none)'}; choose from {', '.join(TRACKERS)} or all")
    return list(dict.fromkeys(names))


@dataclass(frozen=True)
class MethodResult:
    """One method's track, metrics and processing time [s] (its own per-window work only)."""

    name: str
    track: Track
    metrics: Metrics
    wall_s: float


@dataclass(frozen=True)
class BenchmarkResult:
    """Everything one benchmark run produced; see :meth:`to_json` and :meth:`table`."""

    methods: dict[str, MethodResult]
    config: BenchmarkConfig
    camera: CameraModel
    truth: GroundTruth | None
    n_events: int
    stream_duration_s: float
    """Time span of the processed windows [s]."""
    windowing_s: float
    """Time spent reading chunks and splitting them into windows [s] (shared by all methods)."""
    interrupted: bool = False
    sun_radius_px: float = float("nan")
    """R [px], the radius of the Sun's image from K: the unit of the methods' lengths."""

    def timing(self, name: str | None = None) -> dict[str, float | None]:
        """Wall time [s] of method ``name`` (None: all methods together) plus the shared windowing,
        events per second and × real time (stream time / wall time)."""
        own = [self.methods[name]] if name is not None else list(self.methods.values())
        wall = self.windowing_s + sum(r.wall_s for r in own)
        return {
            "wall_s": wall,
            "events_per_s": self.n_events / wall if wall > 0 else None,
            "realtime_factor": self.stream_duration_s / wall if wall > 0 else None,
        }

    def to_json(self, include_track: bool = True) -> dict[str, Any]:
        """JSON-serialisable dict: run info, config, and per method metrics, timing and track
        records {t [s], detected, x, y, r [px]} (None for a missing value)."""
        out: dict[str, Any] = {
            "window_s": self.config.window,
            "n_events": self.n_events,
            "stream_duration_s": self.stream_duration_s,
            "telemetry": self.truth is not None,
            "interrupted": self.interrupted,
            "units": {"t": "s", "x": "px", "y": "px", "r": "px", "angles": "deg",
                      "sensor_px": "full-resolution IMX636 pixels (4.86 µm)"},
            "sun_radius_px": self.sun_radius_px,
            "config": self.config.model_dump(mode="json"),
            "timing_all": self.timing(),
            "methods": {},
        }
        for name, res in self.methods.items():
            entry: dict[str, Any] = {"metrics": res.metrics.to_dict(), "timing": self.timing(name)}
            if include_track:
                entry["track"] = res.track.records()
            out["methods"][name] = entry
        return out

    def figure(self, path: str | Path, title: str = "") -> Path:
        """Save a PNG of estimated vs true centroid over time (see :mod:`sunsim.benchmarks.figures`)."""
        from sunsim.benchmarks.figures import plot_tracks

        return plot_tracks([r.track for r in self.methods.values()], self.truth, path, title)


class BenchmarkRunner:
    """Drives the trackers of ``methods`` window by window over chunks pushed with :meth:`feed`.

    State is explicit and kept between calls, so a run can be stopped at any point and
    :meth:`result` still covers every window processed so far.
    """

    def __init__(self, camera: CameraModel, methods: str | Sequence[str] = "all", config: BenchmarkConfig | None = None,
                 start_us: int = 0):
        self.camera = camera
        self.config = config or BenchmarkConfig()
        self.methods = resolve_methods(methods)
        self.n_events = 0
        self.windowing_s = 0.0
        """Time spent splitting chunks into windows [s]."""
        self.wall_s = {n: 0.0 for n in self.methods}
        """Time spent in each tracker [s]."""
        self.sun_radius_px = camera_sun_radius_px(camera, self.config.sun_e.sun_angular_radius_deg)
        """R [px], the radius of the Sun's image (from K)."""
        self._windower = Windower(self.config.window_us, start_us)
        self._trackers = {n: TRACKERS[n](camera, self.config) for n in self.methods}
        self._builders: dict[str, TrackBuilder] = {}

    def process(self, window: Window) -> None:
        """Run every tracker on one window (windows must come in order, without gaps)."""
        if not self._builders:
            t0 = window.t_start_us * 1e-6
            self._builders = {n: TrackBuilder(n, t0, self.config.window) for n in self.methods}
        estimates = {}
        for name, tracker in self._trackers.items():
            start = time.perf_counter()
            estimates[name] = tracker.step(window)
            self.wall_s[name] += time.perf_counter() - start
        for name, est in estimates.items():
            self._builders[name].append(*est)
        self.n_events += int(window.events.size)

    def _process_all(self, windows: list[Window], progress: Callable[[int, float], None] | None) -> None:
        for window in windows:
            self.process(window)
            if progress is not None:
                progress(self.n_events, window.t_end_us * 1e-6)

    def feed(self, chunk: np.ndarray, progress: Callable[[int, float], None] | None = None) -> None:
        """Process the windows that ``chunk`` (sorted by t [µs]) completes; ``progress(n_events,
        t_s)`` is called after each."""
        start = time.perf_counter()
        windows = self._windower.push(chunk)
        self.windowing_s += time.perf_counter() - start
        self._process_all(windows, progress)

    def finish(self, progress: Callable[[int, float], None] | None = None) -> None:
        """Process the last, still open window (call once after the last chunk)."""
        last = self._windower.flush()
        self._process_all([] if last is None else [last], progress)

    def run(self, chunks: Iterable[np.ndarray], progress: Callable[[int, float], None] | None = None) -> None:
        """Feed a whole stream of chunks, then finish. A KeyboardInterrupt propagates; the windows
        done so far are kept."""
        for chunk in chunks:
            self.feed(chunk, progress)
        self.finish(progress)

    def result(self, telemetry: Any | None = None, interrupted: bool = False) -> BenchmarkResult:
        """Tracks and metrics of the windows processed so far; ``telemetry`` as for
        :func:`~sunsim.benchmarks.metrics.compute_metrics` (None: metrics unavailable)."""
        truth = None if telemetry is None else GroundTruth.from_telemetry(telemetry)
        n = min((len(b.detected) for b in self._builders.values()), default=0)
        out = {}
        for name in self.methods:
            builder = self._builders.get(name) or TrackBuilder(name, 0.0, self.config.window)
            for col in (builder.detected, builder.x, builder.y, builder.r):
                del col[n:]  # an interrupt may have cut a window short for the later methods
            track = builder.build(self.camera)
            metrics = compute_metrics(track, truth, self.camera, beta=self.config.beta, sun_radius_px=self.sun_radius_px)
            out[name] = MethodResult(name, track, metrics, self.wall_s[name])
        return BenchmarkResult(
            methods=out,
            config=self.config,
            camera=self.camera,
            truth=truth,
            n_events=self.n_events,
            stream_duration_s=n * self.config.window,
            windowing_s=self.windowing_s,
            interrupted=interrupted,
            sun_radius_px=self.sun_radius_px,
        )


def run_benchmarks(
    event_chunks: Iterable[np.ndarray] | np.ndarray,
    camera: CameraModel,
    telemetry: Any | None = None,
    methods: str | Sequence[str] = "all",
    config: BenchmarkConfig | None = None,
    progress: Callable[[int, float], None] | None = None,
    start_us: int = 0,
) -> BenchmarkResult:
    """Run the methods (``"sun-e"``, ``"tfs"`` or ``"all"``) over an event stream in one pass.

    Windows are aligned to ``start_us`` [µs] (default 0: the recording's time origin); events
    before it are ignored.

    ``event_chunks``: an event array, or an iterable of event arrays sorted by t [µs];
    ``telemetry``: a Telemetry, a mapping of telemetry columns (t [s], x, y [px], alpha, beta
    [deg], on_sensor, optionally sun_x/y/z) or None (metrics then unavailable);
    ``progress(n_events, t_s)`` is called after every window.
    """
    if isinstance(event_chunks, np.ndarray):
        event_chunks = [event_chunks]
    runner = BenchmarkRunner(camera, methods, config, start_us)
    runner.run(event_chunks, progress)
    return runner.result(telemetry)
