"""One pixel's update as plain Python, compiled for the CPU (numba.njit) and the GPU (numba.cuda).

The arithmetic is that of the pixel update inside :func:`sunsim.events.fast.process_step` (same
branches, same operation order, same counter-based random draws of :mod:`sunsim.events.rng`):
catch-up under the held input, the ln-I ramp, per-pixel substeps, the exact cascade of the two
filters, threshold crossings and noise events, refractory, the next due time and the deferral
band. Nothing here is decorated: :func:`compile_update` takes a decorator (``numba.njit`` for
the CPU, ``numba.cuda.jit(device=True)`` for the GPU) and compiles every function of this module
with it, so both targets run one Python source. Functions see each other through the closure of
:func:`compile_update` (numba freezes closure variables like globals), not through module globals.

Only scalars and numeric arrays cross the interface (no Python objects), and an event is written
by the ``emit`` function the caller supplies (the CPU appends to a buffer; the GPU reserves a slot
with an atomic counter), so the update itself is target-free.

:func:`sunsim.events.fast.process_step` keeps its own inline copy of this update today (written
out inline for speed); tests/events/test_events_gpu.py checks, event for event, that the two
agree (and fails when one changes without the other).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import SimpleNamespace

import numpy as np

from sunsim.events.kernel_math import band_halfwidth, coarse_end, expm1_neg, expm1_small, stays_inside
from sunsim.events.pixel import SAFETY
from sunsim.events.rng import uniform_scalar
from sunsim.events.substeps import substep_end

PIXEL_MAX = 4096
"""Most events one pixel may emit in one step (as :data:`sunsim.events.fast.PIXEL_MAX`)."""
DEFER_SAFETY = 0.9
"""Deferral bands use this fraction of the provable no-event margin (as in :mod:`sunsim.events.fast`)."""
DEFER_HORIZON = 1.0
"""Longest time [s] a deferral band holds (as in :mod:`sunsim.events.fast`)."""

(L_IN, L_F, HP, REF, REL, TN, RATE, T_LAST, C_ON, C_OFF, HOT, CTR, RAW) = range(13)
"""Columns of the state record (:data:`sunsim.events.pixel.RECORD_FIELDS`, then the raw slot)."""
(P_GAIN, P_DARK, P_ESAT, P_TAU_A, P_TAU_B, P_TAU_HP, P_INV_TAU_HP, P_LEAK, P_LEAK_SLOPE, P_SHOT, P_INV_SHOTK, P_REFR) = range(12)
P_TAB = 12
"""Start of the noise-rate table (:func:`sunsim.events.noise.noise_table`) in ``prm``, after the scalars."""
"""Positions in the ``prm`` array (:data:`sunsim.events.fast.PRM_FIELDS`)."""

Jit = Callable[[Callable, bool], Callable]
"""A compiler: ``jit(python_function, inline)`` → a callable for the target."""


def compile_update(jit: Jit, emit: Callable) -> SimpleNamespace:
    """Compile the pixel arithmetic with ``jit``; ``emit`` (already compiled for the target) writes events.

    ``emit(ox, oy, ot, op, oq, cnt, n, x, y, t_us, pol, pix, k) -> n`` stores event ``k`` of
    pixel ``pix`` at ``(x, y)``, time ``t_us`` [µs], polarity ``pol`` (0/1); ``n`` is the
    caller's running count (returned advanced). Returns a namespace with ``u01``, ``d_near``,
    ``exp_draw``, ``cascade``, ``catch_up``, ``safe`` and ``update``.
    """
    def fmin(a, b):
        """min(a, b) as Python evaluates it (a unless b < a); numba's builtin takes ``*args``,
        which the CUDA target of numba 0.68 cannot compile."""
        return b if b < a else a

    def fmax(a, b):
        """max(a, b) as Python evaluates it (a unless b > a)."""
        return b if b > a else a

    mn = jit(fmin, True)
    mx = jit(fmax, True)
    expm1_small_c = jit(expm1_small, True)
    expm1_neg_c = jit(expm1_neg, True)
    band_halfwidth_c = jit(band_halfwidth, True)
    stays_inside_c = jit(stays_inside, True)
    coarse_end_c = jit(coarse_end, True)
    u01 = jit(uniform_scalar, False)

    def d_near(z, em1h, dt, tau, tau_h):
        """D of the high-pass term for τ near τ_h (|z| < 1): (E_h + 1)·expm1(z)/z·dt/(τ τ_h)."""
        phi = math.expm1(z) / z if z != 0.0 else 1.0
        return (em1h + 1.0) * phi * (dt / (tau * tau_h))

    d_near_c = jit(d_near, False)

    def exp_draw(key, pix, k):
        """An Exp(1) variate from draw k of pixel pix: −ln u."""
        return -math.log(u01(key, pix, k))

    exp_draw_c = jit(exp_draw, False)

    def cascade(lf0, b0, x0, x1, dt, inv_dt, tau, tau_h, em1h):
        """Scalar twin of :func:`sunsim.events.pixel.cascade_step` (same branches and operation order)."""
        a = dt / tau
        em1 = expm1_neg_c(a)
        lf1 = x1 + (x1 - x0) * (em1 * (tau * inv_dt)) + (lf0 - x0) * (em1 + 1.0)
        z = dt / tau_h - a
        if abs(z) < 1.0:
            d = d_near_c(z, em1h, dt, tau, tau_h)
        else:
            d = (em1 - em1h) / (tau - tau_h)
        beta = (x1 - x0) * inv_dt
        b1 = x1 + (b0 - x0) * (em1h + 1.0) + beta * (tau + tau_h) * em1h + (lf0 - x0 + beta * tau) * tau * d
        return lf1, b1

    cascade_c = jit(cascade, True)

    def catch_up(lf, hp, l0, ch, gain, dark, tau_a, tau_b, tau_hp, dtc):
        """(l_f, b) after ``dtc`` [s] with the held input (constant ln I = l0)."""
        cur_h = np.float64(ch) * gain + dark
        # constant input: the ramp terms vanish whatever 1/dtc is, so 0 is passed (no division)
        return cascade_c(lf, hp, l0, l0, dtc, 0.0, tau_a / cur_h + tau_b, tau_hp, expm1_small_c(-dtc / tau_hp))

    catch_up_c = jit(catch_up, False)

    def safe(lf, l_in, hp, ref, rel, con, coff, tau, inv_tau_hp, sat, t1):
        """Scalar twin of :func:`sunsim.events.pixel.safe_time`."""
        if sat:
            return np.inf
        u = lf - l_in
        v = hp - l_in
        s = lf - hp
        au = abs(u)
        rate = au / tau + (au + mx(au, abs(v))) * inv_tau_hp
        if not rate > 0:
            return np.inf
        s_lo = mn(u, 0.0) - mx(mx(v, u), 0.0)
        s_hi = mx(u, 0.0) - mn(mn(v, u), 0.0)
        if rel > t1:
            if (s_hi - s_lo) < mn(con, coff):
                return np.inf
            return rel + SAFETY * mn(con, coff) / rate
        if (s_lo > ref - coff) and (s_hi < ref + con):
            return np.inf
        return t1 + SAFETY * mn(ref + con - s, s - (ref - coff)) / rate

    safe_c = jit(safe, True)
    substep_end_c = jit(substep_end, True)

    def update(p, x, y, c1, ch, raw1, prev1, safe_p, t0, t1, em1h, tol, edark, rec, key, prm, csat, lsat,
               sub_dlog, sub_dt, band, ramp_prev, defer_dlog, ox, oy, ot, op, oq, cnt, n):
        """Advance pixel ``p`` at (x, y) from its record's t_last to ``t1`` with new clipped input ``c1``.

        ``ch`` held input, ``raw1`` unclipped new irradiance, ``prev1`` the previous frame's
        irradiance (ramp start with bands) [W/m²]; ``safe_p`` its t_safe [s]; the rest as in
        :func:`sunsim.events.fast.process_step`. Writes the record's state columns and the events
        (through ``emit``). Returns ``(n, err, t_safe, t_due, e_lo, e_hi, n_signal, n_noise,
        ds_fire, substeps)``; err = 1 if the pixel emitted more than :data:`PIXEL_MAX` events (the
        record is then left partly written, as the CPU kernel leaves it before raising).
        """
        gain = prm[P_GAIN]
        dark = prm[P_DARK]
        esat = np.float32(prm[P_ESAT])
        tau_a = prm[P_TAU_A]
        tau_b = prm[P_TAU_B]
        tau_hp = prm[P_TAU_HP]
        inv_tau_hp = prm[P_INV_TAU_HP]
        leak = prm[P_LEAK]
        ntab = int(prm[P_TAB + 2])
        leak_slope = prm[P_LEAK_SLOPE]
        shot = prm[P_SHOT]
        inv_shotk = prm[P_INV_SHOTK]
        refr = prm[P_REFR]
        dt = t1 - t0
        n_sig = 0
        n_noise = 0
        ds_fire = 0.0
        # ---- state at t_last -> t0 (held input) -> t1 (input c1) ----
        l0 = rec[p, L_IN]
        lf = rec[p, L_F]
        hp = rec[p, HP]
        ref = rec[p, REF]
        rel = rec[p, REL]
        tn = rec[p, TN]
        r0 = rec[p, RATE]
        tl = rec[p, T_LAST]
        c_on = rec[p, C_ON]
        c_off = rec[p, C_OFF]
        pix = np.uint64(p)
        kc = np.uint64(rec[p, CTR])
        if tl < t0:  # catch up with the held input: no events possible (it was not due)
            lf, hp = catch_up_c(lf, hp, l0, ch, gain, dark, tau_a, tau_b, tau_hp, t0 - tl)
            if ch >= esat or rel >= t0:
                ref = lf - hp
        sat1 = c1 >= esat
        cur1 = np.float64(c1) * gain + dark
        l1 = l0 if c1 == ch else math.log(cur1)
        # per-pixel substeps on the ln-I ramp of the unclipped irradiance (clipped at saturation)
        raw0 = rec[p, RAW]
        xs = l0  # the ramp's start [ln]: the held input, or the previous frame's (bands)
        if c1 == ch:
            u0 = u1 = l0
            if sat1:
                rec[p, RAW] = raw1
        else:
            if ramp_prev:
                u0 = l0 if prev1 == ch else math.log(prev1 * gain + dark)  # the held input's ln, unless it moved on
                xs = mn(u0, lsat)
            else:
                u0 = math.log(raw0 * gain + dark) if raw0 > ch else l0
            u1 = math.log(raw1 * gain + dark) if sat1 else l1
            rec[p, RAW] = raw1
        nsub = 1
        dl = abs(u1 - u0)
        if dl > sub_dlog:
            nsub = mn(int(math.ceil(dl / sub_dlog)), 100000)
        adapt = False  # fine substeps only around a possible crossing (sunsim.events.substeps)
        if dt > sub_dt and (c1 != ch or safe_p <= t1):
            nt = int(math.ceil(dt / sub_dt))
            if nt > nsub and u0 == xs and u1 == l1 and not sat1:
                # no saturation on the ramp: coarse substeps (nsub, from sub_dlog), fine ones only
                # where a crossing is possible; none at all if a first-order low-pass staying within
                # the hull of its start and its input keeps s = l_f - b inside the thresholds
                lf_lo = mn(lf, mn(xs, l1))
                lf_hi = mx(lf, mx(xs, l1))
                adapt = not (rel <= t0 and tn > t1 and lf_lo - mx(hp, lf_hi) > ref - c_off
                             and lf_hi - mn(hp, lf_lo) < ref + c_on)
                nt = nsub
            nsub = mx(nsub, nt)
        e1h = em1h if nsub == 1 else expm1_small_c(-(dt / nsub) / tau_hp)
        beta = abs(u1 - u0) / dt if adapt else 0.0  # the ramp's slope [ln/s] (read by the adaptive substeps only)
        tb = t0
        xb = xs
        curb = math.exp(xs) if adapt else 0.0
        tau = 0.0
        kq = 0
        nit = 0
        lf_c = hp_c = cur_c = x_c = 0.0
        while tb < t1:
            nit += 1
            ta = tb
            xa = xb
            kq1 = kq + 1
            tce = t1 if kq1 == nsub else t0 + dt * (kq1 / nsub)  # the coarse substep's end
            tb = tce
            e1hk = e1h
            whole = False  # the coarse substep taken whole after the fact (as in sunsim.events.fast)
            if adapt:
                x_c, cur_c = coarse_end_c(kq1, nsub, l1, cur1, u0, u1)  # the coarse substep's end
                tb = substep_end_c(ta, tce, xa, curb, x_c, cur_c, beta, lf, hp, ref, rel, tn, c_on, c_off,
                                   tau_a, tau_b, inv_tau_hp, sub_dt)
                start = ta == t0 + dt * (kq / nsub)
                if tb < tce and start and rel <= ta and tn > tce:
                    # the bound could not rule out a crossing: take the coarse substep whole anyway if
                    # its result shows that none can have happened (kernel_math.stays_inside)
                    tau_c = tau_a / cur_c + tau_b
                    lf_c, hp_c = cascade_c(lf, hp, xa, x_c, tce - ta, 1.0 / (tce - ta), tau_c, tau_hp, e1h)
                    if stays_inside_c(lf, hp, xa, x_c, tce - ta, tau_c, lf_c, hp_c, ref, c_on, c_off, inv_tau_hp):
                        tb = tce
                        whole = True
                if tb != tce or not start:  # not the whole coarse substep
                    e1hk = expm1_small_c(-(tb - ta) / tau_hp)
            if tb == t1:
                xb, curb, satb = l1, cur1, sat1
            else:
                g = kq1 / nsub if tb == tce else (tb - t0) / dt
                ub = u0 + (u1 - u0) * g
                satb = ub >= lsat
                xb = lsat if satb else ub
                curb = cur_c if adapt and tb == tce else (csat if satb else math.exp(xb))  # coarse_end's, when it ends there
            if tb == tce:
                kq = kq1
            dtk = tb - ta
            inv_dtk = 1.0 / dtk
            # noise rates [Hz] from the table after the PRM_FIELDS (sunsim.events.noise.noise_table,
            # linear in ln I; lk = r_on - r_off, other = 2 r_off + hot)
            gj = (xb - prm[P_TAB]) * prm[P_TAB + 1]
            gi = mn(mx(int(math.floor(gj)), 0), ntab - 2)
            gf = 0.0 if gj <= 0.0 else (1.0 if gj >= ntab - 1 else gj - gi)
            ga = P_TAB + 3 + gi
            lk = prm[ga] + (prm[ga + 1] - prm[ga]) * gf
            other = prm[ga + ntab] + (prm[ga + ntab + 1] - prm[ga + ntab]) * gf + rec[p, HOT]
            r1 = 0.0 if satb else lk + other
            if r1 != r0:  # noise clock: stop, start or rescale
                if r1 == 0.0:
                    tn = np.inf
                elif r0 == 0.0:
                    tn = ta + exp_draw_c(key, pix, kc) / r1
                    kc += np.uint64(1)
                elif tn > ta:
                    tn = ta + (tn - ta) * (r0 / r1)
                r0 = r1
            tau = tau_a / curb + tau_b
            if whole:  # the same numbers, computed above
                lf1, hp1 = lf_c, hp_c
            else:
                lf1, hp1 = cascade_c(lf, hp, xa, xb, dtk, inv_dtk, tau, tau_hp, e1hk)
            s0 = lf - hp
            s1 = lf1 - hp1
            ds = s1 - s0
            if satb or not rel < tb:  # saturated or blind all substep: held in reset
                ref = s1
            elif rel <= ta and tn > tb and -c_off < s1 - ref < c_on:
                pass  # available all substep, no crossing, no noise event
            else:
                tc = ta
                if rel > ta:  # released in this substep
                    tc = rel
                    ref = s0 + ds * ((rel - ta) * inv_dtk)
                n_pix = 0
                fired_sig = False
                while True:
                    if tn < tc:  # the noise time fell while blind: draw anew
                        tn = tc + exp_draw_c(key, pix, kc) / r1
                        kc += np.uint64(1)
                    d1 = s1 - ref
                    on = d1 >= c_on
                    t_sig = np.inf
                    if on:
                        t_sig = ta + dtk * ((ref + c_on - s0) / ds)
                    elif d1 <= -c_off:
                        t_sig = ta + dtk * ((ref - c_off - s0) / ds)
                    t_sig = mx(t_sig, tc)
                    noise = tn <= t_sig
                    te = tn if noise else t_sig
                    if not te <= tb:
                        break
                    if noise:
                        pol = u01(key, pix, kc) < (lk + 0.5 * other) / r1
                        tn = te + exp_draw_c(key, pix, kc + np.uint64(1)) / r1
                        kc += np.uint64(2)
                        n_noise += 1
                    else:
                        pol = on
                        fired_sig = True
                        n_sig += 1
                    if n_pix >= PIXEL_MAX:
                        return n, 1, safe_p, t1, c1, c1, n_sig, n_noise, ds_fire, nit
                    n = emit(ox, oy, ot, op, oq, cnt, n, x, y, math.floor(te * 1e6), 1 if pol else 0, p, n_pix)
                    n_pix += 1
                    rel = te + refr
                    if rel < tb:
                        tc = rel
                        ref = s0 + ds * ((rel - ta) * inv_dtk)
                    else:
                        ref = s1
                        break
                if fired_sig and abs(ds) > ds_fire:
                    ds_fire = abs(ds)
            lf = lf1
            hp = hp1
        ts = safe_c(lf, l1, hp, ref, rel, c_on, c_off, tau, inv_tau_hp, sat1, t1)
        due = rel if rel > t1 else mn(ts, tn)
        e_lo = c1
        e_hi = c1
        if band:
            lo = hi = c1  # no deferral: any change beyond the tolerance updates
            gap = mn(ref + c_on - (lf - hp), (lf - hp) - (ref - c_off))
            if not sat1 and rel <= t1 and gap > 0.0:
                # the horizon over which the high-pass baseline may use a quarter of the smaller
                # gap to a threshold, then the widest symmetric band ±d [ln] around l1
                # (≤ defer_dlog) that keeps s strictly inside over it, in closed form
                reach = mx(abs(lf - hp), abs(l1 - hp)) + defer_dlog
                horizon = mn(DEFER_HORIZON, 0.25 * gap * tau_hp / reach)
                drift = horizon * inv_tau_hp
                d = mn(defer_dlog, band_halfwidth_c(lf, hp, l1, ref, c_on, c_off, drift)) * DEFER_SAFETY
                if d > 0.0:
                    ed = math.exp(d)  # e^(l1 ± d) = cur1 · e^±d
                    hi = np.float32((cur1 * ed - dark) / gain)
                    lo = np.float32(mx((cur1 / ed - dark) / gain, 0.0))
                    due = mn(due, t1 + horizon)
            tol_band = tol * (c1 + edark)
            # saturation folded into the band (as in sunsim.events.fast.process_step)
            e_hi = mx(hi, c1 + tol_band) if sat1 else mn(mx(hi, c1 + tol_band), np.float32(np.float64(esat) * (1.0 - 2.0 ** -24)))
            e_lo = esat if sat1 else mn(lo, c1 - tol_band)
        rec[p, L_IN] = l1
        rec[p, L_F] = lf
        rec[p, HP] = hp
        rec[p, REF] = ref
        rec[p, REL] = rel
        rec[p, TN] = tn
        rec[p, RATE] = r0
        rec[p, T_LAST] = t1
        rec[p, CTR] = np.float64(kc)
        return n, 0, ts, due, e_lo, e_hi, n_sig, n_noise, ds_fire, nit

    return SimpleNamespace(mn=mn, mx=mx, u01=u01, d_near=d_near_c, exp_draw=exp_draw_c, cascade=cascade_c, catch_up=catch_up_c,
                           safe=safe_c, update=jit(update, False))
