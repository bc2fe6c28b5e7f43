"""Benchmark of the optics stage (not a timed test): tracer speed, frame rate, accuracy figures and
the cost of a whole Sun-E scene.

    .venv/bin/python benchmarks/optics.py                 # everything, default lens, scene 4
    .venv/bin/python benchmarks/optics.py --quick         # fewer frames
    .venv/bin/python benchmarks/optics.py --scene-only    # only the full-scene timing
    .venv/bin/python benchmarks/optics.py --figures       # (re)make docs/figures/optics-*.png

Prints, on this machine's CPU (Dr.Jit llvm):

* rays/s of the direct path and of all ghosts (one kernel launch each);
* frames/s at full resolution (1280 × 720) at the default sampling, and the ghost image's
  discretisation error against a 4× denser reference ("noise": the renderer has no Monte-Carlo
  noise; this is the deterministic error that remains);
* the energy ledger's closure, the frame-to-frame flicker of a 1 ms-step sweep and the error of
  frames moved between keyframes against direct renders;
* the time to render a whole scene's keyframes and to produce its frames between them.

Ctrl-C stops the current step and prints what was measured so far.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sunsim.backend import mitsuba  # noqa: E402  (libLLVM before drjit)

console = Console()
results: list[tuple[str, str]] = []


def record(name: str, value: str) -> None:
    """Keep and print one result line."""
    results.append((name, value))
    console.print(f"[bold]{name}[/bold]: {value}")


def progress() -> Progress:
    """A rich progress bar."""
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TimeRemainingColumn(), console=console, transient=True)


def camera_sun(fx_deg: float, fy_deg: float = 0.0) -> np.ndarray:
    """Camera-frame unit sun vector at pinhole field angles [deg]."""
    s = np.array([math.tan(math.radians(fx_deg)), math.tan(math.radians(fy_deg)), 1.0])
    return s / np.linalg.norm(s)


def bench_rays(renderer) -> None:
    """Rays per second of the direct path and of all 78 ghosts."""
    from sunsim.optics.trace.kernel import Rays, trace
    from sunsim.optics.trace.sampling import Lattice, Rect, camera_to_lens, sun_rays

    ps = renderer.path_set
    lat = Lattice(ps.lens.barrel_radius, 512)
    o, d, pw = sun_rays(lat, Rect(0, 512, 0, 512), camera_to_lens(camera_sun(1.0, 0.3))[None],
                        np.asarray(ps.lens.bands.fractions)[None], ps.lens.entrance_z)
    for label, rows in (("direct path", [0]), ("all ghosts", list(range(1, len(ps.paths))))):
        n_per = len(pw) if label == "direct path" else len(pw) // 8
        sel = slice(0, n_per)
        rays = Rays(np.tile(o[sel], (len(rows), 1)), np.tile(d[sel], (len(rows), 1)), np.tile(pw[sel], (len(rows), 1)),
                    np.repeat(np.asarray(rows, np.uint32), n_per), np.full(n_per * len(rows), lat.spacing, np.float32))
        trace(ps.packed, ps.table, rays)  # warm up (compile / load the frozen kernel)
        t0 = time.perf_counter()
        reps = 3
        for _ in range(reps):
            trace(ps.packed, ps.table, rays)
        dt = (time.perf_counter() - t0) / reps
        record(f"rays/s, {label}", f"{rays.count / dt / 1e6:.1f} M rays/s ({rays.count} rays in {dt * 1e3:.0f} ms, "
                                   f"{ps.lens.bands.count} bands per ray)")


def bench_frames(renderer, n: int) -> None:
    """Frames per second at full resolution over a set of sun directions."""
    fields = [(0.0, 0.0), (0.5, 0.2), (1.5, -0.5), (3.0, 1.0), (4.5, 0.0), (6.0, 2.0), (10.0, 0.5), (20.0, 0.0)]
    times = []
    with progress() as bar:
        task = bar.add_task("frames", total=n * len(fields))
        for f in fields:
            renderer.render(camera_sun(*f), 1361.0)
            dts = []
            for _ in range(n):
                t0 = time.perf_counter()
                res = renderer.render(camera_sun(*f), 1361.0)
                dts.append(time.perf_counter() - t0)
                bar.advance(task)
            times.append((f, float(np.median(dts)), len(res.placed)))
    for f, dt, count in times:
        record(f"frame at field {f} deg", f"{dt * 1e3:.0f} ms ({count} path images)")
    centre = [dt for f, dt, _ in times if abs(f[0]) < 4.6]
    record("frames/s, full resolution, Sun on the sensor", f"{1.0 / np.mean(centre):.1f} frames/s")


def bench_noise(scene, renderer) -> None:
    """Ghost-image error of the default sampling against a 4× denser reference."""
    from sunsim.optics.render import Renderer
    from sunsim.optics.trace import Quality

    q = renderer.path_set.quality
    ref = Renderer(scene, 1.0, quality=Quality(probe_size=q.probe_size, refine=q.refine * 2, max_rays=q.max_rays * 4,
                                               splat_per_blur=q.splat_per_blur / 2, splat_range=(0.25, 2.0)), scatter=False)
    for f in ((0.5, 0.2), (2.5, -0.8)):
        a = renderer.render(camera_sun(*f), 1361.0).ghosts.astype(np.float64)
        b = ref.render(camera_sun(*f), 1361.0).ghosts.astype(np.float64)
        bright = b > 1e-2 * b.max()
        rel = np.abs(a - b)[bright] / b[bright]
        record(f"ghost error vs 4x denser rays, field {f}", f"L1 {np.abs(a - b).sum() / b.sum():.4f}, "
                                                           f"pixels >1% of max: median {np.median(rel):.4f}, p99 {np.quantile(rel, 0.99):.4f}")


def bench_accuracy(scene, renderer) -> None:
    """Energy closure, flicker of a 1 ms-step sweep, interpolation error between keyframes."""
    from sunsim.optics.trace.ledger import energy_ledger, sun_direction_lens

    lens = renderer.lens
    led = energy_ledger(lens, sun_direction_lens(1.0, 0.5), 1361.0 * np.asarray(lens.bands.fractions), lattice_size=128)
    record("energy closure (direct+ghosts+higher+absorbed+escaped vs input)", f"{led.closure:.2e} relative; "
           f"direct {led.direct / led.input:.4f}, ghosts {sum(led.ghosts.values()) / led.input:.2e}, "
           f"higher orders {led.higher_orders / led.input:.2e}, absorbed {led.absorbed / led.input:.4f}, "
           f"escaped {led.escaped / led.input:.4f}, barrel wall {led.wall / led.input:.2e}")
    frames = []
    with progress() as bar:
        task = bar.add_task("1 ms-step sweep", total=12)
        for k in range(12):
            frames.append(renderer.render(camera_sun(0.7 + 0.001 * k, 0.2), 1361.0))
            bar.advance(task)
    for key in ("direct", "ghosts", "irradiance"):
        f = np.stack([getattr(x, key) for x in frames]).astype(np.float64)
        m = f.mean(0)
        gy, gx = np.gradient(m)
        lap = np.abs(np.gradient(gy, axis=0) + np.gradient(gx, axis=1))
        smooth = (m > 1e-3 * m.max()) & (np.hypot(gx, gy) < 0.02 * m) & (lap < 0.005 * m)
        r = np.abs(f[1:-1] - 0.5 * (f[:-2] + f[2:]))[:, smooth] / m[smooth]
        record(f"flicker, {key} (0.001 deg steps, smooth lit pixels)", f"max {r.max():.1e}, median {np.median(r):.1e}")
    for spacing in (0.25, 0.5):
        spaced = renderer.variant(keyframe_spacing_deg=spacing)
        times = spaced.keyframe_times
        errs = {"direct": [], "ghosts": [], "irradiance": []}
        for t in (27.3, 29.1, 31.2):
            k = int(np.searchsorted(times, t)) - 1
            tm = 0.5 * (times[k] + times[k + 1])
            moved = spaced.irradiance_at(tm)
            exact = renderer.render(renderer.rig.sun_vector(tm), float(renderer.rig.irradiance(tm)))
            for key in errs:
                a, b = getattr(moved, key).astype(np.float64), getattr(exact, key).astype(np.float64)
                if b.sum() > 0:
                    errs[key].append(np.abs(a - b).sum() / b.sum())
        record(f"interpolation error, keyframes {spacing} deg apart (halfway, L1)",
               ", ".join(f"{k} {max(v):.4f}" for k, v in errs.items() if v))


def bench_scene(scene_path: Path, spacing: float, frame_rate: float, limit_s: float | None) -> None:
    """Render every keyframe of a scene and time its frames between them."""
    import sunsim
    from sunsim.optics.render import Renderer

    scene = sunsim.load_scene(scene_path)
    t0 = time.perf_counter()
    r = Renderer(scene, 1.0, keyframe_spacing_deg=spacing)
    setup = time.perf_counter() - t0
    times = r.keyframe_times
    if limit_s is not None:
        times = times[times <= limit_s]
    done = 0
    t0 = time.perf_counter()
    try:
        with progress() as bar:
            task = bar.add_task(f"keyframes of {scene.name} ({spacing} deg)", total=len(times))
            for k in range(len(times)):
                r.keyframe(k)
                done += 1
                bar.advance(task)
    except KeyboardInterrupt:
        console.print("[yellow]interrupted[/yellow]")
    kf = time.perf_counter() - t0
    # Frames between keyframes: a short stretch at the given frame rate, sun on the sensor.
    ts = np.arange(28.5, 29.5, 1.0 / frame_rate)
    r.total_at(ts[0])
    t1 = time.perf_counter()
    for t in ts:
        r.total_at(float(t))
    per_frame = (time.perf_counter() - t1) / len(ts)
    n_frames = scene.duration * frame_rate
    record(f"scene {scene.name}: setup", f"{setup:.1f} s")
    plan = r.keyframe_plan
    rendered = int(np.count_nonzero(plan.source[:done] == np.arange(done)))
    record(f"scene {scene.name}: {done} keyframes ({spacing} deg apart), {rendered} rendered (the rest reuse a revisited direction)",
           f"{kf:.1f} s ({kf / max(rendered, 1) * 1e3:.0f} ms per render)")
    record(f"scene {scene.name}: frame between keyframes (total image)", f"{per_frame * 1e3:.1f} ms "
           f"-> {n_frames:.0f} frames at {frame_rate:g} Hz: {per_frame * n_frames:.1f} s")
    record(f"scene {scene.name}: whole scene at {frame_rate:g} Hz", f"{setup + kf + per_frame * n_frames:.1f} s")


def make_figures(out_dir: Path) -> None:
    """The docs/figures/optics-*.png pictures."""
    import sunsim
    from sunsim.optics import mitsuba_scene
    from sunsim.io.irradiance_files import save_png
    from sunsim.optics.render import Renderer

    out_dir.mkdir(parents=True, exist_ok=True)
    s4 = sunsim.load_scene(REPO / "scenes" / "sun-e-04.toml")
    s5 = sunsim.load_scene(REPO / "scenes" / "sun-e-05.toml")
    jobs = [(s4, 5.0, 30.5, "optics-sun-e-04-f5.png", "Sun-E scene 4 (center), t = 30.5 s (Sun 1.5° off axis), f/5"),
            (s4, 8.0, 30.5, "optics-sun-e-04-f8.png", "Sun-E scene 4 (center), t = 30.5 s (Sun 1.5° off axis), f/8"),
            (s5, 5.0, 34.5, "optics-sun-e-05-edge-f5.png", "Sun-E scene 5 (upper), t = 34.5 s: Sun just outside the field, f/5"),
            (s5, 8.0, 34.5, "optics-sun-e-05-edge-f8.png", "Sun-E scene 5 (upper), t = 34.5 s: Sun just outside the field, f/8"),
            (s5, 5.0, 49.0, "optics-sun-e-05-flare-f5.png", "Sun-E scene 5 (upper), t = 49 s: Sun 20° off axis (barrel flare), f/5"),
            (s5, 8.0, 49.0, "optics-sun-e-05-flare-f8.png", "Sun-E scene 5 (upper), t = 49 s: Sun 20° off axis (barrel flare), f/8")]
    renderers: dict = {}
    with progress() as bar:
        task = bar.add_task("figures", total=len(jobs) + 1)
        for scene, n, t, name, title in jobs:
            key = (scene.name, n)
            if key not in renderers:
                renderers[key] = Renderer(scene, 1.0, f_number=n)
            r = renderers[key]
            res = r.render(r.rig.sun_vector(t), float(r.rig.irradiance(t)))
            save_png(res, out_dir / name, title=title)
            bar.advance(task)
        lens = s4.lens
        mitsuba_scene.render_picture(lens, out_dir / "optics-lens-render.png", lens.stop_radius_for(5.0), spp=128)
        bar.advance(task)
    record("figures", ", ".join(sorted(p.name for p in out_dir.glob("optics-*.png"))))


def main() -> None:
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--scene-only", action="store_true", help="only the whole-scene timing")
    ap.add_argument("--figures", action="store_true", help="only make the docs/figures/optics-*.png pictures")
    ap.add_argument("--scene", default=str(REPO / "scenes" / "sun-e-04.toml"))
    ap.add_argument("--spacing", type=float, default=0.25, help="keyframe spacing [deg]")
    ap.add_argument("--rate", type=float, default=100.0, help="frame rate for the frames between keyframes [Hz]")
    ap.add_argument("--until", type=float, default=None, help="only keyframes up to this scene time [s]")
    args = ap.parse_args()
    mitsuba()
    import sunsim
    from sunsim.optics.render import Renderer

    try:
        if args.figures:
            make_figures(REPO / "docs" / "figures")
            return
        if not args.scene_only:
            scene = sunsim.load_scene(args.scene)
            t0 = time.perf_counter()
            renderer = Renderer(scene, 1.0)
            record("renderer setup (full resolution)", f"{time.perf_counter() - t0:.1f} s")
            bench_rays(renderer)
            bench_frames(renderer, 2 if args.quick else 5)
            bench_noise(scene, renderer)
            bench_accuracy(scene, renderer)
        bench_scene(Path(args.scene), args.spacing, args.rate, args.until)
    except KeyboardInterrupt:
        console.print("[yellow]interrupted; results so far:[/yellow]")
    table = Table("measure", "value", title="sunsim optics benchmark")
    for name, value in results:
        table.add_row(name, value)
    console.print(table)


if __name__ == "__main__":
    main()
