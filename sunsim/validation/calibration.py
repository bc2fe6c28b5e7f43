"""Calibration on Sun-E scene 1 only: one scalar, the background-activity scale, fitted to the
scene's mean event rate (Table 1: 832.3 kev/s); every other scene is then a prediction.

Why this scalar (reasoning in ``validation/calibration.md``): the IMX636's background activity
(leak and shot-noise events) has no published value for the Sun-E rig's biases, temperature and
stray-light level, and it is the term of the event rate that the optics cannot explain. The
Table 1 rates hardly depend on how long the Sun is on the sensor (scene 2: 20 s, 650 kev/s;
scene 1: 60 s, 832 kev/s, although the Sun crosses the 8.9° field in ~9 s of either), so most of
every recording's events come from the whole array all the time, not from the Sun's rim.

Model. Noise events are a Poisson process per pixel with rate k · r(I) (``r`` = leak + shot at
the pixel's photocurrent, 0 while saturated; hot pixels are removed by the online filter and
left out), independent of the signal to first order (a noise event resets the pixel's
reference, which moves, but hardly adds or removes, signal events). So the simulated rate is

    MER(k) = S + k · B,

with S the signal rate of the run (its events minus the noise expected at the run's own k₀) and
B the expected noise rate for k = 1, integrated over the sensor from rendered irradiance frames.
k is the least-squares solution for scene 1's target (bounded ≥ 0); the calibrated sensor file
multiplies ``leak_rate`` and ``shot_rate`` by k / k₀, keeping their light dependence (the knees).
The calibrated scene-1 simulation is then run again as a check of the linear model.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

SCENE1_MER_KEV_S = 832.3
"""Sun-E Table 1, scene 1: mean event rate [kev/s] (the only number calibrated against)."""


@dataclass(frozen=True)
class BackgroundCalibration:
    """Result of :func:`fit_background_scale` (rates in events/s over the full sensor)."""

    target_ev_s: float
    measured_ev_s: float
    """Mean event rate of the scene-1 run [ev/s]."""
    noise_expected_ev_s: float
    """Expected noise rate of that run (its own leak/shot rates) [ev/s]."""
    noise_per_unit_ev_s: float
    """B: expected noise rate per unit of background scale [ev/s]."""
    signal_ev_s: float
    """S = measured − expected noise [ev/s]."""
    scale_run: float
    """k₀: the background scale the run used (1 = the a-priori sensor file)."""
    scale: float
    """k: the fitted background scale (relative to the a-priori sensor file)."""
    leak_rate_hz: float
    shot_rate_hz: float
    """Calibrated dark rates [Hz] to write into the sensor file."""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def expected_noise_rate(scene: Any, times_s: np.ndarray, *, leak_rate: float | None = None,
                        shot_rate: float | None = None) -> float:
    """Expected leak + shot-noise event rate [events/s] of the whole (full-resolution) sensor,
    averaged over rendered frames at ``times_s`` [s]; saturated pixels count 0 (hot pixels are
    left out: the online filter removes them). ``leak_rate``/``shot_rate`` [Hz] override the
    sensor file's dark rates."""
    from dataclasses import replace

    from sunsim.events.biases import pixel_params_from
    from sunsim.events.noise import leak_rate as leak_of
    from sunsim.events.noise import shot_rate as shot_of
    from sunsim.events.pixel import clipped_irradiance, current_of
    from sunsim.optics.render import Renderer

    renderer = Renderer(scene, 1.0)
    g = renderer.grid
    params = pixel_params_from(scene.sensor.pixel, scene.bias, g.width, g.height, scene.sensor.sensor.pixel_pitch * 1e-3,
                               base_dir=Path(scene.config.camera.sensor).parent)
    over = {k: v for k, v in (("leak_rate", leak_rate), ("shot_rate", shot_rate)) if v is not None}
    if over:
        params = replace(params, **over)
    rates = []
    for t in np.asarray(times_s, dtype=np.float64):
        c, sat = clipped_irradiance(renderer.total_at(float(t)), params)
        cur = current_of(c, params)
        r = leak_of(cur, params) + shot_of(cur, params)
        rates.append(float(np.sum(np.where(sat, 0.0, r))))
    return float(np.mean(rates))


def fit_background_scale(measured_ev_s: float, noise_expected_ev_s: float, scale_run: float, *,
                         target_ev_s: float = SCENE1_MER_KEV_S * 1e3, leak_rate_hz: float, shot_rate_hz: float) -> BackgroundCalibration:
    """Least-squares k of MER(k) = S + k·B for the target rate (see the module docstring).

    ``measured_ev_s`` and ``noise_expected_ev_s`` come from one run made with background scale
    ``scale_run`` (dark rates ``leak_rate_hz``, ``shot_rate_hz`` = those of scale 1)."""
    from scipy.optimize import least_squares

    if not (measured_ev_s > 0 and noise_expected_ev_s >= 0 and scale_run > 0 and target_ev_s > 0):
        raise ValueError("need a positive measured rate, run scale and target, and a non-negative noise rate")
    b = noise_expected_ev_s / scale_run
    s = measured_ev_s - noise_expected_ev_s
    fit = least_squares(lambda k: (s + k[0] * b - target_ev_s) / target_ev_s, x0=[scale_run], bounds=([0.0], [np.inf]))
    k = float(fit.x[0])
    return BackgroundCalibration(target_ev_s, measured_ev_s, noise_expected_ev_s, b, s, scale_run, k,
                                 leak_rate_hz * k, shot_rate_hz * k)


def calibrate_scene1(run_path: str | Path, scene: Any, *, scale_run: float = 1.0, sample_interval_s: float = 1.0,
                     out: str | Path | None = None) -> BackgroundCalibration:
    """Fit the background scale on a full-resolution simulation of scene 1 (``run_path``).

    ``scale_run`` is the background scale that run was made with (1 = the a-priori dark rates
    of the sensor file in ``scene``); ``sample_interval_s`` the spacing of the irradiance frames
    the noise expectation is averaged over. Writes the result as JSON to ``out`` if given."""
    from sunsim.io.events_h5 import read_metadata
    from sunsim.io.formats import open_events

    meta = read_metadata(run_path)
    if float(meta.get("resolution_scale", 1.0)) != 1.0:
        raise ValueError(f"{run_path}: calibration needs a full-resolution run (resolution_scale 1)")
    src = open_events(run_path)
    n = sum(int(c.size) for c in src.chunks())
    span = float(meta["end_s"]) - float(meta["start_s"])
    times = np.arange(float(meta["start_s"]) + 0.5 * sample_interval_s, float(meta["end_s"]), sample_interval_s)
    px = scene.sensor.pixel
    leak0, shot0 = float(px.noise.leak_rate), float(px.noise.shot_rate)
    noise = expected_noise_rate(scene, times, leak_rate=leak0 * scale_run, shot_rate=shot0 * scale_run)
    result = fit_background_scale(n / span, noise, scale_run, leak_rate_hz=leak0, shot_rate_hz=shot0)
    if out is not None:
        Path(out).write_text(json.dumps(result.to_json(), indent=1))
    return result
