"""Validation of event sequences: comparison statistic by statistic, whole-stream distances, the
Sun-E paper's targets, the HTML report.

Scripting API::

    from sunsim.analysis import summarize
    from sunsim.validation import compare, check_targets, comparison_table, write_report
    comp = compare(["real.h5", "sim.h5"])      # the first is the reference
    comp.passed, comparison_table(comp), comp.to_json()
    write_report(comp, "out/validation")       # report.html + PNGs + comparison.json
    results = check_targets({1: summarize(f1), ..., 9: summarize(f9)})   # Table 1 and §3

The statistics themselves are :mod:`sunsim.analysis`. Modules: :mod:`~.config` (tolerances),
:mod:`~.align` (time and space alignment), :mod:`~.distances`, :mod:`~.joint` (paired frames),
:mod:`~.compare`, :mod:`~.targets`, :mod:`~.figures`, :mod:`~.report`, :mod:`~.tables`.
Definitions and sources: ``validation/README.md``.
"""

from sunsim.validation.align import Alignment, estimate_alignment
from sunsim.validation.compare import Comparison, Pairing, compare
from sunsim.validation.config import Tolerance, Tolerances, load_tolerances
from sunsim.validation.distances import Difference, DistanceResult
from sunsim.validation.report import write_report
from sunsim.validation.tables import comparison_table, stats_table, targets_table
from sunsim.validation.targets import (
    SunETargets,
    TargetResult,
    check_targets,
    load_targets,
)

__all__ = [
    "Alignment",
    "Comparison",
    "Difference",
    "DistanceResult",
    "Pairing",
    "SunETargets",
    "TargetResult",
    "Tolerance",
    "Tolerances",
    "check_targets",
    "compare",
    "comparison_table",
    "estimate_alignment",
    "load_targets",
    "load_tolerances",
    "stats_table",
    "targets_table",
    "write_report",
]
