"""Throughput of the sun-sensing trackers on a synthetic Sun-E-sized stream.

A ring of radius 38 px (the Sun's image) sweeps across the 1280×720 sensor at 100 px/s (900 px
in 9 s, reversing at the edges), with a fainter ghost ring and uniform background noise, at
833 kev/s: 50 M events in 60 s, as in the Sun-E recordings. The stream is generated in chunks,
so it is never in memory whole; generation time is not counted. Reports per method the
events per second and the ratio of stream time to processing time (> 1: faster than real time),
plus the metrics against the known truth. Ctrl-C stops early and reports what was processed.

    .venv/bin/python benchmarks/trackers.py                 # 60 s, ~50 M events
    .venv/bin/python benchmarks/trackers.py --duration 5    # quick run
"""

from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.progress import (
    BarColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from sunsim.benchmarks import BenchmarkConfig, BenchmarkRunner, result_table
from sunsim.benchmarks.synthetic import moving_ring_stream, moving_ring_truth
from sunsim.scene.camera import CameraModel


def main(argv: list[str] | None = None) -> int:
    """Run the throughput benchmark; returns the process exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="stream length [s] (default 60)")
    ap.add_argument("--rate", type=float, default=833_000.0, help="mean event rate [ev/s] (default 833k)")
    ap.add_argument("--method", default="all", choices=["sun-e", "tfs", "all"])
    ap.add_argument("--window", default="10 ms", help='window 𝕋, e.g. "10 ms" (default)')
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--figure", help="also save the track figure to this PNG")
    args = ap.parse_args(argv)

    console = Console()
    camera = CameraModel.centred(1280, 720, 0.00486, 40.0)
    config = BenchmarkConfig().with_window(args.window)
    runner = BenchmarkRunner(camera, args.method, config)
    stream = moving_ring_stream(args.duration, rate=args.rate, camera=camera, seed=args.seed)
    interrupted = False
    gen_s = 0.0
    columns = (
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s"),
        TextColumn("{task.fields[events]:,} events"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console) as progress:
        task = progress.add_task(f"tracking ({', '.join(runner.methods)})", total=args.duration, events=0)

        def tick(n_events: int, t_s: float) -> None:
            progress.update(task, completed=min(t_s, args.duration), events=n_events)

        try:
            while True:
                start = time.perf_counter()
                chunk = next(stream, None)
                gen_s += time.perf_counter() - start
                if chunk is None:
                    break
                runner.feed(chunk, tick)
            runner.finish(tick)
        except KeyboardInterrupt:
            interrupted = True
    result = runner.result(moving_ring_truth(args.duration, camera), interrupted=interrupted)
    console.print(result_table(result, title="Synthetic moving ring" + (" (interrupted)" if interrupted else "")))
    span = result.stream_duration_s
    rate = result.n_events / max(span, 1e-9) / 1e3
    console.print(f"stream: {result.n_events:,} events over {span:.2f} s ({rate:.0f} kev/s)")
    console.print(f"generation: {gen_s:.1f} s (not counted)")
    console.print(f"windowing: {result.windowing_s:.2f} s")
    names = list(result.methods) + (["all"] if len(result.methods) > 1 else [])
    for name in names:
        t = result.timing(None if name == "all" else name)
        if t["events_per_s"] is not None:
            eps, rt = t["events_per_s"], t["realtime_factor"]
            console.print(f"{name:>6}: {t['wall_s']:.2f} s, {eps / 1e6:.2f} Mev/s, {rt:.1f}× real time")
    if args.figure:
        console.print(f"figure: {result.figure(args.figure, 'synthetic moving ring')}")
    return 130 if interrupted else 0


if __name__ == "__main__":
    raise SystemExit(main())
