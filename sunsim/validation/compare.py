"""Validate sequences against a reference: :func:`compare` → :class:`Comparison`.

The first sequence is the reference (e.g. a real recording); every other one is summarised the
same way, aligned to it in time (estimated from the event-rate curves unless an offset is
given), and compared statistic by statistic (pass/fail against the tolerances) and by the
whole-stream distances of :mod:`sunsim.validation.distances`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sunsim.analysis.config import AnalysisConfig
from sunsim.analysis.sources import SourceLike, as_source
from sunsim.analysis.stats import Stats
from sunsim.analysis.summary import summarize
from sunsim.io.formats import EventSource
from sunsim.validation.align import Alignment, estimate_alignment
from sunsim.validation.config import Tolerances, load_tolerances
from sunsim.validation.distances import (
    Difference,
    DistanceResult,
    compare_statistics,
    density_map_distance,
    distance_results,
    iei_wasserstein,
    rate_curve_l1,
)
from sunsim.validation.joint import FramePair, joint_pass


@dataclass
class Pairing:
    """One sequence against the reference: alignment, judged statistics, distances, frames."""

    label: str
    alignment: Alignment
    differences: list[Difference]
    distances: list[DistanceResult]
    frames: list[FramePair] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """No required statistic or distance failed."""
        checks = [d for d in self.differences if d.required] + [d for d in self.distances if d.required]
        return all(c.passed is not False for c in checks)

    def failures(self) -> list[str]:
        """Names of the required checks that failed."""
        return [d.name for d in (*self.differences, *self.distances) if d.required and d.passed is False]


@dataclass
class Comparison:
    """The reference's and every sequence's :class:`Stats` and one :class:`Pairing` per
    non-reference sequence; see :meth:`table`, :meth:`to_json` and :attr:`passed`."""

    stats: list[Stats]
    pairings: list[Pairing]
    tolerances: Tolerances
    config: AnalysisConfig

    @property
    def labels(self) -> list[str]:
        """Labels of the sequences, reference first."""
        return [s.label for s in self.stats]

    @property
    def passed(self) -> bool:
        """True when every sequence passes every required check against the reference."""
        return all(p.passed for p in self.pairings)

    def to_json(self, include_series: bool = False) -> dict[str, Any]:
        """JSON-ready dict: per-sequence statistics, per-pairing alignment, differences,
        distances and verdicts, and the overall verdict."""
        return {
            "reference": self.labels[0] if self.stats else None,
            "passed": self.passed,
            "sequences": [s.to_json(include_series) for s in self.stats],
            "pairings": [
                {
                    "label": p.label,
                    "passed": p.passed,
                    "failures": p.failures(),
                    "alignment": p.alignment.to_dict(),
                    "differences": [d.to_dict() for d in p.differences],
                    "distances": [d.to_dict() for d in p.distances],
                    "notes": list(p.notes),
                }
                for p in self.pairings
            ],
            "tolerances": self.tolerances.model_dump(mode="json"),
            "analysis": self.config.model_dump(mode="json"),
        }


def _per_sequence(value: Any, n: int, what: str) -> list[Any]:
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"{what}: expected {n} entries (one per sequence), got {len(value)}")
        return list(value)
    return [value] * n


def pair(
    src_a: EventSource,
    src_b: EventSource,
    a: Stats,
    b: Stats,
    tolerances: Tolerances,
    cfg: AnalysisConfig,
    offset_s: float | None = None,
    drift: bool = False,
) -> Pairing:
    """Align, judge and measure the distances of ``b`` against the reference ``a``."""
    notes: list[str] = []
    if offset_s is not None:
        al = Alignment(float(offset_s), 0.0, "given")
    else:
        al = estimate_alignment(a, b, drift=drift, min_bin_s=cfg.rate_bin, max_offset_s=cfg.align_max_offset)
        if al.correlation is None or al.correlation < cfg.align_min_correlation:
            first = ((b.t_first_us or 0) - (a.t_first_us or 0)) * 1e-6
            why = "too short or flat" if al.correlation is None else f"peak correlation {al.correlation:.2f} too weak"
            notes.append(f"rate curves {why} to align on: first events aligned instead")
            al = Alignment(first, 0.0, "first events", al.correlation, al.bin_s)
    diffs = compare_statistics(a, b, tolerances)
    frame_d, frames, note = joint_pass(src_a, src_b, a, b, al, cfg)
    if note:
        notes.append(note)
    values: dict[str, tuple[float | None, float | None, int, str]] = {
        (k if k == "rate_curve_l1" else f"frame_hellinger_{k}"): (*v, "1") for k, v in frame_d.items()
    }
    rate_l1 = values.pop("rate_curve_l1")
    values["density_map_hellinger"] = (density_map_distance(a, b, cfg.frame_cell), None, 1, "1")
    iei = iei_wasserstein(a.iei[0], a.iei[1], b.iei[1]) if a.iei is not None and b.iei is not None else None
    values["iei_wasserstein_decades"] = (iei, None, 1, "decades")
    if rate_l1[0] is None and a.resolution != b.resolution:  # no joint pass: from the rate bins
        rate_l1 = (rate_curve_l1(a, b, al), None, 1, "1")
    values["rate_curve_l1"] = rate_l1
    return Pairing(b.label, al, diffs, distance_results(values, tolerances), frames, notes)


def compare(
    paths_or_sources: Sequence[SourceLike],
    labels: Sequence[str] | None = None,
    telemetry: Any = None,
    tolerances: Tolerances | str | Path | None = None,
    offset_s: float | Sequence[float | None] | None = None,
    *,
    ghosts: Any = None,
    config: AnalysisConfig | None = None,
    benchmarks: bool = True,
    drift: bool = False,
    resolution: tuple[int, int] | None = None,
) -> Comparison:
    """Summarise every sequence and validate each against the first one (the reference).

    ``paths_or_sources``: paths (any readable format), EventSources or EVENT_DTYPE arrays (with
    ``resolution`` (width, height) [px]); ``labels``: names (default: file stems);
    ``telemetry``/``ghosts``: one table for all, a list with one per sequence, or None (each
    file's own tables; see :func:`~sunsim.analysis.summary.summarize`); ``tolerances``: a
    :class:`Tolerances`, a TOML path, or None (``validation/tolerances.toml``); ``offset_s``:
    known offset [s] of each non-reference sequence (t_b = t_a + offset; one value for all, a
    list, None entries estimated); ``drift``: also estimate clock drift; ``benchmarks``: run the
    Sun-E and TFS methods on each sequence. Raises ValueError for mismatched list lengths.
    """
    items = list(paths_or_sources)
    if not items:
        raise ValueError("compare needs at least one sequence")
    n = len(items)
    labels = list(labels) if labels is not None else [None] * n
    if len(labels) != n:
        raise ValueError(f"labels: expected {n}, got {len(labels)}")
    tels = _per_sequence(telemetry, n, "telemetry")
    ghs = _per_sequence(ghosts, n, "ghosts")
    offsets = _per_sequence(offset_s, n - 1, "offset_s") if n > 1 else []
    tol = tolerances if isinstance(tolerances, Tolerances) else load_tolerances(tolerances)
    cfg = config or AnalysisConfig()
    sources = [as_source(x, resolution) for x in items]
    stats = []
    for i, src in enumerate(sources):
        label = labels[i] or (src.path.stem if src.path and src.path.stem != "array" else f"seq{i}")
        if label in (s.label for s in stats):
            label = f"{label}#{i}"
        stats.append(summarize(src, label, tels[i], ghs[i], cfg, benchmarks))
    pairings = [pair(sources[0], sources[i], stats[0], stats[i], tol, cfg, offsets[i - 1], drift) for i in range(1, n)]
    return Comparison(stats, pairings, tol, cfg)
