"""The Sun-E rig: sun simulator, gimbal and camera, and the sun vector in the camera frame.

Lab frame: z horizontal towards the sun simulator (the Sun's direction at gimbal zero), y down,
x right. Camera orientation (camera → lab): R = R_y(az) · R_x(el) · R_mount, where R_y(az) pans
right for positive azimuth, R_x(el) tilts up for positive elevation, and the fixed mount
rotation R_mount = R_y(a₀) · R_x(e₀) · R_z(roll₀) is the alignment offset. The sun vector in the
camera frame is Rᵀ · ẑ; the camera's entrance pupil sits ``pivot_to_pupil`` in front of the
rotation centre, which sits on the beam axis.
"""

from __future__ import annotations

import numpy as np

from sunsim.scene.camera import CameraModel
from sunsim.scene.gimbal import Gimbal
from sunsim.scene.sun import SunSimulator


def rot_x(angle_deg: np.ndarray | float) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about x by ``angle_deg``; positive tilts +z towards −y (up)."""
    a = np.radians(np.asarray(angle_deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    if a.ndim == 0:  # one angle: the same numbers, without stacking 0-d arrays (a frame's sun vector)
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(angle_deg: np.ndarray | float) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about y (down) by ``angle_deg``; positive turns +z towards +x."""
    a = np.radians(np.asarray(angle_deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    if a.ndim == 0:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(angle_deg: np.ndarray | float) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about the optical axis z by ``angle_deg`` (x towards y)."""
    a = np.radians(np.asarray(angle_deg, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    if a.ndim == 0:
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


class Rig:
    """Sun simulator + gimbal + camera of one scene; all queries are vectorised over time [s]."""

    def __init__(
        self,
        sun: SunSimulator,
        gimbal: Gimbal,
        camera: CameraModel,
        mount_offsets_deg: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ):
        self.sun = sun
        self.gimbal = gimbal
        self.camera = camera
        a0, e0, r0 = mount_offsets_deg
        self.mount = rot_y(a0) @ rot_x(e0) @ rot_z(r0)

    def orientation(self, azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
        """Camera → lab rotations (..., 3, 3) for gimbal angles [deg]."""
        return rot_y(azimuth_deg) @ rot_x(elevation_deg) @ self.mount

    def sun_vector_for(self, azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> np.ndarray:
        """Unit sun vectors (..., 3) in the camera frame for gimbal angles [deg]."""
        r = self.orientation(azimuth_deg, elevation_deg)
        return r[..., 2, :]  # Rᵀ ẑ is the third row of R

    def sun_vector(self, t: np.ndarray | float) -> np.ndarray:
        """True unit sun vectors (..., 3) in the camera frame at times [s] (backlash + vibration)."""
        return self.sun_vector_for(*self.gimbal.actual(t))

    def pupil_position_mm(self, azimuth_deg: np.ndarray, elevation_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Entrance-pupil position (x, y) in the beam cross-section [mm] for gimbal angles [deg]."""
        r = self.orientation(azimuth_deg, elevation_deg)
        lever = self.gimbal.cfg.pivot_to_pupil
        return lever * r[..., 0, 2], lever * r[..., 1, 2]

    def irradiance(self, t: np.ndarray | float) -> np.ndarray:
        """Sun-simulator irradiance at the camera's pupil [W/m², normal to the beam] at times [s]."""
        az, el = self.gimbal.actual(t)
        x, y = self.pupil_position_mm(az, el)
        return self.sun.irradiance(t, x, y)
