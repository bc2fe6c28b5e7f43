"""Load a scene file with the lens and sensor files it references, and cross-check them."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sunsim.config.base import read_toml, validate
from sunsim.config.scene import SceneConfig
from sunsim.config.sensor import BiasSet, SensorConfig, load_sensor
from sunsim.core.errors import ConfigError
from sunsim.scene.camera import CameraModel

if TYPE_CHECKING:
    from sunsim.optics.lens import LensModel
    from sunsim.scene.rig import Rig


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene: its config, the referenced sensor and lens, and the derived camera."""

    path: Path | None
    config: SceneConfig
    sensor: SensorConfig
    lens: LensModel

    @property
    def name(self) -> str:
        """Scene name from ``[scene] name``."""
        return self.config.scene.name

    @property
    def duration(self) -> float:
        """Scene duration [s]."""
        return self.config.scene.duration

    @property
    def seed(self) -> int:
        """Master seed."""
        return self.config.scene.seed

    @property
    def bias(self) -> BiasSet:
        """The selected bias set of the sensor."""
        return self.sensor.biases[self.config.camera.bias_set]

    @cached_property
    def camera(self) -> CameraModel:
        """Camera intrinsics from the lens EFL and the sensor geometry."""
        cam, geo = self.config.camera, self.sensor.sensor
        cx, cy = cam.principal_point or ((geo.width - 1) / 2, (geo.height - 1) / 2)
        k1, k2 = cam.distortion
        return CameraModel(geo.width, geo.height, geo.pixel_pitch, float(self.lens.efl_mm), cx, cy, k1, k2)

    def rig(self) -> Rig:
        """Build the seeded rig (sun simulator, gimbal, camera) of this scene."""
        from sunsim.scene.gimbal import Gimbal
        from sunsim.scene.rig import Rig
        from sunsim.scene.sun import SunSimulator

        cfg = self.config
        return Rig(
            SunSimulator(cfg.sun, self.seed, self.duration),
            Gimbal(cfg.gimbal, self.seed, self.duration),
            self.camera,
            cfg.alignment.offsets,
        )


def load_scene(path: str | Path) -> Scene:
    """Load a scene TOML file, its lens and sensor files, and check them against each other.

    Raises
    ------
    ConfigError
        Naming the file and key of the first file with problems: the scene file (including
        an unknown bias set or an f/# below the lens limit) or a referenced lens/sensor file.
    """
    return build_scene(read_toml(path), path)


def build_scene(data: dict[str, Any], path: str | Path | None, base_dir: str | Path | None = None) -> Scene:
    """Validate scene data (a parsed TOML dict) as if read from ``path``; see :func:`load_scene`.

    Relative lens/sensor references resolve against ``base_dir`` (default: the file's directory).
    """
    from sunsim.optics import load_lens

    context = {"base_dir": Path(base_dir)} if base_dir is not None else {}
    config = validate(SceneConfig, data, path, **context)
    sensor = load_sensor(config.camera.sensor)
    lens = load_lens(config.camera.lens)
    problems = []
    if config.camera.bias_set not in sensor.biases:
        have = ", ".join(sorted(sensor.biases))
        problems.append(("camera.bias_set", f"unknown bias set {config.camera.bias_set!r}; {config.camera.sensor.name} has {have}"))
    if config.camera.f_number < lens.min_f_number - 1e-9:
        problems.append(
            (
                "camera.f_number",
                f"f/{config.camera.f_number:g} is faster than the lens {lens.name!r} can reach "
                f"(its limit is f/{lens.min_f_number:.3g})",
            )
        )
    if problems:
        raise ConfigError(path, problems)
    return Scene(Path(path) if path is not None else None, config, sensor, lens)
