"""Plain numpy reference of one pixel-array time step (every pixel, every step; clarity over speed).

The compiled fast path (:mod:`sunsim.events.fast`) implements the same arithmetic pixel by pixel
and is tested against this module. One step [t0, t1] (see :mod:`sunsim.events.pixel` for the
signal chain):

1. new input: clipped irradiance, photocurrent, l = ln I, noise rate, τ(I);
2. noise clock: a pending noise time is rescaled to the new rate (t0 + (t − t0)·r_old/r_new:
   time-rescaling keeps a Poisson process exact under piecewise-constant rates);
3. filters: l_f and the high-pass baseline b integrated exactly for an input linear in time
   (:func:`~sunsim.events.pixel.cascade_step`);
4. change detector, for the pixels that can have an event in the step (released in it, a noise
   time in it, or s beyond a threshold at its end), repeated while events remain: a pixel that becomes available at
   t_c (step start or release from refractory) first replaces a noise time that fell while it
   was blind (t_noise < t_c) by a fresh one, then takes the earlier of its next threshold
   crossing (s linear between the step ends) and its next noise event, emits it, and goes blind
   for the refractory period (ref = s at release).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sunsim.events.biases import PixelParams
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.events.noise import PixelConstants, noise_rates
from sunsim.events.pixel import (
    RECORD_FIELDS,
    ModelConstants,
    PixelState,
    cascade_step,
    clipped_irradiance,
    current_of,
    safe_time,
)
from sunsim.events.rng import uniform


@dataclass(frozen=True)
class StepStats:
    """What one step did, for the step-size policy and for reports."""

    n_signal: int
    """Threshold-crossing events."""
    n_noise: int
    """Noise events (leak, shot, hot pixels)."""
    ds_fire: float
    """Largest change of s [ln] over the step among pixels that emitted signal events."""
    t_safe: float
    """Earliest time [s] any pixel could cross a threshold if the input stayed as it is."""
    pixels_updated: int
    """Pixels whose state was advanced in this step."""


def max_relative_change(e1_w_m2: np.ndarray, state: PixelState, params: PixelParams) -> float:
    """Largest |ΔI|/min(I0, I1) = e^|Δ ln I| − 1 between the held input and ``e1_w_m2`` (float32 math).

    I = gain · (c + E_dark) with c the clipped irradiance, so the ratio is |Δc| / (min(c) + E_dark).
    """
    c1, _ = clipped_irradiance(e1_w_m2, params)
    ch = state.e_held
    d = np.abs(c1 - ch)
    den = np.minimum(c1, ch) + np.float32(params.dark_irradiance)
    return float(np.max(d / den)) if d.size else 0.0


def _draw_exp(key: np.uint64, pix: np.ndarray, ctr: np.ndarray) -> np.ndarray:
    u = uniform(key, pix.astype(np.uint64), ctr[pix])
    ctr[pix] += 1.0
    return -np.log(u)


def reference_step(state: PixelState, e1_w_m2: np.ndarray, t1: float, params: PixelParams, consts: PixelConstants) -> tuple[np.ndarray, StepStats]:
    """Advance ``state`` (in place) from ``state.t`` to ``t1`` [s] with irradiance ``e1_w_m2`` [W/m²] at t1.

    Returns the step's events (EVENT_DTYPE, sorted by time, then pixel, then emission order)
    and its :class:`StepStats`.
    """
    t0 = state.t
    dt = t1 - t0
    if not dt > 0:
        raise ValueError(f"time step must be positive, got t0={t0}, t1={t1}")
    # work on contiguous copies of the record columns (written back at the end)
    cols = state.record[:, : len(RECORD_FIELDS)].T.copy()
    l_in, l_f, hp, ref, rel, tn, r0, _, _, _, _, ctr = cols
    c1, sat1 = clipped_irradiance(e1_w_m2, params)
    cur1 = current_of(c1, params)
    l1 = np.log(cur1)
    rate1, p_on = noise_rates(cur1, sat1, consts.hot_rate, params)
    k = ModelConstants.of(params)
    tau = k.tau_a / cur1 + k.tau_b
    tau_hp = k.tau_hp
    key = consts.key

    # noise clock: rescale pending times to the new rate, start/stop it at saturation edges
    changed = rate1 != r0
    stop = changed & (rate1 == 0)
    tn[stop] = np.inf
    start = np.flatnonzero(changed & (r0 == 0) & (rate1 > 0))
    tn[start] = t0 + _draw_exp(key, start, ctr) / rate1[start]
    resc = changed & (r0 > 0) & (rate1 > 0) & (tn > t0)
    tn[resc] = t0 + (tn[resc] - t0) * (r0[resc] / rate1[resc])

    # filters
    lf1, hp1 = cascade_step(l_f, hp, l_in, l1, dt, tau, tau_hp, math.expm1(-dt / tau_hp))
    inv_dt = 1.0 / dt
    s0, s1 = l_f - hp, lf1 - hp1
    ds = s1 - s0

    # change detector
    c_on, c_off = consts.threshold_on, consts.threshold_off
    avail = ~sat1 & (rel < t1)
    tc = np.full(rel.shape, t0)
    late = avail & (rel > t0)
    tc[late] = rel[late]
    ref[late] = s0[late] + ds[late] * ((rel[late] - t0) * inv_dt)
    ref[~avail] = s1[~avail]
    out_pix, out_t, out_p = [], [], []
    fired_signal = np.zeros(rel.shape, dtype=bool)
    n_noise = 0
    # only pixels that can have an event this step enter the loop (the others: nothing happens)
    d_end = s1 - ref
    idx = np.flatnonzero(avail & (late | (tn <= t1) | (d_end >= c_on) | (d_end <= -c_off)))
    while idx.size:
        pend = idx[tn[idx] < tc[idx]]
        if pend.size:
            tn[pend] = tc[pend] + _draw_exp(key, pend, ctr) / rate1[pend]
        d1 = s1[idx] - ref[idx]
        on = d1 >= c_on[idx]
        off = d1 <= -c_off[idx]
        target = np.where(on, ref[idx] + c_on[idx], ref[idx] - c_off[idx])
        with np.errstate(divide="ignore", invalid="ignore"):
            t_sig = np.where(on | off, t0 + dt * ((target - s0[idx]) / ds[idx]), np.inf)
        t_sig = np.maximum(t_sig, tc[idx])
        t_nz = tn[idx]
        noise_first = t_nz <= t_sig
        t_e = np.where(noise_first, t_nz, t_sig)
        fire = t_e <= t1
        j, t_e, noise_first, on = idx[fire], t_e[fire], noise_first[fire], on[fire]
        if not j.size:
            break
        pol = on.copy()
        jn = j[noise_first]
        if jn.size:
            u = uniform(key, jn.astype(np.uint64), ctr[jn])
            ctr[jn] += 1.0
            pol[noise_first] = u < p_on[jn]
            tn[jn] = t_e[noise_first] + _draw_exp(key, jn, ctr) / rate1[jn]
            n_noise += jn.size
        fired_signal[j[~noise_first]] = True
        out_pix.append(j)
        out_t.append(np.floor(t_e * 1e6).astype(np.int64))
        out_p.append(pol)
        rel[j] = t_e + k.refractory
        cont = rel[j] < t1
        jc, jb = j[cont], j[~cont]
        tc[jc] = rel[jc]
        ref[jc] = s0[jc] + ds[jc] * ((rel[jc] - t0) * inv_dt)
        ref[jb] = s1[jb]
        idx = jc

    # commit
    cols[0], cols[1], cols[2], cols[6], cols[7] = l1, lf1, hp1, rate1, t1
    state.record[:, : len(RECORD_FIELDS)] = cols.T
    state.e_held[:] = c1
    state.t = float(t1)
    ts = safe_time(lf1, l1, hp1, ref, rel, c_on, c_off, tau, k.inv_tau_hp, sat1, t1)
    state.t_safe[:] = ts
    state.t_due[:] = np.where(rel > t1, rel, np.minimum(ts, tn))
    events = _pack(out_pix, out_t, out_p, params.width)
    stats = StepStats(
        n_signal=int(len(events) - n_noise),
        n_noise=int(n_noise),
        ds_fire=float(np.max(np.abs(ds[fired_signal]))) if fired_signal.any() else 0.0,
        t_safe=float(ts.min()) if ts.size else np.inf,
        pixels_updated=int(rel.size),
    )
    return events, stats


def _pack(pix: list[np.ndarray], t_us: list[np.ndarray], pol: list[np.ndarray], width: int) -> np.ndarray:
    if not pix:
        return np.zeros(0, dtype=EVENT_DTYPE)
    p = np.concatenate(pix)
    t = np.concatenate(t_us)
    order = np.lexsort((p, t))
    p, t = p[order], t[order]
    ev = np.empty(p.size, dtype=EVENT_DTYPE)
    ev["x"] = p % width
    ev["y"] = p // width
    ev["t"] = t
    ev["p"] = np.concatenate(pol)[order]
    return ev
