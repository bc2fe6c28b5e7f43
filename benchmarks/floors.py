"""Cost floors measured on this machine, for the pipeline's cost model (benchmarks/pipeline.py).

- ``memory_pass_ms``: one pass over a full frame (read two float32 1280×720 images, write one):
  the least any full-frame operation (a compose, a check of every pixel) can cost.
- ``pixel_eval_ns``: one pixel evaluation of the model — ln of the photocurrent, the exact
  low-pass/high-pass cascade over a linear ramp, the threshold comparison — in the compiled
  kernel's own arithmetic (:func:`sunsim.events.fast._cascade`), over 10⁶ pixels.
- ``write_ns_per_event``: streaming sorted events into the sunsim HDF5 file (gzip).

Each is the median of a few repeats; ratios against them say how far a stage is from what the
hardware allows.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numba as nb
import numpy as np


def _median_s(fn, repeats: int = 7) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


from sunsim.events.fast import _cascade  # noqa: E402  (the kernel's own scalar cascade)


@nb.njit(cache=True)
def _pixel_evals(cur, l0, lf, hp, ref, dt, tau_a, tau_b, tau_hp, thr):
    fired = 0
    em1h = math.expm1(-dt / tau_hp)
    for i in range(cur.size):
        x1 = math.log(cur[i])
        tau = tau_a / cur[i] + tau_b
        lf1, hp1 = _cascade(lf[i], hp[i], l0[i], x1, dt, 1.0 / dt, tau, tau_hp, em1h)
        d = lf1 - hp1 - ref[i]
        if d >= thr or d <= -thr:
            fired += 1
        lf[i], hp[i] = lf1, hp1
    return fired


def measure_floors(width: int = 1280, height: int = 720) -> dict[str, float]:
    """The three floors (see the module docstring), measured now."""
    from sunsim.events.dtype import EVENT_DTYPE
    from sunsim.io.events_h5 import EventWriter

    rng = np.random.default_rng(0)
    a = rng.random((height, width), dtype=np.float32)
    b = rng.random((height, width), dtype=np.float32)
    c = np.empty_like(a)
    memory = _median_s(lambda: np.add(a, b, out=c))
    n = 1_000_000
    cur = 1e-12 * (1.0 + rng.random(n))
    l0 = np.log(cur)
    state = [l0.copy(), np.zeros(n), np.zeros(n)]
    pixel = _median_s(lambda: _pixel_evals(cur * 1.01, l0, state[0], state[1], state[2], 1e-3, 1e-16, 3e-5, 16.0, 0.22))
    m = 2_000_000
    ev = np.zeros(m, dtype=EVENT_DTYPE)
    ev["x"] = rng.integers(0, width, m)
    ev["y"] = rng.integers(0, height, m)
    ev["t"] = np.sort(rng.integers(0, 1_000_000, m))
    ev["p"] = rng.integers(0, 2, m)

    def write() -> None:
        with tempfile.TemporaryDirectory() as d:
            with EventWriter(Path(d) / "floor.h5", (width, height), duration_s=1.0) as w:
                for k in range(0, m, 250_000):
                    w.write(ev[k:k + 250_000])

    writing = _median_s(write, repeats=3)
    return {"memory_pass_ms": 1e3 * memory, "pixel_eval_ns": 1e9 * pixel / n, "write_ns_per_event": 1e9 * writing / m}
