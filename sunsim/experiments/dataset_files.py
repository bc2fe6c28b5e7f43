"""The files of a dataset directory besides the event files: per-scene progress and the manifest.

* ``OUTDIR/.progress/<name>.json`` — ``{"t": simulated s, "total": s, "events": n}`` of a scene
  being simulated, rewritten atomically at most every :data:`PROGRESS_EVERY_S` of wall time by
  the worker that runs it (on any machine of a cluster: the directory is shared) and read by the
  caller to show progress per scene; removed when the scene ends.
* ``OUTDIR/manifest.csv`` and ``OUTDIR/manifest.json`` — one row per scene (:data:`COLUMNS`);
  the JSON adds the run's executor and total wall time.
"""

from __future__ import annotations

import csv
import json
import os
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Self

COLUMNS: tuple[str, ...] = ("scene", "file", "status", "events", "wall_s", "start_s", "duration_s",
                            "resolution_scale", "realtime_ratio", "resumed_events", "fingerprint", "error")
"""Manifest columns: scene name, event file (relative to OUTDIR), status (``simulated``,
``resumed``, ``kept``, ``failed`` or ``pending``), events, wall time [s] of the scene, window
start and length [s] in scene time, resolution scale, wall / simulated time, events found in the
resumed partial file, the run's fingerprint and the error of a failed scene. ``manifest.json``
adds, for a scene simulated in this run, ``stage_s`` (wall time [s] per pipeline stage) and
``cpu_s`` (CPU time [s] of the worker process for the scene, all its threads)."""

PROGRESS_EVERY_S = 0.5
"""Least wall time [s] between two progress-file updates of one scene."""

Record = dict[str, Any]


def progress_path(outdir: Path, name: str) -> Path:
    """The progress file of scene ``name``."""
    return outdir / ".progress" / f"{name}.json"


class ProgressFile:
    """Writer side: ``update(t, events)`` as the scene runs (throttled), ``close()`` at its end."""

    def __init__(self, path: Path, total_s: float):
        self.path, self.total, self._last = path, float(total_s), -1e9
        path.parent.mkdir(parents=True, exist_ok=True)
        self.update(0.0, 0, force=True)

    def update(self, t_done: float, n_events: int, force: bool = False) -> None:
        """Record ``t_done`` [s] simulated and ``n_events`` so far."""
        now = time.monotonic()
        if not force and now - self._last < PROGRESS_EVERY_S:
            return
        self._last = now
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_text(json.dumps({"t": float(t_done), "total": self.total, "events": int(n_events)}))
            os.replace(tmp, self.path)
        except OSError:  # progress is advisory: a failed update never stops the scene
            tmp.unlink(missing_ok=True)

    def close(self) -> None:
        """The scene ended: remove its progress file."""
        self.path.unlink(missing_ok=True)


def read_progress(path: Path) -> tuple[float, float, int] | None:
    """(simulated s, total s, events) from a progress file, None when there is none (yet)."""
    try:
        doc = json.loads(path.read_text())
        return float(doc["t"]), float(doc["total"]), int(doc["events"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


OnProgress = Callable[[str, float, float, int], None]
"""on_progress(scene name, simulated s, total s, events), called from a watcher thread."""


class ProgressWatcher:
    """Reader side: a thread that polls the progress files of ``names`` every ``period_s`` [s]
    and calls ``on_progress`` for each that changed; :meth:`done` stops watching one scene."""

    def __init__(self, outdir: Path, names: Iterable[str], on_progress: OnProgress, period_s: float = 0.25):
        self.outdir, self.on_progress, self.period = outdir, on_progress, period_s
        self._names = set(names)
        self._seen: dict[str, tuple[float, float, int]] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="sunsim-dataset-progress", daemon=True)

    def __enter__(self) -> Self:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def done(self, name: str) -> None:
        """Stop watching ``name`` (it finished)."""
        with self._lock:
            self._names.discard(name)

    def _loop(self) -> None:
        while not self._stop.wait(self.period):
            with self._lock:
                names = sorted(self._names)
            for name in names:
                got = read_progress(progress_path(self.outdir, name))
                if got is None or self._seen.get(name) == got:
                    continue
                self._seen[name] = got
                with self._lock:
                    if name not in self._names:
                        continue
                self.on_progress(name, *got)


def read_manifest(outdir: str | Path) -> dict[str, Any]:
    """``manifest.json`` of a dataset directory (``{}`` when there is none or it is unreadable)."""
    try:
        return json.loads((Path(outdir) / "manifest.json").read_text())
    except (OSError, ValueError):
        return {}


def write_manifest(records: list[Record], outdir: Path, info: dict[str, Any]) -> list[Path]:
    """Write ``manifest.csv`` (:data:`COLUMNS`) and ``manifest.json`` (``info`` + ``scenes``)
    atomically; return their paths."""
    from sunsim.io.atomic import atomic_path

    paths = [outdir / "manifest.csv", outdir / "manifest.json"]
    with atomic_path(paths[0]) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), extrasaction="ignore")
        w.writeheader()
        for r in records:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    with atomic_path(paths[1]) as tmp:
        tmp.write_text(json.dumps({**info, "scenes": records}, indent=1))
    return paths
