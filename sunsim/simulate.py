"""The whole pipeline for one scene: scene → optics → events → HDF5 file.

``simulate(scene, path)`` renders the sensor irradiance along the scene's sun path
(:class:`sunsim.optics.render.Renderer`), runs the IMX636 pixel model over it with adaptive time
steps (:class:`sunsim.events.simulator.EventSimulator`) and streams the events into a Sun-E-layout
HDF5 file (:class:`sunsim.io.events_h5.EventWriter`) with the scene metadata, the 0.1 s telemetry,
the ghost annotations from the tracer and the full configs. Nothing is held in memory beyond one
chunk of events; the file appears atomically when the run completes.

An interrupted run leaves its committed chunks in a partial file; ``resume=True`` re-runs the
(deterministic) simulation and the writer skips the events it already has, so the result is
identical to an uninterrupted run, without lost or duplicated events. (The pixel state is not
checkpointed, so a resumed run costs as much compute as a fresh one; what it saves is the work
of rewriting — and it guarantees the identical file.)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.scene.loader import Scene

STATIC_TOLERANCE = 0.01
"""Default fast-path static tolerance of :func:`simulate`, as a fraction of the smaller nominal
contrast threshold (0.01 × 0.22 ln = 2.2e-3 relative input change with the default biases; see
:class:`sunsim.events.model.PixelArray`). A pixel whose input changed by less keeps its held
input until the change accumulates past it (the comparison is always against the held value, so
slow drifts still fire, late by at most 2·tolerance / |ds/dt|, ≈ 2 % of the pixel's event
interval; see :mod:`sunsim.events.simulator`). Entering or leaving saturation is never deferred. It keeps the
slow ghost drift (far below threshold) from forcing an update of every pixel at every step;
:func:`default_static_tolerance` raises it above the lamp ripple (:data:`RIPPLE_MARGIN`)."""

RIPPLE_MARGIN = 1.25
"""The default static tolerance is at least this × the lamp's peak-to-peak short-term ripple
(2 × STI, relative), so that the sub-threshold ripple alone never forces a pixel update: far
below the 0.22 ln threshold it makes no events itself (the noise model does not couple to it),
and following it would touch every lit pixel every few frames. With the Sun-E scenes' 0.3 % STI
the tolerance is 7.5e-3 (3.4 % of the threshold): crossings of the deferred input are late by at
most 2·tolerance / |ds/dt|, 7 % of a pixel's event interval (10 µs on the sun's rim)."""

Progress = Callable[[float, int], None]
"""progress(simulated time [s] since the start of the run, events so far)."""


@dataclass
class SimulationSummary:
    """What a run produced and what it cost (times in s)."""

    path: Path
    t_start: float
    t_end: float
    n_events: int
    n_on: int
    wall_s: float
    stage_s: dict[str, float] = field(default_factory=dict)
    steps: int = 0
    renders: int = 0
    rejected: int = 0
    """Proposed steps rejected and retried shorter (each cost one render)."""
    pixels_updated: int = 0
    """Pixel updates summed over steps."""
    segments_flagged: int = 0
    """Changed 64-pixel row segments summed over steps (fast path)."""
    n_pixels: int = 0
    n_segments: int = 0

    @property
    def mean_rate_ev_s(self) -> float:
        """Mean event rate over the simulated interval [events/s]."""
        return self.n_events / max(self.t_end - self.t_start, 1e-12)

    @property
    def realtime_ratio(self) -> float:
        """Wall time / simulated time (≤ 1 is faster than real time)."""
        return self.wall_s / max(self.t_end - self.t_start, 1e-12)


class _TimedIrradiance:
    """Wraps an irradiance(t) callable (default: the renderer's total) and accounts its time."""

    def __init__(self, source: Callable[[float], np.ndarray]):
        self.source = source
        self.seconds = 0.0
        self.calls = 0

    def __call__(self, t: float) -> np.ndarray:
        t0 = time.perf_counter()
        out = self.source(t)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out


def _binned(tel: Any, meta: dict[str, Any], s: float) -> tuple[Any, dict[str, Any]]:
    """Telemetry pixel columns and intrinsics in the pixels of a binned preview sensor (scale s)."""
    from dataclasses import replace

    k = np.asarray(meta["K"], dtype=np.float64).copy()
    k[0, 0] *= s
    k[1, 1] *= s
    k[:2, 2] = (k[:2, 2] + 0.5) * s - 0.5
    meta = {**meta, "K": k, "pixel_pitch_mm": meta["pixel_pitch_mm"] / s}
    return replace(tel, x=(tel.x + 0.5) * s - 0.5, y=(tel.y + 0.5) * s - 0.5), meta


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
        ghosts = [p for p in renderer.placed_at(float(t)) if p[0].kind == "ghost"]
        for a in annotate(ghosts, renderer.grid, float(renderer.rig.irradiance(float(t)))):
            i, j = int(a["i"]), int(a["j"])
            for key, value in zip(cols, (float(t), 100 * i + j, i, j, a["x_px"], a["y_px"], a["radius_px"], a["peak_relative"])):
                rows[key].append(value)
    return {k: np.asarray(v, dtype=np.int64 if k in ("ghost_id", "surface_a", "surface_b") else np.float64) for k, v in rows.items()}


def default_static_tolerance(scene: Scene, params: Any) -> float:
    """The static tolerance :func:`simulate` uses (relative input change): :data:`STATIC_TOLERANCE`
    × the smaller threshold, raised to :data:`RIPPLE_MARGIN` × the lamp's peak-to-peak ripple."""
    ins = scene.config.sun.instability
    ripple = 2.0 * float(ins.short_term) if ins is not None else 0.0
    return max(STATIC_TOLERANCE * min(params.threshold_on, params.threshold_off), RIPPLE_MARGIN * ripple)


def simulate(
    scene: Scene,
    path: str | Path,
    *,
    start: float = 0.0,
    duration: float | None = None,
    resolution_scale: float = 1.0,
    resume: bool = False,
    progress: Progress | None = None,
    backend: str = "auto",
    hot_pixel_filter: bool = True,
    annotate_ghosts: bool = True,
    static_tolerance: float | None = None,
    background_interval: float | None = None,
    scatter: bool = True,
    irradiance_of: Callable[[Any], Callable[[float], np.ndarray]] | None = None,
    pixel_overrides: dict[str, Any] | None = None,
    metadata: dict[str, Any] | None = None,
    policy: Any = None,
    scatter_scale: float = 1.0,
) -> SimulationSummary:
    """Simulate ``scene`` from ``start`` for ``duration`` seconds (default: to the end) into ``path``.

    ``static_tolerance`` (relative input change; default :data:`STATIC_TOLERANCE` × threshold,
    at least :data:`RIPPLE_MARGIN` × the lamp's peak-to-peak ripple) and ``background_interval`` [s] (default :data:`sunsim.optics.render.BACKGROUND_INTERVAL`)
    trade a bounded, measured error for speed; 0 and 0 give the exact pipeline.

    ``resolution_scale`` < 1 simulates a binned preview (e.g. 0.25: 320×180 samples of the
    irradiance, each pixel behaving like one real IMX636 pixel at that irradiance), for tests
    and quick looks; 1 is the real 1280×720 IMX636.

    Variants of the physics (used by :mod:`sunsim.experiments.v2e_style` and the calibration):
    ``scatter`` builds the renderer with or without barrel flare, ``scatter_scale`` scales the
    lens file's barrel BSDF; ``irradiance_of(renderer)`` returns the irradiance(t)
    [W/m²] callable to use instead of ``renderer.total_at``; ``pixel_overrides`` replaces fields
    of the :class:`~sunsim.events.biases.PixelParams`; ``metadata`` is merged into the file's.
    ``policy`` is the event simulator's step policy (default
    :class:`~sunsim.events.simulator.FrameSteps`: frames with per-pixel substeps).
    """
    from dataclasses import replace

    from sunsim.events.biases import pixel_params_from
    from sunsim.events.simulator import EventSimulator, FrameSteps
    from sunsim.io.events_h5 import EventWriter, scene_config_texts, scene_metadata
    from sunsim.optics.render import Renderer
    from sunsim.scene.telemetry import sample_times, telemetry

    t_end = scene.duration if duration is None else start + duration
    if not 0 <= start < scene.duration:
        raise SunsimError(f"--start {start:g} s is outside the scene (0 .. {scene.duration:g} s)")
    if not start < t_end <= scene.duration + 1e-9:
        raise SunsimError(f"--duration must be > 0 and end by the scene's {scene.duration:g} s")
    wall0 = time.perf_counter()
    renderer = Renderer(scene, resolution_scale, scatter=scatter, scatter_scale=scatter_scale)
    from sunsim.optics.render import BACKGROUND_INTERVAL

    renderer.background_interval = BACKGROUND_INTERVAL if background_interval is None else float(background_interval)
    grid = renderer.grid
    # A binned preview keeps the real pixel's photocurrent per irradiance (its pitch), so that
    # saturation (the black sun), noise and bandwidth behave as on the chip; only the sampling
    # of the image is coarser.
    pitch_m = scene.sensor.sensor.pixel_pitch * 1e-3
    params = pixel_params_from(scene.sensor.pixel, scene.bias, grid.width, grid.height, pitch_m,
                               base_dir=Path(scene.config.camera.sensor).parent)
    if pixel_overrides:
        params = replace(params, **pixel_overrides)
    irradiance = _TimedIrradiance(renderer.total_at if irradiance_of is None else irradiance_of(renderer))
    sim = EventSimulator(irradiance, params, t_end, t_start=start, seed=scene.seed,
                         hot_pixel_filter=hot_pixel_filter, backend=backend,
                         policy=FrameSteps() if policy is None else policy,
                         static_tolerance=(default_static_tolerance(scene, params) if static_tolerance is None
                                           else float(static_tolerance)))
    tel_times = sample_times(scene.duration, scene.config.scene.telemetry_interval)
    tel = telemetry(scene, tel_times)
    meta = scene_metadata(scene)
    meta.update(start_s=start, end_s=t_end, resolution_scale=resolution_scale, **(metadata or {}))
    if resolution_scale != 1.0:
        tel, meta = _binned(tel, meta, grid.width / scene.camera.width)
    writer = EventWriter(path, (grid.width, grid.height), metadata=meta, duration_s=t_end - start, resume=resume)
    write_s = 0.0
    setup_s = time.perf_counter() - wall0 - irradiance.seconds
    with writer:
        writer.set_config(**scene_config_texts(scene))
        writer.set_telemetry(tel)
        # ghost annotations at the telemetry times, taken as the run passes them (the renderer's
        # keyframes for those times are then still cached)
        inside = tel_times[(tel_times >= start) & (tel_times <= t_end)] if annotate_ghosts else tel_times[:0]
        parts: list[dict[str, np.ndarray]] = []
        done, annotate_s = 0, 0.0
        for i, chunk in enumerate(sim.run()):
            t0 = time.perf_counter()
            writer.write(chunk)
            write_s += time.perf_counter() - t0
            t_now = min(t_end, start + (i + 1) * sim.chunk)
            k = int(np.searchsorted(inside, t_now + 1e-9, side="right"))
            if k > done:
                t0 = time.perf_counter()
                parts.append(ghost_table(renderer, inside[done:k]))
                done = k
                annotate_s += time.perf_counter() - t0
            if progress is not None:
                progress(t_now - start, writer.n_events)
        if annotate_ghosts:
            t0 = time.perf_counter()
            parts.append(ghost_table(renderer, inside[done:]))  # the rest (usually none)
            writer.set_ghosts({key: np.concatenate([p[key] for p in parts]) for key in parts[0]})
            annotate_s += time.perf_counter() - t0
    wall = time.perf_counter() - wall0
    pixel_s = wall - irradiance.seconds - write_s - setup_s - annotate_s
    return SimulationSummary(
        path=Path(path), t_start=start, t_end=t_end, n_events=writer.stats.n_events, n_on=writer.stats.n_on, wall_s=wall,
        stage_s={"setup": setup_s, "optics": irradiance.seconds, "pixel model": pixel_s, "writing": write_s,
                 "ghost annotations": annotate_s},
        steps=sim.stats.steps, renders=irradiance.calls, rejected=sim.stats.rejected,
        pixels_updated=sim.stats.pixels_updated, segments_flagged=sim.stats.segments_flagged,
        n_pixels=grid.width * grid.height, n_segments=grid.height * -(-grid.width // 64),
    )
