"""Frames in, events out: sunsim's IMX636 pixel model on any video or irradiance sequence.

:func:`events_from_frames` drives the pixel model through :func:`sunsim.pipeline.events.event_simulator`,
the generator the pipeline uses between its irradiance and the writer, so the same frames at the
same times with the same seed and options give the same events as :func:`sunsim.pipeline.run` /
:func:`sunsim.simulate` (tests/pipeline/test_pipeline_frames.py feeds it the frames a run
rendered and compares the event arrays).

Time stepping (:class:`~sunsim.events.simulator.FrameTimes`): one step per given frame, each
pixel advanced in :class:`~sunsim.events.simulator.FrameSteps`' per-pixel substeps, its input the
linear ramp in ln I (I = gain·E + I_dark, the photocurrent) between the two frames. Where a
chunk boundary falls between two frames, the input there is taken on that same ramp
(:class:`FrameIrradiance`): the events then differ from an unsplit step only by where substeps
fall. Sub-frame crossing times come from that ramp; what happened between two frames beyond a
ramp in ln I is unknown to the model (a blink shorter than a frame is lost, as in any frame
input).

Resolution (``fit``): ``"sensor"`` takes frames of the sensor's size or a smaller one of the same
aspect (a binned preview, like ``simulate --scale``: each pixel behaves like one real IMX636
pixel at that irradiance); ``"resize"`` area-resamples every frame to the sensor's size;
``"frames"`` makes the pixel array the frames' size whatever it is (e.g. v2e's 346×260 input).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.config.sensor import BiasSet, PixelConfig, SensorConfig, load_sensor
from sunsim.core.errors import SunsimError
from sunsim.events.biases import PixelParams, pixel_params_from
from sunsim.events.simulator import FixedSteps, FrameSteps, FrameTimes
from sunsim.io.frames_in import (
    INPUTS,
    ArrayFrames,
    FrameSource,
    StreamFrames,
    frame_times,
    open_frames,
    to_irradiance,
)
from sunsim.pipeline.events import event_simulator, with_overrides
from sunsim.pipeline.options import RunOptions

FITS = ("sensor", "resize", "frames")
DEFAULT_SENSOR_NAME = "imx636.toml"
"""The shipped sensor file used when none is given (:func:`default_sensor`)."""


def default_sensor() -> Path | None:
    """The shipped IMX636 sensor file (:func:`sunsim.core.data.data_dir`), None when no data
    root is found (then the built-in IMX636 defaults are used)."""
    from sunsim.core.data import data_dir

    try:
        path = data_dir("sensors") / DEFAULT_SENSOR_NAME
    except SunsimError:
        return None
    return path if path.is_file() else None


class FrameIrradiance:
    """irradiance(t) [W/m²] over a stream of frames at ``times`` [s]: the frame itself at a frame
    time, the ln-I ramp of the pixel model (I = gain·E + I_dark) between two frames. Calls must
    not go back before the frame preceding the latest call (the simulator's steps only advance);
    two frames are held at a time."""

    def __init__(self, source: FrameSource, times: np.ndarray, params: PixelParams, *, input: str = "irradiance",
                 scale: float = 1.0, resize: tuple[int, int] | None = None):
        self.source, self.times, self.params = source, times, params
        self.input, self.scale, self.resize = input, float(scale), resize
        self._it = source.frames()
        self.frames_read = 0
        self._k = 0
        self._cur = self._load()
        self._next: np.ndarray | None = None

    def _load(self) -> np.ndarray:
        k = self.frames_read
        try:
            raw = next(self._it)
        except StopIteration:
            raise SunsimError(f"{self.source.name}: ended after {k} of {self.source.n_frames} frames") from None
        if raw.shape != self.source.frame_shape:
            raise SunsimError(f"frame {k}: shape {raw.shape} differs from the first frame's {self.source.frame_shape}")
        e = to_irradiance(raw, self.input, self.scale, index=k)
        if self.resize is not None:
            import cv2

            e = cv2.resize(e, self.resize, interpolation=cv2.INTER_AREA)
        self.frames_read += 1
        return e

    def __call__(self, t: float) -> np.ndarray:
        times, n = self.times, self.times.size
        while self._k + 1 < n and times[self._k + 1] <= t:
            self._cur = self._next if self._next is not None else self._load()
            self._next = None
            self._k += 1
        k = self._k
        if t == times[k]:
            return self._cur
        if t < times[k] or k + 1 >= n:
            raise ValueError(f"irradiance asked at {t!r} s, outside the held frames ({times[k]!r} s ...)")
        if self._next is None:
            self._next = self._load()
        p = self.params
        g = (t - times[k]) / (times[k + 1] - times[k])
        u0 = np.log(self._cur.astype(np.float64) * p.gain + p.dark_current)
        u1 = np.log(self._next.astype(np.float64) * p.gain + p.dark_current)
        e = (np.exp(u0 + (u1 - u0) * g) - p.dark_current) / p.gain
        return np.maximum(e, 0.0).astype(np.float32)


def sensor_and_bias(sensor: Any = None, bias_set: str | BiasSet = "default") -> tuple[PixelConfig, BiasSet, float, tuple[int, int], str]:
    """(pixel config, bias set, pixel pitch [m], sensor (width, height) [px], name) of a sensor
    file (a path or a shipped name), a loaded :class:`SensorConfig`, or None (:func:`default_sensor`,
    else the built-in IMX636 defaults)."""
    from sunsim.core.data import find_config

    if sensor is None:
        sensor = default_sensor()
    if isinstance(sensor, (str, Path)):
        sensor = load_sensor(find_config(sensor, "sensors"))
    if sensor is None:
        if not (isinstance(bias_set, BiasSet) or bias_set == "default"):
            raise SunsimError(f"bias set {bias_set!r}: the built-in IMX636 defaults have only 'default'")
        bias = bias_set if isinstance(bias_set, BiasSet) else BiasSet()
        return PixelConfig(), bias, 4.86e-6, (1280, 720), "IMX636 (built-in defaults)"
    if not isinstance(sensor, SensorConfig):
        raise SunsimError(f"sensor must be a sensor file or a SensorConfig, got {type(sensor).__name__}")
    if isinstance(bias_set, str):
        if bias_set not in sensor.biases:
            raise SunsimError(f"bias set {bias_set!r} not in the sensor file (have {', '.join(sensor.biases)})")
        bias_set = sensor.biases[bias_set]
    geo = sensor.sensor
    return sensor.pixel, bias_set, geo.pixel_pitch * 1e-3, (geo.width, geo.height), geo.name


def fitted_size(frame_size: tuple[int, int], sensor_size: tuple[int, int], fit: str) -> tuple[tuple[int, int], bool]:
    """The pixel array's (width, height) [px] for frames of ``frame_size`` and whether frames
    are resized to it (see the module docstring for ``fit``)."""
    (w, h), (ws, hs) = frame_size, sensor_size
    if fit not in FITS:
        raise SunsimError(f"fit must be one of {', '.join(FITS)}, got {fit!r}")
    if fit == "frames" or (w, h) == (ws, hs):
        return (w, h), False
    if fit == "resize":
        return (ws, hs), True
    if w <= ws and h <= hs and (round(ws * h / hs) == w or round(hs * w / ws) == h):
        return (w, h), False  # a binned preview of the sensor
    raise SunsimError(f"frames are {w}x{h}, the sensor {ws}x{hs} (nor a preview of its aspect): use fit 'resize' "
                      f"(--fit resize) to resample them to the sensor, or 'frames' (--fit frames) for a {w}x{h} array")


def _as_source(frames: Any, times: Any) -> FrameSource:
    if isinstance(frames, FrameSource):
        return frames
    if isinstance(frames, (str, Path)):
        return open_frames(frames)
    if isinstance(frames, (np.ndarray, list, tuple)):
        return ArrayFrames(frames)
    if times is None or isinstance(times, (str, Path)):
        raise SunsimError("a stream of frames needs its frame times as an array (its length is the frame count)")
    return StreamFrames(frames, len(np.asarray(times).reshape(-1)))


def _policy(options: RunOptions, times: np.ndarray) -> Any:
    pol = options.policy
    if pol is None or (isinstance(pol, FrameSteps) and not isinstance(pol, FrameTimes)):
        base = pol if pol is not None else FrameSteps()
        return FrameTimes(**{f.name: getattr(base, f.name) for f in fields(FrameSteps)}, times=times)
    if isinstance(pol, (FrameTimes, FixedSteps)):
        return pol
    raise SunsimError(f"frames are stepped at their times (FrameSteps parameters) or in FixedSteps, not {type(pol).__name__}")


class FrameRun:
    """Events of a frame sequence: iterate for time-sorted EVENT_DTYPE chunks (once).

    ``params`` (the pixel array's :class:`PixelParams`), ``width``/``height`` [px], ``times`` [s],
    ``t_start``/``t_end`` [s] (first and last frame), ``simulator`` (its ``stats``),
    ``frames_read``; :meth:`describe` gives the file metadata of the run."""

    def __init__(self, source: FrameSource, times: np.ndarray, params: PixelParams, irradiance: FrameIrradiance,
                 simulator: Any, meta: dict[str, Any]):
        self.source, self.times, self.params = source, times, params
        self.irradiance, self.simulator, self._meta = irradiance, simulator, meta
        self._used = False

    width = property(lambda self: self.params.width)
    height = property(lambda self: self.params.height)
    t_start = property(lambda self: float(self.times[0]))
    t_end = property(lambda self: float(self.times[-1]))
    frames_read = property(lambda self: self.irradiance.frames_read)
    n_frames = property(lambda self: int(self.times.size))

    @property
    def chunk(self) -> float:
        """Length of the yielded chunks [s]."""
        return self.simulator.chunk

    def __iter__(self) -> Iterator[np.ndarray]:
        if self._used:
            raise SunsimError("a FrameRun can be iterated once; call events_from_frames again")
        self._used = True
        return self.simulator.run()

    def events(self) -> np.ndarray:
        """All events in one array."""
        from sunsim.events.dtype import EVENT_DTYPE

        chunks = [c for c in self if c.size]
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype=EVENT_DTYPE)

    def describe(self) -> dict[str, Any]:
        """JSON-able metadata of the run (input, mapping, times, sensor, biases, seed, options)."""
        return dict(self._meta)


def events_from_frames(frames: Any, times: Any = None, *, fps: float | None = None, sensor: Any = None,
                       bias_set: str | BiasSet = "default", seed: int = 0, input: str = "irradiance",
                       scale: float = 1.0, fit: str = "sensor", options: RunOptions | None = None,
                       short_term_instability: float = 0.0) -> FrameRun:
    """The IMX636 events of a frame sequence, as an iterable of time-sorted event chunks.

    ``frames``: an array (N, H, W[, C]), a sequence of frames, a path (npy/npz/HDF5 stack, image
    folder, video; :func:`sunsim.io.frames_in.open_frames`), a :class:`FrameSource`, or any
    iterable of frames (then ``times`` gives the count). ``times`` [s] (array or .npy path) or
    ``fps`` [frames/s] (times k/fps) or the times stored with the frames. ``input`` and
    ``scale`` [W/m² per unit] map pixel values to irradiance
    (:func:`sunsim.io.frames_in.to_irradiance`); ``sensor`` (file, SensorConfig or None) and
    ``bias_set`` (name or BiasSet) give the pixel parameters, ``options.pixel_overrides`` replace
    fields of them (:func:`v2e_overrides` for v2e-named options); ``fit`` matches the frames to
    the sensor (module docstring); ``seed`` seeds mismatch, hot pixels and noise;
    ``short_term_instability`` (relative) of the light source raises the default static
    tolerance above its ripple (:func:`sunsim.pipeline.options.default_static_tolerance`).

    Bad input raises one :class:`SunsimError` (before any event for what can be checked up front:
    shape, times, readability; NaN or negative irradiance in a later frame when it is read).
    """
    options = options if options is not None else RunOptions()
    if input not in INPUTS:
        raise SunsimError(f"input must be one of {', '.join(INPUTS)}, got {input!r}")
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise SunsimError(f"scale must be > 0 W/m² per unit, got {scale}")
    source = _as_source(frames, times)
    t = frame_times(source, times, fps)
    cfg, bias, pitch, sensor_size, sensor_name = sensor_and_bias(sensor, bias_set)
    (w, h), resize = fitted_size(source.size, sensor_size, fit)
    try:
        params = with_overrides(pixel_params_from(cfg, bias, w, h, pitch), options)
    except TypeError as exc:
        raise SunsimError(f"pixel overrides: {exc}") from None
    irradiance = FrameIrradiance(source, t, params, input=input, scale=scale, resize=(w, h) if resize else None)
    sim = event_simulator(irradiance, params, float(t[0]), float(t[-1]), seed=int(seed), options=options,
                          short_term_instability=short_term_instability, policy=_policy(options, t))
    meta = {**source.describe(), "source": "frames", "input": input, "scale_w_m2_per_unit": float(scale), "fit": fit,
            "start_s": float(t[0]), "end_s": float(t[-1]), "mean_frame_interval_s": float(np.diff(t).mean()),
            "seed": int(seed), "sensor": sensor_name, "biases": bias.model_dump(), "pixel_pitch_mm": pitch * 1e3,
            "resolution_scale": w / sensor_size[0], "options": _jsonable_options(options)}
    return FrameRun(source, t, params, irradiance, sim, meta)


def _jsonable_options(options: RunOptions) -> dict[str, Any]:
    d = options.describe()
    if isinstance(d.get("policy"), dict):
        d["policy"] = {k: v for k, v in d["policy"].items() if k != "times"}
    return {k: v for k, v in d.items() if v is not None}


V2E_DEFAULTS = {"pos_thres": 0.2, "neg_thres": 0.2, "sigma_thres": 0.03, "cutoff_hz": 300.0, "leak_rate_hz": 0.01,
                "shot_noise_rate_hz": 0.001, "refractory_period_s": 0.0005}
"""v2e's command-line defaults of the options :func:`v2e_overrides` maps (ln, ln, ln, Hz, Hz, Hz, s)."""


def v2e_overrides(*, white_irradiance: float | None = None, gain: float | None = None, dark_current: float = 0.0,
                  **v2e: float) -> dict[str, Any]:
    """PixelParams overrides (``RunOptions.pixel_overrides``) for v2e options of the same physics.

    ``pos_thres``/``neg_thres`` [ln] → ``threshold_on``/``threshold_off``; ``sigma_thres`` [ln] →
    ``threshold_sigma``; ``leak_rate_hz`` → ``leak_rate``; ``shot_noise_rate_hz`` (ON+OFF, in the
    dark) → ``shot_rate``; ``refractory_period_s`` → ``refractory``; ``cutoff_hz`` (v2e: the 3 dB
    frequency at white, ∝ intensity below) → ``photo_cutoff`` at ``reference_current`` = the
    photocurrent of ``white_irradiance`` [W/m²] (``gain`` [A/(W/m²)], ``dark_current`` [A] of the
    sensor), with the source follower opened (``fo_cutoff`` 1e9 Hz: v2e has one pole);
    ``cutoff_hz=0`` (v2e: no filter) opens both. Only the options given are mapped."""
    unknown = set(v2e) - set(V2E_DEFAULTS)
    if unknown:
        raise SunsimError(f"unknown v2e option(s) {', '.join(sorted(unknown))} (mapped: {', '.join(V2E_DEFAULTS)})")
    direct = {"pos_thres": "threshold_on", "neg_thres": "threshold_off", "sigma_thres": "threshold_sigma",
              "leak_rate_hz": "leak_rate", "shot_noise_rate_hz": "shot_rate", "refractory_period_s": "refractory"}
    out: dict[str, Any] = {}
    for name, value in v2e.items():
        value = float(value)
        positive = name in ("pos_thres", "neg_thres")
        if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
            raise SunsimError(f"v2e option {name} must be {'> 0' if positive else '>= 0'}, got {value}")
        if name in direct:
            out[direct[name]] = value
    if "cutoff_hz" in v2e:
        f = float(v2e["cutoff_hz"])
        out["fo_cutoff"] = 1e9
        if f == 0:
            out["photo_cutoff"] = 1e9
        else:
            if white_irradiance is None or gain is None:
                raise SunsimError("cutoff_hz needs the irradiance of white [W/m²] and the pixel gain to place the cut-off")
            out["photo_cutoff"] = f
            out["reference_current"] = float(white_irradiance) * float(gain) + float(dark_current)
    return out
