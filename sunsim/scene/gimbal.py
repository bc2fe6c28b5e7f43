"""The two-axis gimbal: programmed trajectory, gearbox backlash (and its compensation), vibration.

- **Programmed trajectory** (what Sun-E's telemetry labels): piecewise-linear angles from the
  segments of the scene file (start angle, angular velocity, terminal angle; holds; round trips,
  repeats and dwells). After the last segment the gimbal holds its pose. Turns are
  instantaneous: the rate flips sign at a knot (no acceleration ramp; a shortcut).
- **Commanded vs actual** (``actual_per_commanded``, k): the camera turns k degrees per
  programmed degree about the same zero (a gear-ratio error between the script's angle and the
  table's). Telemetry's ``*_cmd`` columns keep the programmed angles; α, β, the centroid and the
  sun vector follow the actual motion. An ideal linear scale: no ratio ripple or slip.
- **Backlash**: each axis drives the camera through a gear with play of full width ``b`` (the
  classic play/hysteresis operator: output = clamp(previous output, input − b/2, input + b/2)).
  The axis is pre-loaded in the direction of its first move (the initialisation routine drives
  to the start angle that way). Without compensation the camera lags the command by b/2 while
  moving and stalls for a travel of b after each reversal. With compensation the controller adds
  (b/2)·sign(motion) to the motor command, which cancels the play exactly (an ideal
  compensator; a real one leaves residuals at reversals, not modelled).
- **Vibration**: band-limited seeded jitter on each axis, plus occasional jumps — sudden offsets
  at Poisson times that decay exponentially (the discontinuities of the paper's "Limitations").
"""

from __future__ import annotations

import numpy as np

from sunsim.config.scene import GimbalSection
from sunsim.config.trajectory import AXES, plan_trajectory
from sunsim.core.rng import SineSum, component_rng


def _play(inp: np.ndarray, out0: float, half: float) -> np.ndarray:
    """Play operator with half-width ``half`` applied to sorted samples of a piecewise-linear input."""
    out = np.empty_like(inp)
    prev = out0
    for i, x in enumerate(inp):
        prev = min(max(prev, x - half), x + half)
        out[i] = prev
    return out


class Gimbal:
    """The seeded gimbal of one scene.

    Parameters
    ----------
    cfg:
        The scene's ``[gimbal]`` section.
    seed:
        The scene's master seed.
    duration:
        Scene duration [s] (vibration jumps are drawn on [0, duration]).
    """

    def __init__(self, cfg: GimbalSection, seed: int, duration: float):
        self.cfg = cfg
        self.plan = plan_trajectory(cfg, duration)
        self.duration = duration
        self._backlash_cache: dict[str, tuple | None] = {}
        self._last_actual: tuple[float, tuple[np.ndarray, np.ndarray]] | None = None
        vib = cfg.vibration
        self._jitter: dict[str, SineSum] = {}
        self._jumps: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        if vib.enabled:
            rng = component_rng(seed, "gimbal.vibration")
            for axis in AXES:
                if vib.jitter_rms > 0:
                    self._jitter[axis] = SineSum.from_spectrum(rng, *vib.jitter_band, vib.jitter_rms)
            n = rng.poisson(vib.jump_rate * duration) if vib.jump_rate > 0 else 0
            times = np.sort(rng.uniform(0.0, duration, n))
            for axis in AXES:
                self._jumps[axis] = (times, rng.normal(0.0, vib.jump_rms, n))

    @property
    def jump_times(self) -> np.ndarray:
        """Times of the vibration jumps [s] (empty without vibration)."""
        return self._jumps["azimuth"][0] if self._jumps else np.empty(0)

    def commanded(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Programmed (azimuth, elevation) [deg] at times [s] — Sun-E's telemetry."""
        t = np.asarray(t, dtype=np.float64)
        return np.interp(t, self.plan.t, self.plan.azimuth), np.interp(t, self.plan.t, self.plan.elevation)

    def _backlash_plan(self, axis: str):
        """Knot data of one axis's gearbox, computed once: (knot angles, half play, direction of
        the current or most recent motion per knot interval, the played output at each knot, the
        sign of the first motion) — None when there is no play to take up."""
        cache = self._backlash_cache
        if axis in cache:
            return cache[axis]
        b = self.cfg.backlash
        knots_a = self.plan.angle(axis) * self.cfg.actual_per_commanded
        out = None
        steps = np.diff(knots_a)
        moving = np.sign(steps[steps != 0])
        if b.amount != 0 and moving.size:
            half = b.amount / 2
            direction = np.sign(steps)
            last = moving[0]
            for i, d in enumerate(direction):
                last = d if d != 0 else last
                direction[i] = last
            # A knot is sampled at the end of the piece arriving there (so the output completes
            # that piece before a reversal flips the compensation).
            knot_piece = np.maximum(np.arange(knots_a.size) - 1, 0)
            motor = np.interp(self.plan.t, self.plan.t, knots_a)  # as the general case samples them
            if b.compensation:
                motor = motor + half * direction[knot_piece]
            played = _play(motor, motor[0] - half * moving[0], half)
            out = (knots_a, half, direction, played, float(moving[0]))
        cache[axis] = out
        return out

    def geared(self, t: np.ndarray | float, axis: str) -> np.ndarray:
        """Angle of one axis after the gearbox (backlash, compensation) [deg] at times [s]."""
        t = np.asarray(t, dtype=np.float64)
        b = self.cfg.backlash
        plan = self._backlash_plan(axis)
        knots_a = self.plan.angle(axis) * self.cfg.actual_per_commanded if plan is None else plan[0]
        cmd = np.interp(t, self.plan.t, knots_a)
        if plan is None:
            return cmd
        _, half, direction, played, first_move = plan
        if t.ndim == 0:
            # One time: the play operator after the knots up to t (knots first at equal times),
            # then this sample on the piece it starts — the same arithmetic as the general case,
            # without sorting every knot into a new sequence.
            k = int(np.searchsorted(self.plan.t, float(t), side="right")) - 1
            seg = min(max(k, 0), direction.size - 1)
            motor = float(cmd) + (half * direction[seg] if b.compensation else 0.0)
            if k < 0:  # before the first knot: the sequence starts at this sample
                return np.asarray(motor - half * first_move)
            return np.asarray(min(max(float(played[k]), motor - half), motor + half))
        return self._geared_general(t, axis)

    def _geared_general(self, t: np.ndarray, axis: str) -> np.ndarray:
        """:meth:`geared` for any array of times: the knots and the query times sorted into one
        sequence through the play operator."""
        b = self.cfg.backlash
        knots_a, half, direction, _, first_move = self._backlash_plan(axis)
        # Sample the input at query times and at the knots (exact for piecewise-linear input).
        # A knot is sampled at the end of the piece arriving there (so the output completes that
        # piece before a reversal flips the compensation); query times use the piece they start.
        flat = t.reshape(-1)
        n_knots = self.plan.t.size
        all_t = np.concatenate([self.plan.t, flat])
        knot_piece = np.maximum(np.arange(n_knots) - 1, 0)
        query_piece = np.searchsorted(self.plan.t, flat, side="right") - 1
        piece = np.clip(np.concatenate([knot_piece, query_piece]), 0, direction.size - 1)
        order = np.argsort(all_t, kind="stable")  # knots first at equal times
        seg = piece[order]
        motor = np.interp(all_t[order], self.plan.t, knots_a)
        if b.compensation:
            motor = motor + half * direction[seg]
        out0 = motor[0] - half * first_move
        out_sorted = _play(motor, out0, half)
        out = np.empty_like(out_sorted)
        out[order] = out_sorted
        return out[n_knots:].reshape(t.shape)

    def vibration(self, t: np.ndarray | float, axis: str) -> np.ndarray:
        """Vibration offset of one axis [deg] at times [s] (jitter plus decaying jumps)."""
        t = np.asarray(t, dtype=np.float64)
        out = np.zeros_like(t)
        if axis in self._jitter:
            out += self._jitter[axis](t)
        if axis in self._jumps and self._jumps[axis][0].size:
            times, amps = self._jumps[axis]
            tau = self.cfg.vibration.jump_decay
            if t.ndim == 0:  # one time (a frame): the same terms on scalars, summed in the same order
                acc = out[()]
                for tj, aj in zip(times, amps):
                    dt = t[()] - tj
                    acc = acc + (aj * np.exp(-dt / tau) if dt >= 0 else 0.0)
                return np.asarray(acc)
            for tj, aj in zip(times, amps):
                dt = t - tj
                out += np.where(dt >= 0, aj * np.exp(-np.clip(dt, 0, None) / tau), 0.0)
        return out

    def actual(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """True (azimuth, elevation) [deg] of the camera at times [s]: geared + vibration. The
        last one-time answer is kept (a frame asks for its sun vector and its irradiance at the
        same time)."""
        if np.ndim(t) == 0:
            last = self._last_actual
            if last is not None and last[0] == float(t):
                return tuple(np.copy(v) for v in last[1])  # type: ignore[return-value]
            out = tuple(self.geared(t, a) + self.vibration(t, a) for a in AXES)
            self._last_actual = (float(t), out)
            return out  # type: ignore[return-value]
        return tuple(self.geared(t, a) + self.vibration(t, a) for a in AXES)  # type: ignore[return-value]
