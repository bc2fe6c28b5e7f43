"""What a sunsim event file records about its scene: the Sun-E metadata fields and the configs.

The fields follow the Sun-E paper §3 ("event camera bias
settings, solar intensity, event rate statistics, focal length, and the intrinsic calibration
matrix (K)", plus the measured temperature); the config texts let a file reproduce itself.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sunsim.scene.loader import Scene


def scene_metadata(scene: Scene, temperature_c: float | None = None) -> dict[str, Any]:
    """The Sun-E metadata of a scene: bias set and values, temperature [°C], solar intensity
    (solar constants and W/m²), focal length [mm], f-number, pixel pitch [mm], K [px], name, seed."""
    from sunsim.core.units import SOLAR_CONSTANT_W_M2

    cam = scene.camera
    irr = float(scene.config.sun.irradiance)
    return {
        "scene_name": scene.name,
        "sun_e_id": scene.config.scene.sun_e_id,
        "alignment": scene.config.alignment.preset,
        "seed": scene.seed,
        "duration_s": scene.duration,
        "sensor": scene.sensor.sensor.name,
        "bias_set": scene.config.camera.bias_set,
        "biases": scene.bias.model_dump(),
        "temperature_c": temperature_c,
        "irradiance_w_m2": irr,
        "solar_constants": irr / SOLAR_CONSTANT_W_M2,
        "focal_length_mm": cam.focal_length_mm,
        "f_number": scene.config.camera.f_number,
        "pixel_pitch_mm": cam.pixel_pitch_mm,
        "K": cam.K,
    }


def scene_config_texts(scene: Scene) -> dict[str, str]:
    """TOML texts of the scene file and the lens and sensor files it references (those that
    exist), for :meth:`EventWriter.set_config`; plus the validated scene as JSON."""
    texts = {"scene_resolved_json": json.dumps(scene.config.model_dump(mode="json"), indent=1)}
    for name, p in (("scene", scene.path), ("lens", scene.config.camera.lens), ("sensor", scene.config.camera.sensor)):
        if p is not None and Path(p).is_file():
            texts[name] = Path(p).read_text()
    return texts


def sunsim_fields(meta: dict[str, Any] | None) -> dict[str, Any]:
    """The sunsim metadata tree of an event file's metadata: its ``metadata`` entry (the
    ``read_metadata`` / ``EventSource.metadata`` dict), or ``meta`` itself if it is that tree."""
    meta = meta or {}
    return meta.get("metadata", meta) or {}


def camera_from_metadata(
    meta: dict[str, Any], resolution: tuple[int, int], focal_length_mm: float = 40.0, pixel_pitch_mm: float = 4.86e-3
):
    """The camera of an event file: its recorded K and pixel pitch (sunsim HDF5 metadata, either
    the ``read_metadata`` dict or its ``metadata`` tree), else the given lens EFL [mm] and pitch
    [mm] with the principal point at the sensor centre. Returns ``(CameraModel, assumed)``."""
    import numpy as np

    from sunsim.scene.camera import CameraModel

    inner = sunsim_fields(meta)
    width, height = (int(v) for v in resolution)
    K, pitch = inner.get("K"), inner.get("pixel_pitch_mm")
    if K is not None and pitch:
        K = np.asarray(K, dtype=float)
        return CameraModel(width, height, float(pitch), float(K[0][0]) * float(pitch), float(K[0][2]), float(K[1][2])), False
    return CameraModel.centred(width, height, pixel_pitch_mm, focal_length_mm), True
