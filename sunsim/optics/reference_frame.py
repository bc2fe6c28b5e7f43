"""A whole converged Mitsuba frame beside the fast one, and the comparison figure.

:func:`reference_frame` renders, with the forward reference of :mod:`sunsim.optics.mitsuba_render`
(lens mechanics included by default), the direct image, the ghosts that carry light in the
fast frame (every ghost down to ``ghost_floor`` of the brightest one; fainter ones are left out
and counted) and the scatter of the mechanics' finish, for the same sun direction and beam
irradiance as a fast :class:`~sunsim.optics.render.RenderResult`. :func:`comparison_figure`
draws fast and reference side by side (log irradiance; direct, ghosts, scatter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

SCATTER_AIM = 0.9
"""Share of the scatter class's directions aimed at the next refracting surface
(:meth:`~sunsim.optics.mitsuba_render.ReferenceScene.scatter_sample`; unbiased, less noise)."""


@dataclass(frozen=True, eq=False)
class ReferenceFrame:
    """Reference images (H, W) [W/m²] for the fast frame's beam: ``direct``, ``ghosts`` (sum of
    ``ghost_names``), ``scatter``; ``powers`` [W] and standard errors per class."""

    direct: NDArray[np.float64]
    ghosts: NDArray[np.float64]
    scatter: NDArray[np.float64]
    ghost_names: tuple[str, ...]
    powers: dict[str, tuple[float, float]]
    rays: int
    mechanics: bool

    @property
    def irradiance(self) -> NDArray[np.float64]:
        """direct + ghosts + scatter [W/m²]."""
        return self.direct + self.ghosts + self.scatter


def reference_frame(renderer, result, *, rays: int = 40_000, seed: int = 0, mechanics: bool = True,
                    ghost_floor: float = 1e-3, scatter_rays: int | None = None, progress: bool = False) -> ReferenceFrame:
    """The converged reference of the fast ``result`` of ``renderer`` (see the module docstring)."""
    from sunsim.optics.mitsuba_render import ReferenceScene, render_class

    ref = ReferenceScene(renderer, mechanics)
    sun = np.asarray(result.sun_vector, np.float64)
    beam = float(result.irradiance_w_m2)
    power: dict[str, float] = {}
    for p in result.placed:  # a blended frame holds each path twice (two keyframes, weights)
        if p.image.kind == "ghost":
            power[p.image.name] = power.get(p.image.name, 0.0) + p.image.power_w * p.weight
    top = max(power.values(), default=0.0)
    names = tuple(n for n in sorted(power, key=lambda n: -power[n]) if top > 0 and power[n] >= ghost_floor * top)
    todo = ["direct", *names, "scatter"]
    if progress:
        from rich.progress import track

        todo = track(todo, description="Mitsuba reference")
    images, powers = {}, {}
    for name in todo:
        n = (scatter_rays or 4 * rays) if name == "scatter" else rays
        im = render_class(ref, sun, name, rays=n, seed=seed, aim=SCATTER_AIM if name == "scatter" else 0.0)
        images[name] = im.image * beam
        powers[name] = (im.power_w * beam, im.power_se_w * beam)
    zero = np.zeros((renderer.grid.height, renderer.grid.width))
    g = sum((images[n] for n in names), zero.copy())
    return ReferenceFrame(images["direct"], g, images["scatter"], names, powers, rays, bool(mechanics))


def save_reference_npz(frame: ReferenceFrame, path: str | Path) -> Path:
    """Write ``irradiance``, ``direct``, ``ghosts``, ``scatter`` (float32 [W/m²]), ``ghost_names``,
    ``powers`` (class, power [W], standard error [W]), ``rays``, ``mechanics`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = np.array([(k, v[0], v[1]) for k, v in frame.powers.items()], dtype=[("path", "U16"), ("power_w", "f8"), ("stderr_w", "f8")])
    np.savez_compressed(path, irradiance=frame.irradiance.astype(np.float32), direct=frame.direct.astype(np.float32),
                        ghosts=frame.ghosts.astype(np.float32), scatter=frame.scatter.astype(np.float32),
                        ghost_names=np.array(frame.ghost_names), powers=rows, rays=frame.rays, mechanics=frame.mechanics)
    return path


def comparison_figure(result, frame: ReferenceFrame, path: str | Path, title: str = "") -> Path:
    """PNG: fast (top) and Mitsuba reference (bottom) — direct, ghosts, scatter, each in log₁₀
    irradiance [W/m²] on a shared scale per column, with each panel's power on the sensor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = (("direct", result.direct, frame.direct), ("ghosts", result.ghosts, frame.ghosts),
            ("scatter", result.scatter, frame.scatter))
    area = (result.grid.pitch_mm * 1e-3) ** 2
    fig, ax = plt.subplots(2, 3, figsize=(12, 4.6), constrained_layout=True)
    for c, (name, fast, ref) in enumerate(cols):
        hi = max(float(np.max(fast)), float(np.max(ref)), 1e-30)
        lo = hi * 1e-5
        for r, (label, img) in enumerate((("fast", fast), ("Mitsuba", ref))):
            a = ax[r, c]
            im = a.imshow(np.log10(np.maximum(img, lo)), vmin=math.log10(lo), vmax=math.log10(hi), cmap="inferno")
            a.set_title(f"{label} {name}: {float(np.sum(img)) * area:.3g} W", fontsize=9)
            a.set_xticks([])
            a.set_yticks([])
        fig.colorbar(im, ax=ax[:, c], shrink=0.8, label="log10 E [W/m²]")
    if title:
        fig.suptitle(title, fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
