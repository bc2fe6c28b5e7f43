"""Irradiance on the sensor for a sun direction: the direct image, every two-reflection ghost and
the barrel-scatter flare, separately and summed (W/m² per pixel, row = y).

:class:`Renderer` is built once per scene (lens, f-number, sensor, sun simulator) and then
renders any sun direction (:meth:`Renderer.render`) or the scene at any time
(:meth:`Renderer.irradiance_at`: keyframes along the scene's sun path, each path's image moved
by its own displacement in between, see :mod:`sunsim.optics.trace.motion`). Rendering is
deterministic: the same direction gives the same image, bit for bit, and nearby directions
give nearby images (no Monte-Carlo noise, which the event model would turn into events).

Units: ``irradiance_w_m2`` arguments are the sun simulator's broadband beam irradiance at the
camera [W/m², normal to the beam] (what ``Rig.irradiance`` returns). Images are the irradiance
incident on the sensor plane [W/m²]. The lens is traced in wavelength bands (default
400–1000 nm, the silicon sensor's range; ``RenderResult.band_edges_nm``); by default
(``broadband=True``) the in-band result is scaled by S_total / S_in-band, so that an image is
*broadband-equivalent*: the source's full spectrum, transmitted like its in-band part — what
:mod:`sunsim.events.photo` expects (its responsivity integrates QE over the whole spectrum per
broadband W/m²). With ``broadband=False`` images hold the in-band irradiance only.
"""

from __future__ import annotations

import copy
import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from functools import cached_property
from types import MappingProxyType

import numba
import numpy as np
from numpy.typing import NDArray

from sunsim.core.geometry import binned_coordinate
from sunsim.core.memory import release_free_memory
from sunsim.optics.trace.annotate import annotate
from sunsim.optics.trace.bands import DEFAULT_BAND_EDGES_NM, Bands
from sunsim.optics.trace.frame import PathSet, Quality, build_path_set, render_paths
from sunsim.optics.trace.images import PathImage, Placed, SensorGrid, compose_placed
from sunsim.optics.trace.lens_data import TraceLens
from sunsim.optics.trace.motion import REUSE_DEG, Keyframe, KeyframePlan, blend, keyframe_plan
from sunsim.optics.trace.packing import PackedImages, pack, unpack
from sunsim.optics.trace.scatter import (
    ScatterModel,
    ScatterSetup,
    build_scatter,
    render_scatter,
)

BACKGROUND_INTERVAL = 5e-3
"""Default knot spacing [s] of the interpolated background used by :func:`sunsim.pipeline.simulate`
(``RenderOptions.background_interval``). Measured on scene 1 at full resolution halfway between
knots (t = 20, 26, 29, 31.3 s), as |ln((E_interp + E_floor)/(E_exact + E_floor))| with the
pixel's calibrated low-light floor E_floor ≈ 0.49 W/m²: at most 5.7e-5 for 1 ms knots, 2.1e-3 for
5 ms (99.9 % of pixels ≤ 2.1e-3), 4.6e-3 for 10 ms. 5 ms keeps the error below 1 % of the
0.22 ln threshold and 3.5× below the default static tolerance (7.5e-3) while composing the wide
ghosts and the flare 5× less often than 1 ms knots; 0.2 s windows of scene 1 at 26 and 30 s
gave event counts within 0.02 % of the 1 ms setting. With the focused ghosts interpolated too
the error grows ~10×, hence ``background_exact_level``. tests/optics/trace/test_background_cache.py
checks the bound at preview size and exactness at the knots."""

@dataclass(frozen=True, eq=False)
class RenderResult:
    """One rendered frame. Images are (height, width) float32 irradiance [W/m²], row = y:
    ``irradiance`` = ``direct`` + ``ghosts`` + ``scatter``. ``placed`` holds every path image
    with its shift and weight (each ghost separately); ``ghost_annotations`` is computed on
    first access (:data:`~sunsim.optics.trace.annotate.ANNOTATION_DTYPE`)."""

    irradiance: NDArray[np.float32]
    direct: NDArray[np.float32]
    ghosts: NDArray[np.float32]
    scatter: NDArray[np.float32]
    placed: tuple[Placed, ...] = field(repr=False)
    grid: SensorGrid
    sun_vector: NDArray[np.float64]
    irradiance_w_m2: float
    band_edges_nm: tuple[float, ...]
    time_s: float | None = None

    @cached_property
    def ghost_annotations(self) -> NDArray:
        """Centroid, 90 % radius and intensity of every ghost on the sensor, brightest first."""
        ghosts = [p for p in self.placed if p.image.kind == "ghost"]
        return annotate(ghosts, self.grid, self.irradiance_w_m2)

    def path_image(self, name: str) -> NDArray[np.float32]:
        """One path alone (e.g. ``"ghost 12-11"``, ``"direct"``, ``"scatter"``) [W/m²]."""
        parts = [p for p in self.placed if p.image.name == name]
        if not parts:
            return np.zeros_like(self.irradiance)
        return compose_placed(parts, self.grid)


@numba.njit(cache=True, nogil=True)
def _lerp_scaled(lo, hi, wa, wb, out):
    """out = wa·lo + wb·hi (float32, one pass)."""
    a = lo.reshape(-1)
    b = hi.reshape(-1)
    o = out.reshape(-1)
    for i in range(a.size):
        o[i] = wa * a[i] + wb * b[i]


def _result(placed: list[Placed], grid: SensorGrid, sun, beam: float, bands: Bands, t: float | None) -> RenderResult:
    groups = {}
    for kind in ("direct", "ghost", "scatter"):
        groups[kind] = compose_placed([p for p in placed if p.image.kind == kind], grid)
    total = groups["direct"] + groups["ghost"] + groups["scatter"]
    return RenderResult(total, groups["direct"], groups["ghost"], groups["scatter"], tuple(placed), grid,
                        np.asarray(sun, dtype=np.float64), float(beam), bands.edges_nm, t)


@dataclass(frozen=True)
class RenderOptions:
    """How a :class:`Renderer` samples and composes (frozen; the scene fixes everything else)."""

    f_number: float | None = None
    """Aperture (None: the scene's ``camera.f_number``)."""
    quality: Quality | None = None
    """Ray-grid sampling (None: :class:`~sunsim.optics.trace.frame.Quality` defaults)."""
    band_edges_nm: tuple[float, ...] = tuple(DEFAULT_BAND_EDGES_NM)
    """Wavelength band edges [nm]."""
    scatter: bool = True
    """Include the barrel-scatter flare."""
    scatter_scale: float = 1.0
    """Factor on the barrel's BSDF (reflectance or b0) of the lens file (ablations, calibration)."""
    broadband: bool = True
    """Scale images to broadband-equivalent irradiance (see the module docstring)."""
    keyframe_spacing_deg: float = 0.25
    """Angle [deg] the sun turns between keyframes of :meth:`Renderer.irradiance_at`."""
    keyframe_reuse_deg: float = REUSE_DEG
    """A keyframe within this angle [deg] of a direction rendered for an earlier keyframe takes
    its images (a gimbal going back and forth revisits its directions; 0 = render every keyframe,
    see :func:`~sunsim.optics.trace.motion.keyframe_plan`)."""
    cache_size: int = 48
    """Rendered keyframes kept for a later reuse, packed losslessly (~1 MB each at 1280×720;
    :mod:`~sunsim.optics.trace.packing`); the few in use are kept unpacked besides."""
    background_interval: float = 0.0
    """Knot spacing [s] of the interpolated ghost/flare background of :meth:`Renderer.total_at`
    (0 = exact; the pipeline uses :data:`BACKGROUND_INTERVAL`)."""
    background_exact_level: int = 4
    """Paths at this binning level or finer (focused ghosts) stay exact in :meth:`Renderer.total_at`."""
    background_exact_extent_px: int = 512
    """... and at most this wide [px] (wide veils interpolate well even at level 4)."""
    mechanics_clipping: bool = False
    """Scale the direct image and each ghost by its clipping by the lens mechanics at the sun's
    field angle (a Mitsuba-traced table, cached on disk: :mod:`~sunsim.optics.trace.clipping`).
    Off by default: the fast tracer's clear apertures and barrel only."""
    mechanics_scatter: bool = False
    """Draw the flare from the lens mechanics' Mitsuba-traced scatter table (rings, seats,
    spacers, iris, package and barrel in their finish: :mod:`~sunsim.optics.trace.mechanics_scatter`,
    cached on disk) instead of the barrel-scatter model, scaled by ``scatter_scale``; needs
    ``scatter``. Off by default."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "band_edges_nm", tuple(float(e) for e in self.band_edges_nm))


MECHANICS_SETTINGS = MappingProxyType({"mechanics_clipping": True, "mechanics_scatter": True})
""":class:`RenderOptions` fields that render with the lens mechanics (clipping and flare from the
Mitsuba-traced tables): the ``mechanics`` source, ``sunsim render --mechanics``."""

_TIMING_FIELDS = frozenset({"keyframe_spacing_deg", "keyframe_reuse_deg", "cache_size", "background_interval", "background_exact_level",
                            "background_exact_extent_px"})
"""Settings that change only how frames are placed in time and cached, not the traced paths."""


class Renderer:
    """Renders a scene's sensor irradiance (see the module docstring).

    Parameters
    ----------
    scene:
        A loaded :class:`~sunsim.scene.loader.Scene`.
    resolution_scale:
        Sensor resolution factor: 1 = 1280 × 720, 0.25 = a 320 × 180 preview (pixels 4× larger).
    options:
        :class:`RenderOptions` (default: all defaults).
    **settings:
        Fields of :class:`RenderOptions` to change from ``options`` (e.g. ``f_number=8``,
        ``scatter=False``).

    The settings are fixed at construction; :meth:`variant` gives a renderer with other
    settings (sharing the traced paths when only the timing settings change).
    """

    def __init__(self, scene, resolution_scale: float = 1.0, options: RenderOptions | None = None, **settings):
        opts = replace(options or RenderOptions(), **settings)
        self.options = opts
        self.scene = scene
        self.resolution_scale = float(resolution_scale)
        self.rig = scene.rig()
        cam = scene.camera
        s = self.resolution_scale
        self.grid = SensorGrid(round(cam.width * s), round(cam.height * s), cam.pixel_pitch_mm / s,
                               binned_coordinate(cam.cx, s), binned_coordinate(cam.cy, s))
        self.bands = Bands.from_spectrum(self.rig.sun.spectrum, opts.band_edges_nm)
        fractions = np.asarray(self.bands.fractions, dtype=np.float64)
        self.band_weights = fractions / fractions.sum() if opts.broadband else fractions
        """Share of the beam irradiance each band carries in the images (dimensionless)."""
        self.f_number = float(opts.f_number if opts.f_number is not None else scene.config.camera.f_number)
        stop = scene.lens.stop_radius_for(self.f_number)
        self.lens = TraceLens.from_lens(scene.lens, stop, self.bands)
        self.alpha_rad = math.radians(self.rig.sun.angular_radius_deg)
        self.edge_sigma_rad = math.radians(self.rig.sun.edge_sigma_deg)
        self.path_set: PathSet = build_path_set(self.lens, self.grid, self.alpha_rad, opts.quality or Quality(),
                                                edge_sigma_rad=self.edge_sigma_rad)
        self.scatter_setup: ScatterSetup | None = None
        self.scatter_table = None
        self.scatter_level = max(1, round(16 * s))
        """Binning level of the flare image."""
        if opts.scatter and opts.mechanics_scatter:
            from sunsim.optics.trace.mechanics_scatter import scatter_table

            if not opts.scatter_scale >= 0:
                raise ValueError(f"scatter scale must be >= 0, got {opts.scatter_scale}")
            self.scatter_table = scatter_table(self, progress=True)
        elif opts.scatter:
            self.scatter_setup = build_scatter(self.lens, self.path_set.packed, self.grid,
                                               ScatterModel.from_spec(scene.lens.barrel.scatter).scaled(opts.scatter_scale),
                                               level=self.scatter_level)
        self.clipping = None
        if opts.mechanics_clipping:
            from sunsim.optics.trace.clipping import clipping_table

            self.clipping = clipping_table(self, progress=True)
        self._cache: OrderedDict[int, tuple[NDArray[np.float64], tuple[PathImage, ...]]] = OrderedDict()
        """(sun vector, path images) rendered for a keyframe, by keyframe index (:attr:`keyframe_plan` sources)."""
        self._packed: OrderedDict[int, tuple[NDArray[np.float64], PackedImages]] = OrderedDict()
        """Renders to be reused later, packed (:mod:`~sunsim.optics.trace.packing`)."""
        self._kf_cache: OrderedDict[int, Keyframe] = OrderedDict()
        self._bg_cache: OrderedDict[int, NDArray[np.float32]] = OrderedDict()

    def variant(self, **settings) -> Renderer:
        """A renderer with some :class:`RenderOptions` fields changed and empty caches. When only
        the timing settings (keyframe spacing, caches, background interpolation) change, the
        traced path set, lens and scatter set-up are shared, so this is cheap."""
        if not set(settings) <= _TIMING_FIELDS:
            return Renderer(self.scene, self.resolution_scale, replace(self.options, **settings))
        new = copy.copy(self)
        new.options = replace(self.options, **settings)
        new._cache, new._bg_cache, new._kf_cache, new._packed = OrderedDict(), OrderedDict(), OrderedDict(), OrderedDict()
        new.__dict__.pop("keyframe_plan", None)
        return new

    @property
    def keyframe_spacing_deg(self) -> float:
        """Angle [deg] the sun turns between keyframes."""
        return float(self.options.keyframe_spacing_deg)

    @property
    def background_interval(self) -> float:
        """Knot spacing [s] of the interpolated background of :meth:`total_at` (0 = exact)."""
        return float(self.options.background_interval)

    # -- one direction -----------------------------------------------------------------------
    def images(self, sun_vector_camera_frame: NDArray[np.float64]) -> list[PathImage]:
        """Every path's image for a camera-frame sun vector, for a 1 W/m² beam [W/m²]."""
        sun = np.asarray(sun_vector_camera_frame, dtype=np.float64)
        sun = sun / np.linalg.norm(sun)
        unit = self.band_weights
        out = render_paths(self.path_set, sun, unit)
        if self.clipping is not None:
            from sunsim.optics.trace.clipping import apply_clipping

            out = apply_clipping(out, self.clipping, sun)
        flare = None
        if self.scatter_setup is not None:
            flare = render_scatter(self.scatter_setup, sun, unit)
        elif self.scatter_table is not None:
            flare = self.scatter_table.image(self.grid, self.scatter_level, sun, self.options.scatter_scale)
        if flare is not None:
            out.append(flare)
        return out

    def render(self, sun_vector_camera_frame: NDArray[np.float64], irradiance_w_m2: float) -> RenderResult:
        """The frame for a camera-frame sun vector and a beam irradiance [W/m²] at the camera."""
        sun = np.asarray(sun_vector_camera_frame, dtype=np.float64)
        placed = [Placed(im, (0.0, 0.0), float(irradiance_w_m2)) for im in self.images(sun)]
        return _result(placed, self.grid, sun / np.linalg.norm(sun), irradiance_w_m2, self.bands, None)

    # -- the scene in time -------------------------------------------------------------------
    @cached_property
    def keyframe_plan(self) -> KeyframePlan:
        """The keyframes along the scene's sun path: times, and the render each one uses."""
        return keyframe_plan(self.rig.sun_vector, self.scene.duration, self.keyframe_spacing_deg,
                             reuse_deg=float(self.options.keyframe_reuse_deg))

    @property
    def keyframe_times(self) -> NDArray[np.float64]:
        """Times [s] of the keyframes along the scene's sun path."""
        return self.keyframe_plan.times

    def keyframe(self, index: int) -> Keyframe:
        """Keyframe ``index``: its time, and the images of its direction (rendered on first use,
        or those of the earlier keyframe it reuses; cached)."""
        kf = self._kf_cache.get(index)
        if kf is not None:
            self._kf_cache.move_to_end(index)
            return kf
        plan = self.keyframe_plan
        src = int(plan.source[index])
        rendered = self._cache.get(src)
        if rendered is not None:
            self._cache.move_to_end(src)
        else:
            packed = self._packed.pop(src, None)
            if packed is not None:
                rendered = (packed[0], unpack(packed[1]))
            else:
                sun = np.asarray(self.rig.sun_vector(float(plan.times[src])), dtype=np.float64)
                sun = sun / np.linalg.norm(sun)
                rendered = (sun, tuple(self.images(sun)))
            self._cache[src] = rendered
            self._trim(index)
        kf = Keyframe(float(plan.times[index]), *rendered)
        self._kf_cache[index] = kf  # the same object for the same keyframe (motion.blend caches by pair)
        while len(self._kf_cache) > self._LIVE:
            self._kf_cache.popitem(last=False)
        return kf

    _LIVE = 6
    """Renders kept unpacked (the keyframe pairs in use: frames, background knots, frames ahead)."""

    def _trim(self, index: int) -> None:
        """Keep :data:`_LIVE` renders unpacked; pack the least recently used beyond them if a
        keyframe after ``index`` reuses them (at most ``cache_size`` packed), else drop them."""
        cache, last = self._cache, self.keyframe_plan.last_use
        evicted = len(cache) > self._LIVE
        while len(cache) > self._LIVE:
            s, (sun, images) = cache.popitem(last=False)
            if last[s] > index:
                self._packed[s] = (sun, pack(images))
        while len(self._packed) > self.options.cache_size:
            self._packed.popitem(last=False)
        live = set(cache)
        for k in [k for k in self._kf_cache if int(self.keyframe_plan.source[k]) not in live]:
            del self._kf_cache[k]  # its render was packed or dropped: keep no images alive through it
        if evicted:
            release_free_memory()  # the images' blocks, freed here, would stay in this thread's arena

    def _unit_placed(self, t_s: float, only=None) -> tuple[list[Placed], float]:
        """(path images, shifts and weights for a 1 W/m² beam, beam irradiance [W/m²]) at ``t_s``
        (``only``: just the path images it accepts, see :func:`~sunsim.optics.trace.motion.blend`)."""
        times = self.keyframe_times
        t = float(np.clip(t_s, times[0], times[-1]))
        k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
        a, b = self.keyframe(k), self.keyframe(k + 1)
        sun = np.asarray(self.rig.sun_vector(t), dtype=np.float64)
        beam = float(self.rig.irradiance(t))
        return blend(a, b, t, sun / np.linalg.norm(sun), only), beam

    def placed_at(self, t_s: float) -> list[Placed]:
        """Path images, shifts and weights [W/m²] of the frame at time ``t_s`` [s]."""
        placed, beam = self._unit_placed(t_s)
        return [p.scaled(beam) for p in placed]

    def irradiance_at(self, t_s: float) -> RenderResult:
        """The frame at scene time ``t_s`` [s] (sun vector and beam irradiance from the rig)."""
        sun = np.asarray(self.rig.sun_vector(float(t_s)), dtype=np.float64)
        beam = float(self.rig.irradiance(float(t_s)))
        return _result(self.placed_at(t_s), self.grid, sun / np.linalg.norm(sun), beam, self.bands, float(t_s))

    def total_at(self, t_s: float) -> NDArray[np.float32]:
        """Only the summed irradiance [W/m²] at scene time ``t_s`` [s] (faster than
        :meth:`irradiance_at`).

        With ``background_interval`` > 0 the wide ghosts and the flare (images binned coarser
        than ``background_exact_level``) are composed exactly only at the knots k·``background_interval`` of scene time,
        for a 1 W/m² beam, and linearly interpolated in between; the direct image, the focused ghosts
        (each on a window around itself) and the beam irradiance E(t) (flicker, ripple) stay exact at every call. The error is second order
        in the motion over one interval (see :data:`BACKGROUND_INTERVAL`)."""
        dtk = self.background_interval
        if not dtk > 0:
            return compose_placed(self.placed_at(t_s), self.grid)
        direct, beam = self._unit_placed(t_s, only=self._exact_path)
        t = float(t_s)
        k = math.floor(t / dtk)
        g = t / dtk - k
        lo = self._background_knot(k)
        hi = self._background_knot(k + 1) if g > 0 else lo
        out = np.empty_like(lo)
        _lerp_scaled(lo, hi, np.float32(beam * (1.0 - g)), np.float32(beam * g), out)
        compose_placed(direct, self.grid, out, factor=beam)
        return out

    def _exact_path(self, im: PathImage) -> bool:
        """Composed exactly at every call of :meth:`total_at` (direct image, focused ghosts)."""
        if im.kind == "direct":
            return True
        o = self.options
        return im.level <= o.background_exact_level and im.level * max(im.data.shape) <= o.background_exact_extent_px

    def _background_path(self, im: PathImage) -> bool:
        """Composed at the background knots and interpolated (the paths that are not exact)."""
        return not self._exact_path(im)

    def _background_knot(self, k: int) -> NDArray[np.float32]:
        """Ghosts (coarser than ``background_exact_level``) + flare for a 1 W/m² beam at scene time k·``background_interval`` (cached)."""
        cache = self._bg_cache
        if k in cache:
            cache.move_to_end(k)
            return cache[k]
        placed, _ = self._unit_placed(k * self.background_interval, only=self._background_path)
        img = compose_placed(placed, self.grid)
        cache[k] = img
        while len(cache) > 4:
            cache.popitem(last=False)
        return img
