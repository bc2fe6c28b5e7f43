"""The pipeline's events stage: an irradiance(t) callable → time-sorted event chunks.

:func:`event_simulator` is the one place where a run's options become an
:class:`~sunsim.events.simulator.EventSimulator`; :func:`sunsim.pipeline.run` (rendered optics)
and :func:`sunsim.pipeline.frames.events_from_frames` (frames given by the user) both drive the
pixel model through it, so the two give the same events for the same irradiance, times, seed
and options.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from sunsim.events.biases import PixelParams
from sunsim.events.simulator import EventSimulator, FrameSteps, Irradiance
from sunsim.pipeline.options import RunOptions, default_static_tolerance


def with_overrides(params: PixelParams, options: RunOptions) -> PixelParams:
    """``params`` with the options' ``pixel_overrides`` applied (unknown fields raise TypeError)."""
    return replace(params, **dict(options.pixel_overrides)) if options.pixel_overrides else params


def event_simulator(irradiance: Irradiance, params: PixelParams, t_start: float, t_end: float, *, seed: int,
                    options: RunOptions = RunOptions(), short_term_instability: float = 0.0,
                    policy: Any = None) -> EventSimulator:
    """The event simulator of a run over [``t_start``, ``t_end``] [s].

    ``irradiance(t)`` [W/m²] on the pixel grid of ``params``; ``params`` already carries the
    options' pixel overrides (:func:`with_overrides`); ``short_term_instability`` (relative) of
    the light source sets the default static tolerance above its ripple; ``policy`` overrides
    the options' step policy (a frame-times policy when frames are given)."""
    tol = (default_static_tolerance(params, short_term_instability) if options.static_tolerance is None
           else float(options.static_tolerance))
    chosen = policy if policy is not None else (options.policy if options.policy is not None else FrameSteps())
    return EventSimulator(irradiance, params, t_end, t_start=t_start, seed=seed, policy=chosen,
                          chunk=options.chunk, hot_pixel_filter=options.hot_pixel_filter, backend=options.backend,
                          static_tolerance=tol, render_ahead=options.render_ahead,
                          pixel_threads=options.pixel_threads)
