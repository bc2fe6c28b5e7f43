"""Irradiance frames on disk: a rendered frame (:class:`~sunsim.optics.render.RenderResult`) as an
npz of its parts and as a log-irradiance picture with the ghost annotations."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sunsim.optics.render import RenderResult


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
