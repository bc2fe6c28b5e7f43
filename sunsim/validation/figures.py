"""Figures of a comparison (matplotlib, Agg): event frames, rates, radial profiles, intervals, maps.

Every function saves one PNG (atomically) and returns its path. Colours follow
:func:`sunsim.io.figures.plot_event_frame`: ON events cyan, OFF events red, on black.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sunsim.analysis.stats import Stats
from sunsim.events.stream.frames import OFF_RGB, ON_RGB, on_off_image
from sunsim.io.figures import save_figure

if TYPE_CHECKING:
    from sunsim.validation.compare import Comparison

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    _plt()
    return save_figure(fig, path, dpi=100)


def plot_frames(
    columns: list[tuple[str, list[tuple[float, np.ndarray, tuple[float, float] | None]]]],
    width: int,
    height: int,
    path: str | Path,
    title: str = "",
) -> Path:
    """Side-by-side event frames: ``columns`` = [(label, [(t [s], events, centroid [px]|None), ...])],
    one column per sequence, one row per time."""
    plt = _plt()
    n_col = max(1, len(columns))
    n_row = max(1, max((len(c[1]) for c in columns), default=1))
    fig, axes = plt.subplots(n_row, n_col, figsize=(6.4 * n_col, 3.8 * n_row + 0.6), squeeze=False)
    for j, (label, frames) in enumerate(columns):
        for i in range(n_row):
            ax = axes[i][j]
            ax.set_xticks([])
            ax.set_yticks([])
            if i >= len(frames):
                ax.axis("off")
                continue
            t, ev, c = frames[i]
            ax.imshow(
                on_off_image(ev, width, height, pool=2), interpolation="nearest", extent=(-0.5, width - 0.5, height - 0.5, -0.5)
            )
            if c is not None:
                ax.plot(*c, "+", color="yellow", ms=12, mew=1.5)
            n_on = int(np.count_nonzero(ev["p"] == 1)) if ev.size else 0
            ax.set_title(f"{label}: t = {t:.3f} s, {n_on} ON / {ev.size - n_on} OFF", fontsize=9)
    fig.suptitle(title or "event frames (ON cyan, OFF red; + sun centroid)", fontsize=11)
    fig.tight_layout()
    return _save(fig, Path(path))


def plot_rates(stats: list[Stats], offsets_s: list[float], path: str | Path) -> Path:
    """Event-rate curves [kev/s] on the reference's clock (sequence i shifted by −offset_i [s])."""
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(12, 6.2), sharex=True)
    span = max(((s.t_last_us or 0) - (s.t_first_us or 0)) * 1e-6 for s in stats) if stats else 1.0
    bin_s = max(span / 400.0, 0.001)
    ref0 = (stats[0].t_first_us or 0) * 1e-6 if stats else 0.0
    for k, (s, off) in enumerate(zip(stats, offsets_s, strict=True)):
        t, on, off_r = s.rate_curve(bin_s)
        if t.size == 0:
            continue
        t = t + (s.t_first_us or 0) * 1e-6 - off - ref0
        col = COLOURS[k % len(COLOURS)]
        ax.step(t, (on + off_r) / 1e3, where="post", color=col, lw=1.2, label=f"{s.label} (shift {-off:+.4g} s)")
        ax2.step(t, on / 1e3, where="post", color=col, lw=1.0, label=f"{s.label} ON")
        ax2.step(t, off_r / 1e3, where="post", color=col, lw=1.0, ls="--", label=f"{s.label} OFF")
    ax.set_ylabel("event rate [kev/s]")
    ax.set_title("event rate (aligned to the reference)", fontsize=10)
    ax.legend(fontsize=8)
    ax2.set_ylabel("ON / OFF rate [kev/s]")
    ax2.set_xlabel("time since the reference's first event [s]")
    ax2.legend(fontsize=7, ncol=2)
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, Path(path))


def plot_radial(stats: list[Stats], path: str | Path) -> Path:
    """Radial event density around the centroid [ev/px²/s] with black-sun radius and ring peak."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4.6))
    for k, s in enumerate(stats):
        if s.radial is None or not np.any(s.radial[2] > 0):
            continue
        edges, counts, _, exp = s.radial
        r = 0.5 * (edges[1:] + edges[:-1])
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = np.where(exp > 0, counts / np.where(exp > 0, exp, 1), np.nan)
        col = COLOURS[k % len(COLOURS)]
        ax.plot(r, rho, color=col, lw=1.3, label=f"{s.label} ({s.centroid_source})")
        rb, rp = s.value("black_sun_radius_px"), s.value("ring_peak_radius_px")
        if rb is not None:
            ax.axvline(rb, color=col, ls="--", lw=0.9)
        if rp is not None:
            ax.axvline(rp, color=col, ls=":", lw=0.9)
    ax.set_yscale("log")
    ax.set_xlabel("distance from the sun centroid r [px]")
    ax.set_ylabel("event density [ev/px²/s]")
    ax.set_title("radial profile (dashed: black-sun radius, dotted: ring peak)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    if ax.lines:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, Path(path))


def plot_intervals(stats: list[Stats], path: str | Path) -> Path:
    """Same-pixel inter-event-interval distributions (fraction per decade) with the 1st and 5th
    percentiles marked."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4.4))
    for k, s in enumerate(stats):
        if s.iei is None or s.iei[1].sum() == 0:
            continue
        edges, h = s.iei
        lo = np.log10(np.maximum(edges[:-1], edges[1] / 10))
        hi = np.log10(edges[1:])
        frac = h / h.sum() / np.maximum(hi - lo, 1e-9)
        col = COLOURS[k % len(COLOURS)]
        ax.step(10**lo, frac, where="post", color=col, lw=1.2, label=s.label)
        for name, ls in (("iei_p01_us", "--"), ("iei_p05_us", ":")):
            v = s.value(name)
            if v is not None:
                ax.axvline(v, color=col, ls=ls, lw=0.9)
    ax.set_xscale("log")
    ax.set_xlabel("interval between consecutive events of a pixel [µs]")
    ax.set_ylabel("fraction per decade")
    ax.set_title("inter-event intervals (dashed: 1st, dotted: 5th percentile)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    if ax.lines:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, Path(path))


def plot_density_maps(stats: list[Stats], path: str | Path, pool: int = 4) -> Path:
    """Time-averaged event density [ev/px/s] (log scale, pooled cells), centroid track, and the
    cells where flare regions were found (ON: cyan contour, OFF: red contour)."""
    plt = _plt()
    from matplotlib.colors import LogNorm

    n = max(1, len(stats))
    fig, axes = plt.subplots(1, n, figsize=(6.4 * n, 4.3), squeeze=False)
    for ax, s in zip(axes[0], stats, strict=False):
        span = max(((s.t_last_us or 0) - (s.t_first_us or 0)) * 1e-6, 1e-6)
        if s.density is None:
            ax.axis("off")
            continue
        tot = s.density.sum(axis=0).astype(np.float64)
        h, w = tot.shape
        ny, nx = -(-h // pool), -(-w // pool)
        pad = np.zeros((ny * pool, nx * pool))
        pad[:h, :w] = tot
        img = pad.reshape(ny, pool, nx, pool).sum(axis=(1, 3)) / (pool * pool * span)
        pos = img[img > 0]
        vmin = float(np.percentile(pos, 5)) if pos.size else 1e-3
        im = ax.imshow(
            np.where(img > 0, img, np.nan),
            norm=LogNorm(vmin=vmin, vmax=max(float(img.max()), vmin * 10)),
            cmap="magma",
            extent=(-0.5, w - 0.5, h - 0.5, -0.5),
            interpolation="nearest",
        )
        ax.set_facecolor("black")
        fig.colorbar(im, ax=ax, fraction=0.03, label="ev/px/s")
        if s.track is not None and s.track[0].size:
            ax.plot(s.track[1], s.track[2], color="white", lw=0.6, alpha=0.7)
        if s.flare_hot_maps is not None and s.flare_hot_maps.any():
            cell = -(-w // s.flare_hot_maps.shape[2])
            ext = (-0.5, s.flare_hot_maps.shape[2] * cell - 0.5, s.flare_hot_maps.shape[1] * cell - 0.5, -0.5)
            for pol, col in ((1, ON_RGB), (0, OFF_RGB)):
                if s.flare_hot_maps[pol].any():
                    ax.contour(
                        s.flare_hot_maps[pol] > 0,
                        levels=[0.5],
                        colors=[col],
                        linewidths=0.8,
                        extent=ext,
                        origin="upper",
                    )
        ax.set_xlim(-0.5, w - 0.5)
        ax.set_ylim(h - 0.5, -0.5)
        ax.set_title(f"{s.label}: density, centroid track, flare cells", fontsize=9)
    fig.tight_layout()
    return _save(fig, Path(path))


def plot_flares(
    stats: list[Stats], offsets_s: list[float], path: str | Path, window_us: int, background_us: int
) -> Path:
    """Flare-region area per background window [px²], ON (solid) and OFF (dashed), and the noise
    rate far from the sun [ev/px/s], on the reference's clock; ``window_us`` and
    ``background_us`` [µs] are the analysis and background windows the statistics used."""
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(12, 5.6), sharex=True)
    ref0 = (stats[0].t_first_us or 0) * 1e-6 if stats else 0.0
    for k, (s, off) in enumerate(zip(stats, offsets_s, strict=True)):
        rows = s.flare_windows
        if rows is None or rows.shape[0] == 0:
            continue
        start = (s.t_first_us or 0) // window_us * window_us
        t = (start + (np.arange(rows.shape[0]) + 0.5) * background_us) * 1e-6 - off - ref0
        col = COLOURS[k % len(COLOURS)]
        ax.plot(t, rows[:, 4], color=col, lw=1.2, label=f"{s.label} ON regions")
        ax.plot(t, rows[:, 5], color=col, lw=1.2, ls="--", label=f"{s.label} OFF regions")
        with np.errstate(invalid="ignore", divide="ignore"):
            noise = np.where(rows[:, 8] > 0, rows[:, 7] / np.where(rows[:, 8] > 0, rows[:, 8], 1), np.nan)
        ax2.plot(t, noise, color=col, lw=1.2, label=s.label)
    ax.set_ylabel("flare-region area [px²]")
    ax.set_title("flare regions and background noise per background window", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    ax2.set_ylabel("noise rate [ev/px/s]")
    ax2.set_xlabel("time since the reference's first event [s]")
    if ax2.lines:
        ax2.legend(fontsize=8)
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, Path(path))


def comparison_figures(comp: Comparison, out_dir: str | Path) -> dict[str, Path]:
    """Every figure of a comparison written into ``out_dir``: name → path."""
    out = Path(out_dir)
    st = comp.stats
    offsets = [0.0] + [p.alignment.offset_s for p in comp.pairings]
    w, h = st[0].resolution
    figs: dict[str, Path] = {}
    if comp.pairings:
        for i, p in enumerate(comp.pairings, start=1):
            if not p.frames:
                continue
            t0 = st[0].t_first_us or 0
            a_col = [((f.t0_us - t0) * 1e-6, f.events_a, None) for f in p.frames]
            b_col = [((f.t0_us - t0) * 1e-6, f.events_b, None) for f in p.frames]
            figs[f"frames_{i}"] = plot_frames(
                [(st[0].label, a_col), (p.label, b_col)],
                w,
                h,
                out / f"frames_{i}.png",
                f"{st[0].label} vs {p.label}: matched {comp.config.window * 1e3:g} ms frames "
                "(reference clock; ON cyan, OFF red)",
            )
    else:
        s = st[0]
        first = s.t_first_us or 0
        col = [(max(x.t0_us - first, 0) * 1e-6, x.events, x.centroid) for x in s.snapshots]
        figs["frames_1"] = plot_frames([(s.label, col)], w, h, out / "frames_1.png")
    figs["rates"] = plot_rates(st, offsets, out / "rates.png")
    figs["radial"] = plot_radial(st, out / "radial.png")
    figs["intervals"] = plot_intervals(st, out / "intervals.png")
    figs["density"] = plot_density_maps(st, out / "density.png")
    cfg = comp.config
    figs["flares"] = plot_flares(st, offsets, out / "flares.png", cfg.window_us, cfg.background_window_us)
    for i, s in enumerate(st):
        if s.benchmark is not None and s.benchmark.truth is not None:
            figs[f"benchmark_{i}"] = s.benchmark.figure(out / f"benchmark_{i}.png", title=s.label)
    return figs


def plot_paper_rates(stats: dict[int, Stats], table_kev_s: dict[int, float], path: str | Path,
                     bin_s: float = 0.5) -> Path:
    """The nine Sun-E scenes against Table 1: simulated full-sensor MER (``mean_rate_full_kev_s``,
    ±σ) next to the paper's per scene, and each scene's event-rate curve [kev/s, the file's own
    pixels] over the scene's time."""
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(14, 4.6), gridspec_kw={"width_ratios": [1, 1.6]})
    ids = sorted(stats)
    x = np.arange(len(ids))
    sim = [stats[i].value("mean_rate_full_kev_s") or 0.0 for i in ids]
    err = [stats[i].get("mean_rate_full_kev_s").sigma if stats[i].get("mean_rate_full_kev_s") else 0.0 for i in ids]
    ax.bar(x - 0.2, [table_kev_s.get(i, np.nan) for i in ids], 0.4, color="0.6", label="Sun-E Table 1")
    ax.bar(x + 0.2, sim, 0.4, yerr=err, color="tab:orange", label="sunsim (full-sensor equivalent)")
    ax.set_xticks(x, [str(i) for i in ids])
    ax.set_xlabel("scene")
    ax.set_ylabel("mean event rate [kev/s]")
    ax.set_title("MER: calibrated on scene 1 only, the rest predicted", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    for k, i in enumerate(ids):
        t, on, off = stats[i].rate_curve(bin_s)
        if t.size:
            ax2.plot(t - t[0], (on + off) / 1e3, lw=0.9, color=plt.cm.tab10(k % 10), label=f"scene {i}")
    ax2.set_yscale("log")
    ax2.set_xlabel("time in the scene [s]")
    ax2.set_ylabel(f"event rate [kev/s] in {bin_s:g} s bins (file's pixels)")
    ax2.set_title("event rate over each scene", fontsize=10)
    ax2.legend(fontsize=7, ncol=3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, Path(path))
