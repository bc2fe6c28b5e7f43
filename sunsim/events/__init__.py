"""Events stage: sensor-plane irradiance → IMX636 events. ``EVENT_DTYPE`` is the shared event record.

Main entry points: :func:`pixel_params` (sensor file + bias set → SI parameters),
:class:`PixelArray` (the pixel model, numpy reference or numba fast path) and
:class:`EventSimulator` (irradiance(t) → sorted event chunks with adaptive steps, readout limit
and hot-pixel filter); :mod:`sunsim.events.stream` (operations on event streams: windows, event
frames, per-pixel counts, the hot-pixel filter). :data:`MODEL_LIMITS` lists the physics shortcuts.
"""

from sunsim.events.biases import (
    PixelParams,
    bias_factor,
    pixel_params,
    pixel_params_from,
)
from sunsim.events.dtype import EVENT_DTYPE, as_events, empty_events, to_event_array
from sunsim.events.limits import MODEL_LIMITS, model_limits_markdown
from sunsim.events.model import PixelArray, numba_available
from sunsim.events.noise import PixelConstants, draw_constants
from sunsim.events.photo import (
    black_sun_radius,
    black_sun_radius_analytic,
    effective_responsivity,
    image_irradiance,
    sun_spot_image,
)
from sunsim.events.pixel import PixelState
from sunsim.events.readout import ReadoutLimiter
from sunsim.events.reference import StepStats
from sunsim.events.simulator import (
    EventSimulator,
    FixedSteps,
    FrameSteps,
    SimStats,
    StepPolicy,
)
from sunsim.events.stream import (
    HotPixelFilterConfig,
    OnlineHotPixelFilter,
    Window,
    Windower,
    detect_hot_pixels,
    event_frame,
    filter_hot_pixels,
    iter_windows,
    on_off_image,
    pixel_counts,
)
from sunsim.events.synthetic import MovingSpot, Ramp, Steps

__all__ = [
    "EVENT_DTYPE",
    "MODEL_LIMITS",
    "EventSimulator",
    "FixedSteps",
    "FrameSteps",
    "HotPixelFilterConfig",
    "MovingSpot",
    "OnlineHotPixelFilter",
    "PixelArray",
    "PixelConstants",
    "PixelParams",
    "PixelState",
    "Ramp",
    "ReadoutLimiter",
    "SimStats",
    "StepPolicy",
    "StepStats",
    "Steps",
    "Window",
    "Windower",
    "event_frame",
    "iter_windows",
    "on_off_image",
    "pixel_counts",
    "as_events",
    "to_event_array",
    "bias_factor",
    "black_sun_radius",
    "black_sun_radius_analytic",
    "detect_hot_pixels",
    "draw_constants",
    "effective_responsivity",
    "empty_events",
    "filter_hot_pixels",
    "image_irradiance",
    "model_limits_markdown",
    "numba_available",
    "pixel_params",
    "pixel_params_from",
    "sun_spot_image",
]
