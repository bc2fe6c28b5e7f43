"""Irradiance sources by name: what the pixel model sees, chosen as data (Mitsuba-style plugins).

A source turns a scene into ``irradiance(t)`` [W/m²] on the sensor grid. Each is registered
under a name with :func:`register_source` and built by :func:`build_source` from the scene, the
resolution, the run's start time and its parameters (``RunOptions.source_params``). Every
source is built on a :class:`~sunsim.optics.render.Renderer` of the scene — its grid is the
pixel grid, and the tracer's ghost annotations (where the real lens puts its ghosts) come from
it whatever the source draws — and may change pixel parameters (``pixel_overrides``) and add
file metadata.

Shipped sources:

``full``
    The whole optics: direct image, every two-reflection ghost, barrel-scatter flare
    (parameter ``scatter_scale``, the factor on the barrel's BSDF, default 1).
``mechanics``
    The whole optics with the lens mechanics from the Mitsuba scene: the direct image and each
    ghost scaled by their clipping by the mechanics (:mod:`sunsim.optics.trace.clipping`), and
    the flare from the mechanics' scatter table (:mod:`sunsim.optics.trace.mechanics_scatter`)
    instead of the barrel model (parameter ``scatter_scale``). The tables are traced on first
    use (minutes) and cached.
``no-scatter``
    Direct image and ghosts, no flare.
``direct-only``
    The traced lens's own image of the sun alone (no ghosts, no flare).
``v2e-style``
    The toy a v2e user would feed: no ghosts, no flare, and a pixel that never saturates
    (``saturation_current`` = :data:`NO_SATURATION_A`); the image is the direct path
    (``psf_sigma_px`` = None, default) or an ideal pinhole disk blurred by a Gaussian of
    ``psf_sigma_px`` [IMX636 px] (:class:`~sunsim.optics.pinhole.PinholeSun`).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sunsim.core.errors import SunsimError
from sunsim.optics.render import BACKGROUND_INTERVAL, MECHANICS_SETTINGS, Renderer

NO_SATURATION_A = 1.0
"""Saturation current [A] of the v2e-style pixel: far above any photocurrent (no saturation)."""

V2E_STYLE_MODE = "v2e-style"
"""``metadata/mode`` of a file made with the ``v2e-style`` source."""

V2E_SWITCHED_OFF = ("ghosts", "barrel scatter (flare)", "pixel saturation (black sun)")
"""What the ``v2e-style`` source removes from the full model."""


@dataclass(frozen=True)
class SourceContext:
    """What a source is built from: the scene, the grid's resolution scale, the run's start
    time [s] and the background knot spacing [s] of the renderer (0 = exact)."""

    scene: Any
    resolution_scale: float
    t_start: float
    background_interval: float = BACKGROUND_INTERVAL

    def renderer(self, **settings: Any) -> Renderer:
        """The scene's renderer at this resolution with the run's background interval and
        ``settings`` (fields of :class:`~sunsim.optics.render.RenderOptions`)."""
        return Renderer(self.scene, self.resolution_scale, background_interval=self.background_interval, **settings)


@dataclass(frozen=True)
class Source:
    """A built source: ``irradiance(t)`` [W/m²] on ``renderer.grid``, the renderer (grid, ghost
    annotations, rig), overrides of the pixel parameters and metadata for the file."""

    name: str
    irradiance: Callable[[float], NDArray[np.float32]]
    renderer: Renderer
    pixel_overrides: Mapping[str, Any] = field(default_factory=dict)
    metadata: Mapping[str, Any] = field(default_factory=dict)


SourceBuilder = Callable[..., Source]
"""``builder(ctx: SourceContext, **params) -> Source``."""

_SOURCES: dict[str, SourceBuilder] = {}


def register_source(name: str) -> Callable[[SourceBuilder], SourceBuilder]:
    """Register ``builder(ctx, **params) -> Source`` under ``name`` (decorator)."""

    def deco(builder: SourceBuilder) -> SourceBuilder:
        if name in _SOURCES:
            raise ValueError(f"irradiance source {name!r} is registered already")
        _SOURCES[name] = builder
        return builder

    return deco


def source_names() -> list[str]:
    """The registered source names, sorted."""
    return sorted(_SOURCES)


def build_source(name: str, ctx: SourceContext, params: Mapping[str, Any] | None = None) -> Source:
    """Build the source ``name`` with ``params``; an unknown name or parameter is a SunsimError."""
    if name not in _SOURCES:
        raise SunsimError(f"unknown irradiance source {name!r}; known: {', '.join(source_names())}")
    builder = _SOURCES[name]
    params = dict(params or {})
    accepted = [p for p in inspect.signature(builder).parameters if p != "ctx"]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise SunsimError(f"irradiance source {name!r} takes {', '.join(accepted) or 'no parameters'}; "
                          f"got {', '.join(unknown)}")
    return builder(ctx, **params)


def _scatter_scale(value: float) -> tuple[float, dict[str, float]]:
    """The checked flare factor and its metadata entry (none at the default 1)."""
    v = float(value)
    if not v >= 0:
        raise SunsimError(f"scatter_scale must be >= 0, got {value}")
    return v, ({"scatter_scale": v} if v != 1.0 else {})


@register_source("full")
def _full(ctx: SourceContext, scatter_scale: float = 1.0) -> Source:
    scale, meta = _scatter_scale(scatter_scale)
    r = ctx.renderer(scatter=True, scatter_scale=scale)
    return Source("full", r.total_at, r, metadata=meta)


@register_source("mechanics")
def _mechanics(ctx: SourceContext, scatter_scale: float = 1.0) -> Source:
    scale, meta = _scatter_scale(scatter_scale)
    r = ctx.renderer(scatter=True, scatter_scale=scale, **MECHANICS_SETTINGS)
    return Source("mechanics", r.total_at, r, metadata={"source": "mechanics", **meta})


@register_source("no-scatter")
def _no_scatter(ctx: SourceContext) -> Source:
    r = ctx.renderer(scatter=False)
    return Source("no-scatter", r.total_at, r, metadata={"source": "no-scatter"})


@register_source("direct-only")
def _direct_only(ctx: SourceContext) -> Source:
    from sunsim.optics.pinhole import DirectOnly

    r = ctx.renderer(scatter=False)
    return Source("direct-only", DirectOnly(r), r, metadata={"source": "direct-only"})


@register_source("v2e-style")
def _v2e_style(ctx: SourceContext, psf_sigma_px: float | None = None) -> Source:
    from sunsim.optics.pinhole import DirectOnly, PinholeSun, direct_transmission

    if psf_sigma_px is not None and not psf_sigma_px >= 0:
        raise SunsimError(f"psf_sigma_px must be >= 0 px, got {psf_sigma_px}")
    r = ctx.renderer(scatter=False)
    if psf_sigma_px is None:
        optics = "renderer direct path only (no ghosts, no scatter)"
        irradiance: Callable[[float], NDArray[np.float32]] = DirectOnly(r)
    else:
        optics = f"pinhole disk R = f tan(alpha_sun), Gaussian PSF sigma = {psf_sigma_px:g} px (no ghosts, no scatter)"
        s = r.grid.width / ctx.scene.camera.width
        irradiance = PinholeSun(r, psf_sigma_px * s, direct_transmission(r, ctx.t_start))
    info = {"optics": optics, "switched_off": list(V2E_SWITCHED_OFF), "saturation_current_a": NO_SATURATION_A,
            "psf_sigma_px": -1.0 if psf_sigma_px is None else float(psf_sigma_px)}
    return Source("v2e-style", irradiance, r, pixel_overrides={"saturation_current": NO_SATURATION_A},
                  metadata={"mode": V2E_STYLE_MODE, "v2e_style": info})
