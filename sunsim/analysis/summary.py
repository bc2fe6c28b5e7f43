"""One streaming pass over an event sequence that fills a :class:`~sunsim.analysis.stats.Stats`.

Chunk-level accumulators (rate curve, density map, inter-event intervals) see every chunk;
window-level ones (centroid, radial profile, ghosts, flares and noise, benchmarks, snapshots)
see consecutive analysis windows of ``window`` [s] cut by :class:`sunsim.benchmarks.Windower`.
Memory is bounded by the chunk size, a few per-pixel maps and fixed numbers of time bins.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.analysis.annotations import Centroids, GhostAnnotations, SunTruth
from sunsim.analysis.background import BackgroundAccumulator
from sunsim.analysis.blocks import TimeBins
from sunsim.analysis.config import AnalysisConfig
from sunsim.analysis.ghosts import GhostAccumulator
from sunsim.analysis.iei import IntervalAccumulator, iei_edges_us
from sunsim.analysis.measures import derive_measures
from sunsim.analysis.radial import RadialAccumulator
from sunsim.analysis.sources import SourceLike, as_source, resolve_table
from sunsim.analysis.stats import Snapshot, Stats
from sunsim.benchmarks import BenchmarkConfig, BenchmarkRunner
from sunsim.events.stream.windows import Window, Windower


class _Reservoir:
    """Evenly spread non-empty analysis windows (their events): windows whose index is a
    multiple of a stride that doubles whenever more than 2·n are kept."""

    def __init__(self, n: int):
        self.n, self.stride = n, 1
        self.kept: list[tuple[int, Snapshot]] = []

    def offer(self, window: Window, centre: tuple[float, float] | None) -> None:
        """Keep ``window`` (a copy of its events, centroid [px]) if its index fits the stride."""
        if window.index % self.stride or window.events.size == 0:
            return
        self.kept.append((window.index, Snapshot(window.t_start_us, window.t_end_us, window.events.copy(), centre)))
        while len(self.kept) > 2 * self.n:
            self.stride *= 2
            self.kept = [(i, s) for i, s in self.kept if i % self.stride == 0]

    def pick(self) -> list[Snapshot]:
        """At most n kept windows, evenly spread."""
        if len(self.kept) <= self.n:
            return [s for _, s in self.kept]
        idx = np.linspace(0, len(self.kept) - 1, self.n).round().astype(int)
        return [self.kept[i][1] for i in idx]


class SequenceAnalyzer:
    """The accumulators of one sequence; :meth:`run` a stream of chunks, then :meth:`stats`."""

    def __init__(
        self,
        width: int,
        height: int,
        t_first_us: int,
        config: AnalysisConfig,
        telemetry: Any = None,
        ghosts: Any = None,
        camera: Any = None,
        benchmarks: bool = True,
        resolution_scale: float = 1.0,
    ):
        cfg = self.cfg = config
        self.resolution_scale = float(resolution_scale)
        """Binning of a preview (metadata ``resolution_scale``; 1 = the full sensor)."""
        self.width, self.height = width, height
        self.t_first = int(t_first_us)
        self.t_last = int(t_first_us)
        win = cfg.window_us
        self.start = self.t_first // win * win
        rate_us = max(1, int(round(cfg.rate_bin * 1e6)))
        self.rate = TimeBins(self.t_first // rate_us * rate_us, rate_us, cfg.rate_max_bins, (2,), np.int64)
        self.polarity = TimeBins(self.start, win, cfg.block_max_bins, (3,))
        self.density = np.zeros(2 * width * height, dtype=np.int64)
        self.iei = IntervalAccumulator(
            width,
            height,
            iei_edges_us(cfg.iei_min, cfg.iei_max, cfg.iei_bins_per_decade),
            self.start,
            win,
            cfg.block_max_bins,
        )
        self.telemetry = telemetry
        truth = SunTruth.from_table(telemetry) if telemetry is not None else None
        self.centroids = Centroids(width, height, truth)
        self.radial = RadialAccumulator(
            width, height, cfg.radial_max, cfg.radial_bin, cfg.sun_zone, self.start, win, cfg.block_max_bins
        )
        self.ghost_table = GhostAnnotations(ghosts, cfg.ghost_min_relative_intensity) if ghosts is not None else None
        self.ghosts = GhostAccumulator(
            width, height, cfg.sun_zone, cfg.ghost_margin, self.start, win, cfg.block_max_bins
        )
        self.background = BackgroundAccumulator(
            width,
            height,
            self.start,
            cfg.background_window_us,
            cfg.cell,
            cfg.sun_zone,
            cfg.far_from_sun,
            cfg.flare_sigma,
            cfg.flare_contrast,
            cfg.flare_min_cells,
            cfg.ghost_margin,
        )
        self.runner = None
        if benchmarks and camera is not None:
            self.runner = BenchmarkRunner(camera, "all", BenchmarkConfig(window=cfg.window))
        self.reservoir = _Reservoir(cfg.snapshots)
        self.windower = Windower(win, self.start)
        self.n_events = 0

    def feed(self, chunk: np.ndarray) -> None:
        """Add one chunk (EVENT_DTYPE, sorted by t [µs], after the previous chunk)."""
        if chunk.size == 0:
            return
        windows = self.windower.push(chunk)  # checks the order first
        t = chunk["t"]
        self.t_last = int(t[-1])
        self.n_events += int(chunk.size)
        self.rate.add_counts(t, chunk["p"])
        lin = (chunk["p"].astype(np.int64) * self.height + chunk["y"]) * self.width + chunk["x"]
        self.density += np.bincount(lin, minlength=self.density.size)
        self.iei.add(chunk)
        for w in windows:
            self._window(w, final=False)

    def finish(self) -> None:
        """Process the last, open window (call once after the last chunk)."""
        last = self.windower.flush()
        if last is not None:
            self._window(last, final=True)
        self.background.finish()

    def run(self, chunks, progress: Callable[[int], None] | None = None) -> None:
        """Feed every chunk of an iterable, then finish; ``progress(n_events)`` after each chunk."""
        for chunk in chunks:
            self.feed(chunk)
            if progress is not None:
                progress(self.n_events)
        self.finish()

    def _window(self, w: Window, final: bool) -> None:
        ev = w.events
        lo = max(w.t_start_us, self.t_first)
        hi = self.t_last if final else w.t_end_us
        dur = max(hi - lo, 0) * 1e-6
        tc = (w.t_start_us + w.t_end_us) // 2
        n_on = int(np.count_nonzero(ev["p"] == 1)) if ev.size else 0
        self.polarity.add(w.t_start_us, np.array([n_on, ev.size - n_on, dur]))
        centre = self.centroids.locate(w)
        cx = cy = None
        if centre is not None:
            cx, cy = self.centroids.per_event(w, centre)
            self.radial.add(ev, cx, cy, centre, dur, tc)
        ghosts = self.ghost_table.at(tc) if self.ghost_table is not None else []
        self.ghosts.add(ev, ghosts, centre, cx, cy, dur, tc)
        self.background.add(ev, w.t_start_us, dur, centre, ghosts)
        if self.runner is not None:
            self.runner.process(w)
        self.reservoir.offer(w, centre)

    def stats(self, label: str, path: str | None = None, fmt: str = "?") -> Stats:
        """The finished statistics (call after :meth:`finish`)."""
        st = Stats(
            label=label,
            values={},
            path=path,
            format=fmt,
            resolution=(self.width, self.height),
            n_events=self.n_events,
            t_first_us=self.t_first,
            t_last_us=self.t_last,
            centroid_source=self.centroids.kind if self.radial.windows else "none",
            ghost_annotations=len(self.ghost_table) if self.ghost_table is not None else 0,
        )
        st.rate = self.rate
        st.radial = self.radial.profile()
        st.iei = (
            self.iei.edges,
            self.iei.bins.values().sum(axis=0) if self.iei.bins.n_used else np.zeros(self.iei.edges.size - 1),
        )
        st.density = self.density.reshape(2, self.height, self.width)
        st.flare_windows = self.background.table()
        st.flare_regions = self.background.region_table()
        st.flare_hot_maps = self.background.hot_maps
        c = self.centroids
        st.track = (np.asarray(c.track_t), np.asarray(c.track_x), np.asarray(c.track_y))
        st.snapshots = self.reservoir.pick()
        if self.runner is not None:
            try:
                st.benchmark = self.runner.result(self.telemetry)
            except ValueError as exc:  # telemetry without α, β, on_sensor: metrics need them
                st.benchmark = self.runner.result(None)
                st.notes.append(f"benchmark metrics without telemetry: {exc}")
        st.values = derive_measures(self, st)
        return st


def summarize(
    source: SourceLike,
    label: str | None = None,
    telemetry: Any = None,
    ghosts: Any = None,
    config: AnalysisConfig | None = None,
    benchmarks: bool = True,
    chunk_size: int = 1_000_000,
    resolution: tuple[int, int] | None = None,
    progress: Callable[[int], None] | None = None,
) -> Stats:
    """Statistics of one event sequence in one streaming pass.

    ``source``: a path (any format :func:`sunsim.io.formats.open_events` reads), an opened
    EventSource, or an EVENT_DTYPE array (t [µs], sorted; ``resolution`` (width, height) [px]).
    ``telemetry``: columns t [s], x, y [px], on_sensor (+ alpha, beta [deg] for benchmark
    metrics) as a mapping, a Telemetry, or a telemetry CSV path; None: the file's own table if it
    has one, else the centroid is estimated by the Sun-E tracker; False: never telemetry.
    ``ghosts``: ghost annotations (t [s], ghost_id, x, y, radius [px]); None: the file's own.
    ``benchmarks``: also run the Sun-E and TFS benchmarks (camera from the file's K, else
    ``config.focal_length_mm`` and ``config.pixel_pitch_mm``). ``chunk_size`` [events].
    Raises SunsimError for unreadable input and ValueError for unsorted events.
    """
    from sunsim.io.formats.scene_meta import camera_from_metadata, sunsim_fields

    cfg = config or AnalysisConfig()
    src = as_source(source, resolution)
    tel = resolve_table(telemetry, src, "telemetry")
    gh = resolve_table(ghosts, src, "ghosts")
    width, height = src.resolution
    scale = float(sunsim_fields(src.metadata).get("resolution_scale", 1.0) or 1.0)
    name = label or (Path(str(src.path)).stem if src.path else "sequence")
    chunks = src.chunks(chunk_size)
    first = next((c for c in chunks if c.size), None)
    camera = camera_from_metadata(src.metadata or {}, (width, height), cfg.focal_length_mm, cfg.pixel_pitch_mm)[0]
    if first is None:
        an = SequenceAnalyzer(width, height, 0, cfg, tel, gh, camera, benchmarks=False, resolution_scale=scale)
        an.finish()
        st = an.stats(name, str(src.path), src.format)
        st.notes.append("no events")
        return st
    an = SequenceAnalyzer(width, height, int(first["t"][0]), cfg, tel, gh, camera, benchmarks, resolution_scale=scale)

    def stream():
        yield first
        yield from chunks

    an.run(stream(), progress)
    return an.stats(name, str(src.path), src.format)
