"""Constant-velocity Kalman filter on the sun-spot centroid (Algorithm 1's KalmanPredict/Update).

State x = (x, y, vx, vy) [px, px/s]; the measurement is a centre (x, y) [px]. Process noise is a
white acceleration of spectral density q [px²/s³] on each axis (the standard discretisation
Q = q·[[dt³/3, dt²/2], [dt²/2, dt]] per axis); measurement noise is isotropic, σ [px]. The
config gives the noise in units of R (the Sun's image radius); ``scale`` [px per R] converts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sunsim.benchmarks.config import KalmanConfig

MIN_SIGMA_PX = 1.0
"""Floor of the measurement noise σ [px]: a circle fitted to a ring a pixel or two wide on the
pixel grid scatters by about a pixel however small the image (the 320×180 preview: ≈ 1–2 px)."""


@dataclass
class ConstantVelocityKalman:
    """The filter's explicit state: ``x`` (4,) and covariance ``P`` (4, 4); None until initialised."""

    config: KalmanConfig = field(default_factory=KalmanConfig)
    scale: float = 1.0
    """Pixels per unit of the config's lengths (R [px] for the scale-free config)."""
    x: np.ndarray | None = None
    P: np.ndarray | None = None

    @property
    def initialised(self) -> bool:
        """True once a first measurement has set the state."""
        return self.x is not None

    @property
    def position(self) -> tuple[float, float]:
        """Current centroid estimate (x, y) [px]; NaN before initialisation."""
        if self.x is None:
            return np.nan, np.nan
        return float(self.x[0]), float(self.x[1])

    def initialise(self, z: tuple[float, float]) -> None:
        """Start at the measured centre ``z`` [px] at rest, with the configured uncertainties."""
        s_z, s_v = self.sigma_z, self.config.initial_velocity_sigma * self.scale
        self.x = np.array([z[0], z[1], 0.0, 0.0])
        self.P = np.diag([s_z**2, s_z**2, s_v**2, s_v**2])

    @property
    def sigma_z(self) -> float:
        """Measurement noise σ [px]: the config's σ times ``scale``, at least ``MIN_SIGMA_PX``."""
        return max(self.config.measurement_noise * self.scale, MIN_SIGMA_PX)

    def innovation_covariance(self) -> np.ndarray | None:
        """S = H P Hᵀ + σ² I (2×2, px²) of a centre measurement; None before initialisation."""
        if self.P is None:
            return None
        return self.P[:2, :2] + np.eye(2) * self.sigma_z**2

    def mahalanobis(self, z: tuple[float, float]) -> float:
        """Distance of a measured centre ``z`` [px] from the prediction in units of the innovation
        covariance, √(νᵀ S⁻¹ ν); inf before initialisation."""
        s = self.innovation_covariance()
        if s is None:
            return float("inf")
        nu = np.asarray(z, dtype=np.float64) - self.x[:2]
        return float(np.sqrt(max(float(nu @ np.linalg.solve(s, nu)), 0.0)))

    def reset(self) -> None:
        """Forget the state (the next measurement initialises again)."""
        self.x = None
        self.P = None

    def predict(self, dt: float) -> None:
        """Propagate the state by ``dt`` [s] (no-op before initialisation)."""
        if self.x is None:
            return
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        q = self.config.process_noise * self.scale**2
        qa = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        big_q = np.zeros((4, 4))
        big_q[np.ix_([0, 2], [0, 2])] = qa
        big_q[np.ix_([1, 3], [1, 3])] = qa
        self.x = f @ self.x
        self.P = f @ self.P @ f.T + big_q

    def update(self, z: tuple[float, float]) -> None:
        """Standard measurement update with the centre ``z`` [px]; initialises if needed."""
        if self.x is None:
            self.initialise(z)
            return
        h = np.zeros((2, 4))
        h[0, 0] = h[1, 1] = 1.0
        r = np.eye(2) * self.sigma_z**2
        innovation = np.asarray(z, dtype=np.float64) - h @ self.x
        s = h @ self.P @ h.T + r
        gain = self.P @ h.T @ np.linalg.inv(s)
        self.x = self.x + gain @ innovation
        self.P = (np.eye(4) - gain @ h) @ self.P
