"""Figures of a sweep: every recorded metric against each axis, one PNG per axis.

Numeric axes (``f_number``, ``irradiance`` in W/m²) are plotted on a numeric x axis, the others
(alignment, bias set, lens, coating) at evenly spaced category positions. Points that differ in
the other axes are drawn as separate lines, labelled with those axes' values; 1-σ error bars where
the statistic has one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sunsim.experiments.sweep import RENDER_METRICS, Sweep

NUMERIC_AXES = ("f_number", "irradiance")


def axis_number(axis: str, value: Any) -> float | None:
    """The plotted x of a value on a numeric axis (irradiance in W/m²), None for categories."""
    if axis == "f_number":
        return float(value)
    if axis == "irradiance":
        from sunsim.core.units import parse_quantity

        return float(parse_quantity(value, "irradiance"))
    return None


def _unit(metric: str) -> str:
    from sunsim.analysis.stats import unit_of

    return RENDER_METRICS[metric][0] if metric in RENDER_METRICS else unit_of(metric)


def axis_figure(rows: list[dict[str, Any]], sweep: Sweep, axis: str, metrics: list[str], path: Path) -> Path:
    """Write a grid of (metric vs ``axis``) panels to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sunsim.io.atomic import atomic_path

    values = dict(sweep.axes)[axis]
    others = [a for a, _ in sweep.axes if a != axis]
    numeric = axis in NUMERIC_AXES
    xs_of = {json_key(v): (axis_number(axis, v) if numeric else i) for i, v in enumerate(values)}
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(a) for a in others), []).append(r)
    n = len(metrics)
    ncol = min(3, n)
    nrow = -(-n // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    for ax, m in zip(axs.flat, metrics):
        for g, members in groups.items():
            pts = sorted((xs_of[json_key(r.get(axis))], r.get(m), r.get(f"{m}_sigma")) for r in members
                         if r.get(m) is not None and json_key(r.get(axis)) in xs_of)
            if not pts:
                continue
            x, y, e = zip(*pts)
            label = ", ".join(f"{a}={v}" for a, v in zip(others, g)) or None
            ax.errorbar(x, y, yerr=[s or 0.0 for s in e], marker="o", capsize=2, label=label)
        unit = _unit(m)
        ax.set_title(m, fontsize=9)
        ax.set_ylabel(unit if unit and unit != "1" else "", fontsize=8)
        if numeric:
            ax.set_xlabel(f"{axis} [W/m²]" if axis == "irradiance" else axis, fontsize=8)
        else:
            ax.set_xticks(range(len(values)), [str(v) for v in values], fontsize=8)
            ax.set_xlabel(axis, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    if others and len(groups) > 1:
        axs.flat[0].legend(fontsize=7)
    fig.suptitle(f"{sweep.config.sweep.name}: metrics vs {axis}", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def json_key(v: Any) -> str:
    """A hashable, type-stable key of an axis value (1 and 1.0 agree)."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(float(v))
    return repr(v)


def sweep_figures(rows: list[dict[str, Any]], sweep: Sweep, outdir: str | Path) -> list[Path]:
    """One PNG per axis with two or more values (``OUTDIR/<axis>.png``), every numeric metric."""
    outdir = Path(outdir)
    metrics = [m for m in sweep.config.sweep.metrics if any(isinstance(r.get(m), (int, float)) for r in rows)]
    if not metrics or not rows:
        return []
    return [axis_figure(rows, sweep, a, metrics, outdir / f"{a}.png") for a, v in sweep.axes if len(v) > 1]
