"""Figures (matplotlib, Agg backend): the sun-spot path over the sensor and the telemetry curves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sunsim.events.stream.frames import OFF_RGB, ON_RGB, on_off_image
from sunsim.io.atomic import atomic_path
from sunsim.scene.telemetry import Telemetry


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically and close it; returns the path."""
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path


def plot_sun_path(tel: Telemetry, width: int, height: int, spot_radius_px: float, title: str, path: str | Path) -> Path:
    """Save a PNG: left, the centroid path over the sensor (colour = time) with the Sun's disk drawn
    every few seconds; right, α and β and the gimbal angles (programmed vs true) over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [1.55, 1]})
    ax.add_patch(Rectangle((-0.5, -0.5), width, height, fill=False, lw=1.5, color="k"))
    visible = np.isfinite(tel.x) & (tel.spot_fraction > 0)
    margin = 3 * spot_radius_px
    near = visible & (tel.x > -margin) & (tel.x < width + margin) & (tel.y > -margin) & (tel.y < height + margin)
    sc = ax.scatter(tel.x[near], tel.y[near], c=tel.t[near], s=4, cmap="viridis", zorder=3)
    step = max(1, int(round(2.0 / max(np.median(np.diff(tel.t)) if len(tel) > 1 else 1.0, 1e-9))))
    for i in np.flatnonzero(near)[::step]:
        ax.add_patch(Circle((tel.x[i], tel.y[i]), spot_radius_px, fill=False, lw=0.6, color="orange", alpha=0.8))
    if near.any():
        fig.colorbar(sc, ax=ax, label="t [s]", fraction=0.035)
    ax.set_xlim(-margin, width + margin)
    ax.set_ylim(height + margin, -margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    on = tel.spot_fraction > 0
    frac = f"Sun on sensor {on.mean() * 100:.0f}% of the time" if len(tel) else ""
    ax.set_title(f"{title}\nsun-spot path over the {width}×{height} sensor; {frac}", fontsize=10)

    ax2.plot(tel.t, tel.alpha, label="α (sun latitude)")
    ax2.plot(tel.t, tel.azimuth_cmd, "--", lw=1, label="gimbal azimuth (programmed)")
    ax2.plot(tel.t, tel.elevation_cmd, ":", lw=1, label="gimbal elevation (programmed)")
    ax2.fill_between(tel.t, 0, 1, where=on, transform=ax2.get_xaxis_transform(), color="orange", alpha=0.15, label="Sun on sensor")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("angle [deg]")
    ax2.legend(fontsize=8, loc="best")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_event_frame(
    events: np.ndarray,
    width: int,
    height: int,
    path: str | Path,
    title: str = "",
    centroid: tuple[float, float] | None = None,
    ghosts: list[tuple[float, float, float]] | None = None,
    spot_radius_px: float | None = None,
) -> Path:
    """Save a PNG event frame like the Sun-E paper's Figures 4–7: ON events in one colour, OFF in
    another, on black; the true sun centroid (+ its disk radius) and ghost annotations
    ``(x, y, radius)`` [px] overlaid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    img = on_off_image(events, width, height, both=OFF_RGB)  # OFF drawn over ON, as Sun-E's figures
    fig, ax = plt.subplots(figsize=(12.8, 7.6))
    ax.imshow(img, interpolation="nearest")
    n_on = int(np.count_nonzero(events["p"] == 1))
    handles = []
    if centroid is not None and np.all(np.isfinite(centroid)):
        handles.append(ax.plot(*centroid, "+", color="yellow", ms=14, mew=2, label="true sun centroid")[0])
        if spot_radius_px:
            ax.add_patch(Circle(centroid, spot_radius_px, fill=False, color="yellow", lw=0.8, ls="--"))
    for i, (gx, gy, gr) in enumerate(ghosts or []):
        ax.add_patch(Circle((gx, gy), gr, fill=False, color="lime", lw=1.0))
        if i == 0:
            handles.append(ax.plot([], [], "o", mfc="none", color="lime", label="ghost annotation")[0])
    handles.append(ax.plot([], [], "s", color=ON_RGB, label=f"ON ({n_on})")[0])
    handles.append(ax.plot([], [], "s", color=OFF_RGB, label=f"OFF ({events.size - n_on})")[0])
    ax.legend(handles=handles, loc="upper right", fontsize=9, framealpha=0.6)
    ax.set_xlim(-0.5, width - 0.5)
    ax.set_ylim(height - 0.5, -0.5)
    ax.set_title(title, fontsize=11)
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)
