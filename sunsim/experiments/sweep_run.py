"""Running a sweep: one point → one row, executors (serial, process pool, Dask), resume, table.

Layout of a sweep's output directory::

    OUTDIR/points/<key>.h5     the point's events (written atomically by :func:`sunsim.pipeline.simulate`)
    OUTDIR/points/<key>.json   the point's row; its presence (with a matching fingerprint and the
                               .h5 next to it) marks the point complete, so a rerun skips it
    OUTDIR/points/<key>.started  the fingerprint of a point in progress: an interrupted point's
                               partial event file is resumed only if the point is unchanged
    OUTDIR/lenses/             lens copies made by a ``coating`` axis
    OUTDIR/sweep.csv           the table, one row per finished point (+ sweep.parquet with pyarrow)
    OUTDIR/<axis>.png          metrics against each axis (:mod:`sunsim.experiments.sweep_figures`)

Every executor (:mod:`sunsim.experiments.executors`, shared with ``sunsim dataset``) runs the
same picklable :func:`run_point` on a :class:`PointTask`; a point is deterministic from its seed,
so serial, pool and cluster runs give the same rows (apart from the ``wall_s`` column). With
Dask, OUTDIR must be on a file system the workers share. Pool workers are started with
``spawn``, so a script that calls ``run_sweep(workers > 1)`` needs the usual
``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sunsim.experiments.executors import (
    DaskExecutor,
    PoolExecutor,
    SerialExecutor,
    make_executor,
)
from sunsim.experiments.sweep import RENDER_METRICS, Point, Sweep

__all__ = ["DaskExecutor", "PointTask", "PoolExecutor", "Row", "SerialExecutor", "finished_row", "make_executor",
           "read_table", "run_point", "run_sweep", "tasks_of", "write_table"]

Row = dict[str, Any]
"""One table row: ``index``, ``key``, ``seed``, the axis values, ``n_events``, ``wall_s`` [s]
and each metric (None when undefined; ``<metric>_sigma`` its 1-σ where the statistic has one)."""


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs for one point (plain data, picklable)."""

    point: Point
    h5: Path
    row_file: Path
    start: float
    duration: float | None
    resolution_scale: float
    metrics: tuple[str, ...]
    benchmarks: bool
    fingerprint: str


def ghost_energy(scene: Any, t: float, resolution_scale: float) -> tuple[float, float]:
    """(ghost power on the sensor [W], ghost / total irradiance [1]) of one render at ``t`` [s]."""
    from sunsim.optics.render import Renderer

    renderer = Renderer(scene, resolution_scale)
    res = renderer.irradiance_at(t)
    pitch_m = scene.sensor.sensor.pixel_pitch * 1e-3 * scene.camera.width / res.ghosts.shape[1]
    ghosts = float(res.ghosts.sum(dtype="float64"))
    total = float(res.irradiance.sum(dtype="float64"))
    return ghosts * pitch_m**2, (ghosts / total if total > 0 else math.nan)


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_point(task: PointTask) -> Row:
    """Simulate, summarise (and render, for ghost metrics) one point; write and return its row.

    The row file is written atomically after the event file exists, so an interrupted point is
    either complete or redone (the simulation then resumes its partial event file).
    """
    from sunsim.analysis.summary import summarize
    from sunsim.io.atomic import atomic_path
    from sunsim.io.events_h5 import partial_path
    from sunsim.pipeline import simulate

    p = task.point
    t0 = time.perf_counter()
    scene = p.scene()
    task.h5.parent.mkdir(parents=True, exist_ok=True)
    # A partial event file is resumed only if it was started by this very point configuration.
    stamp = task.row_file.with_suffix(".started")
    resume = stamp.is_file() and stamp.read_text() == task.fingerprint
    if not resume:
        partial_path(task.h5).unlink(missing_ok=True)
        stamp.write_text(task.fingerprint)
    summary = simulate(scene, task.h5, start=task.start, duration=task.duration,
                       resolution_scale=task.resolution_scale, resume=resume)
    stats = summarize(task.h5, benchmarks=task.benchmarks)
    row: Row = {"index": p.index, "key": p.key, "seed": p.seed, **p.values, "n_events": summary.n_events}
    wanted_render = [m for m in task.metrics if m in RENDER_METRICS]
    render: dict[str, float] = {}
    if wanted_render:
        power, frac = ghost_energy(scene, 0.5 * (summary.t_start + summary.t_end), task.resolution_scale)
        render = {"ghost_power_W": power, "ghost_fraction": frac}
    for m in task.metrics:
        if m in RENDER_METRICS:
            row[m] = _clean(render[m])
            continue
        meas = stats.get(m)
        row[m] = None if meas is None else _clean(stats.value(m))
        if meas is not None and meas.sigma is not None:
            row[f"{m}_sigma"] = _clean(float(meas.sigma))
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    with atomic_path(task.row_file) as tmp:
        tmp.write_text(json.dumps({"fingerprint": task.fingerprint, "h5": task.h5.name, "row": row}, indent=1))
    stamp.unlink(missing_ok=True)
    return row


def finished_row(task: PointTask) -> Row | None:
    """The stored row of a complete point (matching fingerprint, event file present), else None."""
    try:
        doc = json.loads(task.row_file.read_text())
    except (OSError, ValueError):
        return None
    if doc.get("fingerprint") != task.fingerprint or not (task.row_file.parent / doc.get("h5", "")).is_file():
        return None
    return doc.get("row")


# ---- the sweep -------------------------------------------------------------------------------

def tasks_of(sweep: Sweep, outdir: Path) -> list[PointTask]:
    """One task per point, files under ``outdir/points``."""
    start, duration, scale = sweep.window
    metrics = tuple(sweep.config.sweep.metrics)
    return [
        PointTask(p, outdir / "points" / f"{p.key}.h5", outdir / "points" / f"{p.key}.json", start, duration, scale,
                  metrics, sweep.config.sweep.benchmarks,
                  p.fingerprint(sweep.window, [*metrics, f"benchmarks={sweep.config.sweep.benchmarks}"]))
        for p in sweep.points
    ]


OnPoint = Callable[[Row, bool], None]
"""on_point(row, skipped): called for each point as it completes (skipped: found finished)."""


def run_sweep(
    sweep: Sweep,
    outdir: str | Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    figures: bool = True,
) -> list[Row]:
    """Run every unfinished point of ``sweep`` into ``outdir``; write the table and figures.

    Returns the rows in point order. Finished points are kept on any interruption (Ctrl-C
    included): the table of the points done so far is written, and a rerun resumes.
    """
    outdir = Path(outdir)
    tasks = tasks_of(sweep, outdir)
    rows: dict[int, Row] = {}
    todo = []
    for t in tasks:
        row = finished_row(t)
        if row is None:
            todo.append(t)
        else:
            rows[t.point.index] = row
            if on_point is not None:
                on_point(row, True)
    executor = make_executor(workers, scheduler) if todo else SerialExecutor()
    ok = False
    try:
        for t, row in executor.map_unordered(run_point, todo, key=lambda t: t.point.key):
            rows[t.point.index] = row
            if on_point is not None:
                on_point(row, False)
        ok = True
    finally:
        executor.close(cancel=not ok)
        ordered = [rows[i] for i in sorted(rows)]
        if ordered:
            write_table(ordered, outdir)
            if figures and ok:
                from sunsim.experiments.sweep_figures import sweep_figures

                sweep_figures(ordered, sweep, outdir)
    return ordered


def columns_of(rows: list[Row]) -> list[str]:
    """Column names in first-seen order over all rows."""
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    return list(cols)


def write_table(rows: list[Row], outdir: Path) -> list[Path]:
    """Write ``sweep.csv`` (and ``sweep.parquet`` when pyarrow is installed); return the paths."""
    from sunsim.io.atomic import atomic_path

    cols = columns_of(rows)
    out = [outdir / "sweep.csv"]
    with atomic_path(out[0]) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return out
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    out.append(outdir / "sweep.parquet")
    with atomic_path(out[1]) as tmp:
        pq.write_table(table, tmp)
    return out


def read_table(path: str | Path) -> list[Row]:
    """Read a ``sweep.csv`` back (numbers parsed, empty cells None)."""

    def parse(v: str) -> Any:
        if v == "":
            return None
        for kind in (int, float):
            try:
                return kind(v)
            except ValueError:
                pass
        return v

    with Path(path).open(newline="") as fh:
        return [{k: parse(v) for k, v in r.items()} for r in csv.DictReader(fh)]
