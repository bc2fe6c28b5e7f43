"""One run of the pipeline: scene → irradiance source → pixel model → event chunks.

:class:`Run` prepares everything a file needs before any compute — the irradiance source, the
pixel parameters, the telemetry and intrinsics in the grid's pixels, the metadata and the
config texts — and then, iterated, yields :class:`Chunk` s: time-sorted events plus the tracer's
ghost annotations at the telemetry times the run has passed (computed on the render-ahead
thread, one chunk behind). Nothing is held beyond one chunk.
Writing is a separate consumer (:func:`sunsim.pipeline.write.write`), so tests, benchmarks,
notebooks and parallel executors drive the same generator.

The run is deterministic: the same scene, window, resolution and options give the same events,
bit for bit (the seeds derive from the scene's master seed).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.core.geometry import binned_coordinate
from sunsim.events.ahead import AheadIrradiance
from sunsim.events.simulator import SimStats
from sunsim.pipeline.events import event_simulator, with_overrides
from sunsim.pipeline.options import RunOptions
from sunsim.pipeline.sources import Source, SourceContext, build_source


@dataclass(frozen=True)
class Chunk:
    """One piece of a run: ``events`` (EVENT_DTYPE, sorted by t [µs]) up to scene time
    ``t_end_s`` [s], and ``ghosts``, the ghost-annotation rows (see :func:`ghost_table`) at the
    telemetry times passed with the chunk before it (they are computed on the render-ahead thread
    while this one runs) and, in the last chunk, with it too (None when there were none or
    annotation is off). Over a run the rows are those of every telemetry time in it, in order."""

    events: np.ndarray
    t_end_s: float
    ghosts: dict[str, np.ndarray] | None = None


@dataclass
class RunStats:
    """What a run cost so far: wall time per stage [s] (``optics``: the time the run waited for
    frames; with ``render_ahead`` most rendering overlaps the pixel model; ``ghost annotations``:
    the time it waited for them), irradiance evaluations, the wall time the renderer ran
    (``optics_busy_s``, on either thread), the wall time the ghost annotations ran
    (``ghosts_busy_s``, on the render-ahead thread), and the event simulator's own counters
    (:class:`~sunsim.events.simulator.SimStats`, once it runs)."""

    stage_s: dict[str, float] = field(default_factory=lambda: {"setup": 0.0, "optics": 0.0, "ghost annotations": 0.0})
    renders: int = 0
    optics_busy_s: float = 0.0
    ghosts_busy_s: float = 0.0
    sim: SimStats = field(default_factory=SimStats)


def ghost_table(renderer: Any, times: np.ndarray) -> dict[str, np.ndarray]:
    """Ghost annotations from the tracer at ``times`` [s], one row per ghost on the sensor and time.

    ``ghost_id`` = 100·i + j for the ghost reflected at surfaces i (back) and j (forward again);
    ``relative_intensity`` = the ghost's peak irradiance / the beam irradiance at the camera.
    """
    from sunsim.optics.trace.annotate import annotate

    cols = ("t", "ghost_id", "surface_a", "surface_b", "x", "y", "radius", "relative_intensity")
    rows: dict[str, list] = {k: [] for k in cols}
    for t in times:
        # the annotations need only the placed ghost images, not the composed frame
        ghosts = [p for p in renderer.placed_at(float(t)) if p.image.kind == "ghost"]
        for a in annotate(ghosts, renderer.grid, float(renderer.rig.irradiance(float(t)))):
            i, j = int(a["i"]), int(a["j"])
            for key, value in zip(cols, (float(t), 100 * i + j, i, j, a["x_px"], a["y_px"], a["radius_px"], a["peak_relative"])):
                rows[key].append(value)
    return {k: np.asarray(v, dtype=np.int64 if k in ("ghost_id", "surface_a", "surface_b") else np.float64) for k, v in rows.items()}


def joined_ghosts(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Ghost-annotation tables (:func:`ghost_table`, non-empty list) joined in order: one table."""
    return parts[0] if len(parts) == 1 else {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def run_fingerprint(scene: Any, t_start: float, t_end: float, resolution_scale: float,
                    options: RunOptions | None = None) -> str:
    """Digest of everything a run's events depend on — the scene, lens and sensor files' texts,
    the window [``t_start``, ``t_end``] [s], the resolution scale, the seed, the options and the
    code version (:func:`sunsim.io.fingerprint.fingerprint`) — without preparing the run."""
    from sunsim.core.version import __version__
    from sunsim.io.fingerprint import fingerprint
    from sunsim.io.formats.scene_meta import scene_config_texts

    return fingerprint({"configs": scene_config_texts(scene), "t_start_s": float(t_start), "t_end_s": float(t_end),
                        "resolution_scale": float(resolution_scale), "seed": scene.seed,
                        "options": (options or RunOptions()).describe(), "sunsim_version": __version__})


def _binned(tel: Any, meta: dict[str, Any], s: float) -> tuple[Any, dict[str, Any]]:
    """Telemetry pixel columns and intrinsics in the pixels of a binned preview sensor (scale s)."""
    k = np.asarray(meta["K"], dtype=np.float64).copy()
    k[0, 0] *= s
    k[1, 1] *= s
    k[:2, 2] = binned_coordinate(k[:2, 2], s)
    meta = {**meta, "K": k, "pixel_pitch_mm": meta["pixel_pitch_mm"] / s}
    return replace(tel, x=binned_coordinate(tel.x, s), y=binned_coordinate(tel.y, s)), meta


class Run:
    """A prepared run of ``scene`` over [``start``, ``start + duration``] [s] (default: to the
    scene's end) at ``resolution_scale`` (1 = the 1280×720 IMX636; < 1 a binned preview whose
    pixels behave like real pixels at that irradiance) with ``options``.

    Iterate it once for its :class:`Chunk` s. Before that, :attr:`resolution`,
    :attr:`metadata`, :attr:`telemetry` and :attr:`configs` are what the file needs;
    :attr:`stats` accumulates the cost as it runs.
    """

    def __init__(self, scene: Any, *, start: float = 0.0, duration: float | None = None, resolution_scale: float = 1.0,
                 options: RunOptions | None = None):
        from sunsim.events.biases import pixel_params_from
        from sunsim.io.formats.scene_meta import scene_config_texts, scene_metadata
        from sunsim.scene.telemetry import sample_times, telemetry

        wall0 = time.perf_counter()
        self.scene, self.options = scene, options or RunOptions()
        self.t_start = float(start)
        self.t_end = scene.duration if duration is None else self.t_start + float(duration)
        if not 0 <= self.t_start < scene.duration:
            raise SunsimError(f"--start {start:g} s is outside the scene (0 .. {scene.duration:g} s)")
        if not self.t_start < self.t_end <= scene.duration + 1e-9:
            raise SunsimError(f"--duration must be > 0 and end by the scene's {scene.duration:g} s")
        if not 0 < float(resolution_scale) <= 1:
            raise SunsimError(f"resolution scale must be in (0, 1], got {resolution_scale}")
        self.resolution_scale = float(resolution_scale)
        self.stats = RunStats()
        opts = self.options
        from sunsim.optics.render import BACKGROUND_INTERVAL

        bg = BACKGROUND_INTERVAL if opts.background_interval is None else float(opts.background_interval)
        self.source: Source = build_source(opts.source, SourceContext(scene, self.resolution_scale, self.t_start, bg),
                                           opts.source_params)
        grid = self.source.renderer.grid
        self.resolution = (grid.width, grid.height)
        # A binned preview keeps the real pixel's photocurrent per irradiance (its pitch), so that
        # saturation (the black sun), noise and bandwidth behave as on the chip; only the sampling
        # of the image is coarser.
        pitch_m = scene.sensor.sensor.pixel_pitch * 1e-3
        params = pixel_params_from(scene.sensor.pixel, scene.bias, grid.width, grid.height, pitch_m,
                                   base_dir=Path(scene.config.camera.sensor).parent)
        if self.source.pixel_overrides:
            params = replace(params, **dict(self.source.pixel_overrides))
        self.params = with_overrides(params, opts)
        self.telemetry_times = sample_times(scene.duration, scene.config.scene.telemetry_interval)
        tel = telemetry(scene, self.telemetry_times)
        meta = scene_metadata(scene)
        meta.update(start_s=self.t_start, end_s=self.t_end, resolution_scale=self.resolution_scale,
                    **dict(self.source.metadata), **dict(opts.metadata))
        if self.resolution_scale != 1.0:
            tel, meta = _binned(tel, meta, grid.width / scene.camera.width)
        self.telemetry, self.metadata = tel, meta
        self.configs = scene_config_texts(scene)
        self._used = False
        self.stats.stage_s["setup"] = time.perf_counter() - wall0

    def fingerprint(self) -> str:
        """This run's :func:`run_fingerprint`. A partial file resumes only under the same."""
        return run_fingerprint(self.scene, self.t_start, self.t_end, self.resolution_scale, self.options)

    @property
    def renderer(self) -> Any:
        """The source's renderer (grid, rig, ghost annotations)."""
        return self.source.renderer

    def __iter__(self) -> Iterator[Chunk]:
        if self._used:
            raise SunsimError("a Run can be iterated only once; build a new one")
        self._used = True
        wall0 = time.perf_counter()
        st, opts, scene = self.stats, self.options, self.scene
        ins = scene.config.sun.instability
        ahead = AheadIrradiance(self.source.irradiance)
        sim = event_simulator(ahead, self.params, self.t_start, self.t_end, seed=scene.seed, options=opts,
                              short_term_instability=float(ins.short_term) if ins is not None else 0.0)
        st.sim = sim.stats
        st.stage_s["setup"] += time.perf_counter() - wall0  # nothing is rendered before the first chunk
        tel_times = self.telemetry_times
        inside = (tel_times[(tel_times >= self.t_start) & (tel_times <= self.t_end)] if opts.annotate_ghosts
                  else tel_times[:0])
        done, n_chunks = 0, sim.n_chunks
        asked = None  # the annotations asked at the last chunk, computed on the render-ahead thread
        try:
            for i, events in enumerate(sim.run()):
                self._account(ahead)
                t_now = min(self.t_end, self.t_start + (i + 1) * sim.chunk)
                last = i == n_chunks - 1
                k = len(inside) if last else int(np.searchsorted(inside, t_now + 1e-9, side="right"))
                ghosts = None if asked is None else self._collect(asked)
                asked = None
                if opts.annotate_ghosts and (k > done or last):
                    # queued on the renderer's own thread behind the frames asked so far (they share
                    # its state): the pixel model goes on, and the rows come with the next chunk
                    asked = ahead.call(self._annotate, inside[done:k])
                    done = k
                    if last:
                        ghosts = joined_ghosts([g for g in (ghosts, self._collect(asked)) if g is not None])
                        asked = None
                yield Chunk(events, t_now, ghosts)
        finally:
            if asked is not None:
                asked.cancel()
            ahead.close()
            self._account(ahead)

    def _annotate(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """:func:`ghost_table` at ``times``, timed (it runs on the render-ahead thread)."""
        t0 = time.perf_counter()
        try:
            return ghost_table(self.renderer, times)
        finally:
            self.stats.ghosts_busy_s += time.perf_counter() - t0

    def _collect(self, fut: Any) -> dict[str, np.ndarray]:
        """The rows of an annotation call, waiting for them if needed (the wait is the stage's time)."""
        t0 = time.perf_counter()
        try:
            return fut.result()
        finally:
            self.stats.stage_s["ghost annotations"] += time.perf_counter() - t0

    def _account(self, ahead: AheadIrradiance) -> None:
        st = self.stats
        st.stage_s["optics"], st.renders, st.optics_busy_s = ahead.wait_s, ahead.calls, ahead.busy_s


def run(scene: Any, *, start: float = 0.0, duration: float | None = None, resolution_scale: float = 1.0,
        options: RunOptions | None = None) -> Run:
    """Prepare a run of ``scene`` (see :class:`Run`); iterate the result for event chunks."""
    return Run(scene, start=start, duration=duration, resolution_scale=resolution_scale, options=options)
