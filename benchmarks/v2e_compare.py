"""sunsim's IMX636 pixel model and v2e on the same frames: frames/s, events, per-pixel counts.

The input is a frame stack (``--frames``: npy/npz/HDF5, image folder or video, read as
sunsim reads it) or, by default, a synthetic one: a bright blurred disk crossing a dim
background, 8-bit, ``--n`` frames at ``--fps`` on a ``--size`` grid (default 346x260, v2e's
DAVIS346). Both tools get the same pixel values: v2e as its 0..255 luminance (its lin-log
input), sunsim as linear values × ``--scale`` W/m² (``--input irradiance``) on a pixel array of
the frames' size. The options v2e and sunsim share (thresholds, σ, cutoff, leak, shot noise,
refractory; v2e's command-line defaults unless given) are set alike through
:func:`sunsim.pipeline.frames.v2e_overrides`; sunsim's hot pixels and hot-pixel filter are off
(v2e has neither). sunsim runs twice: with its default static tolerance and exact (0).

v2e is not a dependency: when ``v2ecore`` does not import, sunsim's side is measured and the
comparison is skipped with a message (exit status 0).

    .venv/bin/python benchmarks/v2e_compare.py                      # synthetic 346x260, 300 frames
    .venv/bin/python benchmarks/v2e_compare.py --size 1280x720 --n 100
    .venv/bin/python benchmarks/v2e_compare.py --frames clip.mp4 --scale 0.5

Ctrl-C stops early and reports what completed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def synthetic_frames(n: int, fps: float, width: int, height: int) -> np.ndarray:
    """(n, height, width) uint8: a disk (radius height/8, edge σ 1.5 px) crossing the grid
    left to right in n frames, 230 on a background of 12."""
    from sunsim.events.synthetic import MovingSpot

    r = height / 8
    speed = (width + 2 * r) / (n / fps)
    spot = MovingSpot((height, width), -r, height / 2, speed, 0.0, r, 1.5, 218.0, 12.0)
    return np.stack([np.clip(np.rint(spot(k / fps)), 0, 255).astype(np.uint8) for k in range(n)])


def counts_map(x: np.ndarray, y: np.ndarray, width: int, height: int) -> np.ndarray:
    """Events per pixel, (height, width)."""
    return np.bincount(y.astype(np.int64) * width + x.astype(np.int64), minlength=width * height).reshape(height, width)


def run_sunsim(frames, times, width, height, v2e_opts, scale, static_tolerance):
    from sunsim.events.biases import pixel_params_from
    from sunsim.pipeline.frames import (
        events_from_frames,
        sensor_and_bias,
        v2e_overrides,
    )
    from sunsim.pipeline.options import RunOptions

    cfg, bias, pitch, _, _ = sensor_and_bias()  # the default sensor file's photodiode
    unit = pixel_params_from(cfg, bias, 1, 1, pitch)
    overrides = {**v2e_overrides(white_irradiance=255.0 * scale, gain=unit.gain, dark_current=unit.dark_current,
                                 **v2e_opts),
                 "hot_pixel_fraction": 0.0}
    opts = RunOptions(pixel_overrides=overrides, hot_pixel_filter=False, static_tolerance=static_tolerance)
    t0 = time.perf_counter()
    run = events_from_frames(frames, times, input="irradiance", scale=scale, fit="frames", seed=1, options=opts)
    ev = run.events()
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "fps": len(times) / wall, "n": int(ev.size), "n_on": int((ev["p"] == 1).sum()),
            "counts": counts_map(ev["x"], ev["y"], width, height)}


def run_v2e(frames, times, width, height, v2e_opts):
    import torch
    from v2ecore.emulator import EventEmulator

    device = "cuda" if torch.cuda.is_available() else "cpu"
    emu = EventEmulator(seed=1, device=device, **v2e_opts)
    parts = []
    t0 = time.perf_counter()
    for frame, t in zip(frames, times):
        out = emu.generate_events(frame.astype(np.float32), float(t))
        if out is not None and len(out):
            parts.append(np.asarray(out))
    wall = time.perf_counter() - t0
    ev = np.concatenate(parts) if parts else np.zeros((0, 4))
    return {"wall_s": wall, "fps": len(times) / wall, "n": len(ev), "n_on": int((ev[:, 3] > 0).sum()),
            "counts": counts_map(ev[:, 1], ev[:, 2], width, height), "device": device}


def main() -> int:
    from sunsim.pipeline.frames import V2E_DEFAULTS

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=Path, help="frame stack, image folder or video (default: synthetic disk)")
    ap.add_argument("--n", type=int, default=300, help="synthetic frames")
    ap.add_argument("--fps", type=float, default=1000.0, help="frame rate [frames/s]")
    ap.add_argument("--size", default="346x260", help="synthetic WIDTHxHEIGHT [px]")
    ap.add_argument("--scale", type=float, default=1.0, help="sunsim: W/m² per unit of pixel value")
    for name, value in V2E_DEFAULTS.items():
        ap.add_argument(f"--{name.replace('_', '-')}", dest=name, type=float, default=value, help=f"v2e {name} (default {value})")
    args = ap.parse_args()
    v2e_opts = {k: getattr(args, k) for k in V2E_DEFAULTS}

    if args.frames is not None:
        from sunsim.io.frames_in import frame_times, open_frames

        src = open_frames(args.frames)
        if len(src.frame_shape) != 2 and src.frame_shape[2] != 1:
            sys.exit("give grey frames (v2e takes one channel)")
        frames = np.stack([f.reshape(src.frame_shape[:2]) for f in src.frames()])
        times = frame_times(src, fps=None if src.times is not None or src.fps else args.fps)
    else:
        width, height = (int(v) for v in args.size.lower().split("x"))
        frames = synthetic_frames(args.n, args.fps, width, height)
        times = np.arange(args.n) / args.fps
    n, height, width = frames.shape
    print(f"{n} frames {width}x{height}, {times[-1] - times[0]:.4g} s; v2e options {v2e_opts}")

    results = {}
    run_sunsim(frames[:3], times[:3], width, height, v2e_opts, args.scale, None)  # compile the kernels first
    try:
        for label, tol in (("sunsim", None), ("sunsim exact", 0.0)):
            results[label] = run_sunsim(frames, times, width, height, v2e_opts, args.scale, tol)
            r = results[label]
            print(f"{label:13s} {r['fps']:8.1f} frames/s  {r['n']:>9,} events ({r['n_on']:,} ON)  wall {r['wall_s']:.2f} s")
        try:
            import v2ecore.emulator  # noqa: F401
        except ImportError as exc:
            print(f"v2e is not importable ({exc}): comparison skipped (pip install v2e to run it)")
            return 0
        r = results["v2e"] = run_v2e(frames, times, width, height, v2e_opts)
        print(f"{'v2e (' + r['device'] + ')':13s} {r['fps']:8.1f} frames/s  {r['n']:>9,} events ({r['n_on']:,} ON)  "
              f"wall {r['wall_s']:.2f} s")
    except KeyboardInterrupt:
        print(f"interrupted; completed: {', '.join(results) or 'nothing'}")
        if "v2e" not in results:
            return 130
    a, b = results["sunsim"]["counts"].ravel(), results["v2e"]["counts"].ravel()
    corr = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else float("nan")
    print(f"per-pixel event-count correlation sunsim vs v2e: {corr:.3f}; events sunsim/v2e "
          f"{results['sunsim']['n'] / max(results['v2e']['n'], 1):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
