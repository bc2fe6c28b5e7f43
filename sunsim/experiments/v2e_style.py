"""The "v2e-style" toy of a scene, and how far it is from the full physics (Sun-E paper, Fig. 2).

A v2e user turns an ideal video of the Sun into events: a sharp (or slightly blurred) bright
disk, no lens ghosts, no stray light, and a pixel whose log response keeps following the light
however bright it gets. :func:`simulate_v2e_style` builds that toy from the *same* scene, sun
path and beam irradiance as :func:`sunsim.pipeline.simulate` (it is that function with the
``v2e-style`` irradiance source of :mod:`sunsim.pipeline.sources`), so that a comparison isolates what
the full model adds. Exactly what changes:

Switched off
    - **ghosts**: none of the two-reflection ghost paths reach the sensor;
    - **scatter**: no barrel-scatter flare (the renderer is built with ``scatter=False``);
    - **saturation**: ``PixelParams.saturation_current`` is set to :data:`NO_SATURATION_A`
      (1 A, 5·10⁶ × the IMX636's 2·10⁻⁷ A), i.e. a saturation irradiance ≈ 3.5·10¹¹ W/m² at the
      IMX636 pitch, six orders of magnitude above the sun image (≈ 5·10⁵ W/m² at f/5), so no
      pixel ever clips and there is no "black sun".

Kept as in the full model
    the sun path (gimbal, backlash, vibration), the beam irradiance with its non-uniformity
    and flicker, the pixel model otherwise (thresholds and their mismatch, photoreceptor and
    source-follower bandwidth, high-pass, refractory time, leak/shot/hot-pixel noise, same
    seed), the readout limit and the online hot-pixel filter. The file carries the same
    telemetry and the *full* renderer's ghost annotations (where the real lens puts its ghosts),
    so that the ghost statistics are measured at the same places in both sequences.

The sensor image, two choices (``psf_sigma_px``):

- ``None`` (default): the renderer's ``direct`` path alone — the traced lens's own image of the
  sun disk (aberration blur, vignetting, coating transmission), exactly the direct part of the
  full model's irradiance. The full model's irradiance is then this + ghosts + scatter.
- a number σ [IMX636 pixels, 4.86 µm]: a pinhole image — the disk of radius R = f·tan(α_sun)
  [px] centred on ``CameraModel.project`` of the sun vector, anti-aliased by its linear
  pixel-coverage ramp, uniformly bright, blurred by a Gaussian PSF of σ. Its irradiance
  conserves the direct path's flux: E_disk = τ · E_beam · cos θ · (D/2)² / R² [W/m²] (D the
  entrance pupil f/N, θ the field angle), with the transmission τ calibrated once from the
  direct path's flux at ``start``.

:func:`v2e_style_comparison` simulates both over one window, compares them with
:func:`sunsim.validation.compare` (full physics as the reference), writes the report and
returns a :class:`V2eStyleSummary` ranking the statistics by how far the toy is off.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from sunsim.scene.loader import Scene
from sunsim.pipeline import Progress, RunOptions, SimulationSummary, simulate
from sunsim.pipeline.sources import V2E_STYLE_MODE as MODE

KEY_STATISTICS = ("black_sun_contrast", "black_sun_radius_px", "ghost_event_fraction", "ghost_contrast",
                  "flare_event_fraction", "flare_window_fraction", "mean_rate_kev_s", "sun_event_fraction")
"""Statistics the summary always lists (plus every ``bench_*`` metric and every failing statistic)."""


def simulate_v2e_style(
    scene: Scene,
    path: str | Path,
    start: float = 0.0,
    duration: float | None = None,
    resolution_scale: float = 1.0,
    *,
    psf_sigma_px: float | None = None,
    progress: Progress | None = None,
    hot_pixel_filter: bool = True,
    backend: str = "auto",
) -> SimulationSummary:
    """Simulate the v2e-style toy of ``scene`` into ``path`` (same HDF5 layout as
    :func:`sunsim.pipeline.simulate`, ``metadata/mode = "v2e-style"``).

    ``start``, ``duration`` [s] (default: to the end of the scene); ``resolution_scale`` as in
    ``simulate``; ``psf_sigma_px``: None = the renderer's direct path, else a pinhole disk blurred
    by a Gaussian of this σ [IMX636 px] (module docstring); ``progress(simulated s, events)``.
    """
    options = RunOptions(source="v2e-style", source_params={"psf_sigma_px": psf_sigma_px},
                         hot_pixel_filter=hot_pixel_filter, backend=backend)
    return simulate(scene, path, start=start, duration=duration, resolution_scale=resolution_scale,
                    options=options, progress=progress)


@dataclass
class StatisticGap:
    """One statistic, full physics (reference) vs v2e-style: values, Δ = v2e − full, the
    tolerance's allowance and verdict; ``severity`` = |Δ| / allowance (> 1: fails)."""

    name: str
    unit: str
    full: float | None
    v2e: float | None
    delta: float | None
    allowed: float | None
    passed: bool | None
    severity: float | None
    required: bool = False
    note: str = ""


@dataclass
class V2eStyleSummary:
    """What :func:`v2e_style_comparison` found: ``gaps`` sorted by severity, worst first;
    ``failures`` the required checks the toy fails (the comparison's, plus the black-sun
    contrast judged with a pooled background where the comparison could not judge it);
    ``distances`` the whole-stream distances; ``comparison`` the full :class:`Comparison`."""

    full_path: Path
    v2e_path: Path
    report_path: Path
    n_events_full: int
    n_events_v2e: int
    passed: bool
    failures: list[str]
    gaps: list[StatisticGap] = field(default_factory=list)
    distances: dict[str, float | None] = field(default_factory=dict)
    comparison: Any = field(default=None, repr=False)

    def gap(self, name: str) -> StatisticGap | None:
        """The :class:`StatisticGap` of statistic ``name`` (None if not compared)."""
        return next((g for g in self.gaps if g.name == name), None)

    def worst(self, n: int = 5) -> list[StatisticGap]:
        """The ``n`` judged statistics furthest out of tolerance."""
        return [g for g in self.gaps if g.severity is not None][:n]

    def table(self) -> Any:
        """A ``rich.table.Table`` of the gaps, worst first (values in each statistic's unit;
        |Δ|/tol is the severity, Δ = v2e − full over the allowance: above 1 fails)."""
        from rich.markup import escape
        from rich.table import Table

        def num(v: float | None) -> str:
            return "—" if v is None or not math.isfinite(v) else f"{v:.3g}"

        tab = Table(title="full physics (reference) vs v2e-style", title_justify="left")
        tab.add_column("statistic [unit]", overflow="fold", min_width=30)
        for col in ("full", "v2e", "|Δ|/tol"):
            tab.add_column(col, justify="right", no_wrap=True)
        tab.add_column("verdict", no_wrap=True)
        for g in self.gaps:
            verdict = "—" if g.passed is None else "pass" if g.passed else ("FAIL" if g.required else "fail (info)")
            name = f"{g.name} [{g.unit}]" + (" *" if g.note else "")
            tab.add_row(escape(name), num(g.full), num(g.v2e), num(g.severity), verdict)
        if any(g.note for g in self.gaps):
            tab.caption = "* " + "; ".join(dict.fromkeys(f"{g.name}: {g.note}" for g in self.gaps if g.note))
        return tab

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (without the full comparison)."""
        return {
            "full_path": str(self.full_path), "v2e_path": str(self.v2e_path), "report": str(self.report_path),
            "n_events_full": self.n_events_full, "n_events_v2e": self.n_events_v2e, "passed": self.passed,
            "failures": list(self.failures), "gaps": [g.__dict__ for g in self.gaps], "distances": dict(self.distances),
        }


def preview_config(scale: float) -> Any:
    """The default :class:`~sunsim.validation.AnalysisConfig` for a preview at ``scale`` (1:
    unchanged): the sun zone, the far-from-sun distance, the cells and the pixel pitch converted
    to preview pixels; ``radial_max`` stays 200 px, i.e. the radial profile's background reaches
    across the whole preview sensor — each preview pixel is one real pixel, so a preview has
    1/scale² fewer background events per sun radius and needs the larger area to count them."""
    from sunsim.analysis.config import AnalysisConfig

    d = AnalysisConfig()
    if scale == 1.0:
        return d
    s = float(scale)
    return d.model_copy(update={
        "sun_zone": max(10.0, d.sun_zone * s),
        "far_from_sun": max(20.0, d.far_from_sun * s), "cell": max(2, round(d.cell * s)),
        "frame_cell": max(2, round(d.frame_cell * s)), "pixel_pitch_mm": d.pixel_pitch_mm / s,
    })


def pooled_black_sun_contrast(stats: Any, peak_radius_px: float) -> Any:
    """ρ_c / ρ_bg of a sequence's radial profile with the background *pooled* (events / exposure
    over the outer bins, instead of the median bin density) — defined whenever the background
    has any event, as in windows too short for the median. Regions as in
    :func:`~sunsim.analysis.radial.ring_shape` for ring peak ``peak_radius_px`` [px]; σ from
    Poisson counts. Returns a :class:`~sunsim.validation.Measure` (value None if undefined)."""
    from sunsim.analysis.blocks import Measure

    if stats.radial is None:
        return Measure(None, None, "1", "poisson", 0)
    edges, counts, _, exposure = stats.radial
    r = 0.5 * (edges[1:] + edges[:-1])
    inner = r < peak_radius_px / 2
    outer = r >= max(2 * peak_radius_px, peak_radius_px + 20.0)
    if not (outer & (exposure > 0)).any():
        outer = r >= r[int(0.75 * r.size)]
    n_c, e_c = float(counts[inner].sum()), float(exposure[inner].sum())
    n_b, e_b = float(counts[outer].sum()), float(exposure[outer].sum())
    if not (e_c > 0 and e_b > 0 and n_b > 0):
        return Measure(None, None, "1", "poisson", int(n_c + n_b))
    value = (n_c / e_c) / (n_b / e_b)
    sigma = (max(n_c, 1.0) ** 0.5 / e_c) / (n_b / e_b) * math.sqrt(1.0 + max(n_c, 1.0) / n_b)
    return Measure(value, sigma, "1", "poisson", int(n_c + n_b))


def _black_sun_fallback(comp: Any) -> Any:
    """The black-sun contrast judged with pooled backgrounds, in the reference's ring geometry."""
    from sunsim.validation.distances import judge, tolerance_for

    ref, toy = comp.stats[0], comp.stats[1]
    rp = ref.value("ring_peak_radius_px") or toy.value("ring_peak_radius_px")
    if rp is None:
        return None
    a, b = pooled_black_sun_contrast(ref, rp), pooled_black_sun_contrast(toy, rp)
    return judge("black_sun_contrast", a, b, tolerance_for("black_sun_contrast", comp.tolerances))


def _gaps(comp: Any) -> list[StatisticGap]:
    pairing = comp.pairings[0]
    out = []
    for d in pairing.differences:
        if not (d.name in KEY_STATISTICS or d.name.startswith("bench_") or d.passed is False):
            continue
        note = d.note
        if d.name == "black_sun_contrast" and d.passed is None:
            alt = _black_sun_fallback(comp)
            if alt is not None and alt.passed is not None:
                d, note = alt, "pooled background (the median background density is empty in this window)"
        sev = None
        if d.delta is not None and d.allowed is not None:
            sev = abs(d.delta) / d.allowed if d.allowed > 0 else (math.inf if d.delta else 0.0)
        val = lambda m: None if m is None or m.value is None or not math.isfinite(m.value) else float(m.value)  # noqa: E731
        out.append(StatisticGap(d.name, d.unit, val(d.reference), val(d.value), d.delta, d.allowed, d.passed, sev, d.required, note))
    return sorted(out, key=lambda g: (g.severity is None, -(g.severity or 0.0)))


def v2e_style_comparison(
    scene: Scene,
    out_dir: str | Path,
    start: float = 0.0,
    duration: float | None = None,
    scale: float = 1.0,
    *,
    psf_sigma_px: float | None = None,
    benchmarks: bool = True,
    progress: Progress | None = None,
) -> V2eStyleSummary:
    """Simulate ``scene`` over [start, start + duration] [s] at resolution ``scale`` with the full
    physics and as the v2e-style toy, compare them (full physics = reference, same clock) and
    write ``full.h5``, ``v2e-style.h5`` and the report (``report.html``, ``comparison.json``,
    PNGs) into ``out_dir``."""
    from sunsim.io.atomic import atomic_path
    from sunsim.validation.compare import compare
    from sunsim.validation.report import write_report

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    full = simulate(scene, out / "full.h5", start=start, duration=duration, resolution_scale=scale, progress=progress)
    toy = simulate_v2e_style(scene, out / "v2e-style.h5", start, duration, scale,
                             psf_sigma_px=psf_sigma_px, progress=progress)
    comp = compare([full.path, toy.path], labels=["full physics", MODE], offset_s=0.0, benchmarks=benchmarks,
                   config=preview_config(scale))
    report = write_report(comp, out)
    p = comp.pairings[0]
    gaps = _gaps(comp)
    failures = list(dict.fromkeys([*p.failures(), *(g.name for g in gaps if g.required and g.passed is False)]))
    summary = V2eStyleSummary(full.path, toy.path, Path(report), full.n_events, toy.n_events, not failures,
                              failures, gaps, {d.name: d.value for d in p.distances}, comp)
    with atomic_path(out / "v2e-style-summary.json") as tmp:
        tmp.write_text(json.dumps(summary.to_json(), indent=1, default=str))
    return summary
