"""Terminal tables (rich) and the several-sequence summary of the paper's Tables 2–3.

A summary has one row per (sequence, method) and, per method, the averages over the ``center``
sequences and over the off-center ones (every other alignment label: ``upper``, ``lower``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from rich.table import Table

from sunsim.benchmarks.metrics import Metrics, average_metrics

if TYPE_CHECKING:
    from sunsim.benchmarks.runner import BenchmarkResult

_COLUMNS: list[tuple[str, str, str]] = [
    ("D %", "detection_rate", "pct"),
    ("D on %", "detection_rate_on_sensor", "pct"),
    ("on Sun %", "on_sun_rate", "pct"),
    ("α err °", "alpha_error_deg", "3f"),
    ("β err °", "beta_error_deg", "2f"),
    ("xy err px", "centroid_error_sensor_px", "2f"),
    ("xy med px", "centroid_error_sensor_median_px", "2f"),
]


def _fmt(value: Any, kind: str) -> str:
    if value is None:
        return "—"
    if kind == "pct":
        return f"{100 * value:.1f}"
    return f"{value:.{kind}}"


def _metric_cells(m: Metrics) -> list[str]:
    return [_fmt(getattr(m, key), kind) for _, key, kind in _COLUMNS]


def result_table(result: BenchmarkResult, title: str | None = None) -> Table:
    """Rich table of one run: per method the metrics (— where unavailable) and the throughput."""
    table = Table(title=title or f"Sun-sensing benchmark ({result.n_events:,} events, {result.stream_duration_s:.2f} s)")
    table.add_column("method")
    for head, _, _ in _COLUMNS:
        table.add_column(head, justify="right")
    table.add_column("Mev/s", justify="right")
    table.add_column("×RT", justify="right")
    for name, res in result.methods.items():
        timing = result.timing(name)
        eps, rt = timing["events_per_s"], timing["realtime_factor"]
        table.add_row(
            name,
            *_metric_cells(res.metrics),
            "—" if eps is None else f"{eps / 1e6:.2f}",
            "—" if rt is None else f"{rt:.1f}",
        )
    notes = ["D: detections at all 0.1 s telemetry samples (the paper's); D on: with the Sun on the sensor; "
             "on Sun: detections within one Sun radius of the truth; α, β errors: mean absolute [deg]; "
             "xy: centroid error in sensor (IMX636) pixels, mean and median; ×RT: stream time / processing time"]
    if result.truth is None:
        notes.append("no telemetry: synchronised metrics unavailable")
    if result.interrupted:
        notes.append("interrupted: partial stream")
    table.caption = "; ".join(notes)
    return table


@dataclass(frozen=True)
class SequenceRow:
    """One sequence's metrics for one method."""

    sequence: str
    alignment: str
    method: str
    metrics: Metrics


@dataclass(frozen=True)
class SequenceSummary:
    """Rows per (sequence, method) and averages per method over center / off-center sequences."""

    rows: list[SequenceRow]
    averages: dict[str, dict[str, Metrics]]
    """method → {"center" | "off-center" | "all": averaged Metrics}."""

    def to_json(self) -> dict[str, Any]:
        """JSON-serialisable dict of rows and averages."""
        return {
            "rows": [
                {"sequence": r.sequence, "alignment": r.alignment, "method": r.method, "metrics": r.metrics.to_dict()}
                for r in self.rows
            ],
            "averages": {m: {g: v.to_dict() for g, v in groups.items()} for m, groups in self.averages.items()},
        }

    def table(self, title: str = "Sun-sensing benchmark per sequence") -> Table:
        """Rich table: the sequence rows, then the average rows of each method."""
        table = Table(title=title)
        for head in ("sequence", "alignment", "method"):
            table.add_column(head)
        for head, _, _ in _COLUMNS:
            table.add_column(head, justify="right")
        for r in self.rows:
            table.add_row(r.sequence, r.alignment, r.method, *_metric_cells(r.metrics))
        table.add_section()
        for method, groups in self.averages.items():
            for group, m in groups.items():
                table.add_row(f"average ({group})", "", method, *_metric_cells(m), style="bold")
        return table


def summarize_sequences(results: Sequence[tuple[str, str, BenchmarkResult]]) -> SequenceSummary:
    """Summary of several runs given as (sequence name, alignment label, result) triples.

    Alignment labels are compared case-insensitively; ``center`` (or ``centre``) sequences form
    the center group, every other label the off-center group. Empty groups are left out.
    """
    rows: list[SequenceRow] = []
    for seq, alignment, result in results:
        for method, res in result.methods.items():
            rows.append(SequenceRow(seq, alignment, method, res.metrics))
    averages: dict[str, dict[str, Metrics]] = {}
    for method in dict.fromkeys(r.method for r in rows):
        mine = [r for r in rows if r.method == method]
        centre = [r.metrics for r in mine if r.alignment.lower() in ("center", "centre")]
        off = [r.metrics for r in mine if r.alignment.lower() not in ("center", "centre")]
        groups = {"center": centre, "off-center": off, "all": [r.metrics for r in mine]}
        averages[method] = {g: average_metrics(ms) for g, ms in groups.items() if ms}
    return SequenceSummary(rows, averages)
