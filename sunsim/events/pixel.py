"""The IMX636 pixel: state and the pure stage functions both implementations share.

Signal chain of one pixel (all in natural-log units of photocurrent, "ln"):

1. photocurrent I = gain · min(E, E_sat) + I_dark [A]; saturated when E ≥ E_sat;
2. photoreceptor + source follower: first-order low-pass l_f of l = ln I with time constant
   τ(I) = τ_pr(I) + τ_fo, τ_pr = 1/(2π f_pr), f_pr = photo_cutoff · I / reference_current (bright
   = fast), τ_fo = 1/(2π fo_cutoff) (the bias_fo limit); τ is taken at the step's end current;
3. change-detector input high-pass: s = l_f − b, where b follows l_f through a first-order
   low-pass at hpf_cutoff (bias_hpf), i.e. s is l_f high-passed;
4. change detector: ON event when s − ref ≥ C_on, OFF when s − ref ≤ −C_off (per-pixel
   mismatched thresholds); after an event the detector is held in reset for the refractory
   period (blind, ref follows s) and released with ref = s at release time.

Within a time step the input l is linear in time; both filters are integrated exactly for that
input (:func:`cascade_step`), and s is interpolated linearly between the step ends to time
threshold crossings. Saturated pixels are held in reset and emit nothing, noise included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sunsim.events.biases import PixelParams
from sunsim.events.noise import PixelConstants, noise_rates
from sunsim.events.rng import uniform

TWO_PI = 2.0 * math.pi
SAFETY = 0.999
"""Fraction of the bound-derived quiet interval trusted by :func:`safe_time` (float rounding margin)."""

RECORD_FIELDS = ("l_in", "l_f", "hp", "ref", "release", "t_noise", "rate", "t_last", "c_on", "c_off", "hot", "ctr")
"""Columns of the per-pixel state record (see :class:`PixelState`)."""
RECORD_WIDTH = 16
"""float64 slots per pixel record (128 bytes: two cache lines; slots 13..15 unused)."""
RAW_SLOT = 12
"""Record slot of the unclipped irradiance the pixel last took [W/m²] (the start of the ln-I ramp
of substeps, so that a pixel entering or leaving saturation inside a long step does so on time;
not updated while the pixel stays saturated)."""


def _aligned_records(n: int) -> np.ndarray:
    """A zeroed (n, RECORD_WIDTH) float64 array whose rows start on 64-byte boundaries."""
    raw = np.zeros(n * RECORD_WIDTH + 8)
    off = (-raw.ctypes.data % 64) // 8
    return raw[off : off + n * RECORD_WIDTH].reshape(n, RECORD_WIDTH)


@dataclass(eq=False)
class PixelState:
    """Per-pixel state (length-N arrays, N = H·W row-major); ``t`` is the time it is valid at [s].

    ``record`` holds one 128-byte row per pixel (columns :data:`RECORD_FIELDS`, each readable as
    an attribute, e.g. ``state.l_f``): l_in, l_f, hp, ref [ln]; release, t_noise [s]; rate [Hz];
    t_last [s]; c_on, c_off [ln] and hot [Hz] (copies of the pixel's constants); ctr (noise-draw
    counter, integral float64). A pixel's update touches one record, not a dozen arrays.
    ``e_held``, ``t_due`` and ``t_safe`` are separate arrays because they are scanned per segment:
    the clipped irradiance the pixel last saw [W/m²] (float32), the next time it needs an update
    [s] and the earliest time it could cross a threshold if its input stayed the same [s].
    The reference updates every pixel every step (``t_last = t``); the fast path updates lazily.
    """

    t: float
    e_held: np.ndarray
    t_due: np.ndarray
    t_safe: np.ndarray
    record: np.ndarray = field(repr=False)

    def __getattr__(self, name: str) -> np.ndarray:
        if name in RECORD_FIELDS:
            return self.record[:, RECORD_FIELDS.index(name)]
        raise AttributeError(name)

    def copy(self) -> PixelState:
        """A deep copy."""
        rec = _aligned_records(self.record.shape[0])
        rec[:] = self.record
        return PixelState(self.t, self.e_held.copy(), self.t_due.copy(), self.t_safe.copy(), rec)

    def image(self, name: str, width: int) -> np.ndarray:
        """One state field as an (H, W) array."""
        return np.ascontiguousarray(getattr(self, name)).reshape(-1, width)


@dataclass(frozen=True)
class ModelConstants:
    """Scalars of the per-step arithmetic, precomputed once so both backends use identical values.

    τ(I) = tau_a / I + tau_b [s]; leak rate = leak_rate + leak_slope · I [Hz];
    shot rate = shot_rate / (1 + I · inv_shot_knee) [Hz].
    """

    gain: float
    dark: float
    esat32: float
    tau_a: float
    tau_b: float
    tau_hp: float
    inv_tau_hp: float
    leak_rate: float
    leak_slope: float
    shot_rate: float
    inv_shot_knee: float
    refractory: float

    @classmethod
    def of(cls, params: PixelParams) -> ModelConstants:
        """The constants of a parameter set."""
        tau_hp = 1.0 / (TWO_PI * params.hpf_cutoff)
        return cls(
            gain=params.gain,
            dark=params.dark_current,
            esat32=float(np.float32(params.saturation_irradiance)),
            tau_a=params.reference_current / (TWO_PI * params.photo_cutoff),
            tau_b=1.0 / (TWO_PI * params.fo_cutoff),
            tau_hp=tau_hp,
            inv_tau_hp=1.0 / tau_hp,
            leak_rate=params.leak_rate,
            leak_slope=params.leak_rate / params.leak_knee_current,
            shot_rate=params.shot_rate,
            inv_shot_knee=1.0 / params.shot_knee_current,
            refractory=params.refractory,
        )


def clipped_irradiance(e_w_m2: np.ndarray, params: PixelParams) -> tuple[np.ndarray, np.ndarray]:
    """min(E, E_sat) as float32 and the saturation mask, for an irradiance image [W/m²]."""
    e_sat = np.float32(params.saturation_irradiance)
    c = np.minimum(np.asarray(e_w_m2, dtype=np.float32).reshape(-1), e_sat) + np.float32(0.0)  # -0.0 -> +0.0
    return c, c >= e_sat


def current_of(c_f32: np.ndarray, params: PixelParams) -> np.ndarray:
    """Photocurrent [A] (float64) of clipped irradiance [W/m²]: c · gain + I_dark."""
    return c_f32.astype(np.float64) * params.gain + params.dark_current


def lowpass_tau(current_a: np.ndarray, params: PixelParams) -> np.ndarray:
    """Photoreceptor + source-follower time constant τ(I) = τ_pr(I) + τ_fo [s] at photocurrent [A]."""
    k = ModelConstants.of(params)
    return k.tau_a / current_a + k.tau_b


def hpf_tau(params: PixelParams) -> float:
    """Time constant of the change-detector high-pass [s]."""
    return ModelConstants.of(params).tau_hp


def first_order_step(y0: np.ndarray, x0: np.ndarray, x1: np.ndarray, dt: float | np.ndarray, tau: np.ndarray | float) -> np.ndarray:
    """Exact output of τ dy/dt = x − y after ``dt`` [s] for an input ramping linearly from x0 to x1.

    y1 = x1 − (x1 − x0) · (1 − e^−a)/a + (y0 − x0) · e^−a with a = dt/τ (expm1 keeps small a exact).
    The result is a convex combination of y0, x0 and x1.
    """
    a = dt / tau
    em1 = np.expm1(-a)
    return x1 + (x1 - x0) * (em1 / a) + (y0 - x0) * (em1 + 1.0)


def cascade_step(lf0: np.ndarray, b0: np.ndarray, x0: np.ndarray, x1: np.ndarray, dt: float, tau: np.ndarray, tau_h: float, em1h: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exact (l_f, b) after ``dt`` [s] of τ l_f' = x − l_f, τ_h b' = l_f − b, input x linear x0 → x1.

    l_f is :func:`first_order_step`. With β = (x1 − x0)/dt, E = e^(−dt/τ) − 1, E_h = e^(−dt/τ_h) − 1
    (``em1h``, computed if not given) and D = (e^(−dt/τ) − e^(−dt/τ_h))/(τ − τ_h) [1/s],

        b1 = x1 + (b0 − x0)(E_h + 1) + β(τ + τ_h) E_h + (l_f0 − x0 + βτ) τ D.

    D is evaluated as (E − E_h)/(τ − τ_h), or for |dt/τ_h − dt/τ| < 1 (τ near τ_h) as
    (E_h + 1)·expm1(z)/z·dt/(τ τ_h) with z = dt/τ_h − dt/τ. Being the exact solution for a
    piecewise-linear input, successive steps compose exactly (up to rounding).
    """
    inv_dt = 1.0 / dt
    a = dt / tau
    em1 = np.expm1(-a)
    lf1 = x1 + (x1 - x0) * (em1 * (tau * inv_dt)) + (lf0 - x0) * (em1 + 1.0)
    if em1h is None:
        em1h = math.expm1(-dt / tau_h)
    z = dt / tau_h - a
    small = np.abs(z) < 1.0
    zs = np.where(small & (z != 0.0), z, 1.0)
    phi = np.where(small & (z != 0.0), np.expm1(zs) / zs, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(small, (em1h + 1.0) * phi * (dt / (tau * tau_h)), (em1 - em1h) / np.where(small, 1.0, tau - tau_h))
    beta = (x1 - x0) * inv_dt
    b1 = x1 + (b0 - x0) * (em1h + 1.0) + beta * (tau + tau_h) * em1h + (lf0 - x0 + beta * tau) * tau * d
    return lf1, b1


def safe_time(l_f: np.ndarray, l_in: np.ndarray, hp: np.ndarray, ref: np.ndarray, release: np.ndarray, c_on: np.ndarray,
              c_off: np.ndarray, tau: np.ndarray, inv_tau_hp: float, saturated: np.ndarray, t1: float) -> np.ndarray:
    """Earliest time [s] each pixel could next cross a threshold if its input stays as it is.

    With a constant input, u = l_f − l decays and the baseline v = b − l follows it, so
    s = u − v stays within [min(u,0) − max(v,u,0), max(u,0) − min(v,u,0)] and changes at most at
    R = |u|/τ + (|u| + max(|u|,|v|))/τ_hp [ln/s] (``inv_tau_hp`` = 1/τ_h). If that hull cannot reach a threshold the answer
    is +inf; otherwise the time for a change of the remaining gap at rate R (after the release of
    a blind pixel, with the full threshold as gap). Saturated pixels: +inf. Arguments are the
    per-pixel state at t1 ([ln] for l_f, l_in, hp, ref; [s] for release, tau), c_on/c_off [ln].
    """
    u = l_f - l_in
    v = hp - l_in
    s = l_f - hp
    au = np.abs(u)
    rate = au / tau + (au + np.maximum(au, np.abs(v))) * inv_tau_hp
    s_lo = np.minimum(u, 0.0) - np.maximum(np.maximum(v, u), 0.0)
    s_hi = np.maximum(u, 0.0) - np.minimum(np.minimum(v, u), 0.0)
    c_min = np.minimum(c_on, c_off)
    blind = release > t1
    with np.errstate(divide="ignore", invalid="ignore"):
        gap_free = np.minimum(ref + c_on - s, s - (ref - c_off))
        t_free = t1 + SAFETY * gap_free / rate
        t_blind = release + SAFETY * c_min / rate
    never_free = (s_lo > ref - c_off) & (s_hi < ref + c_on)
    never_blind = (s_hi - s_lo) < c_min
    out = np.where(blind, np.where(never_blind, np.inf, t_blind), np.where(never_free, np.inf, t_free))
    out = np.where(rate > 0, out, np.inf)
    return np.where(saturated, np.inf, out)


def init_state(e0_w_m2: np.ndarray, t0: float, params: PixelParams, consts: PixelConstants) -> PixelState:
    """A settled pixel array at time ``t0`` [s] under irradiance ``e0_w_m2`` (H, W) [W/m²].

    Filters settled (l_f = l, b = l_f, s = 0), references at s, no pixel blind, first noise
    event of each pixel drawn (draw 0 of its stream) at t0 + Exp(1)/rate. Times must be ≥ 0.
    """
    n = params.n_pixels
    if not t0 >= 0:
        raise ValueError(f"start time must be >= 0 s, got {t0}")
    c, sat = clipped_irradiance(e0_w_m2, params)
    if c.size != n:
        raise ValueError(f"irradiance has {c.size} pixels, the sensor {params.width}x{params.height}")
    st = PixelState(float(t0), c.copy(), np.zeros(n), np.full(n, np.inf), _aligned_records(n))
    cur = current_of(c, params)
    st.l_in[:] = np.log(cur)
    st.l_f[:] = st.l_in
    st.hp[:] = st.l_in
    st.ref[:] = 0.0
    st.release[:] = -np.inf
    st.c_on[:] = consts.threshold_on
    st.c_off[:] = consts.threshold_off
    st.hot[:] = consts.hot_rate
    rate, _ = noise_rates(cur, sat, consts.hot_rate, params)
    st.rate[:] = rate
    pix = np.arange(n, dtype=np.uint64)
    u = uniform(consts.key, pix, np.zeros(n, dtype=np.uint64))
    st.ctr[:] = 1.0
    with np.errstate(divide="ignore"):
        st.t_noise[:] = np.where(rate > 0, t0 + (-np.log(u)) / rate, np.inf)
    st.t_last[:] = t0
    st.record[:, RAW_SLOT] = np.asarray(e0_w_m2, dtype=np.float32).reshape(-1)
    st.t_due[:] = st.t_noise
    return st
