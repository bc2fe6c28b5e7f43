"""The writer consumer of a run: chunks → a Sun-E-layout HDF5 file, atomically and resumably.

:func:`write` streams a :class:`~sunsim.pipeline.run.Run` into
:class:`~sunsim.io.events_h5.EventWriter` with the run's metadata, telemetry, config texts and
ghost annotations. The writer runs on its own thread behind the run, at most
:data:`WRITES_IN_FLIGHT` chunks behind, so memory holds no more events than those chunks and the
one being simulated; the file appears atomically when the run completes.

An interrupted run leaves its committed chunks in a partial file; ``resume=True`` re-runs the
(deterministic) simulation and the writer skips the events it already has, so the result is
identical to an uninterrupted run, without lost or duplicated events. (The pixel state is not
checkpointed, so a resumed run costs as much compute as a fresh one; what it saves is the work
of rewriting — and it guarantees the identical file.)
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.events.simulator import SimStats
from sunsim.pipeline.run import Run, joined_ghosts

Progress = Callable[[float, int], None]
"""progress(simulated time [s] since the start of the run, events so far)."""

WRITES_IN_FLIGHT = 4
"""Chunks queued for the writer thread at most before the run waits for it (each holds its
events: a window's worth of events released by the hot-pixel filter, ~50 MB at 1280×720 in
scene 1, and a few empty chunks)."""


@dataclass
class SimulationSummary:
    """What a run produced and what it cost (times in s)."""

    path: Path
    t_start: float
    t_end: float
    n_events: int
    n_on: int
    wall_s: float
    stage_s: dict[str, float] = field(default_factory=dict)
    renders: int = 0
    """Irradiance evaluations (accepted and rejected proposals, and frames rendered ahead for a
    proposal that was then not made)."""
    optics_busy_s: float = 0.0
    """Wall time the renderer ran [s]; with render-ahead most of it overlaps the pixel model,
    and ``stage_s["optics"]`` is only the time the run waited for frames."""
    write_busy_s: float = 0.0
    """Wall time the HDF5 writer ran [s], on its own thread beside the pixel model;
    ``stage_s["writing"]`` is only the time the run waited for it."""
    ghosts_busy_s: float = 0.0
    """Wall time the ghost annotations ran [s], on the render-ahead thread beside the pixel model;
    ``stage_s["ghost annotations"]`` is only the time the run waited for them."""
    sim: SimStats = field(default_factory=SimStats)
    """The event simulator's counters: steps, rejected proposals (each cost one render), pixel
    updates and changed 64-pixel row segments summed over steps."""
    n_pixels: int = 0
    n_segments: int = 0

    @property
    def steps(self) -> int:
        """Accepted steps (frames)."""
        return self.sim.steps

    @property
    def rejected(self) -> int:
        """Proposed steps rejected and retried shorter."""
        return self.sim.rejected

    @property
    def pixels_updated(self) -> int:
        """Pixel updates summed over steps."""
        return self.sim.pixels_updated

    @property
    def segments_flagged(self) -> int:
        """Changed 64-pixel row segments summed over steps (fast path)."""
        return self.sim.segments_flagged

    @property
    def mean_rate_ev_s(self) -> float:
        """Mean event rate over the simulated interval [events/s]."""
        return self.n_events / max(self.t_end - self.t_start, 1e-12)

    @property
    def realtime_ratio(self) -> float:
        """Wall time / simulated time (≤ 1 is faster than real time)."""
        return self.wall_s / max(self.t_end - self.t_start, 1e-12)


def _write(writer: Any, events: np.ndarray) -> tuple[float, int]:
    """Append ``events`` to ``writer`` (on the writer thread); returns (how long it took [s], the
    writer's events so far)."""
    t0 = time.perf_counter()
    writer.write(events)
    return time.perf_counter() - t0, writer.n_events


def write(run: Run, path: str | Path, *, resume: bool = False, progress: Progress | None = None,
          **writer_options: Any) -> SimulationSummary:
    """Write ``run`` into ``path`` (sunsim HDF5). ``resume`` continues an interrupted partial of
    the same run — the same :meth:`~sunsim.pipeline.run.Run.fingerprint` (scene files, window,
    scale, seed, options, code version); another is refused before any compute.
    ``progress(simulated s, events)`` is called after every chunk; ``writer_options`` go to
    :class:`~sunsim.io.events_h5.EventWriter`."""
    from sunsim.io.events_h5 import EventWriter

    wall0 = time.perf_counter()
    w, h = run.resolution
    writer = EventWriter(path, (w, h), metadata=run.metadata, duration_s=run.t_end - run.t_start, resume=resume,
                         fingerprint=run.fingerprint(), **writer_options)
    write_s = busy_s = 0.0  # the run waited for the writer / the writer ran
    # The writer runs on a thread of its own (h5py releases the GIL while HDF5 compresses and
    # writes) behind the run: the chunks reach the file in order while later chunks are
    # simulated. Most chunks are empty (the hot-pixel filter releases its events a window at a
    # time), so a window's write may take several chunks; the run waits only when
    # WRITES_IN_FLIGHT writes are queued. Progress is reported as each write completes.
    with writer, ThreadPoolExecutor(1, thread_name_prefix="sunsim-writer") as pool:
        writer.set_config(**run.configs)
        writer.set_telemetry(run.telemetry)
        parts: list[dict[str, np.ndarray]] = []
        inflight: deque[tuple[Future, float]] = deque()

        def settle(block: bool) -> None:
            """Account the writes that are done (``block``: wait for the oldest one first)."""
            nonlocal write_s, busy_s
            while inflight and (block or inflight[0][0].done()):
                block = False
                fut, t_sim = inflight[0]
                t0 = time.perf_counter()
                try:
                    took, n_events = fut.result()
                finally:
                    inflight.popleft()
                    write_s += time.perf_counter() - t0
                busy_s += took
                if progress is not None:
                    progress(t_sim - run.t_start, n_events)

        try:
            for chunk in run:
                settle(block=len(inflight) >= WRITES_IN_FLIGHT)
                inflight.append((pool.submit(_write, writer, chunk.events), chunk.t_end_s))
                if chunk.ghosts is not None:
                    parts.append(chunk.ghosts)
            while inflight:
                settle(block=True)
        finally:
            # an exception or Ctrl-C: what was queued is dropped, the write under way completes,
            # and the file is left as the writer had it
            for fut, _ in inflight:
                fut.cancel()
            wait([fut for fut, _ in inflight])
        if parts:
            writer.set_ghosts(joined_ghosts(parts))
    st = run.stats
    wall = st.stage_s["setup"] + time.perf_counter() - wall0
    stage = dict(st.stage_s)
    stage["pixel model"] = wall - stage["setup"] - stage["optics"] - write_s - stage["ghost annotations"]
    stage["writing"] = write_s
    return SimulationSummary(
        path=Path(path), t_start=run.t_start, t_end=run.t_end, n_events=writer.stats.n_events, n_on=writer.stats.n_on,
        wall_s=wall, stage_s=stage, renders=st.renders, optics_busy_s=st.optics_busy_s, write_busy_s=busy_s,
        ghosts_busy_s=st.ghosts_busy_s, sim=st.sim,
        n_pixels=w * h, n_segments=h * -(-w // 64),
    )
