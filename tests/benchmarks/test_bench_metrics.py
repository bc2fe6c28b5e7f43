"""Metric definitions on hand-made tracks and telemetry (hand-computed expectations)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sunsim.benchmarks.metrics import (
    GroundTruth,
    Metrics,
    average_metrics,
    compute_metrics,
    beta_eq2,
    max_latitude_deg,
    wrap_deg,
)
from sunsim.benchmarks.report import summarize_sequences
from sunsim.benchmarks.track import Track, TrackBuilder
from sunsim.scene.camera import CameraModel

# 100×100 px sensor, f = 100 px, principal point at the centre: the corner is 50√2 px off axis.
CAM = CameraModel.centred(100, 100, 0.01, 1.0)
NAN = math.nan


def _track(detected, x, y, alpha, beta, window=0.1):
    n = len(detected)
    arr = lambda v: np.asarray(v, dtype=np.float64)  # noqa: E731
    return Track(
        method="hand", t_start=0.0, window=window, t=(np.arange(n) + 0.5) * window,
        detected=np.asarray(detected, bool), x=arr(x), y=arr(y), r=np.full(n, 38.0),
        alpha=arr(alpha), beta=arr(beta), sun=np.zeros((n, 3)),
    )


TRUTH = {
    "t": np.array([0.0, 0.1, 0.2, 0.3, 0.4]),
    "x": np.full(5, 10.0),
    "y": np.full(5, 20.0),
    "alpha": np.full(5, 1.0),
    "beta": np.full(5, 179.0),
    "on_sensor": np.array([True, True, True, True, False]),
}


def test_hand_computed_metrics():
    # 4 windows of 0.1 s: the samples at 0.0–0.3 are covered, the one at 0.4 (off sensor) not.
    track = _track(
        detected=[True, False, True, True],
        x=[13.0, NAN, 10.0, 10.0],
        y=[24.0, NAN, 20.0, 21.0],
        alpha=[1.5, NAN, 0.5, 1.0],
        beta=[-179.0, 0.0, 178.0, 179.0],
    )
    m = compute_metrics(track, TRUTH, CAM, sun_radius_px=4.0)
    assert (m.windows, m.samples, m.eligible, m.detected) == (4, 4, 4, 3)
    assert m.detection_rate == pytest.approx(0.75) and m.detection_rate_on_sensor == pytest.approx(0.75)
    assert m.window_detection_fraction == pytest.approx(0.75)
    assert m.alpha_error_deg == pytest.approx((0.5 + 0.5 + 0.0) / 3)
    assert m.beta_error_deg == pytest.approx((2.0 + 1.0 + 0.0) / 3)  # −179 vs 179 is 2°, wrapped
    assert m.centroid_error_px == pytest.approx((5.0 + 0.0 + 1.0) / 3)
    assert m.centroid_error_median_px == pytest.approx(1.0)
    assert m.on_sun_rate == pytest.approx(2 / 4)  # the 5-px miss is beyond R = 4 px
    # CAM's pixels are 10 µm: 10/4.86 IMX636 pixels each
    assert m.centroid_error_sensor_px == pytest.approx(m.centroid_error_px * 0.01 / 0.00486)
    alpha_max = math.degrees(math.atan(50 * math.sqrt(2) / 100))
    assert max_latitude_deg(CAM) == pytest.approx(alpha_max)


def test_beta_by_eq2_as_written():
    """β of eq. 2 is arctan(Δy/Δx): 179° and −179° (left of the axis) become −1° and 1°, and
    the difference is not wrapped; atan2 and eq. 2 agree right of the axis."""
    assert beta_eq2(np.array([179.0, -179.0, 45.0, 135.0, -90.0])).tolist() == [-1.0, 1.0, 45.0, -45.0, -90.0]
    track = _track([True, True], [10.0, 10.0], [20.0, 20.0], [1.0, 1.0], [-179.0, 100.0])
    truth = dict(TRUTH, beta=np.full(5, 179.0))
    a = compute_metrics(track, truth, CAM)
    e = compute_metrics(track, truth, CAM, beta="eq2")
    assert a.beta_error_deg == pytest.approx((2.0 + 79.0) / 2)
    assert e.beta_error_deg == pytest.approx((2.0 + 79.0) / 2)  # |1 − (−1)|, |−80 − (−1)|
    right = compute_metrics(_track([True], [10.0], [20.0], [1.0], [44.0]), dict(TRUTH, beta=np.full(5, 45.0)), CAM,
                            beta="eq2")
    assert right.beta_error_deg == pytest.approx(1.0) and e.beta == "eq2"
    with pytest.raises(ValueError, match="beta"):
        compute_metrics(track, truth, CAM, beta="atan")


def test_off_sensor_samples_are_not_eligible():
    truth = dict(TRUTH, on_sensor=np.array([False, True, False, True, True]))
    track = _track([True, False, False, True, True], [10] * 5, [20] * 5, [1] * 5, [179] * 5)
    m = compute_metrics(track, truth, CAM)
    assert (m.samples, m.eligible, m.detected, m.detected_on_sensor) == (5, 3, 3, 2)
    assert m.detection_rate == pytest.approx(3 / 5)  # the paper's D counts detections with the Sun away
    assert m.detection_rate_on_sensor == pytest.approx(2 / 3)
    assert m.on_sun_rate == pytest.approx(2 / 3)
    assert m.centroid_error_px == 0.0


def test_sample_on_window_boundary_maps_to_later_window():
    track = _track([False] * 3 + [True], [10] * 4, [20] * 4, [1] * 4, [179] * 4)
    k = track.window_index(np.array([0.30000000000000004, 0.29999999, 0.1, -0.01, 0.4]))
    assert k.tolist() == [3, 3, 1, -1, -1]


def test_truth_is_interpolated_to_window_centres():
    truth = dict(TRUTH, x=np.array([0.0, 10.0, 20.0, 30.0, 40.0]), beta=np.array([170.0, 178.0, -174.0, -166.0, -158.0]))
    track = _track([True, True], [5.0, 15.0], [20.0, 20.0], [1.0, 1.0], [174.0, -178.0])
    m = compute_metrics(track, truth, CAM)
    assert m.centroid_error_px == pytest.approx(0.0, abs=1e-12)
    assert m.beta_error_deg == pytest.approx(0.0, abs=1e-9)  # β interpolated across ±180°


def test_no_telemetry_leaves_metrics_unavailable():
    track = _track([True, False], [1, 2], [1, 2], [0, 0], [0, 0])
    m = compute_metrics(track, None, CAM)
    assert m.windows == 2 and m.window_detection_fraction == 0.5
    assert m.detection_rate is None and m.alpha_error_deg is None and m.samples is None
    nobody = compute_metrics(_track([False, False], [NAN] * 2, [NAN] * 2, [NAN] * 2, [NAN] * 2), TRUTH, CAM)
    assert nobody.detection_rate == 0.0 and nobody.centroid_error_px is None


def test_ground_truth_from_telemetry_object_and_missing_columns():
    obj = SimpleNamespace(**TRUTH, sun_x=np.zeros(5), sun_y=np.zeros(5), sun_z=np.ones(5))
    gt = GroundTruth.from_telemetry(obj)
    assert gt.sun is not None and gt.sun.shape == (5, 3)
    x, y, alpha, beta = gt.at(np.array([0.05]))
    assert (x[0], y[0], alpha[0]) == (10.0, 20.0, 0.0)
    with pytest.raises(ValueError, match="beta"):
        GroundTruth.from_telemetry({k: v for k, v in TRUTH.items() if k != "beta"})


def test_track_builder_angles_through_camera():
    b = TrackBuilder("x", 0.0, 0.01)
    b.append(True, 49.5 + 100.0, 49.5, 38.0)  # 100 px right of the axis: α = 45°, β = 0°
    b.append(True, 49.5, 49.5 - 100.0, 38.0)  # 100 px up: β = −90°
    b.append(False, NAN, NAN, NAN)
    tr = b.build(CAM)
    assert tr.alpha[:2] == pytest.approx([45.0, 45.0])
    assert tr.beta[:2] == pytest.approx([0.0, -90.0])
    assert tr.sun[0] == pytest.approx([math.sqrt(0.5), 0.0, math.sqrt(0.5)])
    assert tr.t == pytest.approx([0.005, 0.015, 0.025])
    assert tr.records()[2] == {"t": 0.025, "detected": False, "x": None, "y": None, "r": None}


def test_wrap_deg():
    assert wrap_deg(np.array([358.0, -358.0, 180.0, -180.0, 10.0])).tolist() == [-2.0, 2.0, -180.0, -180.0, 10.0]


def test_sequence_summary_averages():
    def result(rate, err):
        m = Metrics(
            windows=10, window_detection_fraction=rate, samples=5, eligible=5, detected=int(5 * rate),
            detection_rate=rate, centroid_error_px=err,
        )
        return SimpleNamespace(methods={"sun-e": SimpleNamespace(metrics=m)})

    summary = summarize_sequences(
        [
            ("1", "center", result(1.0, 1.0)),
            ("2", "Center", result(0.6, 3.0)),
            ("5", "upper", result(0.8, None)),
            ("7", "lower", result(0.4, 2.0)),
        ]
    )
    assert len(summary.rows) == 4
    avg = summary.averages["sun-e"]
    assert avg["center"].detection_rate == pytest.approx(0.8)
    assert avg["center"].centroid_error_px == pytest.approx(2.0)
    assert avg["off-center"].detection_rate == pytest.approx(0.6)
    assert avg["off-center"].centroid_error_px == pytest.approx(2.0)  # None is skipped
    assert avg["all"].eligible == 20 and avg["all"].alpha_error_deg is None
    assert summary.to_json()["averages"]["sun-e"]["center"]["detection_rate"] == pytest.approx(0.8)
    assert average_metrics([]).windows == 0
