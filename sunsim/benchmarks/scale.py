"""The benchmarks' length unit: R, the radius [px] of the Sun's image, from K and the Sun's size.

R = f_px · tan(θ☉) with f_px the focal length in pixels (K[0, 0]) and θ☉ the Sun's angular radius
(0.2665°, half of the 0.533° the scene config uses). On the Sun-E rig (40 mm lens, 4.86 µm IMX636
pixels: f_px = 8230) R = 38.3 px; on a 320×180 preview (K scaled by 1/4) R = 9.6 px. Method
parameters in units of R (:mod:`sunsim.benchmarks.config`) thus mean the same on any lens and
resolution.
"""

from __future__ import annotations

import math

from sunsim.scene.camera import CameraModel

SUN_ANGULAR_RADIUS_DEG = 0.2665
"""Angular radius of the Sun seen from Earth [deg]."""
RIG_FOCAL_PX = 40.0 / 0.00486
"""Focal length [px] of the Sun-E rig at full resolution: 40 mm lens, 4.86 µm IMX636 pixels."""
RIG_WIDTH = 1280
"""Columns of the IMX636."""
IMX636_PITCH_MM = 0.00486
"""Pixel pitch of the IMX636 [mm]: the unit of the benchmarks' "sensor pixel" errors."""


def sun_radius_px(focal_px: float, angular_radius_deg: float = SUN_ANGULAR_RADIUS_DEG) -> float:
    """R [px]: radius of the Sun's image for a focal length of ``focal_px`` pixels."""
    if not (focal_px > 0 and 0 < angular_radius_deg < 90):
        raise ValueError(f"need focal_px > 0 and 0 < angular radius < 90°, got {focal_px}, {angular_radius_deg}")
    return float(focal_px * math.tan(math.radians(angular_radius_deg)))


def camera_sun_radius_px(camera: CameraModel, angular_radius_deg: float = SUN_ANGULAR_RADIUS_DEG) -> float:
    """R [px] of a camera (its K)."""
    return sun_radius_px(camera.focal_px, angular_radius_deg)


def rig_sun_radius_px(width: int, angular_radius_deg: float = SUN_ANGULAR_RADIUS_DEG) -> float:
    """R [px] of the Sun-E rig binned to ``width`` columns (for callers without a camera)."""
    return sun_radius_px(RIG_FOCAL_PX * width / RIG_WIDTH, angular_radius_deg)
