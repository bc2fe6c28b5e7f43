"""Benchmark metrics against 0.1 s ground-truth telemetry (the Sun-E paper's D, α and β errors).

Definitions (a telemetry sample i at time tᵢ [s]):

- *Covered*: tᵢ lies in a window of the track, window k(i) = ⌊(tᵢ − t_start)/𝕋⌋ (tᵢ rounded to
  1 µs). Samples before the first or after the last window are ignored.
- *On the sensor*: covered and the Sun's centroid is on the sensor (telemetry ``on_sensor``).
- ``detection_rate`` D = (covered samples whose window k(i) has a detection) / (covered samples):
  the paper's D, over the whole sequence, which "does not necessarily indicate an accurate
  match" (a detection while the Sun is away counts too).
- ``detection_rate_on_sensor``: the same over the samples with the Sun on the sensor (sunsim's).
- ``on_sun_rate``: samples with the Sun on the sensor whose window has a detection within one
  Sun radius R of the truth (R from K, :mod:`~.scale`) / samples with the Sun on the sensor.
- Errors, over the samples with the Sun on the sensor and a detection: the estimate of window
  k(i) against the truth interpolated linearly to that window's centre time (the time the
  estimate refers to, see :mod:`sunsim.benchmarks.track`); α, β of the truth come from the
  interpolated sun vector. ``alpha_error_deg`` = mean |α̂ − α| [deg]; ``beta_error_deg`` = mean
  |β̂ − β| [deg], β by ``atan2`` (difference wrapped to [−180°, 180°)) or by the paper's eq. 2 as
  written, ``eq2`` (β = arctan(Δy/Δx) in (−90°, 90°), difference not wrapped); centroid errors
  ‖(x̂, ŷ) − (x, y)‖ in the file's pixels and in *sensor pixels* (full-resolution IMX636 pixels,
  4.86 µm: a 320×180 preview pixel is 4), mean and median.
- The paper's "mean normalized error" of α and β is not defined in the paper; sunsim reports
  the errors in degrees and does not normalise them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from sunsim.benchmarks.scale import IMX636_PITCH_MM, camera_sun_radius_px
from sunsim.benchmarks.track import Track
from sunsim.scene.camera import CameraModel


@dataclass(frozen=True)
class GroundTruth:
    """Telemetry columns the metrics need: t [s], x, y [px], α, β [deg], on_sensor; sun vector or None."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    on_sensor: np.ndarray
    sun: np.ndarray | None = None

    @classmethod
    def from_telemetry(cls, tel: Any) -> GroundTruth:
        """From a :class:`~sunsim.scene.Telemetry`, or a mapping of arrays such as
        :func:`~sunsim.io.telemetry_csv.read_telemetry_csv` returns (same names and units)."""
        if isinstance(tel, GroundTruth):
            return tel

        def get(name: str) -> np.ndarray | None:
            value = tel.get(name) if isinstance(tel, Mapping) else getattr(tel, name, None)
            return None if value is None else np.asarray(value)

        missing = [n for n in ("t", "x", "y", "alpha", "beta", "on_sensor") if get(n) is None]
        if missing:
            raise ValueError(f"telemetry lacks column(s) {', '.join(missing)}")
        parts = [get(n) for n in ("sun_x", "sun_y", "sun_z")]
        sun = np.stack(parts, axis=-1).astype(np.float64) if all(p is not None for p in parts) else None
        f64 = lambda n: get(n).astype(np.float64)  # noqa: E731
        return cls(f64("t"), f64("x"), f64("y"), f64("alpha"), f64("beta"), get("on_sensor").astype(bool), sun)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Truth (x, y [px], α, β [deg]) linearly interpolated to times ``t`` [s]."""
        t = np.asarray(t, dtype=np.float64)
        x, y = np.interp(t, self.t, self.x), np.interp(t, self.t, self.y)
        if self.sun is not None:
            v = np.stack([np.interp(t, self.t, self.sun[:, i]) for i in range(3)], axis=-1)
            alpha, beta = CameraModel.alpha_beta_of_vector(v)
        else:
            alpha = np.interp(t, self.t, self.alpha)
            b = np.interp(t, self.t, np.unwrap(np.radians(self.beta)))
            beta = np.degrees(np.angle(np.exp(1j * b)))
        return x, y, np.asarray(alpha), np.asarray(beta)


@dataclass(frozen=True)
class Metrics:
    """Metrics of one track (see the module docstring); None where unavailable (no telemetry,
    no sample, or no detection)."""

    windows: int
    """Number of windows in the track."""
    window_detection_fraction: float | None
    """Fraction of all windows with a detection (needs no telemetry)."""
    samples: int | None = None
    """Telemetry samples covered by the track."""
    eligible: int | None = None
    """Covered samples with the Sun on the sensor."""
    detected: int | None = None
    """Covered samples whose window has a detection."""
    detected_on_sensor: int | None = None
    """Samples with the Sun on the sensor whose window has a detection."""
    detection_rate: float | None = None
    """The paper's D = detected / samples."""
    detection_rate_on_sensor: float | None = None
    """D with the Sun on the sensor = detected_on_sensor / eligible."""
    on_sun_rate: float | None = None
    """Samples with the Sun on the sensor and a detection within R of the truth / eligible."""
    alpha_error_deg: float | None = None
    """Mean |Δα| [deg]."""
    beta_error_deg: float | None = None
    """Mean |Δβ| [deg] (β by ``beta``)."""
    centroid_error_px: float | None = None
    """Mean centroid error [px of the file]."""
    centroid_error_median_px: float | None = None
    """Median centroid error [px of the file]."""
    centroid_error_sensor_px: float | None = None
    """Mean centroid error [full-resolution sensor pixels]."""
    centroid_error_sensor_median_px: float | None = None
    """Median centroid error [full-resolution sensor pixels]."""
    beta: str = "atan2"
    """Definition of β: ``atan2`` or ``eq2`` (the paper's eq. 2 as written)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready)."""
        return asdict(self)


def max_latitude_deg(camera: CameraModel) -> float:
    """α_max [deg]: the latitude of the sensor corner farthest from the principal point."""
    cx = np.array([-0.5, camera.width - 0.5, -0.5, camera.width - 0.5])
    cy = np.array([-0.5, -0.5, camera.height - 0.5, camera.height - 0.5])
    alpha, _ = camera.alpha_beta_of_vector(camera.unproject(cx, cy))
    return float(np.max(alpha))


def wrap_deg(d: np.ndarray) -> np.ndarray:
    """Angle differences [deg] wrapped to [−180, 180)."""
    return np.mod(np.asarray(d, dtype=np.float64) + 180.0, 360.0) - 180.0


def _mean(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else None


def _median(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else None


def beta_eq2(beta_deg: np.ndarray) -> np.ndarray:
    """β [deg] of the paper's eq. 2 as written, arctan(L Δy / (W Δx)) ∈ [−90°, 90°), from the
    two-argument β (same Δx, Δy): the azimuth folded onto the right half-plane."""
    return np.mod(np.asarray(beta_deg, dtype=np.float64) + 90.0, 180.0) - 90.0


def compute_metrics(track: Track, truth: Any | None, camera: CameraModel, beta: str = "atan2",
                    sun_radius_px: float | None = None, sensor_pitch_mm: float = IMX636_PITCH_MM) -> Metrics:
    """Metrics of ``track`` against telemetry ``truth`` (Telemetry, mapping or GroundTruth; None:
    only the track-only fields are filled). Angles in degrees, positions in pixels; ``beta``:
    ``atan2`` or ``eq2``; ``sun_radius_px``: R of the on-the-Sun rate (default: from the
    camera's K); ``sensor_pitch_mm``: the pitch of a "sensor pixel" (IMX636)."""
    if beta not in ("atan2", "eq2"):
        raise ValueError(f"beta must be 'atan2' or 'eq2', got {beta!r}")
    base = Metrics(windows=len(track), window_detection_fraction=track.detection_fraction if len(track) else None,
                   beta=beta)
    if truth is None:
        return base
    gt = GroundTruth.from_telemetry(truth)
    r_sun = camera_sun_radius_px(camera) if sun_radius_px is None else float(sun_radius_px)
    k = track.window_index(gt.t)
    covered = k >= 0
    n_samples = int(covered.sum())
    hit_all = track.detected[k[covered]]
    eligible = covered & gt.on_sensor
    ke = k[eligible]
    hit = track.detected[ke]
    n_eligible = int(eligible.sum())
    out: dict[str, Any] = dict(samples=n_samples, eligible=n_eligible, detected=int(hit_all.sum()),
                               detected_on_sensor=int(hit.sum()))
    out["detection_rate"] = float(hit_all.mean()) if n_samples else None
    out["detection_rate_on_sensor"] = float(hit.mean()) if n_eligible else None
    kd = ke[hit]
    out["on_sun_rate"] = 0.0 if n_eligible else None
    if kd.size:
        x, y, alpha, beta_true = gt.at(track.t[kd])
        beta_est = track.beta[kd]
        if beta == "eq2":
            d_beta = np.abs(beta_eq2(beta_est) - beta_eq2(beta_true))
        else:
            d_beta = np.abs(wrap_deg(beta_est - beta_true))
        err = np.hypot(track.x[kd] - x, track.y[kd] - y)
        to_sensor = camera.pixel_pitch_mm / sensor_pitch_mm
        out["on_sun_rate"] = float(np.count_nonzero(err <= r_sun) / n_eligible)
        out["alpha_error_deg"] = _mean(np.abs(track.alpha[kd] - alpha))
        out["beta_error_deg"] = _mean(d_beta)
        out["centroid_error_px"] = _mean(err)
        out["centroid_error_median_px"] = _median(err)
        out["centroid_error_sensor_px"] = _mean(err * to_sensor)
        out["centroid_error_sensor_median_px"] = _median(err * to_sensor)
    return Metrics(windows=base.windows, window_detection_fraction=base.window_detection_fraction, beta=beta, **out)


def average_metrics(rows: Sequence[Metrics]) -> Metrics:
    """Unweighted mean over sequences of every rate and error (ignoring None), counts summed —
    the "average" rows of the paper's tables."""
    values: dict[str, Any] = {}
    for f in fields(Metrics):
        col = [getattr(m, f.name) for m in rows if getattr(m, f.name) is not None]
        if f.name == "beta":
            values[f.name] = col[0] if col and all(c == col[0] for c in col) else "mixed"
        elif f.name in ("windows", "samples", "eligible", "detected", "detected_on_sensor"):
            values[f.name] = int(sum(col)) if col or f.name == "windows" else None
        else:
            values[f.name] = float(np.mean(col)) if col else None
    return Metrics(**values)
