"""Barrel scatter: sunlight that meets the barrel wall, is scattered by it and reaches the sensor
through the rest of the lens — the off-axis flare that appears when the Sun is far off axis or
outside the field.

Model:

* **Where the light hits.** The direct path is traced over the whole barrel opening (a fixed
  lattice, one direction: the disk centre); rays that meet the barrel wall in an air gap
  (:mod:`~sunsim.optics.trace.kernel`) deposit their power on it. The wall is cut into patches
  (z bins of about ``patch_mm`` per gap × ``phi_bins`` in azimuth); each hit is shared between
  the four nearest patch centres with bilinear (tent) weights, so patch powers change smoothly
  with the sun direction.
* **How it scatters.** Each patch scatters with the lens file's ``[barrel] scatter`` BSDF:
  Lambertian with total reflectance ρ, or Harvey–Shack ``b0 (1 + (|β − β₀|/l)²)^(s/2)`` [1/sr]
  with β, β₀ the projections of the scattered and of the specular direction on the wall's
  tangent plane (β₀ from the power-weighted mean incident direction of the patch).
* **Where it goes.** From the centre of every pixel of a coarse sensor grid, a fixed set of
  stratified cosine-weighted directions is traced back through the lens once (Fresnel
  losses, hard apertures); the rays that end on the wall link the pixel to a patch with a
  gain (throughput × solid angle / patch area). A pixel's flare irradiance is then the
  quadrature Σ BSDF × patch irradiance × gain over its links. Per frame only the patch powers
  change (smoothly), so the flare image is deterministic and temporally coherent.

Shortcuts (README "Model limits"): single scattering off the barrel wall only (lens edges,
retaining rings, the iris and the sensor package absorb); light scattered towards the front
is not followed; ghost-path light reaching the wall is not scattered; one incident direction
per patch for the Harvey lobe, whose narrow specular core the fixed ray set samples coarsely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter
from scipy.sparse import csr_matrix

from sunsim.optics.trace.images import PathImage, SensorGrid
from sunsim.optics.trace.kernel import PackedLens, PathTable, Rays, trace
from sunsim.optics.trace.lens_data import TraceLens
from sunsim.optics.trace.paths import Mode, Path, direct_path
from sunsim.optics.trace.sampling import Lattice, Rect, camera_to_lens, sun_rays


@dataclass(frozen=True)
class ScatterModel:
    """The wall's BSDF: ``kind`` ``"lambertian"`` (``reflectance``) or ``"harvey"`` (``b0`` [1/sr],
    ``s``, ``l``)."""

    kind: str
    reflectance: float = 0.0
    b0: float = 0.0
    s: float = 0.0
    l: float = 1.0  # noqa: E741

    @classmethod
    def from_spec(cls, spec) -> ScatterModel:
        """From a lens file's ``[barrel] scatter`` entry."""
        if spec.model == "lambertian":
            return cls("lambertian", reflectance=spec.reflectance)
        return cls("harvey", b0=spec.b0, s=spec.s, l=spec.l)

    def scaled(self, factor: float) -> ScatterModel:
        """The same BSDF shape, ``factor`` × brighter (reflectance or b0): single-scatter flare
        is linear in it."""
        if not factor >= 0:
            raise ValueError(f"scatter scale must be >= 0, got {factor}")
        return ScatterModel(self.kind, self.reflectance * factor, self.b0 * factor, self.s, self.l)

    def bsdf(self, beta: NDArray[np.float64], beta0: NDArray[np.float64]) -> NDArray[np.float64]:
        """BSDF [1/sr] for tangent-plane projections ``beta`` (..., 2) of the scattered and
        ``beta0`` (..., 2) of the specular direction."""
        if self.kind == "lambertian":
            return np.full(beta.shape[:-1], self.reflectance / math.pi)
        d = np.linalg.norm(beta - beta0, axis=-1)
        return self.b0 * (1.0 + (d / self.l) ** 2) ** (0.5 * self.s)


@dataclass(frozen=True)
class Gap:
    """An air gap with barrel wall: light there next meets surface ``first``; wall z range [mm]."""

    first: int
    z0: float
    z1: float
    bins: int


@dataclass(frozen=True, eq=False)
class ScatterSetup:
    """Fixed data of the barrel-scatter model for one lens, f-number and sensor."""

    lens: TraceLens
    packed: PackedLens
    table: PathTable
    grid: SensorGrid
    model: ScatterModel
    gaps: tuple[Gap, ...]
    phi_bins: int
    primary: Lattice
    level: int
    ray_patch: NDArray[np.int64]      # per (pixel, patch) link: the wall patch
    ray_pixel: NDArray[np.int64]      # its level pixel (row-major)
    ray_gain: NDArray[np.float64]     # (n, bands) Σ throughput × π / samples / patch area [1/mm²]
    ray_beta: NDArray[np.float64]     # (n, 2) mean wall-tangent projection of the scattered direction
    samples: int
    blur_px: float

    @cached_property
    def matrices(self) -> list:
        """Per band, the sparse (pixels × patches) gain matrix of the links [1/mm²]."""
        rows, cols = self.grid.level_shape(self.level)
        return [csr_matrix((self.ray_gain[:, b], (self.ray_pixel, self.ray_patch)), shape=(rows * cols, self.patches))
                for b in range(self.ray_gain.shape[1])]

    @property
    def patches(self) -> int:
        """Number of wall patches."""
        return sum(g.bins for g in self.gaps) * self.phi_bins


def _sag(c: float, h: float) -> float:
    return c * h * h / (1.0 + math.sqrt(max(0.0, 1.0 - (c * h) ** 2)))


def wall_gaps(lens: TraceLens, patch_mm: float) -> tuple[Gap, ...]:
    """The air gaps of ``lens`` along its barrel wall, each cut into ~``patch_mm`` [mm] z bins."""
    rb = lens.barrel_radius
    zb0, zb1 = lens.barrel_z

    def edge(k: int) -> float:
        c = lens.curvature[k]
        h = rb if abs(c * rb) < 1 else lens.semi_aperture[k]
        return float(lens.z[k] + _sag(c, h))

    out = []
    if edge(0) > zb0:
        out.append((0, zb0, edge(0)))
    for k in range(lens.count - 2):
        if lens.medium_is_air(k, after=True):
            out.append((k + 1, max(edge(k), zb0), min(edge(k + 1), zb1)))
    return tuple(Gap(k, z0, z1, max(1, math.ceil((z1 - z0) / patch_mm))) for k, z0, z1 in out if z1 > z0)


def _patch_of(gaps: tuple[Gap, ...], phi_bins: int, pos: NDArray[np.float64]) -> NDArray[np.int64]:
    """Index of the wall patch containing each point ``pos`` (n, 3) [mm] (−1 if none)."""
    out = np.full(len(pos), -1, dtype=np.int64)
    phi = np.mod(np.arctan2(pos[:, 1], pos[:, 0]), 2 * math.pi)
    pb = np.minimum((phi / (2 * math.pi) * phi_bins).astype(np.int64), phi_bins - 1)
    base = 0
    for g in gaps:
        inside = (pos[:, 2] >= g.z0) & (pos[:, 2] <= g.z1)
        zb = np.minimum(((pos[inside, 2] - g.z0) / (g.z1 - g.z0) * g.bins).astype(np.int64), g.bins - 1)
        out[inside] = base + zb * phi_bins + pb[inside]
        base += g.bins * phi_bins
    return out


def _hemisphere(n: int) -> NDArray[np.float64]:
    """n² stratified cosine-weighted unit vectors about +z (x, y, z)."""
    g = (np.arange(n) + 0.5) / n
    u, v = [a.ravel() for a in np.meshgrid(g, g)]
    return np.stack([np.sqrt(u) * np.cos(2 * math.pi * v), np.sqrt(u) * np.sin(2 * math.pi * v), np.sqrt(1.0 - u)], -1)


def gather_path(count: int) -> Path:
    """From the sensor plane back through every surface to the front (the barrel wall stops it)."""
    return Path("scatter", count - 1, None, tuple([(m, Mode.TRANSMIT) for m in range(count - 2, -1, -1)] + [(0, Mode.ESCAPE)]), 0)


def build_scatter(lens: TraceLens, packed_lens: PackedLens, grid: SensorGrid, model: ScatterModel, *,
                  level: int = 16, patch_mm: float = 1.0, phi_bins: int = 32, directions: int = 16,
                  primary_size: int = 128) -> ScatterSetup:
    """Trace the fixed gather rays (once): from the centre of every level-``level`` sensor pixel,
    ``directions``² stratified cosine-weighted directions back through the lens; those that end
    on the barrel wall link the pixel to a wall patch. ``primary_size`` lattice points across the
    opening for the per-frame primary trace.

    Each link carries throughput × π / directions² / patch area, so that the pixel's irradiance
    is Σ BSDF × (patch power) × gain — the cosine-weighted quadrature of the wall's radiance
    over the pixel's hemisphere (radiance of a patch = BSDF × its irradiance).
    """
    gaps = wall_gaps(lens, patch_mm)
    rows, cols = grid.level_shape(level)
    jj, ii = [a.ravel() for a in np.mgrid[0:rows, 0:cols]]
    px, py = level * ii + 0.5 * (level - 1), level * jj + 0.5 * (level - 1)
    xmm, ymm = (grid.cx - px) * grid.pitch_mm, (grid.cy - py) * grid.pitch_mm
    dirs = _hemisphere(directions) * np.array([1.0, 1.0, -1.0])  # towards the lens
    nd = len(dirs)
    o = np.repeat(np.stack([xmm, ymm, np.full(xmm.shape, lens.sensor_z - 1e-4)], -1), nd, axis=0)
    d = np.tile(dirs, (len(xmm), 1))
    n, nb = len(o), lens.bands.count
    res = trace(packed_lens, PathTable.pack([gather_path(lens.count)], lens),
                Rays(o.astype(np.float32), d.astype(np.float32), np.ones((n, nb), np.float32),
                     np.zeros(n, np.uint32), np.zeros(n, np.float32)), wall=True)
    patch = _patch_of(gaps, phi_bins, res.wall_pos.astype(np.float64))
    hit = (res.wall_power.sum(axis=1) > 0) & (patch >= 0)
    area = np.array([(g.z1 - g.z0) / g.bins * 2 * math.pi * lens.barrel_radius / phi_bins
                     for g in gaps for _ in range(g.bins * phi_bins)])
    gain = res.wall_power[hit].astype(np.float64) * (math.pi / nd) / area[patch[hit]][:, None]
    out_dir = -res.wall_dir[hit].astype(np.float64)  # the scattered light's direction
    ph = np.arctan2(res.wall_pos[hit, 1], res.wall_pos[hit, 0])
    beta = np.stack([-np.sin(ph) * out_dir[:, 0] + np.cos(ph) * out_dir[:, 1], out_dir[:, 2]], -1)
    pixel = np.repeat(np.arange(len(xmm)), nd)[hit]
    # Links with the same (pixel, patch) add up (the BSDF is taken at their mean direction).
    npatch = sum(g.bins for g in gaps) * phi_bins
    key, inverse = np.unique(pixel * npatch + patch[hit], return_inverse=True)
    g_sum = np.stack([np.bincount(inverse, weights=gain[:, b], minlength=len(key)) for b in range(nb)], -1)
    wsum = gain.sum(axis=1)
    beta = np.stack([np.bincount(inverse, weights=wsum * beta[:, c], minlength=len(key)) for c in range(2)], -1)
    beta /= np.maximum(g_sum.sum(axis=1), 1e-300)[:, None]
    pixel, link_patch, gain = key // npatch, key % npatch, g_sum
    return ScatterSetup(
        lens=lens, packed=packed_lens, table=PathTable.pack([direct_path(lens.count)], lens), grid=grid, model=model,
        gaps=gaps, phi_bins=phi_bins, primary=Lattice(lens.barrel_radius, primary_size), level=level,
        ray_patch=link_patch, ray_pixel=pixel, ray_gain=gain, ray_beta=beta, samples=nd, blur_px=0.5,
    )


def wall_power(sc: ScatterSetup, sun: NDArray[np.float64], band_irradiance: NDArray[np.float64]):
    """Power [W] per band hitting each wall patch, and each patch's mean incident direction.

    Returns (patches, bands) powers, (patches, 3) unit directions (zero where nothing hits),
    and the total wall power per band [W].
    """
    lat = sc.primary
    rect = Rect(0, lat.size, 0, lat.size)
    d = camera_to_lens(np.asarray(sun, dtype=np.float64)[None] / np.linalg.norm(sun))
    o, dd, pw = sun_rays(lat, rect, d, np.asarray(band_irradiance, dtype=np.float64)[None], sc.lens.entrance_z)
    res = trace(sc.packed, sc.table, Rays(o, dd, pw, np.zeros(len(pw), np.uint32), np.full(len(pw), lat.spacing, np.float32)),
                wall=True)
    hit = res.wall_power.sum(axis=1) > 0
    p, pos, dirs = res.wall_power[hit].astype(np.float64), res.wall_pos[hit].astype(np.float64), res.wall_dir[hit].astype(np.float64)
    nb = p.shape[1]
    out = np.zeros((sc.patches, nb))
    mean_dir = np.zeros((sc.patches, 3))
    phi = np.mod(np.arctan2(pos[:, 1], pos[:, 0]), 2 * math.pi) / (2 * math.pi) * sc.phi_bins - 0.5
    base = 0
    for g in sc.gaps:
        inside = (pos[:, 2] >= g.z0) & (pos[:, 2] <= g.z1)
        zc = (pos[inside, 2] - g.z0) / (g.z1 - g.z0) * g.bins - 0.5
        ph = phi[inside]
        z0 = np.floor(zc).astype(int)
        p0 = np.floor(ph).astype(int)
        fz, fp = zc - z0, ph - p0
        for dz_, wz in ((0, 1 - fz), (1, fz)):
            zi = np.clip(z0 + dz_, 0, g.bins - 1)
            for dp, wp in ((0, 1 - fp), (1, fp)):
                pi_ = np.mod(p0 + dp, sc.phi_bins)
                idx = base + zi * sc.phi_bins + pi_
                wgt = wz * wp
                for b in range(nb):
                    out[:, b] += np.bincount(idx, weights=wgt * p[inside, b], minlength=sc.patches)
                tot = p[inside].sum(axis=1) * wgt
                for c in range(3):
                    mean_dir[:, c] += np.bincount(idx, weights=tot * dirs[inside, c], minlength=sc.patches)
        base += g.bins * sc.phi_bins
    norm = np.linalg.norm(mean_dir, axis=1, keepdims=True)
    mean_dir = np.where(norm > 0, mean_dir / np.where(norm > 0, norm, 1), 0.0)
    return out, mean_dir, p.sum(axis=0)


def render_scatter(sc: ScatterSetup, sun: NDArray[np.float64], band_irradiance: NDArray[np.float64]) -> PathImage | None:
    """The barrel-scatter (flare) image for one sun direction (camera-frame unit vector ``sun``,
    beam irradiance per band [W/m²]); None when no light reaches the sensor this way."""
    patch_p, patch_dir, total = wall_power(sc, sun, band_irradiance)
    if not np.any(patch_p) or sc.ray_patch.size == 0:
        return None
    rows, cols = sc.grid.level_shape(sc.level)
    if sc.model.kind == "lambertian":
        img = sum(m @ patch_p[:, b] for b, m in enumerate(sc.matrices)) * (sc.model.reflectance / math.pi * 1e6)
    else:
        pp = patch_p[sc.ray_patch]  # (n, bands) power on the link's patch [W]
        f = sc.model.bsdf(sc.ray_beta, _specular_beta(sc, patch_dir[sc.ray_patch]))
        q = (pp * sc.ray_gain).sum(axis=1) * f * 1e6  # W/mm² → W/m²
        img = np.bincount(sc.ray_pixel, weights=q, minlength=rows * cols)
    img = img.reshape(rows, cols)
    if not img.any():
        return None
    m = 1
    canvas = np.pad(img, m, mode="edge")
    if sc.blur_px > 0:
        canvas = gaussian_filter(canvas, sc.blur_px, mode="nearest")
    area_m2 = (sc.level * sc.grid.pitch_mm * 1e-3) ** 2
    return PathImage("scatter", "scatter", None, None, sc.level, -m, -m, canvas.astype(np.float32),
                     np.zeros((2, 2)), float(img.sum() * area_m2), extra={"wall_power_w": total})


def _specular_beta(sc: ScatterSetup, incident: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tangent-plane projection (t1, t2) of the specular direction for each secondary ray."""
    # Per ray: its patch's azimuth gives the local frame; recover it from the patch index.
    per_gap = sc.phi_bins
    pb = np.mod(sc.ray_patch, per_gap)
    ph = (pb + 0.5) * 2 * math.pi / sc.phi_bins
    t1 = np.stack([-np.sin(ph), np.cos(ph), np.zeros_like(ph)], -1)
    nrm = np.stack([-np.cos(ph), -np.sin(ph), np.zeros_like(ph)], -1)
    refl = incident - 2.0 * np.sum(incident * nrm, axis=1, keepdims=True) * nrm
    return np.stack([np.sum(refl * t1, axis=1), refl[:, 2]], -1)
