"""Frames in, events out (:func:`sunsim.pipeline.frames.events_from_frames`, ``sunsim events``):
the frames a pipeline run rendered, fed back with their times and the run's seed, give that run's
events bit for bit; synthetic disks, videos and image folders run; bad input gives one error and
no output file."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from sunsim_testpaths import scene_path
from typer.testing import CliRunner

import sunsim
from sunsim.cli import app
from sunsim.core.errors import SunsimError
from sunsim.events.biases import PixelParams
from sunsim.events.synthetic import MovingSpot
from sunsim.io.events_h5 import partial_path, read_events, read_metadata
from sunsim.io.frames_in import ArrayFrames
from sunsim.pipeline import RunOptions, default_static_tolerance, run, write
from sunsim.pipeline.frames import FrameIrradiance, events_from_frames, v2e_overrides

runner = CliRunner()
H, W = 54, 96  # a 0.075 preview of the 1280x720 sensor (even sizes, as video codecs want)


class _Recorder:
    """Wraps an irradiance(t) callable and keeps every frame it returned, with its time."""

    def __init__(self, source):
        self.source, self.calls = source, []

    def __call__(self, t):
        e = self.source(t)
        self.calls.append((t, np.array(e, copy=True)))
        return e

    def accepted(self):
        """The frames of accepted steps: a rejected proposal is followed by an earlier time."""
        c = self.calls
        keep = [i for i in range(len(c)) if i == len(c) - 1 or c[i + 1][0] > c[i][0]]
        return np.stack([c[i][1] for i in keep]), np.array([c[i][0] for i in keep])


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A pipeline run (scene 1 as the Sun enters the sensor at 25.6 s, 1/8 preview, two chunks, with
    rejected proposals) written as
    ``simulate`` writes it, with the frames its event stage evaluated at the accepted times."""
    scene = sunsim.load_scene(scene_path(1).parent / "alternatives" / "h0-sun-e-01.toml")  # the single sweep: the Sun enters
    # rendered in turn: the recorder infers the accepted frames from the order of the calls, which
    # frames guessed ahead would break (the events are the same either way)
    r = run(scene, start=25.6, duration=0.06, resolution_scale=0.125,
            options=RunOptions(annotate_ghosts=False, render_ahead=False))
    rec = _Recorder(r.source.irradiance)
    r.source = replace(r.source, irradiance=rec)
    path = tmp_path_factory.mktemp("rendered") / "simulate.h5"
    write(r, path)
    frames, times = rec.accepted()
    sti = float(scene.config.sun.instability.short_term)
    return scene, r, path, frames, times, sti


def test_the_frames_a_run_rendered_give_its_events_bit_for_bit(rendered):
    scene, r, path, frames, times, sti = rendered
    ref = read_events(path)
    assert ref.size > 500 and times.size > 30 and (times[-1], times[0]) == (25.66, 25.6)
    assert len(rendered[1].source.irradiance.calls) > times.size  # the run rejected some proposals
    fr = events_from_frames(frames, times, sensor=scene.sensor, bias_set=scene.bias, seed=scene.seed,
                            short_term_instability=sti)
    assert (fr.width, fr.height) == r.resolution and fr.params == r.params
    ev = fr.events()
    assert np.array_equal(ev, ref)
    assert fr.simulator.stats.steps == times.size - 1 and fr.simulator.stats.rejected == 0
    # a different seed is a different sensor: the comparison can fail
    other = events_from_frames(frames, times, sensor=scene.sensor, bias_set=scene.bias, seed=scene.seed + 1,
                               short_term_instability=sti).events()
    assert not np.array_equal(other, ref)


def test_sunsim_events_on_rendered_frames_writes_the_simulate_file_events(rendered, tmp_path):
    scene, r, path, frames, times, sti = rendered
    npz = tmp_path / "frames.npz"
    np.savez_compressed(npz, frames=frames, times=times)
    out = tmp_path / "events.h5"
    tol = default_static_tolerance(r.params, sti)
    res = runner.invoke(app, ["events", str(npz), "-o", str(out), "--sensor", str(scene.config.camera.sensor),
                              "--bias-set", scene.config.camera.bias_set, "--seed", str(scene.seed),
                              "--static-tolerance", repr(tol)])
    assert res.exit_code == 0, res.output
    assert np.array_equal(read_events(out), read_events(path))
    meta = read_metadata(out)
    assert meta["resolution"] == list(r.resolution)
    assert meta["metadata"]["input"] == "irradiance" and meta["metadata"]["n_frames"] == times.size
    assert "sensor" in meta["config"]


def _disk(n=60, dt=1e-3):
    spot = MovingSpot((H, W), 20.0, 22.0, 500.0, 0.0, 6.0, 1.2, 300.0, 1e-2)
    times = np.arange(n) * dt
    return np.stack([spot(t) for t in times]), times


def test_moving_disk_npy_through_the_cli(tmp_path):
    frames, _ = _disk()
    np.save(tmp_path / "disk.npy", frames)
    out = tmp_path / "disk.h5"
    res = runner.invoke(app, ["events", str(tmp_path / "disk.npy"), "-o", str(out), "--fps", "1000", "--seed", "3"])
    assert res.exit_code == 0, res.output
    ev = read_events(out)
    assert read_metadata(out)["resolution"] == [W, H]
    on, off = ev[ev["p"] == 1], ev[ev["p"] == 0]
    assert on.size > 1000 and off.size > 1000
    # the disk moves +x: ON events on its leading edge lie ahead of the OFF events of its trailing edge
    assert on["x"].astype(float).mean() > off["x"].astype(float).mean() + 5
    assert ev["t"].min() >= 0 and ev["t"].max() <= 59_000


def test_frames_are_stepped_at_their_times_and_chunk_boundaries_between_frames_stay_on_the_ramp():
    frames, times = _disk(n=40, dt=1.0 / 300)  # 300 frames/s; 10.7 ms chunks end between frames
    kw = {"seed": 2, "options": RunOptions(chunk=0.0107)}
    split = events_from_frames(frames, times, **kw)
    ev_split = split.events()
    whole = events_from_frames(frames, times, seed=2, options=RunOptions(chunk=1.0)).events()
    assert split.simulator.stats.steps == times.size - 1 + 12  # one extra step per boundary inside
    assert whole.size > 1000 and abs(ev_split.size - whole.size) <= 0.01 * whole.size
    # between two frames the input is the ramp in ln I of the photocurrent
    p = PixelParams.nominal(W, H)
    irr = FrameIrradiance(ArrayFrames(frames[:2]), times[:2], p)
    mid = irr(0.5 * times[1]).astype(np.float64)
    i0, i1 = (f.astype(np.float64) * p.gain + p.dark_current for f in frames[:2])
    assert np.allclose(mid * p.gain + p.dark_current, np.sqrt(i0 * i1), rtol=1e-5)


def test_video_file_made_here_and_image_folder(tmp_path):
    cv2 = pytest.importorskip("cv2")
    frames, _ = _disk(n=30)
    img = np.clip(frames / frames.max() * 255, 0, 255).astype(np.uint8)
    video = tmp_path / "disk.avi"
    vw = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 1000.0, (W, H))
    for f in img:
        vw.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    vw.release()
    res = runner.invoke(app, ["events", str(video), "-o", str(tmp_path / "v.h5"), "--scale", "2"])
    assert res.exit_code == 0, res.output
    meta = read_metadata(tmp_path / "v.h5")["metadata"]
    assert meta["input"] == "luminance" and meta["n_frames"] == 30 and meta["input_kind"] == "video"
    assert read_events(tmp_path / "v.h5").size > 500
    folder = tmp_path / "pngs"
    folder.mkdir()
    for k, f in enumerate(img):
        cv2.imwrite(str(folder / f"f{k}.png"), f)
    res = runner.invoke(app, ["events", str(folder), "-o", str(tmp_path / "i.h5"), "--fps", "1000", "--scale", "2"])
    assert res.exit_code == 0, res.output
    assert read_events(tmp_path / "i.h5").size > 500


def test_fit_resize_frames_and_a_mismatch():
    frames, times = _disk(n=3)
    odd = frames[:, :, :60]  # 60x54: not the sensor's aspect
    with pytest.raises(SunsimError, match="--fit resize"):
        events_from_frames(odd, times)
    assert events_from_frames(odd, times, fit="frames").width == 60
    big = events_from_frames(odd, times, fit="resize")
    assert (big.width, big.height) == (1280, 720)
    assert big.irradiance(times[1]).shape == (720, 1280)


def test_v2e_options_map_onto_pixel_parameters():
    o = v2e_overrides(pos_thres=0.3, neg_thres=0.25, sigma_thres=0.02, leak_rate_hz=0.1, shot_noise_rate_hz=1.0,
                      refractory_period_s=1e-3, cutoff_hz=200.0, white_irradiance=255.0, gain=2e-12, dark_current=1e-15)
    assert o == {"threshold_on": 0.3, "threshold_off": 0.25, "threshold_sigma": 0.02, "leak_rate": 0.1, "shot_rate": 1.0,
                 "refractory": 1e-3, "photo_cutoff": 200.0, "fo_cutoff": 1e9, "reference_current": 255.0 * 2e-12 + 1e-15}
    with pytest.raises(SunsimError, match="unknown v2e option"):
        v2e_overrides(dvs_params="clean")
    with pytest.raises(SunsimError, match="> 0"):
        v2e_overrides(pos_thres=0.0)
    frames, times = _disk(n=30)
    base = events_from_frames(frames, times, seed=1).events().size
    high = events_from_frames(frames, times, seed=1, options=RunOptions(pixel_overrides=v2e_overrides(
        pos_thres=0.6, neg_thres=0.6))).events().size
    assert high < 0.6 * base


def test_a_generator_of_frames_with_times():
    frames, times = _disk(n=20)
    a = events_from_frames((f for f in frames), times, seed=4).events()
    b = events_from_frames(frames, times, seed=4).events()
    assert a.size > 100 and np.array_equal(a, b)
    with pytest.raises(SunsimError, match="frame times as an array"):
        events_from_frames((f for f in frames), fps=1000)


def _bad_inputs(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    frames, _ = _disk(n=12)
    cases = {}
    nan = frames.copy()
    nan[9, 3, 3] = np.nan  # found only when frame 9 is read: the partial file must go
    np.save(tmp_path / "nan.npy", nan)
    cases["nan"] = (["nan.npy", "--fps", "1000"], "frame 9: 1 pixels are not finite")
    neg = frames.copy()
    neg[4] *= -1
    np.save(tmp_path / "neg.npy", neg)
    cases["negative"] = (["neg.npy", "--fps", "1000"], "frame 4: negative irradiance")
    np.save(tmp_path / "flat.npy", frames.reshape(12, -1))
    cases["shape"] = (["flat.npy", "--fps", "1000"], "stack must be")
    np.save(tmp_path / "ok.npy", frames)
    np.save(tmp_path / "t.npy", np.r_[np.arange(6), np.arange(6)] * 1e-3)
    cases["times"] = (["ok.npy", "--times", str(tmp_path / "t.npy")], "must increase strictly")
    (tmp_path / "broken.mp4").write_bytes(b"\x00garbage" * 64)
    cases["video"] = (["broken.mp4"], "not a readable video")
    return cases


@pytest.mark.parametrize("case", ["nan", "negative", "shape", "times", "video"])
def test_bad_input_gives_one_error_and_no_output_file(tmp_path, case):
    args, message = _bad_inputs(tmp_path)[case]
    out = tmp_path / "out.h5"
    res = runner.invoke(app, ["events", str(tmp_path / args[0]), "-o", str(out), *args[1:]])
    assert res.exit_code == 2, res.output
    assert "error:" in res.output and message in res.output and "Traceback" not in res.output
    assert not out.exists() and not partial_path(out).exists()
