"""Event text reading speed: sunsim's reader against numpy's loader on one generated file.

Writes a v2e-style ``events.txt`` (``#`` header lines, then ``t x y p`` with t as Python's
``str()`` of float32 seconds, as v2e's DVSTextOutput writes it) of ``--events`` events and
measures, in this process, events per second [ev/s] of:

- ``np.loadtxt`` on the whole file (float64, the whole array in memory at once): the target;
- sunsim's reader (``open_events(...).read()``; compiled block parser, streamed in blocks),
  after one small read so that the compiled parser is loaded; and the one-time load itself;
- sunsim's general reader alone (``numpy.loadtxt`` as text per block, then conversion: what
  the reader did for every block before the compiled parser, and still does for odd blocks).

The three readings must give the same events (checked). Each time is the best of ``--repeats``.
Run: ``.venv/bin/python benchmarks/text_reader.py [--events 2000000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def write_v2e_text(path: Path, n: int, seed: int = 1) -> None:
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 20, n)).astype(np.float32).astype(np.float64)
    x, y, p = rng.integers(0, 346, n), rng.integers(0, 260, n), rng.integers(0, 2, n)
    with open(path, "w") as fh:
        fh.write("#!events.txt\n# This is a text DVS created by v2e\n"
                 "# Format is time (float s), x, y, polarity (0=off, 1=on)\n")
        for lo in range(0, n, 100_000):
            sl = slice(lo, lo + 100_000)
            fh.write("".join(f"{a} {b} {c} {d}\n" for a, b, c, d in
                             zip(t[sl].tolist(), x[sl].tolist(), y[sl].tolist(), p[sl].tolist(), strict=True)))


def best(fn, repeats: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=2_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    from sunsim.io.formats import open_events
    from sunsim.io.formats.text import TextSource

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "events.txt"
        write_v2e_text(path, args.events)
        small = Path(tmp) / "small.txt"
        write_v2e_text(small, 10)
        t0 = time.perf_counter()
        open_events(small).read()  # loads the compiled parser (numba cache)
        load_s = time.perf_counter() - t0
        mb = path.stat().st_size / 1e6
        s_np, arr = best(lambda: np.loadtxt(path, comments="#"), args.repeats)
        s_new, ev = best(lambda: open_events(path).read(), args.repeats)

        def general():
            src = TextSource(path)
            return np.concatenate([src._parse(b, line) for b, line in src._blocks()])

        s_gen, ev_gen = best(general, 1)
        n = ev.size
        same = np.array_equal(ev, ev_gen) and np.array_equal(ev["t"], np.rint(arr[:, 0] * 1e6).astype(np.int64))
        print(f"{n:,} events, {mb:.1f} MB: np.loadtxt {n / s_np / 1e6:.2f} M ev/s; sunsim reader "
              f"{n / s_new / 1e6:.2f} M ev/s ({s_np / s_new:.2f}x np.loadtxt; one-time parser load "
              f"{load_s:.2f} s); general reader alone {n / s_gen / 1e6:.2f} M ev/s; same events: {same}")
        if not same:
            raise SystemExit("the readers disagree")


if __name__ == "__main__":
    main()
