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

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numba
import numpy as np
from numpy.typing import NDArray

from sunsim.optics.trace.annotate import annotate
from sunsim.optics.trace.bands import DEFAULT_BAND_EDGES_NM, Bands
from sunsim.optics.trace.frame import PathSet, Quality, build_path_set, render_paths
from sunsim.optics.trace.images import PathImage, SensorGrid, compose, compose_window
from sunsim.optics.trace.lens_data import TraceLens
from sunsim.optics.trace.motion import Keyframe, blend, keyframe_times
from sunsim.optics.trace.scatter import (
    ScatterModel,
    ScatterSetup,
    build_scatter,
    render_scatter,
)

BACKGROUND_INTERVAL = 1e-3
"""Default knot spacing [s] of the interpolated background used by :func:`sunsim.simulate`
(``Renderer.background_interval``). Measured on scene 1 at full resolution over the 0.1 s around
the centre crossing (frames every 0.37 ms): the interpolated frame differs from the exact one by
at most 3.6e-4 of the local irradiance (+ E_dark), i.e. < 0.2 % of the 0.22 ln threshold and
below the pixel model's 2.2e-3 static tolerance; with the focused ghosts interpolated too it
was 3e-3, hence ``background_exact_level``. tests/optics_trace/test_background_cache.py checks
1e-3 at preview size and exactness at the knots."""

Placed = tuple[PathImage, tuple[float, float], float]
"""A path image, its shift [px] and its weight (the beam irradiance it is scaled to [W/m²])."""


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
        ghosts = [(im, s, w) for im, s, w in self.placed if im.kind == "ghost"]
        return annotate(ghosts, self.grid, self.irradiance_w_m2)

    def path_image(self, name: str) -> NDArray[np.float32]:
        """One path alone (e.g. ``"ghost 12-11"``, ``"direct"``, ``"scatter"``) [W/m²]."""
        parts = [(im, s, w) for im, s, w in self.placed if im.name == name]
        if not parts:
            return np.zeros_like(self.irradiance)
        return compose([p[0] for p in parts], self.grid, [p[1] for p in parts], [p[2] for p in parts])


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
        sel = [p for p in placed if p[0].kind == kind]
        groups[kind] = compose([p[0] for p in sel], grid, [p[1] for p in sel], [p[2] for p in sel])
    total = groups["direct"] + groups["ghost"] + groups["scatter"]
    return RenderResult(total, groups["direct"], groups["ghost"], groups["scatter"], tuple(placed), grid,
                        np.asarray(sun, dtype=np.float64), float(beam), bands.edges_nm, t)


class Renderer:
    """Renders a scene's sensor irradiance (see the module docstring).

    Parameters
    ----------
    scene:
        A loaded :class:`~sunsim.scene.loader.Scene`.
    resolution_scale:
        Sensor resolution factor: 1 = 1280 × 720, 0.25 = a 320 × 180 preview (pixels 4× larger).
    f_number:
        Aperture (default: the scene's ``camera.f_number``).
    quality:
        Ray-grid sampling (:class:`~sunsim.optics.trace.frame.Quality`).
    band_edges_nm:
        Wavelength band edges [nm].
    scatter:
        Include the barrel-scatter flare.
    scatter_scale:
        Factor on the barrel's BSDF (reflectance or b0) of the lens file (ablations, calibration).
    broadband:
        Scale images to broadband-equivalent irradiance (see the module docstring).
    keyframe_spacing_deg:
        Angle [deg] the sun turns between keyframes of :meth:`irradiance_at`.
    cache_size:
        Keyframes kept in memory.
    """

    def __init__(self, scene, resolution_scale: float = 1.0, *, f_number: float | None = None,
                 quality: Quality | None = None, band_edges_nm=DEFAULT_BAND_EDGES_NM, scatter: bool = True,
                 broadband: bool = True, keyframe_spacing_deg: float = 0.25, cache_size: int = 8,
                 scatter_scale: float = 1.0):
        self.scene = scene
        self.rig = scene.rig()
        cam = scene.camera
        s = float(resolution_scale)
        self.grid = SensorGrid(round(cam.width * s), round(cam.height * s), cam.pixel_pitch_mm / s,
                               (cam.cx + 0.5) * s - 0.5, (cam.cy + 0.5) * s - 0.5)
        self.bands = Bands.from_spectrum(self.rig.sun.spectrum, band_edges_nm)
        fractions = np.asarray(self.bands.fractions, dtype=np.float64)
        self.band_weights = fractions / fractions.sum() if broadband else fractions
        """Share of the beam irradiance each band carries in the images (dimensionless)."""
        self.f_number = float(f_number if f_number is not None else scene.config.camera.f_number)
        stop = scene.lens.stop_radius_for(self.f_number)
        self.lens = TraceLens.from_lens(scene.lens, stop, self.bands)
        self.alpha_rad = math.radians(self.rig.sun.angular_radius_deg)
        self.path_set: PathSet = build_path_set(self.lens, self.grid, self.alpha_rad, quality or Quality())
        self.scatter_setup: ScatterSetup | None = None
        if scatter:
            self.scatter_setup = build_scatter(self.lens, self.path_set.packed, self.grid,
                                               ScatterModel.from_spec(scene.lens.barrel.scatter).scaled(scatter_scale),
                                               level=max(1, round(16 * s)))
        self.keyframe_spacing_deg = float(keyframe_spacing_deg)
        self._cache: OrderedDict[int, Keyframe] = OrderedDict()
        self._cache_size = int(cache_size)
        self.background_interval = 0.0
        """Knot spacing [s] of the interpolated ghost/flare background of :meth:`total_at` (0 = exact)."""
        self.background_exact_level = 4
        """Paths at this binning level or finer (focused ghosts) stay exact in :meth:`total_at`."""
        self.background_exact_extent_px = 512
        """... and at most this wide [px] (wide veils interpolate well even at level 4)."""
        self._bg_cache: OrderedDict[int, NDArray[np.float32]] = OrderedDict()

    # -- one direction -----------------------------------------------------------------------
    def images(self, sun_vector_camera_frame: NDArray[np.float64]) -> list[PathImage]:
        """Every path's image for a camera-frame sun vector, for a 1 W/m² beam [W/m²]."""
        sun = np.asarray(sun_vector_camera_frame, dtype=np.float64)
        sun = sun / np.linalg.norm(sun)
        unit = self.band_weights
        out = render_paths(self.path_set, sun, unit)
        if self.scatter_setup is not None:
            flare = render_scatter(self.scatter_setup, sun, unit)
            if flare is not None:
                out.append(flare)
        return out

    def render(self, sun_vector_camera_frame: NDArray[np.float64], irradiance_w_m2: float) -> RenderResult:
        """The frame for a camera-frame sun vector and a beam irradiance [W/m²] at the camera."""
        sun = np.asarray(sun_vector_camera_frame, dtype=np.float64)
        placed = [(im, (0.0, 0.0), float(irradiance_w_m2)) for im in self.images(sun)]
        return _result(placed, self.grid, sun / np.linalg.norm(sun), irradiance_w_m2, self.bands, None)

    # -- the scene in time -------------------------------------------------------------------
    @cached_property
    def keyframe_times(self) -> NDArray[np.float64]:
        """Times [s] of the keyframes along the scene's sun path."""
        return keyframe_times(self.rig.sun_vector, self.scene.duration, self.keyframe_spacing_deg)

    def keyframe(self, index: int) -> Keyframe:
        """Keyframe ``index`` (rendered on first use, then cached)."""
        if index in self._cache:
            self._cache.move_to_end(index)
            return self._cache[index]
        t = float(self.keyframe_times[index])
        sun = np.asarray(self.rig.sun_vector(t), dtype=np.float64)
        kf = Keyframe(t, sun / np.linalg.norm(sun), tuple(self.images(sun)))
        self._cache[index] = kf
        while len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return kf

    def _unit_placed(self, t_s: float) -> tuple[list[Placed], float]:
        """(path images, shifts and weights for a 1 W/m² beam, beam irradiance [W/m²]) at ``t_s``."""
        times = self.keyframe_times
        t = float(np.clip(t_s, times[0], times[-1]))
        k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
        a, b = self.keyframe(k), self.keyframe(k + 1)
        sun = np.asarray(self.rig.sun_vector(t), dtype=np.float64)
        beam = float(self.rig.irradiance(t))
        return blend(a, b, t, sun / np.linalg.norm(sun)), beam

    def placed_at(self, t_s: float) -> list[Placed]:
        """Path images, shifts and weights [W/m²] of the frame at time ``t_s`` [s]."""
        placed, beam = self._unit_placed(t_s)
        return [(im, s, w * beam) for im, s, w in placed]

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
            placed = self.placed_at(t_s)
            return compose([p[0] for p in placed], self.grid, [p[1] for p in placed], [p[2] for p in placed])
        placed, beam = self._unit_placed(t_s)
        direct = [p for p in placed if self._exact_path(p[0])]
        t = float(t_s)
        k = math.floor(t / dtk)
        g = t / dtk - k
        lo = self._background_knot(k)
        hi = self._background_knot(k + 1) if g > 0 else lo
        out = np.empty_like(lo)
        _lerp_scaled(lo, hi, np.float32(beam * (1.0 - g)), np.float32(beam * g), out)
        compose_window([p[0] for p in direct], self.grid, [p[1] for p in direct], [p[2] * beam for p in direct], out)
        return out

    def _exact_path(self, im: PathImage) -> bool:
        """Composed exactly at every call of :meth:`total_at` (direct image, focused ghosts)."""
        if im.kind == "direct":
            return True
        return im.level <= self.background_exact_level and im.level * max(im.data.shape) <= self.background_exact_extent_px

    def _background_knot(self, k: int) -> NDArray[np.float32]:
        """Ghosts (coarser than ``background_exact_level``) + flare for a 1 W/m² beam at scene time k·``background_interval`` (cached)."""
        cache = self._bg_cache
        if k in cache:
            cache.move_to_end(k)
            return cache[k]
        placed, _ = self._unit_placed(k * self.background_interval)
        rest = [p for p in placed if not self._exact_path(p[0])]
        img = compose([p[0] for p in rest], self.grid, [p[1] for p in rest], [p[2] for p in rest])
        cache[k] = img
        while len(cache) > 4:
            cache.popitem(last=False)
        return img


def save_npz(result: RenderResult, path: str | Path) -> Path:
    """Write a frame to ``path`` (.npz): ``irradiance``, ``direct``, ``ghosts``, ``scatter``
    (H × W float32 [W/m²], row = y, sum = irradiance), ``ghost_annotations``, ``sun_vector``,
    ``irradiance_w_m2``, ``time_s`` (NaN if none), ``band_edges_nm``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path, irradiance=result.irradiance, direct=result.direct, ghosts=result.ghosts, scatter=result.scatter,
        ghost_annotations=result.ghost_annotations, sun_vector=result.sun_vector,
        irradiance_w_m2=np.float64(result.irradiance_w_m2),
        time_s=np.float64(np.nan if result.time_s is None else result.time_s),
        band_edges_nm=np.asarray(result.band_edges_nm),
    )
    return path


def save_png(result: RenderResult, path: str | Path, *, floor_w_m2: float = 1e-4, annotate_above: float = 1e-4,
             title: str | None = None) -> Path:
    """Write a log-irradiance picture of a frame to ``path`` (.png): log₁₀ of the irradiance
    [W/m²] from ``floor_w_m2`` up, with circles (centroid, 90 % radius) on ghosts whose mean
    irradiance exceeds ``annotate_above`` × the beam irradiance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    img = np.log10(np.maximum(result.irradiance, floor_w_m2))
    h, w = img.shape
    fig, ax = plt.subplots(figsize=(10, 10 * h / w + 0.8), dpi=120)
    im = ax.imshow(img, cmap="inferno", vmin=math.log10(floor_w_m2), vmax=max(img.max(), math.log10(floor_w_m2) + 1),
                   interpolation="nearest")
    for row in result.ghost_annotations:
        if row["mean_relative"] >= annotate_above:
            ax.add_patch(Circle((row["x_px"], row["y_px"]), row["radius_px"], fill=False, color="cyan", lw=0.6, alpha=0.8))
            ax.text(row["x_px"], row["y_px"], row["name"].replace("ghost ", ""), color="cyan", fontsize=6, ha="center", va="center")
    fig.colorbar(im, ax=ax, fraction=0.03, pad=0.01, label="log10 irradiance [W/m²]")
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    sv = result.sun_vector
    field_deg = math.degrees(math.atan2(math.hypot(sv[0], sv[1]), sv[2]))
    ax.set_title(title or f"sun {field_deg:.2f}° off axis, beam {result.irradiance_w_m2:.0f} W/m²"
                 + ("" if result.time_s is None else f", t = {result.time_s:.2f} s"), fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
