"""Terminal tables (rich) of a comparison, of one sequence's statistics and of target checks."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from rich.table import Table

from sunsim.analysis.blocks import finite
from sunsim.analysis.stats import Stats

if TYPE_CHECKING:
    from sunsim.validation.compare import Comparison
    from sunsim.validation.targets import TargetResult


def verdict(passed: bool | None, required: bool = True) -> str:
    """``pass`` / ``FAIL`` / ``fail (info)`` / ``—`` as rich markup."""
    if passed is None:
        return "[dim]—[/dim]"
    if passed:
        return "[green]pass[/green]"
    return "[bold red]FAIL[/bold red]" if required else "[yellow]fail (info)[/yellow]"


def num(v: float | None, digits: int = 4) -> str:
    """A number with ``digits`` significant digits (— when missing)."""
    v = finite(v)
    return "—" if v is None else f"{v:.{digits}g}"


def comparison_table(comp: Comparison, title: str | None = None) -> Table:
    """Statistics of every sequence, Δ and verdict per compared sequence, then distances."""
    ref = comp.stats[0]
    status = "[green]PASSED[/green]" if comp.passed else "[bold red]FAILED[/bold red]"
    table = Table(title=title or f"Validation against {ref.label}: {status}")
    table.add_column("statistic")
    table.add_column("unit")
    for s in comp.stats:
        table.add_column(s.label + (" (ref)" if s is ref else ""), justify="right")
    for p in comp.pairings:
        table.add_column(f"Δ {p.label}", justify="right")
        table.add_column("allowed", justify="right")
        table.add_column("", justify="center")
    names = list(ref.values) + [k for s in comp.stats[1:] for k in s.values if k not in ref.values]
    names = list(dict.fromkeys(names))
    for name in names:
        unit = next((s.get(name).unit for s in comp.stats if s.get(name) is not None), "")
        row = [name, unit] + [s.get(name).fmt() if s.get(name) else "—" for s in comp.stats]
        for p in comp.pairings:
            d = next((d for d in p.differences if d.name == name), None)
            row += (
                ["—", "—", "[dim]—[/dim]"]
                if d is None
                else [num(d.delta), num(d.allowed, 3), verdict(d.passed, d.required)]
            )
        table.add_row(*row)
    if comp.pairings:
        table.add_section()
        dist_names = list(dict.fromkeys(d.name for p in comp.pairings for d in p.distances))
        for name in dist_names:
            row = [f"distance: {name}", ""] + [""] * len(comp.stats)
            for p in comp.pairings:
                d = next((d for d in p.distances if d.name == name), None)
                if d is None:
                    row += ["—", "—", "[dim]—[/dim]"]
                else:
                    row[1] = d.unit
                    v = num(d.value) if d.sigma is None else f"{num(d.value)} ± {num(d.sigma, 2)}"
                    row += [v, "≤ " + num(d.limit, 3) if d.limit is not None else "—", verdict(d.passed, d.required)]
            table.add_row(*row)
        table.add_section()
        row = ["time offset (t − t_ref)", "s", ""] + [""] * (len(comp.stats) - 1)
        for p in comp.pairings:
            row += [f"{p.alignment.offset_s:+.6g}", p.alignment.method, ""]
        table.add_row(*row)
    return table


def stats_table(stats: Sequence[Stats], title: str | None = None) -> Table:
    """Value ± σ of every statistic of one or more sequences."""
    table = Table(title=title or "Sequence statistics")
    table.add_column("statistic")
    table.add_column("unit")
    for s in stats:
        table.add_column(s.label, justify="right")
    names = list(dict.fromkeys(k for s in stats for k in s.values))
    for name in names:
        unit = next((s.get(name).unit for s in stats if s.get(name) is not None), "")
        table.add_row(name, unit, *[s.get(name).fmt() if s.get(name) else "—" for s in stats])
    return table


def targets_table(results: Sequence[TargetResult], title: str | None = None) -> Table:
    """One row per target: expected, simulated, ratio, verdict, note."""
    n_pass = sum(1 for r in results if r.passed)
    n_fail = sum(1 for r in results if r.passed is False)
    table = Table(title=title or f"Sun-E targets: {n_pass} pass, {n_fail} fail, {len(results) - n_pass - n_fail} n/a")
    for col, just in (
        ("target", "left"),
        ("expected", "right"),
        ("simulated", "right"),
        ("ratio", "right"),
        ("", "center"),
        ("note", "left"),
    ):
        table.add_column(col, justify=just)
    for r in results:
        table.add_row(r.target, r.expected_text(), num(r.simulated), num(r.ratio, 3), verdict(r.passed), r.note)
    return table
