"""Differences of statistics with pass/fail, and whole-stream distances between two sequences.

Per statistic (:func:`compare_statistics`): Δ = value − reference, passing when
|Δ| ≤ max(abs, rel·|reference|) + sigma·√(σ_ref² + σ²) (:class:`~sunsim.validation.config.Tolerance`).

Whole-stream distances (each in [0, 1] or in decades; 0 for identical streams):

- ``frame_hellinger_<W>`` — event-frame histogram distance at window W. Both streams (B on A's
  clock after alignment) are cut into windows W over their common span; each window becomes a
  two-channel (OFF, ON) histogram of event counts over cells of ``frame_cell`` px, normalised to
  unit mass, and the two histograms are compared with the Hellinger distance
  H = √(1 − Σ √(p q)) (Hellinger 1909; H = 1 when one window is empty, both-empty windows are
  skipped); the distance is the mean over up to ``frame_max_pairs`` evenly strided windows, σ
  its standard error. Two-channel polarity histograms are the usual event-frame representation
  (e.g. Maqueda et al., CVPR 2018); comparing real and simulated streams through such
  per-window event tensors is what EQS (Chanda et al., CVPR Workshops 2025) does in a learned
  feature space — the direct Hellinger comparison here is our own definition.
- ``density_map_hellinger`` — the same Hellinger distance between the time-integrated density
  maps (no alignment needed).
- ``iei_wasserstein_decades`` — the 1-Wasserstein (earth mover's) distance between the
  distributions of log10 same-pixel inter-event intervals, ∫|F_a − F_b| d log10 Δt [decades]
  (Rubner et al., IJCV 2000; recommended for comparing per-feature distributions of a
  simulation with reference data by Kansal et al., Phys. Rev. D 107, 076017, 2023).
- ``rate_curve_l1`` — Σ|n_a − n_b| / Σ(n_a + n_b) of the event counts n in 100 ms bins on A's
  clock over the common span, counted in the joint pass (from the rate bins when the two
  resolutions differ) — our own definition; 0 = the same curve, 1 = disjoint.
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import asdict, dataclass

import numpy as np

from sunsim.analysis.blocks import Measure, finite
from sunsim.analysis.config import AnalysisConfig
from sunsim.analysis.stats import Stats, unit_of
from sunsim.validation.config import Tolerance, Tolerances

RATE_L1_BIN_S = 0.1
"""Bin of the rate-curve distance [s] (the Sun-E telemetry interval)."""


@dataclass(frozen=True)
class Difference:
    """One statistic of a sequence against the reference: Δ = value − reference, the allowance
    and the verdict (``passed`` None: not judged — missing value or no tolerance)."""

    name: str
    unit: str
    reference: Measure | None
    value: Measure | None
    delta: float | None
    rel_delta: float | None
    allowed: float | None
    passed: bool | None
    required: bool
    note: str = ""

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = asdict(self)
        d["reference"] = self.reference.to_dict() if self.reference else None
        d["value"] = self.value.to_dict() if self.value else None
        return d


@dataclass(frozen=True)
class DistanceResult:
    """A whole-stream distance, its σ, the number of window pairs, its limit and verdict."""

    name: str
    value: float | None
    sigma: float | None
    unit: str
    n: int
    limit: float | None
    passed: bool | None
    required: bool
    note: str = ""

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = asdict(self)
        d["value"], d["sigma"] = finite(self.value), finite(self.sigma)
        return d


def tolerance_for(name: str, tolerances: Tolerances) -> Tolerance | None:
    """The tolerance of ``name``: an exact key, else the first glob pattern that matches."""
    if name in tolerances.statistics:
        return tolerances.statistics[name]
    for pattern, tol in tolerances.statistics.items():
        if fnmatch.fnmatchcase(name, pattern):
            return tol
    return None


def judge(name: str, ref: Measure | None, val: Measure | None, tol: Tolerance | None) -> Difference:
    """The :class:`Difference` of one statistic under tolerance ``tol`` (module docstring)."""
    unit = (ref or val).unit if (ref or val) else unit_of(name)
    a = None if ref is None else finite(ref.value)
    b = None if val is None else finite(val.value)
    required = tol.required if tol else False
    if a is None or b is None:
        note = "not measured in " + (
            "either" if a is None and b is None else "the reference" if a is None else "this sequence"
        )
        return Difference(name, unit, ref, val, None, None, None, None, required, note)
    delta = b - a
    rel = delta / abs(a) if a != 0 else (0.0 if delta == 0 else None)
    if tol is None:
        return Difference(name, unit, ref, val, delta, rel, None, None, False, "no tolerance")
    sig = math.sqrt(sum((finite(m.sigma) or 0.0) ** 2 for m in (ref, val)))
    allowed = max(tol.abs, tol.rel * abs(a)) + tol.sigma * sig
    return Difference(
        name, unit, ref, val, delta, rel, allowed, abs(delta) <= allowed + 1e-12 * max(abs(a), 1.0), required
    )


def compare_statistics(ref: Stats, other: Stats, tolerances: Tolerances) -> list[Difference]:
    """Every statistic measured in either sequence, in the reference's order, judged."""
    names = list(ref.values) + [k for k in other.values if k not in ref.values]
    return [judge(n, ref.get(n), other.get(n), tolerance_for(n, tolerances)) for n in names]


def hellinger(p: np.ndarray, q: np.ndarray) -> float | None:
    """Hellinger distance √(1 − Σ√(p̂ q̂)) of two count histograms normalised to unit mass;
    1 when exactly one is empty, None when both are."""
    sp, sq = float(p.sum()), float(q.sum())
    if sp == 0 and sq == 0:
        return None
    if sp == 0 or sq == 0:
        return 1.0
    bc = float(np.sum(np.sqrt(p * q))) / math.sqrt(sp * sq)
    return math.sqrt(max(0.0, 1.0 - bc))


def iei_wasserstein(edges_us: np.ndarray, h_a: np.ndarray, h_b: np.ndarray) -> float | None:
    """W1 between two interval histograms on the same ``edges_us`` in log10 Δt [decades]
    (CDFs at the log-spaced edges, the first bin [0, min) placed at log10(min))."""
    if h_a.sum() <= 0 or h_b.sum() <= 0:
        return None
    fa, fb = np.cumsum(h_a) / h_a.sum(), np.cumsum(h_b) / h_b.sum()
    x = np.log10(edges_us[1:])  # the CDF after bin k holds up to its upper edge
    return float(np.sum(np.abs(fa - fb)[:-1] * np.diff(x)))


def density_map_distance(a: Stats, b: Stats, cell: int) -> float | None:
    """Hellinger distance of the two density maps pooled into cells (None: other resolutions)."""
    if a.density is None or b.density is None or a.density.shape != b.density.shape:
        return None

    def pooled(d: np.ndarray) -> np.ndarray:
        _, h, w = d.shape
        ny, nx = math.ceil(h / cell), math.ceil(w / cell)
        pad = np.zeros((2, ny * cell, nx * cell), dtype=np.float64)
        pad[:, :h, :w] = d
        return pad.reshape(2, ny, cell, nx, cell).sum(axis=(2, 4)).ravel()

    return hellinger(pooled(a.density), pooled(b.density))


def rate_curve_l1(a: Stats, b: Stats, alignment) -> float | None:
    """The ``rate_curve_l1`` distance (module docstring), B's fine rate bins moved onto A's clock."""
    if a.rate is None or b.rate is None or not a.rate.n_used or not b.rate.n_used:
        return None
    t0 = int(a.t_first_us or 0)
    centres_b = b.rate.edges_us()[:-1] + b.rate.width_us // 2
    tb = alignment.to_reference_us(centres_b, t0)
    ta = a.rate.edges_us()[:-1] + a.rate.width_us // 2
    lo = max(ta[0] - a.rate.width_us // 2, tb[0] - b.rate.width_us // 2)
    hi = min(ta[-1] + a.rate.width_us // 2, tb[-1] + b.rate.width_us // 2)
    if hi - lo < RATE_L1_BIN_S * 1e6:
        return None
    edges = np.arange(lo, hi + 1, RATE_L1_BIN_S * 1e6)
    ca, _ = np.histogram(ta, edges, weights=a.rate.values().sum(axis=1))
    cb, _ = np.histogram(tb, edges, weights=b.rate.values().sum(axis=1))
    total = float(ca.sum() + cb.sum())
    return float(np.abs(ca - cb).sum() / total) if total > 0 else None


def distance_results(
    values: dict[str, tuple[float | None, float | None, int, str]],
    tolerances: Tolerances,
    notes: dict[str, str] | None = None,
) -> list[DistanceResult]:
    """Judge distances ``name → (value, σ, n, unit)`` against ``tolerances.distances``."""
    out = []
    for name, (v, s, n, unit) in values.items():
        tol = tolerances.distances.get(name)
        if tol is None:
            tol = next((t for p, t in tolerances.distances.items() if fnmatch.fnmatchcase(name, p)), None)
        v = finite(v)
        passed = None if (v is None or tol is None) else v <= tol.max
        note = (notes or {}).get(name, "" if tol is not None else "no tolerance")
        out.append(
            DistanceResult(
                name, v, finite(s), unit, n, tol.max if tol else None, passed, bool(tol and tol.required), note
            )
        )
    return out


def window_name(seconds: float) -> str:
    """Name suffix of a frame window: ``1ms``, ``10ms``, ``100ms``, ``1s`` ..."""
    ms = seconds * 1e3
    return f"{ms:g}ms" if ms < 1000 else f"{seconds:g}s"


def frame_names(cfg: AnalysisConfig) -> list[str]:
    """The ``frame_hellinger_<W>`` names of a config's frame windows."""
    return [f"frame_hellinger_{window_name(w)}" for w in cfg.frame_windows]
