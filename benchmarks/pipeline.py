"""Whole-pipeline throughput (scene → optics → pixel model → HDF5) on a short window of scene 1.

Runs :func:`sunsim.pipeline.simulate` at full IMX636 resolution (1280×720) over a window around the Sun's
centre crossing (scene 1: t ≈ 30 s; default ``--start 29 --duration 0.1``) and reports wall
time, peak RSS, events/s and the ratio to real time, with a per-stage breakdown: optics
(renderer calls), pixel model (steps, rejected proposals, fraction of pixels updated and of
64-pixel segments flagged as changed per step), the ghost annotations (recorded by default, as
:func:`~sunsim.pipeline.simulate` does; ``--no-annotations`` skips them) and writing, and a cost model: time per render,
per step, per pixel update and per event, beside floors measured in the same run (a full-frame
memory pass, one pixel evaluation, the HDF5 write; ``benchmarks/floors.py``).

``--compare`` runs a baseline and the chosen settings alternately: ``--baseline exact`` (the
default) is the exact pipeline of sunsim 0.1 (global adaptive steps, ``--static-tolerance 0
--background-interval 0``), ``--baseline adaptive`` the global adaptive steps with the default
tolerances, ``--baseline serial`` the chosen settings without rendering ahead (one thread
renders and steps in turn: the events must be identical), ``--baseline default`` sunsim's
default settings (to weigh ``--frame-interval``/``--frame-dlog`` against them); the chosen run uses frames with
per-pixel substeps (``FrameSteps``). Runs alternate (``--repeat`` rounds, interleaved, so both see the same machine load) and
also reports how far the event streams differ: counts, per-pixel event-count differences, and
the timing of the events paired per pixel and polarity (median and 99th percentile |Δt|, all
and on the rim; :mod:`sunsim.events.matching`). Each run also reports its CPU time per thread
(pixel model, renderer ahead, Dr.Jit workers, keyframe pool; ``benchmarks/thread_cpu.py``).

    .venv/bin/python benchmarks/pipeline.py                         # 0.1 s at 1280x720
    .venv/bin/python benchmarks/pipeline.py --compare --duration 0.05
    .venv/bin/python benchmarks/pipeline.py --compare --baseline adaptive --scale 0.25 --duration 0.5
    .venv/bin/python benchmarks/pipeline.py --compare --baseline serial --start 3 --duration 1
    .venv/bin/python benchmarks/pipeline.py --compare --baseline default --frame-interval 2e-3 --start 3 --duration 1
    .venv/bin/python benchmarks/pipeline.py --scale 0.25 --duration 1

Ctrl-C stops early and reports the runs that completed (and how far the current one got).
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from thread_cpu import ROLES, ThreadCPU  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def run_once(scene, args, label: str, settings: dict, out_dir: Path, bar) -> dict:
    from sunsim.io.events_h5 import read_events
    from sunsim.pipeline import RunOptions, simulate

    path = out_dir / f"{label}.h5"
    if path.exists():
        path.unlink()
    task = bar.add_task(label, total=args.duration, t=0.0, ev=0)

    def progress(t_sim: float, n_ev: int) -> None:
        bar.update(task, completed=t_sim, t=t_sim, ev=n_ev)

    from sunsim.events import FrameSteps, StepPolicy

    kw = dict(settings)
    name = kw.pop("policy", "frames")
    frames = {k: kw.pop(k) for k in ("frame_dlog", "frame_interval") if k in kw}
    kw["policy"] = FrameSteps(**frames) if name == "frames" else StepPolicy()
    t0 = time.perf_counter()
    with ThreadCPU() as threads:
        s = simulate(scene, path, start=args.start, duration=args.duration, resolution_scale=args.scale,
                     options=RunOptions(annotate_ghosts=args.annotations, **kw), progress=progress)
    wall, cpu = time.perf_counter() - t0, threads.total_s
    bar.remove_task(task)
    peak = _peak_rss_mib()  # before any events are read back for --compare
    ev = read_events(path) if args.compare else None
    steps = max(s.steps, 1)
    return {
        "label": label, "settings": settings, "wall_s": wall, "cpu_s": cpu, "sim_s": s.t_end - s.t_start,
        "x_realtime_cpu": cpu / (s.t_end - s.t_start), "substeps_per_update": getattr(s.sim, "substeps", 0) / max(s.pixels_updated, 1),
        "x_realtime": wall / (s.t_end - s.t_start), "events": s.n_events, "events_per_wall_s": s.n_events / wall,
        "stage_s": s.stage_s, "steps": s.steps, "renders": s.renders, "rejected": s.rejected,
        "steps_per_s": s.steps / wall, "renders_per_s": s.renders / wall,
        "ms_per_step_pixel": 1e3 * s.stage_s["pixel model"] / steps,
        "ms_per_render": 1e3 * s.optics_busy_s / max(s.renders, 1),
        "optics_busy_s": s.optics_busy_s, "write_busy_s": s.write_busy_s, "ghosts_busy_s": s.ghosts_busy_s,
        "pixels_visited": s.pixels_updated / (steps * s.n_pixels),
        "segments_flagged": s.segments_flagged / (steps * s.n_segments),
        "peak_rss_mib": peak, "_events": ev,
        "cost": cost_model(s, wall), "cpu_by_thread_s": threads.by_role,
    }


def cost_model(s, wall: float) -> dict:
    """Time per frame, per pixel update and per event of each stage [µs], from a summary."""
    st, ev = s.stage_s, max(s.n_events, 1)
    return {
        "optics_us_per_render": 1e6 * s.optics_busy_s / max(s.renders, 1),
        "pixel_us_per_step": 1e6 * st["pixel model"] / max(s.steps, 1),
        "pixel_ns_per_update": 1e9 * st["pixel model"] / max(s.pixels_updated, 1),
        "writing_ns_per_event": 1e9 * s.write_busy_s / ev,
        "wall_us_per_event": 1e6 * wall / ev,
        "pixels_per_step": s.pixels_updated / max(s.steps, 1),
    }


def compare_events(a: np.ndarray, b: np.ndarray, shape: tuple[int, int]) -> dict:
    """Differences of stream ``b`` from the reference ``a``: totals, per-pixel counts, and the
    timing of the events paired per pixel and polarity (:func:`sunsim.events.matching.match_events`:
    |Δt| [µs], all and on the rim, where the reference's same-pixel events are ≤ 2 ms apart)."""
    from sunsim.events.matching import match_events

    w, h = shape

    def counts(ev):
        return np.bincount(ev["y"].astype(np.int64) * w + ev["x"], minlength=w * h)

    ca, cb = counts(a), counts(b)
    d = np.abs(ca - cb)
    return {"events_ref": int(a.size), "events_new": int(b.size),
            "relative_count_difference": (b.size - a.size) / max(a.size, 1),
            "pixels_with_events_ref": int(np.count_nonzero(ca)),
            "pixels_differing": int(np.count_nonzero(d)), "per_pixel_abs_diff_sum": int(d.sum()),
            "max_per_pixel_diff": int(d.max(initial=0)), "timing": match_events(b, a, w).summary()}


def report(r: dict, console) -> None:
    st = r["stage_s"]
    console.print(
        f"[bold]{r['label']}[/] {r['settings']}\n"
        f"  wall {r['wall_s']:.2f} s for {r['sim_s'] * 1e3:.0f} ms simulated = [bold]{r['x_realtime']:.0f}× real time[/] "
        f"(CPU {r['cpu_s']:.2f} s = {r['x_realtime_cpu']:.0f}×: the figure to compare when other jobs share the cores); "
        f"{r['events']} events ({r['events_per_wall_s']:.0f} ev/s wall); peak RSS {r['peak_rss_mib']:.0f} MiB\n"
        f"  setup   {st.get('setup', 0.0):6.2f} s  (renderer, telemetry, file; not in the stages below)\n"
        f"  optics  {st['optics']:6.2f} s  waited for {r['renders']} renders ({r['renders_per_s']:.1f}/s); the renderer "
        f"ran {r['optics_busy_s']:.2f} s ({r['ms_per_render']:.1f} ms each, on the render-ahead thread unless serial)\n"
        f"  pixels  {st['pixel model']:6.2f} s  {r['steps']} steps ({r['steps_per_s']:.1f}/s, {r['ms_per_step_pixel']:.1f} ms each), "
        f"{r['rejected']} rejected proposals; per step {100 * r['pixels_visited']:.2f} % pixels updated, "
        f"{100 * r['segments_flagged']:.2f} % segments flagged, {r['substeps_per_update']:.2f} substeps per update\n"
        f"  ghosts  {st.get('ghost annotations', 0.0):6.2f} s  waited for the ghost annotations at the 0.1 s telemetry "
        f"times; they ran {r['ghosts_busy_s']:.2f} s (on the render-ahead thread; off with --no-annotations)\n"
        f"  writing {st['writing']:6.2f} s  waited for the writer; it ran {r['write_busy_s']:.2f} s (on its own thread)")
    if r["cpu_by_thread_s"]:
        parts = ", ".join(f"{role} {r['cpu_by_thread_s'][role]:.2f} s ({what})" for role, what in ROLES)
        console.print(f"  CPU by thread: {parts}")
    c, f = r["cost"], r.get("floors")
    if f:
        frame_ms = c["optics_us_per_render"] / 1e3
        console.print(
            f"  cost model (floors measured in this run: full-frame pass {f['memory_pass_ms']:.2f} ms, "
            f"pixel evaluation {f['pixel_eval_ns']:.0f} ns, HDF5 write {f['write_ns_per_event']:.0f} ns/event):\n"
            f"    optics  {frame_ms:8.2f} ms per render       = {frame_ms / f['memory_pass_ms']:6.1f} × a full-frame pass\n"
            f"    pixels  {c['pixel_us_per_step'] / 1e3:8.2f} ms per step, {c['pixel_ns_per_update']:.0f} ns per pixel update "
            f"= {c['pixel_ns_per_update'] / f['pixel_eval_ns']:5.1f} × a pixel evaluation ({c['pixels_per_step']:.0f} updates/step)\n"
            f"    writing {c['writing_ns_per_event']:8.0f} ns per event        = {c['writing_ns_per_event'] / f['write_ns_per_event']:6.2f} × the write floor\n"
            f"    all     {c['wall_us_per_event']:8.1f} µs of wall time per event")


def main(argv=None) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    import sunsim

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=str(REPO / "scenes" / "sun-e-01.toml"))
    ap.add_argument("--start", type=float, default=29.0, help="window start [s] (default 29)")
    ap.add_argument("--duration", type=float, default=0.1, help="window length [s] (default 0.1)")
    ap.add_argument("--scale", type=float, default=1.0, help="resolution scale (1 = 1280x720)")
    ap.add_argument("--static-tolerance", type=float, default=None,
                    help="fast-path static tolerance (relative; default: sunsim's default)")
    ap.add_argument("--background-interval", type=float, default=None,
                    help="knot spacing [s] of the interpolated ghost/flare background (default: sunsim's default)")
    ap.add_argument("--compare", action="store_true", help="also run the --baseline settings, interleaved")
    ap.add_argument("--repeat", type=int, default=1, help="rounds (with --compare: pairs)")
    ap.add_argument("--frame-dlog", type=float, default=None,
                    help="FrameSteps.frame_dlog [ln] of the chosen run (default: sunsim's, 1 ln)")
    ap.add_argument("--frame-interval", type=float, default=None,
                    help="FrameSteps.frame_interval [s] of the chosen run (default: sunsim's, 1 ms)")
    ap.add_argument("--baseline", choices=("exact", "adaptive", "serial", "default"), default="exact",
                    help="the --compare baseline (default: sunsim's default settings)")
    ap.add_argument("--no-annotations", dest="annotations", action="store_false",
                    help="skip the ghost annotations (simulate() records them by default; runs before session 12 skipped them)")
    ap.add_argument("--json", type=Path, help="write the results as JSON")
    args = ap.parse_args(argv)
    console = Console(stderr=True)
    scene = sunsim.load_scene(args.scene)
    new = {k: v for k, v in (("static_tolerance", args.static_tolerance),
                             ("background_interval", args.background_interval),
                             ("frame_dlog", args.frame_dlog), ("frame_interval", args.frame_interval)) if v is not None}
    if args.compare and args.baseline == "default" and not new:
        ap.error("--baseline default compares sunsim's defaults with chosen settings: give some "
                 "(--frame-interval, --frame-dlog, --static-tolerance, --background-interval)")
    frames = {k: v for k, v in new.items() if k.startswith("frame_")}
    base = {"exact": {"static_tolerance": 0.0, "background_interval": 0.0, "policy": "adaptive"},
            "adaptive": {"policy": "adaptive"}, "serial": {"render_ahead": False, **frames},
            "default": {}}[args.baseline]
    runs = [(args.baseline, base)] if args.compare else []
    runs.append(("default" if not new else "chosen", new))
    results: list[dict] = []
    diffs: list[dict] = []
    from floors import measure_floors

    console.print("measuring the cost floors (full-frame pass, pixel evaluation, HDF5 write) ...")
    floors = measure_floors(round(scene.camera.width * args.scale), round(scene.camera.height * args.scale))
    with tempfile.TemporaryDirectory() as tmp, Progress(
            TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[t]:.3f} s sim, {task.fields[ev]} events"),
            TimeElapsedColumn(), console=console, transient=True) as bar:
        try:
            for k in range(args.repeat):
                pair = []
                for label, settings in runs:
                    r = run_once(scene, args, f"{label}#{k + 1}", settings, Path(tmp), bar)
                    r["floors"] = floors
                    bar.console.print()
                    report(r, bar.console)
                    results.append(r)
                    pair.append(r)
                if len(pair) == 2:
                    w = round(scene.camera.width * args.scale), round(scene.camera.height * args.scale)
                    d = compare_events(pair[0]["_events"], pair[1]["_events"], w)
                    d["speedup"] = pair[0]["wall_s"] / pair[1]["wall_s"]
                    diffs.append(d)
                    tm = d["timing"]
                    bar.console.print(
                        f"  [bold]speed-up {d['speedup']:.2f}×[/]; events {d['events_ref']} → {d['events_new']} "
                        f"({100 * d['relative_count_difference']:+.3f} %), {d['pixels_differing']} of "
                        f"{d['pixels_with_events_ref']} pixels with events differ (by ≤ {d['max_per_pixel_diff']}); "
                        f"event times, paired per pixel and polarity ({100 * tm['share_same_count']:.2f} % of the keys "
                        f"have equal counts): |Δt| median {tm['median_us']:.0f} µs, 99 % {tm['p99_us']:.0f} µs; "
                        f"on the rim (≤ 2 ms apart) median {tm['rim_median_us']:.0f} µs, 99 % {tm['rim_p99_us']:.0f} µs, "
                        f"max {tm['rim_max_us']:.0f} µs")
        except KeyboardInterrupt:
            console.print("[yellow]interrupted: reporting the completed runs[/]")
    if args.json:
        clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in results]
        args.json.write_text(json.dumps({"runs": clean, "differences": diffs}, indent=1))
    return 0 if results else 1


if __name__ == "__main__":
    raise SystemExit(main())
