"""How a run is made: :class:`RunOptions`, one frozen value instead of a dozen keyword flags.

Everything here changes *how* the pipeline computes, not *what* scene it simulates: the
irradiance source (a name from :mod:`sunsim.pipeline.sources`, with its parameters), overrides of
the pixel parameters, the pixel-model backend, the hot-pixel filter, the accuracy/speed settings
of the time stepping and of the renderer's background cache, and extra file metadata. The
defaults are the full physics at the documented, tested tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any, Mapping

from sunsim.core.errors import SunsimError
from sunsim.events.simulator import StepPolicy

STATIC_TOLERANCE = 0.01
"""Default static tolerance, as a fraction of the smaller nominal contrast threshold (0.01 ×
0.22 ln = 2.2e-3 relative input change with the default biases; see
:class:`sunsim.events.model.PixelArray`). A pixel whose input changed by less keeps its held
input until the change accumulates past it (the comparison is always against the held value, so
slow drifts still fire, late by at most 2·tolerance / |ds/dt|, ≈ 2 % of the pixel's event
interval; see :mod:`sunsim.events.simulator`). Entering or leaving saturation is never
deferred. It keeps the slow ghost drift (far below threshold) from forcing an update of every
pixel at every step; :func:`default_static_tolerance` raises it above the lamp ripple
(:data:`RIPPLE_MARGIN`)."""

RIPPLE_MARGIN = 1.25
"""The default static tolerance is at least this × the lamp's peak-to-peak short-term ripple
(2 × STI, relative), so that the sub-threshold ripple alone never forces a pixel update: far
below the 0.22 ln threshold it makes no events itself (the noise model does not couple to it),
and following it would touch every lit pixel every few frames. With the Sun-E scenes' 0.3 % STI
the tolerance is 7.5e-3 (3.4 % of the threshold): crossings of the deferred input are late by at
most 2·tolerance / |ds/dt|, 7 % of a pixel's event interval (10 µs on the sun's rim)."""


def _frozen(mapping: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return MappingProxyType(dict(mapping or {}))


@dataclass(frozen=True)
class RunOptions:
    """The options of one run (frozen; build a variant with :func:`dataclasses.replace`).

    ``RunOptions()`` is the full physics with the documented tolerances;
    ``RunOptions.exact()`` the exact pipeline (no static tolerance, no background
    interpolation, the global adaptive step policy).
    """

    source: str = "full"
    """Irradiance source, a name registered in :mod:`sunsim.pipeline.sources` (``full``,
    ``no-scatter``, ``direct-only``, ``v2e-style``, …)."""
    source_params: Mapping[str, Any] = field(default_factory=dict)
    """Parameters of the source (e.g. ``{"scatter_scale": 2.0}`` for ``full``)."""
    pixel_overrides: Mapping[str, Any] = field(default_factory=dict)
    """Fields of :class:`~sunsim.events.biases.PixelParams` to replace (SI units)."""
    backend: str = "auto"
    """Pixel-model backend: ``auto`` (numba when available), ``numba`` or ``numpy``."""
    hot_pixel_filter: bool = True
    """Apply Sun-E's online hot-pixel filter to the events."""
    annotate_ghosts: bool = True
    """Record the tracer's ghost annotations at the telemetry times inside the run."""
    static_tolerance: float | None = None
    """Relative input change a pixel may ignore (None: :func:`default_static_tolerance`; 0: exact)."""
    background_interval: float | None = None
    """Knot spacing [s] of the renderer's interpolated ghost/flare background (None: the
    renderer's default :data:`~sunsim.optics.render.BACKGROUND_INTERVAL`; 0: exact)."""
    policy: StepPolicy | None = None
    """Step policy of the event simulator (None: :class:`~sunsim.events.simulator.FrameSteps`)."""
    chunk: float = 0.05
    """Length [s] of the event chunks the run yields (the file's commit unit)."""
    metadata: Mapping[str, Any] = field(default_factory=dict)
    """Merged into the file's metadata (JSON-able values)."""
    render_ahead: bool = True
    """Render the next frames on a second thread while the pixel model advances the current one
    (:mod:`sunsim.events.ahead`). The events are the same either way, so this is not part of
    :meth:`describe` (nor of a run's fingerprint)."""
    pixel_threads: int = 2
    """Threads of the pixel model's fast path (1 or 2: the change check and the pixel updates
    shared in chunks of the sensor; :class:`~sunsim.events.model.PixelArray`). The events
    are the same either way (not part of :meth:`describe`)."""

    def __post_init__(self) -> None:
        for name in ("source_params", "pixel_overrides", "metadata"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        if self.static_tolerance is not None and not self.static_tolerance >= 0:
            raise SunsimError(f"static_tolerance must be >= 0, got {self.static_tolerance}")
        if self.background_interval is not None and not self.background_interval >= 0:
            raise SunsimError(f"background_interval must be >= 0 s, got {self.background_interval}")
        if not self.chunk > 0:
            raise SunsimError(f"chunk must be > 0 s, got {self.chunk}")
        if not (isinstance(self.pixel_threads, int) and not isinstance(self.pixel_threads, bool)
                and self.pixel_threads in (1, 2)):
            raise SunsimError(f"pixel_threads must be 1 or 2, got {self.pixel_threads!r}")
        if self.backend not in ("auto", "numba", "numpy"):
            raise SunsimError(f"backend must be auto, numba or numpy, got {self.backend!r}")

    @classmethod
    def exact(cls, **kw: Any) -> RunOptions:
        """The exact pipeline: no static tolerance, no background interpolation, the global
        adaptive step policy (:class:`~sunsim.events.simulator.StepPolicy`)."""
        return cls(static_tolerance=0.0, background_interval=0.0, policy=StepPolicy(), **kw)

    def describe(self) -> dict[str, Any]:
        """JSON-able description (for fingerprints and file metadata)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            if f.name in _NOT_DESCRIBED:
                continue
            v = getattr(self, f.name)
            if isinstance(v, Mapping):
                v = {k: v[k] for k in sorted(v)}
            elif isinstance(v, StepPolicy):
                v = {"policy": type(v).__name__, **{g.name: getattr(v, g.name) for g in fields(v)}}
            out[f.name] = v
        return out


_NOT_DESCRIBED = frozenset({"render_ahead", "pixel_threads"})
""":class:`RunOptions` fields that change how fast a run computes, never its events."""


def default_static_tolerance(params: Any, short_term_instability: float = 0.0) -> float:
    """The default static tolerance (relative input change): :data:`STATIC_TOLERANCE` × the
    smaller threshold of ``params``, raised to :data:`RIPPLE_MARGIN` × the lamp's peak-to-peak
    ripple (2 × ``short_term_instability``, relative)."""
    ripple = 2.0 * float(short_term_instability)
    return max(STATIC_TOLERANCE * min(params.threshold_on, params.threshold_off), RIPPLE_MARGIN * ripple)
