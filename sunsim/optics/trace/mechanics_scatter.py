"""Flare from the lens mechanics: Mitsuba-traced scatter maps over sun field angle, tabulated,
cached on disk and drawn by the fast renderer (``RenderOptions(mechanics_scatter=True)``) in
place of its barrel-scatter model (:mod:`~sunsim.optics.trace.scatter`).

For each field angle θ and sun azimuth φ of a table (φ from 0°, the sun along the camera's +x,
to 90°, along +y) the Mitsuba forward reference
(:func:`sunsim.optics.mitsuba_render.trace_class_rays`, path class ``scatter``, the lens
mechanics of :mod:`sunsim.optics.mechanics`: rings, seats, spacers, iris, sensor package,
barrel, all in their anodised finish) traces sun rays that scatter once on the first mechanical
part they meet and reach the sensor plane through the rest of the lens. Scattered directions
are sampled from a mixture of the finish's BSDF and a cone aimed at the next refracting surface
(``aim``; unbiased, ~5× less variance per second than BSDF sampling alone at 20°). Landings are
binned on a square map of the sensor plane, ±``half_mm`` about the axis (the sensor's
half-diagonal plus a margin, so a map can be turned), in irradiance [W/m²] for a 1 W/m² beam,
and smoothed by a Gaussian of ``smooth_bins`` bins.

At run time the maps are interpolated linearly in θ (beyond the last angle held); the sun's
azimuth is folded into 0°–90° by the mechanics' mirror symmetry in x and y (the package's
rectangular window; the point is mirrored with it), and the maps of the two tabulated azimuths
around it, each turned about the optical axis by the remaining angle, are blended linearly;
the result is sampled bilinearly at the centres of the renderer's coarse flare grid. Why more
than one azimuth: the flare's footprint is set partly by the sun's direction (it turns with
it) and partly by the rectangular window (it does not): one map turned from 0° to 90°
under-reads the reference's power on the sensor by 28 % (scene 4, f/8, 25°; 3 % at 0° and 180°).

Measured against the reference (scene 1, f/5, 100 000 rays; power on the sensor): 0.98–1.02
at 17–20° and azimuths between the tabulated ones; 0.95–1.7 where the sun image straddles the
window's edge (a sharp band: there the maps of the nodes are read at the field angle that puts
their sun image as far from the window's edge, :meth:`ScatterTable.node_angle`).

Shortcuts (README "Model limits"): mirror symmetry in x and y is assumed (the iris's seven
blades break it; they are seen at the tabulated azimuths only); single scatter, once, on the
first part met (light the glass reflects onto the mechanics, and light scattered twice, is not
followed); the map is smoothed by ``smooth_bins`` (≈ 25 full-resolution pixels at the default)
and keeps Monte-Carlo noise of a few per cent per smoothing kernel where the flare is faint
(the power's standard error is stored); an angle whose pilot batch finds no light is stored as
zero (its flare is below ~1e-13 W for a 1 W/m² beam, the pilot's reach).

Cache: ``$SUNSIM_CACHE_DIR/mechanics-scatter/<key>.npz``, the key a hash of :data:`VERSION`,
the lens inputs (:func:`~sunsim.optics.trace.clipping.lens_inputs`), the angles, ray count,
seed, azimuths, aim, map size and smoothing. The map is in millimetres on the sensor plane, so one table
serves every resolution of a lens and f-number.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter, map_coordinates

from sunsim.optics.trace.clipping import cache_dir, cached_table, field_angle_deg, lens_inputs
from sunsim.optics.trace.images import PathImage, SensorGrid

VERSION = 2
"""Version of the table's definition (bump when the reference, the sampling or the binning change)."""

DEFAULT_ANGLES_DEG = (0.0, 2.5, *(2.75 + 0.25 * k for k in range(18)), 7.5, 8.0, 9.0, 10.0, 12.0, 13.0, 14.0, 15.0,
                      16.0, 17.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 29.0, 30.0, 32.0, 35.0)
"""Field angles [deg] of the default table. For the Sun-E lens two bands carry light: 2.9–6.5°,
where the sun image straddles the edge of the sensor package's window (its walls scatter onto
the die: up to ~3 % of the direct image's power, over a fraction of a degree, so in 0.25°
steps), and 16–29° at f/5, where the beam reaches the parts behind the stop."""

DEFAULT_AZIMUTHS_DEG = (0.0, 22.5, 45.0, 67.5, 90.0)
"""Sun azimuths [deg] of the default table (the others follow by the mechanics' mirror symmetry
in x and y and by turning the nearest two maps)."""

MAP_BINS = 64
"""Bins across the default map."""

MARGIN_MM = 0.25
"""Map half-width beyond the sensor's half-diagonal [mm]."""

WINDOW_BAND_MM = 1.0
"""How far [mm] outside the package window's edge a sun image is matched by its distance from
the edge when azimuths are blended (beyond, by field angle)."""


@dataclass(frozen=True, eq=False)
class ScatterTable:
    """Scatter maps (angles × azimuths × bins × bins) [W/m² per W/m² of beam] over ±``half_mm``
    [mm] of the lens-frame sensor plane (row = y, column = x), their powers on the map and
    standard errors [W] (angles × azimuths), at field angles ``angles_deg`` and sun azimuths
    ``azimuths_deg`` (from 0 to 90) [deg]."""

    angles_deg: NDArray[np.float64]
    azimuths_deg: NDArray[np.float64]
    maps: NDArray[np.float64]
    half_mm: float
    power_w: NDArray[np.float64]
    stderr_w: NDArray[np.float64]
    rays: int
    seed: int
    aim: float
    smooth_bins: float
    window_mm: tuple[float, float] = (0.0, 0.0)
    """Half width and half height [mm] of the sensor package's window (0: none)."""
    efl_mm: float = 0.0
    """Focal length [mm] that places the sun image at efl·tan θ (0: no window matching)."""
    version: int = VERSION

    @property
    def bin_mm(self) -> float:
        """Map bin size [mm]."""
        return 2.0 * self.half_mm / self.maps.shape[-1]

    def map_at(self, field_deg: float, k: int = 0) -> NDArray[np.float64]:
        """The map of azimuth ``k`` at field angle ``field_deg`` [deg], linear between the
        table's angles, held beyond them."""
        a = self.angles_deg
        if field_deg <= a[0]:
            return self.maps[0, k]
        if field_deg >= a[-1]:
            return self.maps[-1, k]
        i = int(np.searchsorted(a, field_deg, side="right")) - 1
        f = (field_deg - a[i]) / (a[i + 1] - a[i])
        return (1.0 - f) * self.maps[i, k] + f * self.maps[i + 1, k]

    def _sample(self, m: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64], turn_rad: float):
        c, si = math.cos(turn_rad), math.sin(turn_rad)
        xr, yr = c * x + si * y, -si * x + c * y  # the point turned back by turn_rad
        col = (xr + self.half_mm) / self.bin_mm - 0.5
        row = (yr + self.half_mm) / self.bin_mm - 0.5
        return map_coordinates(m, [row, col], order=1, mode="constant", cval=0.0)

    def _window_sdf(self, x: float, y: float) -> float:
        """Signed distance [mm] of a first-quadrant sun-image position from the window's edge."""
        qx, qy = x - self.window_mm[0], y - self.window_mm[1]
        return math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0)

    def node_angle(self, theta_deg: float, phi_deg: float, node_deg: float) -> float:
        """The field angle [deg] at which a tabulated azimuth ``node_deg`` sees what the sun at
        (``theta_deg``, ``phi_deg``) sees near the package window: the same signed distance of
        the sun image (at efl·tan θ) from the window's edge. Away from the window (more than
        :data:`WINDOW_BAND_MM` outside it) and without a window, θ itself."""
        if self.efl_mm <= 0 or min(self.window_mm) <= 0:
            return theta_deg
        rho = self.efl_mm * math.tan(math.radians(theta_deg))
        p = math.radians(phi_deg)
        d = self._window_sdf(rho * math.cos(p), rho * math.sin(p))
        if d > WINDOW_BAND_MM:
            return theta_deg
        u = (math.cos(math.radians(node_deg)), math.sin(math.radians(node_deg)))
        lo, hi = 0.0, 4.0 * (max(self.window_mm) + WINDOW_BAND_MM)
        for _ in range(48):  # the distance grows along the ray: bisection
            mid = 0.5 * (lo + hi)
            if self._window_sdf(mid * u[0], mid * u[1]) < d:
                lo = mid
            else:
                hi = mid
        return math.degrees(math.atan2(0.5 * (lo + hi), self.efl_mm))

    def irradiance(self, x_mm: NDArray[np.float64], y_mm: NDArray[np.float64], sun_camera: NDArray[np.float64]) -> NDArray[np.float64]:
        """Irradiance [W/m² per W/m² of beam] at lens-frame sensor-plane points (x, y) [mm] for a
        camera-frame sun vector: its azimuth φ is folded into [0°, 90°] by the mirror symmetry
        of the mechanics in x and y (the point mirrored with it), and the maps of the two
        tabulated azimuths around it, each turned by the rest and read at the field angle that
        puts the sun image as far from the package window's edge (:meth:`node_angle`), are
        blended linearly."""
        s = np.asarray(sun_camera, np.float64)
        theta = field_angle_deg(s)
        x = np.asarray(x_mm, np.float64) * (1.0 if s[0] >= 0 else -1.0)
        y = np.asarray(y_mm, np.float64) * (1.0 if s[1] >= 0 else -1.0)
        phi = math.degrees(math.atan2(abs(s[1]), abs(s[0])))
        az = self.azimuths_deg
        if len(az) == 1 or phi <= az[0]:
            pairs = [(0, 1.0)]
        elif phi >= az[-1]:
            pairs = [(len(az) - 1, 1.0)]
        else:
            k = int(np.searchsorted(az, phi, side="right")) - 1
            f = (phi - az[k]) / (az[k + 1] - az[k])
            pairs = [(k, 1.0 - f), (k + 1, f)]
        out = np.zeros(np.shape(x))
        for k, w in pairs:
            m = self.map_at(self.node_angle(theta, phi, float(az[k])), k)
            if w > 0 and m.any():
                out += w * self._sample(m, x, y, math.radians(phi - az[k]))
        return np.maximum(out, 0.0)

    def image(self, grid: SensorGrid, level: int, sun_camera: NDArray[np.float64], scale: float = 1.0) -> PathImage | None:
        """The flare image on ``grid``'s level-``level`` pixels [W/m² per W/m² of beam] × ``scale``
        (None when the table holds no light at this angle)."""
        rows, cols = grid.level_shape(level)
        jj, ii = np.mgrid[0:rows, 0:cols]
        px, py = level * ii + 0.5 * (level - 1), level * jj + 0.5 * (level - 1)
        x, y = (grid.cx - px) * grid.pitch_mm, (grid.cy - py) * grid.pitch_mm
        img = self.irradiance(x, y, sun_camera) * float(scale)
        if not img.any():
            return None
        area_m2 = (level * grid.pitch_mm * 1e-3) ** 2
        return PathImage("scatter", "scatter", None, None, level, 0, 0, img.astype(np.float32), np.zeros((2, 2)),
                         float(img.sum() * area_m2), extra={"source": "mechanics scatter table"})

    def save(self, path: Path) -> None:
        """Write the table (npz, atomically)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, angles_deg=self.angles_deg, azimuths_deg=self.azimuths_deg, maps=self.maps, half_mm=self.half_mm, power_w=self.power_w,
                 stderr_w=self.stderr_w, rays=self.rays, seed=self.seed, aim=self.aim, smooth_bins=self.smooth_bins,
                 window_mm=np.asarray(self.window_mm), efl_mm=self.efl_mm, version=self.version)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> ScatterTable:
        """Read a table written by :meth:`save`."""
        with np.load(path) as z:
            return cls(z["angles_deg"], z["azimuths_deg"], z["maps"], float(z["half_mm"]), z["power_w"], z["stderr_w"], int(z["rays"]),
                       int(z["seed"]), float(z["aim"]), float(z["smooth_bins"]),
                       (float(z["window_mm"][0]), float(z["window_mm"][1])), float(z["efl_mm"]), int(z["version"]))


def map_half_mm(grid: SensorGrid) -> float:
    """Half-width [mm] of the map: the active area's half-diagonal plus :data:`MARGIN_MM`."""
    return 0.5 * math.hypot(grid.width * grid.pitch_mm, grid.height * grid.pitch_mm) + MARGIN_MM


def table_key(renderer, angles_deg, azimuths_deg, rays: int, seed: int, aim: float, bins: int, smooth_bins: float) -> str:
    """Hash of everything a table depends on (see the module docstring)."""
    data = {**lens_inputs(renderer), "kind": "mechanics-scatter", "version": VERSION,
            "angles": [float(a) for a in angles_deg], "azimuths": [float(a) for a in azimuths_deg], "rays": rays, "seed": seed, "aim": aim, "bins": bins,
            "smooth": smooth_bins}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:24]


def _increasing(values, name: str, hi: float) -> NDArray[np.float64]:
    v = np.asarray(values, np.float64)
    if v.ndim != 1 or v.size == 0 or np.any(np.diff(v) <= 0) or v[0] < 0 or v[-1] > hi:
        raise ValueError(f"{name} must be increasing, within 0..{hi:g} [deg], got {values}")
    return v


def build_table(renderer, angles_deg=DEFAULT_ANGLES_DEG, rays: int = 150_000, seed: int = 0, *,
                azimuths_deg=DEFAULT_AZIMUTHS_DEG, aim: float = 0.9, bins: int = MAP_BINS, smooth_bins: float = 1.0,
                rings: int = 32, sectors: int = 128, progress: bool = False) -> ScatterTable:
    """Trace the table for a fast :class:`~sunsim.optics.render.Renderer` (its lens, f-number,
    bands and sensor area): ``rays`` sun rays per angle and azimuth (~8 s each with light at
    150 000 rays on 2 cores; one whose pilot finds none costs the pilot: 4–5 min for the
    default table of the Sun-E lens)."""
    from sunsim.optics.mitsuba_render import ReferenceScene, power_and_error, trace_class_rays

    angles = _increasing(angles_deg, "angles", 90.0)
    azimuths = _increasing(azimuths_deg, "azimuths", 90.0)
    mech = ReferenceScene(renderer, True, rings=rings, sectors=sectors, dispersion=False)
    half = map_half_mm(renderer.grid)
    bin_mm = 2.0 * half / bins
    maps = np.zeros((len(angles), len(azimuths), bins, bins))
    power = np.zeros((len(angles), len(azimuths)))
    se = np.zeros_like(power)
    steps = [(a, k) for a in range(len(angles)) for k in range(len(azimuths))]
    if progress:
        from rich.progress import track

        steps = track(steps, description="mechanics scatter table")
    for a, k in steps:
        t, p = math.radians(angles[a]), math.radians(azimuths[k])
        sun = np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])
        i, x, y, pw = trace_class_rays(mech, sun, "scatter", rays, seed + len(azimuths) * a + k, aim,
                                          skip_if_pilot_empty=True)
        if i.size == 0:
            continue
        col = np.floor((x + half) / bin_mm).astype(np.int64)
        row = np.floor((y + half) / bin_mm).astype(np.int64)
        on = (col >= 0) & (col < bins) & (row >= 0) & (row < bins)
        q = pw.sum(axis=1)
        img = np.bincount(row[on] * bins + col[on], weights=q[on], minlength=bins * bins).reshape(bins, bins)
        img /= (bin_mm * 1e-3) ** 2
        if smooth_bins > 0:
            img = gaussian_filter(img, smooth_bins, mode="constant")
        maps[a, k] = img
        power[a, k], se[a, k] = power_and_error(i[on], q[on], rays)
    from sunsim.optics.mechanics import mechanics_of

    w, h = mechanics_of(renderer.scene.lens).sensor_package.window
    return ScatterTable(angles, azimuths, maps, half, power, se, rays, seed, aim, smooth_bins,
                        (0.5 * float(w), 0.5 * float(h)), float(renderer.scene.lens.efl_mm))


def scatter_table(renderer, angles_deg=DEFAULT_ANGLES_DEG, rays: int = 150_000, seed: int = 0, *,
                  azimuths_deg=DEFAULT_AZIMUTHS_DEG, aim: float = 0.9, bins: int = MAP_BINS, smooth_bins: float = 1.0,
                  cache: bool = True, progress: bool = False) -> ScatterTable:
    """The cached table for ``renderer`` (built with :func:`build_table` on first use)."""
    key = table_key(renderer, angles_deg, azimuths_deg, rays, seed, aim, bins, smooth_bins)
    path = cache_dir("mechanics-scatter") / f"{key}.npz"
    return cached_table(path, ScatterTable.load, VERSION,
                        lambda: build_table(renderer, angles_deg, rays, seed, azimuths_deg=azimuths_deg, aim=aim,
                                            bins=bins, smooth_bins=smooth_bins, progress=progress), cache)
