"""A self-contained HTML report of a comparison: tables with uncertainties and verdicts, figures.

:func:`write_report` writes ``report.html`` into a folder, with every figure embedded as a
base64 PNG (the file opens anywhere, alone) and the same PNGs beside it, plus
``comparison.json``. Everything is written atomically.
"""

from __future__ import annotations

import base64
import datetime
import html
import json
import os
from collections.abc import Sequence
from pathlib import Path

from sunsim.analysis.blocks import finite
from sunsim.analysis.stats import BENCH_METRICS, STATISTICS, describe
from sunsim.io.atomic import atomic_path
from sunsim.validation.compare import Comparison
from sunsim.validation.distances import __doc__ as DISTANCES_DOC
from sunsim.validation.targets import TargetResult

CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:24px auto;max-width:1320px;color:#1d1d1f;padding:0 16px}
h1{font-size:24px;margin-bottom:4px} h2{font-size:19px;margin-top:30px;border-bottom:1px solid #ddd;padding-bottom:4px}
table{border-collapse:collapse;font-size:13px;margin:8px 0} th,td{padding:3px 8px;border-bottom:1px solid #eee;text-align:right}
th{background:#f5f5f7;position:sticky;top:0} td.l,th.l{text-align:left} tr:hover td{background:#fafafa}
.pass{color:#0a7d24;font-weight:600} .fail{color:#c00;font-weight:700} .info{color:#b36b00} .na{color:#999}
.badge{display:inline-block;padding:3px 10px;border-radius:12px;color:#fff;font-weight:700}
.ok{background:#0a7d24} .bad{background:#c00} figure{margin:14px 0} figcaption{font-size:12px;color:#555}
img{max-width:100%;border:1px solid #ddd} .small{font-size:12px;color:#555}
pre{font-size:12px;white-space:pre-wrap;background:#f7f7f7;padding:10px}
"""


def _e(text: object) -> str:
    return html.escape(str(text))


def _num(v: float | None, digits: int = 4) -> str:
    v = finite(v)
    return "—" if v is None else f"{v:.{digits}g}"


def _verdict(passed: bool | None, required: bool = True) -> str:
    if passed is None:
        return '<span class="na">—</span>'
    if passed:
        return '<span class="pass">pass</span>'
    return '<span class="fail">FAIL</span>' if required else '<span class="info">fail (info)</span>'


def _table(head: Sequence[str], rows: Sequence[Sequence[str]], left: int = 1) -> str:
    """An HTML table; the first ``left`` columns left-aligned; cells are HTML already."""
    th = "".join(f'<th class="{"l" if i < left else ""}">{h}</th>' for i, h in enumerate(head))
    body = "".join(
        "<tr>" + "".join(f'<td class="{"l" if i < left else ""}">{c}</td>' for i, c in enumerate(r)) + "</tr>"
        for r in rows
    )
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def _sequences(comp: Comparison) -> str:
    rows = []
    for i, s in enumerate(comp.stats):
        span = ((s.t_last_us or 0) - (s.t_first_us or 0)) * 1e-6
        rows.append(
            [
                _e(s.label) + (" <b>(reference)</b>" if i == 0 else ""),
                _e(s.path or "—"),
                _e(s.format),
                f"{s.resolution[0]}×{s.resolution[1]}",
                f"{s.n_events:,}",
                f"{span:.4g}",
                _e(s.centroid_source),
                str(s.ghost_annotations),
                _e("; ".join(s.notes)) or "—",
            ]
        )
    return _table(
        ["sequence", "file", "format", "px", "events", "span [s]", "centroid from", "ghost tracks", "notes"], rows, 3
    )


def _statistics(comp: Comparison) -> str:
    ref = comp.stats[0]
    names = list(dict.fromkeys([*ref.values, *(k for s in comp.stats[1:] for k in s.values)]))
    head = ["statistic", "unit"] + [_e(s.label) for s in comp.stats]
    for p in comp.pairings:
        head += [f"Δ {_e(p.label)}", "Δ/ref", "allowed", "verdict"]
    rows = []
    for n in names:
        unit = next((s.get(n).unit for s in comp.stats if s.get(n) is not None), "")
        row = [f'<span title="{_e(describe(n))}">{_e(n)}</span>', _e(unit)]
        row += [_e(s.get(n).fmt()) if s.get(n) else "—" for s in comp.stats]
        for p in comp.pairings:
            d = next((d for d in p.differences if d.name == n), None)
            if d is None:
                row += ["—"] * 3 + [_verdict(None)]
            else:
                rel = "—" if d.rel_delta is None else f"{100 * d.rel_delta:+.1f}%"
                row += [
                    _num(d.delta),
                    rel,
                    _num(d.allowed, 3),
                    _verdict(d.passed, d.required) + (f' <span class="small">{_e(d.note)}</span>' if d.note else ""),
                ]
        rows.append(row)
    return _table(head, rows, 1)


def _distances(comp: Comparison) -> str:
    if not comp.pairings:
        return "<p>One sequence only: nothing to compare.</p>"
    rows = []
    for p in comp.pairings:
        for d in p.distances:
            v = _num(d.value) if d.sigma is None else f"{_num(d.value)} ± {_num(d.sigma, 2)}"
            rows.append(
                [
                    _e(p.label),
                    _e(d.name),
                    v,
                    _e(d.unit),
                    str(d.n),
                    "—" if d.limit is None else f"≤ {d.limit:g}",
                    _verdict(d.passed, d.required)
                    + ("" if d.required else ' <span class="small">(informative)</span>'),
                    _e(d.note),
                ]
            )
        a = p.alignment
        rows.append(
            [
                _e(p.label),
                "time offset t − t_ref",
                f"{a.offset_s:+.6g}",
                "s",
                "—",
                _e(a.method),
                "" if a.correlation is None else f"peak r = {a.correlation:.3f}",
                f"drift {a.drift:+.3g} s/s",
            ]
        )
    return _table(["sequence", "distance", "value", "unit", "pairs", "limit", "verdict", "note"], rows, 2)


def _benchmarks(comp: Comparison) -> str:
    rows = []
    for s in comp.stats:
        if s.benchmark is None:
            continue
        for m, res in s.benchmark.methods.items():
            met = res.metrics
            rows.append([_e(s.label), _e(m)] + [_num(getattr(met, k)) for k in BENCH_METRICS] + [str(met.windows)])
    if not rows:
        return "<p>Benchmarks not run.</p>"
    return _table(["sequence", "method", *BENCH_METRICS, "windows"], rows, 2)


def _targets(results: Sequence[TargetResult]) -> str:
    rows = [
        [
            _e(r.target),
            _e(r.statistic),
            _e(r.expected_text()),
            _num(r.simulated),
            _num(r.ratio, 3),
            _verdict(r.passed),
            _e(r.note),
        ]
        for r in results
    ]
    n_pass = sum(1 for r in results if r.passed)
    n_fail = sum(1 for r in results if r.passed is False)
    return f"<p>{n_pass} pass, {n_fail} fail, {len(results) - n_pass - n_fail} not checkable.</p>" + _table(
        ["target", "statistic", "expected", "simulated", "ratio", "verdict", "note"], rows, 2
    )


def _definitions() -> str:
    items = "".join(f"<li><b>{_e(k)}</b> [{_e(u)}]: {_e(d)}</li>" for k, (u, d) in STATISTICS.items())
    items += "".join(
        f"<li><b>bench_&lt;method&gt;_{_e(k)}</b> [{_e(u)}]: {_e(d)}</li>" for k, (u, d) in BENCH_METRICS.items()
    )
    return (
        f"<ul class='small'>{items}</ul><p class='small'>Uncertainties: block bootstrap over time blocks, "
        "Poisson for counts, binomial for the detection rate. Verdict: |Δ| ≤ max(abs, rel·|ref|) + sigma·σ.</p>"
        f"<pre>{_e((DISTANCES_DOC or '').strip())}</pre>"
    )


CAPTIONS = {
    "frames": "Matched event frames (B on the reference's clock after alignment). ON cyan, OFF red, both white.",
    "rates": "Event rate (total, and ON solid / OFF dashed), the compared sequences shifted by their offset.",
    "radial": "Radial event density around the sun centroid (telemetry or Sun-E track).",
    "intervals": "Distribution of intervals between consecutive events of a pixel (refractory period: the lower edge).",
    "density": "Time-averaged event density, centroid track (white) and flare cells (contours).",
    "flares": "Flare-region area per background window and the noise rate far from the sun.",
    "benchmark": "Sun-E and TFS centroid tracks against the telemetry (sunsim.benchmarks).",
}


def write_report(
    comparison: Comparison, out_dir: str | Path, title: str | None = None, targets: Sequence[TargetResult] | None = None
) -> Path:
    """Write ``out_dir/report.html`` (figures embedded as base64 PNG), the PNGs beside it and
    ``comparison.json``; ``targets``: optional Sun-E target results to include. Returns the
    HTML path."""
    from sunsim.validation.figures import comparison_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = comparison_figures(comparison, out)
    comp = comparison
    compared = ", ".join(comp.labels[1:])
    title = title or (
        f"sunsim validation: {compared} vs {comp.labels[0]}" if compared else f"sunsim statistics: {comp.labels[0]}"
    )
    badge = '<span class="badge ok">PASSED</span>' if comp.passed else '<span class="badge bad">FAILED</span>'
    fails = "; ".join(f"{p.label}: {', '.join(p.failures())}" for p in comp.pairings if p.failures())
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_e(title)}</title><style>{CSS}</style></head><body>",
        f"<h1>{_e(title)}</h1><p>{badge} &nbsp; reference: <b>{_e(comp.labels[0])}</b>"
        f"{' &nbsp; failed: ' + _e(fails) if fails else ''}</p>",
        f"<p class='small'>generated {datetime.datetime.now().isoformat(timespec='seconds')} by sunsim.validation</p>",
        "<h2>Sequences</h2>",
        _sequences(comp),
        "<h2>Statistics (value ± 1σ)</h2>",
        _statistics(comp),
        "<h2>Whole-stream distances and alignment</h2>",
        _distances(comp),
        "<h2>Benchmarks</h2>",
        _benchmarks(comp),
    ]
    if targets:
        parts += ["<h2>Sun-E targets</h2>", _targets(targets)]
    parts.append("<h2>Figures</h2>")
    for name, path in figs.items():
        data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
        cap = CAPTIONS.get(name.split("_")[0], name)
        parts.append(
            f"<figure><img alt='{_e(name)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{_e(cap)} ({_e(Path(path).name)})</figcaption></figure>"
        )
    parts += ["<h2>Definitions</h2>", _definitions(), "</body></html>"]
    html_path = out / "report.html"
    with atomic_path(html_path) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    payload = comp.to_json()
    if targets:
        payload["targets"] = [t.to_dict() for t in targets]
    with atomic_path(out / "comparison.json") as tmp:
        tmp.write_text(json.dumps(payload, indent=1, default=str), encoding="utf-8")
    for p in [html_path, out / "comparison.json", *figs.values()]:
        os.chmod(p, 0o644)  # the temporary files behind atomic writes are private
    return html_path
