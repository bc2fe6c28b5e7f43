"""Clipping of the sequential paths by the lens mechanics: one transmission factor per path and
sun field angle, from the Mitsuba forward reference, tabulated, cached on disk and applied by
the fast renderer (``RenderOptions(mechanics_clipping=True)``).

The fast tracer clips light at each surface's clear aperture and at the barrel wall; the
mechanics (:mod:`sunsim.optics.mechanics`: retaining rings standing in front of/behind the
glass, spacers, an iris of blades with a thickness, the sensor package's window) clip where
they stand *between* surfaces. For each path (direct, ghost i-j) the factor is

    T(θ) = P_mechanics(θ) / P_mount(θ)

the power landing on the sensor's active area in the Mitsuba scene with the mechanics over
that in the scene with the fast tracer's mount, both traced with the same rays
(:func:`sunsim.optics.mitsuba_render.transmission_factors`), at field angles θ of the sun
(azimuth 0: the sun along the camera's +x). Between the table's angles T is interpolated
linearly; beyond the last it is held; where no light of the path reaches the active area in
the mount scene T is 1 (nothing to scale).

Shortcuts (README "Model limits"): one factor per path scales the whole path image (the
mechanics may clip one side of a wide ghost more than the other: that shape change is not
modelled); the table is over field angle only (the iris blades' and the package window's
azimuthal dependence is averaged out at azimuth 0); Monte-Carlo noise of a few 10⁻³ (the
standard error is stored with the table).

Cache: ``$SUNSIM_CACHE_DIR/clipping/<key>.npz`` (default ``~/.cache/sunsim``), the key a hash
of :data:`VERSION`, the lens file's prescription and mechanics, the stop radius, band weights,
active area, solar radius, angles, ray count and seed — the same inputs give the same table.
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

from sunsim.optics.trace.images import PathImage

VERSION = 1
"""Version of the table's definition (bump when the reference or the mechanics change)."""

DEFAULT_ANGLES_DEG = (0.0, 1.5, 3.0, 4.5, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 25.0, 30.0)
"""Field angles [deg] of the default table (the sensor's half-diagonal field is ~5.1°; the Sun-E
scenes reach 30°)."""


@dataclass(frozen=True, eq=False)
class ClippingTable:
    """Factors (paths × angles) and their standard errors, dimensionless."""

    names: tuple[str, ...]
    angles_deg: NDArray[np.float64]
    factors: NDArray[np.float64]
    stderr: NDArray[np.float64]
    rays: int
    seed: int
    version: int = VERSION

    def factor(self, name: str, field_deg: float) -> float:
        """T of path ``name`` at field angle ``field_deg`` [deg] (1 for unknown paths)."""
        if name not in self.names:
            return 1.0
        row = self.factors[self.names.index(name)]
        ok = np.isfinite(row)
        if not ok.any():
            return 1.0
        return float(np.interp(field_deg, self.angles_deg[ok], row[ok]))

    def save(self, path: Path) -> None:
        """Write the table (npz, atomically)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, names=np.array(self.names), angles_deg=self.angles_deg, factors=self.factors,
                 stderr=self.stderr, rays=self.rays, seed=self.seed, version=self.version)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> ClippingTable:
        """Read a table written by :meth:`save`."""
        with np.load(path) as z:
            return cls(tuple(str(n) for n in z["names"]), z["angles_deg"], z["factors"], z["stderr"],
                       int(z["rays"]), int(z["seed"]), int(z["version"]))


def field_angle_deg(sun_camera: NDArray[np.float64]) -> float:
    """Angle [deg] between a camera-frame sun vector and the optical axis."""
    s = np.asarray(sun_camera, np.float64)
    return math.degrees(math.atan2(math.hypot(s[0], s[1]), s[2]))


def cache_dir(kind: str = "clipping") -> Path:
    """Folder of the cached tables of ``kind`` (``$SUNSIM_CACHE_DIR/<kind>``, default
    ``~/.cache/sunsim/<kind>``)."""
    root = os.environ.get("SUNSIM_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "sunsim")
    return Path(root) / kind


def lens_inputs(renderer) -> dict:
    """What a Mitsuba-traced table of ``renderer`` depends on besides its own settings: the lens
    file's prescription, coatings, barrel and mechanics, the stop radius, band weights and edges,
    the sensor's active area and the solar radius (JSON-ready)."""
    from sunsim.optics.mechanics import mechanics_of

    model = renderer.scene.lens
    g = renderer.grid
    return {
        "surfaces": [s.model_dump(mode="json") for s in model.spec.surfaces],
        "coatings": {k: v.model_dump(mode="json") for k, v in model.spec.coatings.items()},
        "barrel": model.spec.barrel.model_dump(mode="json"), "mechanics": mechanics_of(model).model_dump(mode="json"),
        "stop": round(float(renderer.lens.semi_aperture[renderer.lens.stop_index]), 9),
        "bands": [round(float(b), 9) for b in renderer.band_weights], "edges": list(renderer.bands.edges_nm),
        "area": [round(g.width * g.pitch_mm, 6), round(g.height * g.pitch_mm, 6)],
        "alpha": round(float(renderer.alpha_rad), 12),
    }


def table_key(renderer, angles_deg, rays: int, seed: int, paths: tuple[str, ...] | None = None) -> str:
    """Hash of everything a table depends on (see the module docstring)."""
    data = {**lens_inputs(renderer), "version": VERSION, "angles": [float(a) for a in angles_deg], "rays": rays,
            "seed": seed, "paths": None if paths is None else list(paths)}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:24]


def build_table(renderer, angles_deg=DEFAULT_ANGLES_DEG, rays: int = 5000, seed: int = 0, *, rings: int = 32,
                sectors: int = 128, progress: bool = False, paths: tuple[str, ...] | None = None) -> ClippingTable:
    """Trace the table for a fast :class:`~sunsim.optics.render.Renderer` (its lens, f-number,
    bands and sensor): every sequential path (or those named in ``paths``) at every angle,
    ``rays`` rays per path and angle (~3–5 min for all 79 paths, 5000 rays, 12 angles on 2 cores)."""
    from sunsim.optics.mitsuba_render import ReferenceScene, transmission_factors

    plain = ReferenceScene(renderer, None, rings=rings, sectors=sectors, dispersion=False)
    mech = ReferenceScene(renderer, True, rings=rings, sectors=sectors, dispersion=False)
    names = tuple(p.name for p in renderer.path_set.paths) if paths is None else tuple(paths)
    angles = np.asarray(angles_deg, np.float64)
    f = np.full((len(names), len(angles)), np.nan)
    se = np.full_like(f, np.nan)
    steps = range(len(angles))
    if progress:
        from rich.progress import track

        steps = track(steps, description="mechanics clipping table")
    for a in steps:
        t = math.radians(angles[a])
        sun = np.array([math.sin(t), 0.0, math.cos(t)])
        f[:, a], se[:, a] = transmission_factors(plain, mech, sun, list(names), rays, seed + a)
    return ClippingTable(names, angles, f, se, rays, seed)


def clipping_table(renderer, angles_deg=DEFAULT_ANGLES_DEG, rays: int = 5000, seed: int = 0, *, cache: bool = True,
                   progress: bool = False, paths: tuple[str, ...] | None = None) -> ClippingTable:
    """The cached table for ``renderer`` (built with :func:`build_table` on first use)."""
    path = cache_dir() / f"{table_key(renderer, angles_deg, rays, seed, paths)}.npz"
    return cached_table(path, ClippingTable.load, VERSION,
                        lambda: build_table(renderer, angles_deg, rays, seed, progress=progress, paths=paths), cache)


def cached_table(path: Path, load, version: int, build, cache: bool = True):
    """The table cached at ``path`` (read with ``load``) when it is of ``version``; else (or
    when damaged, or with ``cache`` False) ``build()``, saved there when ``cache``."""
    if cache and path.exists():
        try:
            table = load(path)
            if table.version == version:
                return table
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    table = build()
    if cache:
        table.save(path)
    return table


def apply_clipping(images: list[PathImage], table: ClippingTable, sun_camera: NDArray[np.float64]) -> list[PathImage]:
    """The sequential path images scaled by their factor at the sun's field angle (others as they are)."""
    from dataclasses import replace

    theta = field_angle_deg(sun_camera)
    out = []
    for im in images:
        if im.kind in ("direct", "ghost"):
            f = table.factor(im.name, theta)
            if f != 1.0:
                im = replace(im, data=(im.data * np.float32(f)).astype(np.float32), power_w=im.power_w * f,
                             extra={**im.extra, "clipping": f})
        out.append(im)
    return out
