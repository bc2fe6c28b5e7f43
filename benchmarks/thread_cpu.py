"""CPU time per thread of this process during a run (Linux ``/proc``), for the benchmarks' cost model.

The pipeline runs the pixel model on the calling thread, the renderer ahead of it on another
(``sunsim-render-ahead``), the keyframes' path images on a short-lived pool, the ray tracer on
Dr.Jit's own workers (``nt …``) and, with ``pixel_threads=2``, half of some steps on
``sunsim-pixels``. :class:`ThreadCPU` samples every thread's user + system time while the run
goes and reports the sum per role. The process's CPU time not attributed to a named role (the
pools, the CPU a thread used after its last sample before it ended, the sampler itself) is
reported as ``other``, so the roles add up to the process's CPU time.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

ROLES = (("main", "pixel model, setup"), ("render-ahead", "renderer"),
         ("pixel helper", "second pixel thread"), ("post", "readout limit, hot-pixel filter, HDF5 writer"),
         ("drjit", "Dr.Jit workers: ray tracing"),
         ("other", "keyframe path-image pool and the rest"))


def _role(name: str) -> str:
    if name == "MainThread":
        return "main"
    if name.startswith("sunsim-render-ahead"):
        return "render-ahead"
    if name.startswith("sunsim-pixels"):
        return "pixel helper"
    if name.startswith(("sunsim-finish", "sunsim-writer")):
        return "post"
    if name.startswith("nt "):  # Dr.Jit's nanothread pool
        return "drjit"
    return "other"


class ThreadCPU:
    """Context manager: ``with ThreadCPU() as tc: ...``, then ``tc.by_role`` (role → CPU s) and
    ``tc.total_s``; ``tc.available`` is False where ``/proc/self/task`` does not exist."""

    def __init__(self, interval_s: float = 0.05):
        self.interval_s = interval_s
        self.available = Path("/proc/self/task").is_dir()
        self._tick = os.sysconf("SC_CLK_TCK") if self.available else 100
        self._last: dict[tuple[str, int], tuple[str, float]] = {}
        self._names: dict[tuple[str, int], str] = {}
        self._start: dict[tuple[str, int], float] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.by_role: dict[str, float] = {}
        self.total_s = 0.0

    def _sample(self) -> dict[tuple[str, int], tuple[str, float]]:
        """(name, CPU s) of every live thread, keyed by (thread id, start time): the kernel reuses
        the ids of ended threads. A thread's name is looked up once (its Python name where it has
        one, else the kernel's ``comm``); its stat file is read each time."""
        out = {}
        for tid in os.listdir("/proc/self/task"):
            try:
                with open(f"/proc/self/task/{tid}/stat", "rb") as f:
                    fields = f.read().rsplit(b")", 1)[1].split()
                key = (tid, int(fields[19]))  # field 22 of stat: the start time [ticks]
                name = self._names.get(key)
                if name is None:
                    py = {str(t.native_id): t.name for t in threading.enumerate()}
                    name = py.get(tid) or Path(f"/proc/self/task/{tid}/comm").read_text().strip()
                    self._names[key] = name
            except OSError:  # the thread ended
                continue
            out[key] = (name, (int(fields[11]) + int(fields[12])) / self._tick)
        return out

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._last.update(self._sample())

    def __enter__(self) -> ThreadCPU:
        self._c0 = time.process_time()
        if self.available:
            self._start = {key: cpu for key, (_, cpu) in self._sample().items()}
            self._thread = threading.Thread(target=self._loop, name="benchmark-thread-cpu", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.total_s = time.process_time() - self._c0
        if not self.available:
            return
        self._stop.set()
        self._thread.join()
        self._last.update(self._sample())
        roles = {role: 0.0 for role, _ in ROLES}
        for key, (name, cpu) in self._last.items():
            role = _role(name)
            if role != "other":  # (the sampler itself counts there)
                roles[role] += cpu - self._start.get(key, 0.0)
        roles["other"] = max(self.total_s - sum(roles.values()), 0.0)  # pools, ended threads, the sampler
        self.by_role = roles
