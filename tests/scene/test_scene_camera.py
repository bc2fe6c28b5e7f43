"""Camera model: K, eq. 1-3 of the Sun-E paper, projection round trips."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sunsim.scene.camera import CameraModel

CAM = CameraModel.centred(1280, 720, 4.86e-3, 40.0)


def test_intrinsics_from_focal_length_and_pitch():
    f = 40.0 / 4.86e-3
    np.testing.assert_allclose(CAM.K, [[f, 0, 639.5], [0, f, 359.5], [0, 0, 1]])
    fov_h, fov_v = CAM.field_of_view_deg
    assert fov_h == pytest.approx(2 * math.degrees(math.atan(1280 * 4.86e-3 / 2 / 40)))
    assert (round(fov_h, 1), round(fov_v, 1)) == (8.9, 5.0)  # not the paper's "8 x 10 deg"


def test_alpha_beta_hand_computed():
    # 100 px right of the principal point: alpha = atan(100 * 4.86 um / 40 mm), beta = 0.
    a, b = CAM.alpha_beta(639.5 + 100, 359.5)
    assert a == pytest.approx(math.degrees(math.atan(0.486 / 40)))
    assert b == pytest.approx(0.0)
    # 3-4-5 triangle up-left: dx = -300 px, dy = -400 px (up): r = 500 px.
    a, b = CAM.alpha_beta(639.5 - 300, 359.5 - 400)
    assert a == pytest.approx(math.degrees(math.atan(500 * 4.86e-3 / 40)))
    assert b == pytest.approx(math.degrees(math.atan2(-400, -300)))
    # Principal point: alpha = 0.
    assert CAM.alpha_beta(639.5, 359.5)[0] == 0.0


@pytest.mark.parametrize("cam", [CAM, CameraModel(1280, 720, 4.86e-3, 40.0, 630.0, 365.0, -0.2, 0.05)])
@settings(max_examples=200, deadline=None)
@given(x=st.floats(-0.5, 1279.5), y=st.floats(-0.5, 719.5))
def test_centroid_vector_centroid_round_trip(cam, x, y):
    v = cam.unproject(x, y)  # eq. 3
    assert np.linalg.norm(v) == pytest.approx(1.0)
    x2, y2 = cam.project(v)
    assert x2 == pytest.approx(x, abs=1e-6)
    assert y2 == pytest.approx(y, abs=1e-6)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-0.5, 1279.5), y=st.floats(-0.5, 719.5))
def test_eq1_eq2_agree_with_the_vector_angles_without_distortion(x, y):
    a1, b1 = CAM.alpha_beta(x, y)
    a2, b2 = CAM.alpha_beta_of_vector(CAM.unproject(x, y))
    assert a1 == pytest.approx(a2, abs=1e-9)
    if a1 > 1e-6:
        assert math.cos(math.radians(b1 - b2)) == pytest.approx(1.0, abs=1e-9)


def test_points_behind_the_camera_do_not_project():
    x, y = CAM.project(np.array([0.0, 0.0, -1.0]))
    assert np.isnan(x) and np.isnan(y)
    assert not CAM.on_sensor(x, y)
