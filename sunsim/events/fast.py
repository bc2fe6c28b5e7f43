"""Compiled CPU fast path (numba): segment skipping plus lazy per-pixel updates.

Same model and arithmetic as :mod:`sunsim.events.reference`, but a step only touches what can
matter:

1. :func:`~sunsim.events.fast_check.check_segments` streams the new frame once against the held input (the only pass over
   every pixel; for ``static_tolerance == 0`` an exact compare of float32 bit patterns) and
   flags 64-pixel row segments whose input changed by more than ``static_tolerance``
   (relative; 0 = any change); it returns the largest relative change for the step policy;
2. :func:`process_step` visits flagged segments and segments with a *due* pixel
   (``t_due ≤ t1``: a noise event, the end of a refractory period, or a possible threshold
   crossing of a still-relaxing filter, see :func:`sunsim.events.pixel.safe_time`) and updates
   only the pixels whose own input changed or that are due. A pixel left alone keeps its state
   at ``t_last`` and is first advanced analytically (constant input: exact exponentials, no
   events possible by construction) when next touched.

Each visited segment is handled in three passes — a branch-free candidate pass that sets one bit
per candidate in a 64-bit mask (vectorised), the scalar updates of the candidates, visited from
the mask's set bits (:func:`~sunsim.events.intrinsics.lowest_bit`; a test of each of the 64
pixels mispredicted about twice per candidate), and branch-free minima of ``t_due``/``t_safe``
(taken on the int64 bit patterns: times are ≥ 0, and float min reductions do not vectorise in
numba).

Differences from the reference: float rounding only (exponentials composed over skipped steps
instead of step by step), so event times agree to ±1 µs and counts match except at exact ties;
with ``static_tolerance > 0`` input changes below the tolerance are additionally deferred until
they accumulate past it (an error ≤ tolerance in ln units); a pixel entering or leaving
saturation always takes its new input (deferring it would skip or delay the reset).

Per-pixel substeps (``sub_dlog``, ``sub_dt`` of :func:`process_step`): a frame-to-frame step
can be long (a millisecond) while a pixel on the sun's rim sees its input change by several
thresholds in it; that pixel alone is advanced in short substeps (the same arithmetic, its input
linear in ln I between the frames), so the timing bound of :mod:`sunsim.events.simulator`
holds per pixel, not per frame. With one substep the arithmetic is the reference's. Where the
a-priori bound of :func:`~sunsim.events.substeps.substep_end` would split a coarse substep, it is
still taken whole if its result proves that no threshold was reached inside it
(:func:`~sunsim.events.kernel_math.stays_inside`: both ends inside, the signal monotone).

Events are buffered in row-major pixel order and sorted by :func:`pack_sorted`. A pixel
emitting more than :data:`PIXEL_MAX` events in one step is reported as an error (the step
policy prevents it).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from sunsim.events.fast_check import SEG, check_segments, n_segments
from sunsim.events.kernel_math import EXPM1_FLOOR, band_halfwidth, coarse_end, expm1_neg, expm1_small, stays_inside
from sunsim.events.pixel import SAFETY
from sunsim.events.intrinsics import lowest_bit, prefetch
from sunsim.events.rng import uniform_scalar
from sunsim.events.substeps import substep_end

__all__ = ["EXPM1_FLOOR", "PIXEL_MAX", "PRM_FIELDS", "SEG", "check_segments", "chunk_bounds", "n_segments", "pack_sorted", "process_step", "segment_minima"]

PIXEL_MAX = 4096
"""Most events one pixel may emit in one step (the output buffer keeps this much headroom)."""

DEFER_SAFETY = 0.9
"""Deferral bands (:func:`process_step`) use this fraction of the provable no-event margin."""
DEFER_HORIZON = 1.0
"""Longest time [s] a deferral band holds; a pixel's own horizon is shorter when its high-pass
baseline is far from its input (the baseline's drift over the horizon may use at most a quarter
of the gap to the nearer threshold). The pixel is then visited and gets a new band."""

(L_IN, L_F, HP, REF, REL, TN, RATE, T_LAST, C_ON, C_OFF, HOT, CTR, RAW) = range(13)
"""Columns of the state record (:data:`sunsim.events.pixel.RECORD_FIELDS`)."""
PRM_FIELDS = ("gain", "dark", "esat32", "tau_a", "tau_b", "tau_hp", "inv_tau_hp", "leak_rate", "leak_slope", "shot_rate", "inv_shot_knee", "refractory")
"""Order of :class:`sunsim.events.pixel.ModelConstants` fields in the ``prm`` array."""
(P_GAIN, P_DARK, P_ESAT, P_TAU_A, P_TAU_B, P_TAU_HP, P_INV_TAU_HP, P_LEAK, P_LEAK_SLOPE, P_SHOT, P_INV_SHOTK, P_REFR) = range(12)
P_TAB = 12
"""Start of the noise-rate table (:func:`sunsim.events.noise.noise_table`) in ``prm``, after the scalars."""

_u01 = nb.njit(cache=True, nogil=True, error_model="numpy")(uniform_scalar)
_substep_end = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(substep_end)
_expm1_small = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(expm1_small)
_expm1_neg = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(expm1_neg)
_band_halfwidth = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(band_halfwidth)
_stays_inside = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(stays_inside)
_coarse_end = nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")(coarse_end)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _d_near(z, em1h, dt, tau, tau_h):
    """D of the high-pass term for τ near τ_h (|z| < 1): (E_h + 1)·expm1(z)/z·dt/(τ τ_h)."""
    phi = math.expm1(z) / z if z != 0.0 else 1.0
    return (em1h + 1.0) * phi * (dt / (tau * tau_h))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _exp_draw(key, pix, k):
    """An Exp(1) variate from draw k of pixel pix: −ln u."""
    return -math.log(_u01(key, pix, k))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _catch_up(lf, hp, l0, ch, gain, dark, tau_a, tau_b, tau_hp, dtc):
    """(l_f, b) after ``dtc`` [s] with the held input (constant ln I = l0)."""
    cur_h = np.float64(ch) * gain + dark
    # constant input: the ramp terms vanish whatever 1/dtc is, so 0 is passed (no division)
    return _cascade(lf, hp, l0, l0, dtc, 0.0, tau_a / cur_h + tau_b, tau_hp, _expm1_small(-dtc / tau_hp))


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _cascade(lf0, b0, x0, x1, dt, inv_dt, tau, tau_h, em1h):
    """Scalar twin of :func:`sunsim.events.pixel.cascade_step` (same branches and operation order)."""
    a = dt / tau
    em1 = _expm1_neg(a)
    lf1 = x1 + (x1 - x0) * (em1 * (tau * inv_dt)) + (lf0 - x0) * (em1 + 1.0)
    z = dt / tau_h - a
    if abs(z) < 1.0:
        d = _d_near(z, em1h, dt, tau, tau_h)
    else:
        d = (em1 - em1h) / (tau - tau_h)
    beta = (x1 - x0) * inv_dt
    b1 = x1 + (b0 - x0) * (em1h + 1.0) + beta * (tau + tau_h) * em1h + (lf0 - x0 + beta * tau) * tau * d
    return lf1, b1


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _band_ok(lf, hp, l_in, ref, con, coff, d, drift):
    """True if no input path inside [l_in − d, l_in + d] [ln] can make the pixel fire within the
    deferral horizon: the low-pass stays in the hull [lo, hi] of its state and the band, and the
    high-pass baseline moves by at most ``drift`` × its largest distance from that hull
    (``drift`` = horizon / τ_hp), so s = l_f − b keeps inside (ref − c_off, ref + c_on)."""
    lo = min(lf, l_in - d)
    hi = max(lf, l_in + d)
    dh = max(abs(lo - hp), abs(hi - hp)) * drift
    return (lo - (hp + dh) > ref - coff) & (hi - (hp - dh) < ref + con)  # both tested: no branch


@nb.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _safe(lf, l_in, hp, ref, rel, con, coff, tau, inv_tau_hp, sat, t1):
    """Scalar twin of :func:`sunsim.events.pixel.safe_time`."""
    if sat:
        return np.inf
    u = lf - l_in
    v = hp - l_in
    s = lf - hp
    au = abs(u)
    rate = au / tau + (au + max(au, abs(v))) * inv_tau_hp
    if not rate > 0:
        return np.inf
    s_lo = min(u, 0.0) - max(max(v, u), 0.0)
    s_hi = max(u, 0.0) - min(min(v, u), 0.0)
    if rel > t1:
        if (s_hi - s_lo) < min(con, coff):
            return np.inf
        return rel + SAFETY * min(con, coff) / rate
    if (s_lo > ref - coff) and (s_hi < ref + con):
        return np.inf
    return t1 + SAFETY * min(ref + con - s, s - (ref - coff)) / rate


@nb.njit(cache=True, nogil=True, error_model="numpy")
def process_step(e1, t0, t1, em1h, tol, edark, rec, e_held, t_due, t_safe, key, prm, width, height,
                 changed, seg_next, seg_safe, ox, oy, ot, op, n, seg_start, stats, sub_dlog, sub_dt,
                 e_lo, e_hi, e_prev, defer_dlog, seg_stop):
    """Advance every segment in [``seg_start``, ``seg_stop``) that needs it from t0 to t1;
    resumable: returns (n, segment, err). Calls on disjoint segment ranges touch disjoint state
    (every array is indexed by the segment's own pixels), so they may run on two threads.

    ``segment == seg_stop`` when the range is complete; otherwise fewer than
    ``SEG · PIXEL_MAX`` slots are left in the output buffers, which the caller empties before
    calling again from ``segment``. ``stats`` (float64[5]) accumulates signal events, noise
    events, ds_fire, pixels updated and substeps taken. In a flagged segment a pixel takes the new input only if
    its own change exceeds ``tol``; a pixel is updated when its input changed or it is due.

    Arguments: ``e1`` new irradiance (float32 [W/m²], flat); ``t0``, ``t1`` step ends [s];
    ``em1h`` = expm1(−(t1−t0)/τ_h); ``tol`` static tolerance (float32); ``edark`` dark
    irradiance (float32 [W/m²]); ``rec``, ``e_held``, ``t_due``, ``t_safe`` the
    :class:`~sunsim.events.pixel.PixelState` arrays; ``key`` noise key; ``prm`` the
    :data:`PRM_FIELDS` constants; ``changed``, ``seg_next``, ``seg_safe`` per-segment flags and
    minima [s]; ``ox``, ``oy``, ``ot`` [µs], ``op`` output buffers, ``n`` events already in them;
    ``sub_dlog`` [ln] and ``sub_dt`` [s] the per-pixel substep limits (``inf`` = one substep,
    the whole step, as the reference takes it): an updated pixel splits the step into
    ceil(|Δ ln I| / sub_dlog) equal substeps, and into at least ceil(dt / sub_dt) while its
    input changes or it may cross a threshold (``t_safe`` ≤ t1), its input ramping linearly in
    ln I over the step. Only the pixels that need them pay for short substeps, so the caller's
    steps (frames) can be long.

    Deferral bands (``defer_dlog`` > 0 and ``tol`` > 0): after each update a pixel gets a band
    [``e_lo``, ``e_hi``] [W/m²] of inputs under which it provably cannot fire for a horizon (at
    most :data:`DEFER_HORIZON`) — the low-pass hull of its state and the band, with the high-pass
    baseline's bounded drift, keeps s = l_f − b strictly between the thresholds
    (:func:`_band_ok`) — shrunk by :data:`DEFER_SAFETY`, at most ``defer_dlog`` [ln] wide on each
    side, never narrower than the static tolerance; the pixel is due again after the horizon. While
    its input stays in the band the pixel is not updated (work only where the light changes
    enough to matter); it is still visited when due (noise, end of refractory, relaxation) and
    then takes any input change beyond ``tol``. Its noise rates are those of its held input,
    within the band (≤ ``defer_dlog`` in ln I, a few % in rate). With ``defer_dlog`` > 0 a pixel that changed takes
    the step as a ramp from its input at the previous frame ``e_prev`` (its true value at t0, not
    the held one), so a deferred drift is not compressed into the last step (also when ``tol`` is
    0, as in a run's last step). With ``defer_dlog`` ≤ 0 the ramp starts at the held input, as
    the reference does.

    The pixel update and the segment passes are written out inline (no function taking arrays,
    no slices): numba reference-counts every array argument of a call, inlined or not, and every
    slice, with an atomic increment and decrement (~50 per visited segment with the passes as
    helpers).
    """
    nsx = (width + SEG - 1) // SEG
    cap = ox.size
    gain, dark, esat = prm[P_GAIN], prm[P_DARK], np.float32(prm[P_ESAT])
    tau_a, tau_b, tau_hp, inv_tau_hp = prm[P_TAU_A], prm[P_TAU_B], prm[P_TAU_HP], prm[P_INV_TAU_HP]
    leak, leak_slope, shot, inv_shotk, refr = prm[P_LEAK], prm[P_LEAK_SLOPE], prm[P_SHOT], prm[P_INV_SHOTK], prm[P_REFR]
    ntab = int(prm[P_TAB + 2])
    dt = t1 - t0
    csat = np.float64(esat) * gain + dark
    lsat = math.log(csat)
    esat_below = np.float32(np.float64(esat) * (1.0 - 2.0 ** -24))  # the float32 just below E_sat
    cmask = np.zeros(2, np.uint64)  # candidate masks (bit j: pixel j of the segment), this segment's and the next one's
    due_i = t_due.view(np.int64)
    safe_i = t_safe.view(np.int64)
    inf_i = np.int64(0x7FF0000000000000)
    next_i = seg_next.view(np.int64)
    safe_seg_i = seg_safe.view(np.int64)
    band = defer_dlog > 0.0 and tol > 0.0  # deferral bands (a static tolerance is on)
    ramp_prev = defer_dlog > 0.0  # ramps start at the previous frame (deferred inputs were not held)
    nt_step = int(math.ceil(dt / sub_dt)) if dt > sub_dt else 1  # substeps of sub_dt over the step
    rflat = rec.reshape(-1)  # the records flat, for prefetching their cache lines
    ncol = rec.shape[1]
    # segments: ``sg`` is visited now, ``nxt`` next and ``after`` then; indices are uint64 rather
    # than slices (no reference counts, see the docstring; no wrap-around test, so the loops
    # vectorise)
    cs = 0  # the slot of cmask holding this segment's candidates
    pre = -1  # the segment whose candidates were found ahead (in slot cs)
    after = -1  # the visited segment after the next one, once found
    sg = seg_start
    while sg < seg_stop and not changed[sg] and seg_next[sg] > t1:  # the first to visit: changed or due
        sg += 1
    while sg < seg_stop:
        if cap - n < SEG * PIXEL_MAX:
            return n, sg, 0
        y = sg // nsx
        x0 = (sg - y * nsx) * SEG
        b = y * width + x0
        w = min(SEG, width - x0)
        # the next two segments to visit (the next one known from the last search but at the start)
        nxt = after
        for k in range(0 if after <= sg else 1, 2):
            s = sg + 1 if k == 0 else nxt + 1
            while s < seg_stop and not changed[s] and seg_next[s] > t1:
                s += 1
            if k == 0:
                nxt = s
            else:
                after = min(s, seg_stop)
        # pass A (branch-free, vectorised): the candidate mask of this segment (unless found ahead)
        # and of the next one, whose records are then fetched while this one is updated (a miss
        # to memory per candidate otherwise: ~a quarter of the step's time)
        for k in range(0 if pre != sg else 1, 2 if nxt < seg_stop else 1):
            sa = sg if k == 0 else nxt
            ysa = sa // nsx
            xsa = (sa - ysa * nsx) * SEG
            ua = np.uint64(ysa * width + xsa)  # unsigned indices: no wrap-around test, the loops vectorise
            wa = min(SEG, width - xsa)
            m = np.uint64(0)
            if band:
                for j in range(wa):
                    ip = ua + np.uint64(j)
                    cn = min(e1[ip], esat)
                    hit = (cn < e_lo[ip]) | (cn > e_hi[ip]) | ((cn >= esat) != (e_held[ip] >= esat)) | (t_due[ip] <= t1)
                    m |= (np.uint64(1) if hit else np.uint64(0)) << np.uint64(j)
            elif changed[sa]:
                for j in range(wa):
                    ip = ua + np.uint64(j)
                    ch = e_held[ip]
                    cn = min(e1[ip], esat) + np.float32(0.0)
                    hit = (abs(cn - ch) > tol * (ch + edark)) | ((cn >= esat) != (ch >= esat)) | (t_due[ip] <= t1)
                    m |= (np.uint64(1) if hit else np.uint64(0)) << np.uint64(j)
            else:
                for j in range(wa):
                    m |= (np.uint64(1) if t_due[ua + np.uint64(j)] <= t1 else np.uint64(0)) << np.uint64(j)
            cmask[cs if k == 0 else 1 - cs] = m
            if k == 1:  # start loading the next segment's candidate records (first, middle and last
                # column: every cache line of a record), its t_safe and, with ramps from there, e_prev
                pre = nxt
                while m != 0:
                    q = (np.int64(ua) + lowest_bit(m)) * ncol
                    m &= m - np.uint64(1)
                    prefetch(rflat, q)
                    prefetch(rflat, q + ncol // 2)
                    prefetch(rflat, q + ncol - 1)
                for j in range(0, wa, 8):
                    prefetch(t_safe, ua + np.uint64(j))
                if ramp_prev:
                    for j in range(0, wa, 16):
                        prefetch(e_prev, ua + np.uint64(j))
        if after < seg_stop:  # and the inputs of the segment after it, for its pass A
            ysa = after // nsx
            ia = ysa * width + (after - ysa * nsx) * SEG
            for i in range(ia, min(ia + SEG, e1.size), 16):  # float32: 16 per 64-byte line
                prefetch(e1, i)
                prefetch(e_held, i)
                if band:
                    prefetch(e_lo, i)
                    prefetch(e_hi, i)
            for i in range(ia, min(ia + SEG, e1.size), 8):
                prefetch(t_due, i)
        # pass B: update the candidates
        full = changed[sg]
        mb = cmask[cs]
        while mb != 0:  # the candidates, in pixel order
            j = lowest_bit(mb)
            mb &= mb - np.uint64(1)
            p = b + j
            x = x0 + j
            ch = e_held[p]
            # the new input: a candidate takes it if it left its band (or, without bands, changed
            # beyond the tolerance), or, due, if it changed beyond the tolerance; else it keeps ch
            cn = min(e1[p], esat) + np.float32(0.0)  # folds -0.0 to +0.0
            satch = (cn >= esat) != (ch >= esat)  # saturation is never deferred
            big = (abs(cn - ch) > tol * (ch + edark)) | satch
            if band:
                moved = (cn < e_lo[p]) | (cn > e_hi[p]) | satch | big
            else:
                moved = full & big
            c1 = cn if moved else ch
            # ---- pixel update: state at t_last -> t0 (held input) -> t1 (input c1) ----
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
                lf, hp = _catch_up(lf, hp, l0, ch, gain, dark, tau_a, tau_b, tau_hp, t0 - tl)
                if ch >= esat or rel >= t0:
                    ref = lf - hp
            sat1 = c1 >= esat
            cur1 = np.float64(c1) * gain + dark
            l1 = l0 if c1 == ch else math.log(cur1)
            # per-pixel substeps: the input ramps linearly in ln of the unclipped irradiance
            # (clipped at saturation) over the step; a pixel takes ceil(|Δ ln| / sub_dlog)
            # equal substeps, and at least ceil(dt / sub_dt) while its input changes or it may
            # cross a threshold
            raw0 = rec[p, RAW]
            raw1 = np.float64(e1[p])
            xs = l0  # the ramp's start [ln]: the held input, or the previous frame's (bands)
            if c1 == ch:
                u0 = u1 = l0
                if sat1:
                    rec[p, RAW] = raw1
            else:
                if ramp_prev:
                    ep = e_prev[p]  # the held input's ln, unless the pixel moved on since
                    u0 = l0 if ep == ch else math.log(np.float64(ep) * gain + dark)
                    xs = min(u0, lsat)
                else:
                    u0 = math.log(raw0 * gain + dark) if raw0 > ch else l0
                u1 = math.log(raw1 * gain + dark) if sat1 else l1
                rec[p, RAW] = raw1
            nsub = 1
            dl = abs(u1 - u0)
            if dl > sub_dlog:
                nsub = min(int(math.ceil(dl / sub_dlog)), 100000)
            adapt = False  # fine substeps only around a possible crossing (sunsim.events.substeps)
            if dt > sub_dt and (c1 != ch or t_safe[p] <= t1):
                nt = nt_step
                if nt > nsub and u0 == xs and u1 == l1 and not sat1:
                    # no saturation on the ramp: coarse substeps (nsub, from sub_dlog), fine
                    # ones only where a crossing is possible; none at all if a first-order
                    # low-pass staying within the hull of its start and its input keeps
                    # s = l_f - b inside the thresholds for the whole step
                    lf_lo = min(lf, min(xs, l1))
                    lf_hi = max(lf, max(xs, l1))
                    adapt = not (rel <= t0 and tn > t1 and lf_lo - max(hp, lf_hi) > ref - c_off
                                 and lf_hi - min(hp, lf_lo) < ref + c_on)
                    nt = nsub
                nsub = max(nsub, nt)
            e1h = em1h if nsub == 1 else _expm1_small(-(dt / nsub) / tau_hp)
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
                whole = False  # the coarse substep taken whole after the fact (its result: lf_c, hp_c)
                if adapt:
                    x_c, cur_c = _coarse_end(kq1, nsub, l1, cur1, u0, u1)  # the coarse substep's end
                    tb = _substep_end(ta, tce, xa, curb, x_c, cur_c, beta, lf, hp, ref, rel, tn, c_on, c_off,
                                      tau_a, tau_b, inv_tau_hp, sub_dt)
                    start = ta == t0 + dt * (kq / nsub)
                    if tb < tce and start and rel <= ta and tn > tce:
                        # the bound could not rule out a crossing: take the coarse substep whole anyway if
                        # its result shows that none can have happened (kernel_math.stays_inside)
                        tau_c = tau_a / cur_c + tau_b
                        lf_c, hp_c = _cascade(lf, hp, xa, x_c, tce - ta, 1.0 / (tce - ta), tau_c, tau_hp, e1h)
                        if _stays_inside(lf, hp, xa, x_c, tce - ta, tau_c, lf_c, hp_c, ref, c_on, c_off, inv_tau_hp):
                            tb = tce
                            whole = True
                    if tb != tce or not start:  # not the whole coarse substep
                        e1hk = _expm1_small(-(tb - ta) / tau_hp)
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
                gi = min(max(int(math.floor(gj)), 0), ntab - 2)
                gf = 0.0 if gj <= 0.0 else (1.0 if gj >= ntab - 1 else gj - gi)
                ga = P_TAB + 3 + gi
                lk = prm[ga] + (prm[ga + 1] - prm[ga]) * gf
                other = prm[ga + ntab] + (prm[ga + ntab + 1] - prm[ga + ntab]) * gf + rec[p, HOT]
                r1 = 0.0 if satb else lk + other
                if r1 != r0:  # noise clock: stop, start or rescale
                    if r1 == 0.0:
                        tn = np.inf
                    elif r0 == 0.0:
                        tn = ta + _exp_draw(key, pix, kc) / r1
                        kc += np.uint64(1)
                    elif tn > ta:
                        tn = ta + (tn - ta) * (r0 / r1)
                    r0 = r1
                tau = tau_a / curb + tau_b
                if whole:  # the same numbers, computed above
                    lf1, hp1 = lf_c, hp_c
                else:
                    lf1, hp1 = _cascade(lf, hp, xa, xb, dtk, inv_dtk, tau, tau_hp, e1hk)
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
                            tn = tc + _exp_draw(key, pix, kc) / r1
                            kc += np.uint64(1)
                        d1 = s1 - ref
                        on = d1 >= c_on
                        t_sig = np.inf
                        if on:
                            t_sig = ta + dtk * ((ref + c_on - s0) / ds)
                        elif d1 <= -c_off:
                            t_sig = ta + dtk * ((ref - c_off - s0) / ds)
                        t_sig = max(t_sig, tc)
                        noise = tn <= t_sig
                        te = tn if noise else t_sig
                        if not te <= tb:
                            break
                        if noise:
                            pol = _u01(key, pix, kc) < (lk + 0.5 * other) / r1
                            tn = te + _exp_draw(key, pix, kc + np.uint64(1)) / r1
                            kc += np.uint64(2)
                            stats[1] += 1
                        else:
                            pol = on
                            fired_sig = True
                            stats[0] += 1
                        if n_pix >= PIXEL_MAX:
                            return n, sg, 1
                        ox[n] = x
                        oy[n] = y
                        ot[n] = math.floor(te * 1e6)
                        op[n] = 1 if pol else 0
                        n += 1
                        n_pix += 1
                        rel = te + refr
                        if rel < tb:
                            tc = rel
                            ref = s0 + ds * ((rel - ta) * inv_dtk)
                        else:
                            ref = s1
                            break
                    if fired_sig and abs(ds) > stats[2]:
                        stats[2] = abs(ds)
                lf = lf1
                hp = hp1
            stats[4] += nit
            ts = _safe(lf, l1, hp, ref, rel, c_on, c_off, tau, inv_tau_hp, sat1, t1)
            due = rel if rel > t1 else min(ts, tn)
            if band:
                lo = hi = c1  # no deferral: any change beyond the tolerance updates
                gap = min(ref + c_on - (lf - hp), (lf - hp) - (ref - c_off))
                if not sat1 and rel <= t1 and gap > 0.0:
                    # the horizon over which the high-pass baseline may use a quarter of the
                    # smaller gap to a threshold, then the widest symmetric band ±d [ln] around
                    # l1 (≤ defer_dlog) that keeps s strictly inside over it, in closed form
                    reach = max(abs(lf - hp), abs(l1 - hp)) + defer_dlog
                    horizon = min(DEFER_HORIZON, 0.25 * gap * tau_hp / reach)
                    drift = horizon * inv_tau_hp
                    d = min(defer_dlog, _band_halfwidth(lf, hp, l1, ref, c_on, c_off, drift)) * DEFER_SAFETY
                    if d > 0.0:
                        ed = math.exp(d)  # e^(l1 ± d) = cur1 · e^±d
                        hi = np.float32((cur1 * ed - dark) / gain)
                        lo = np.float32(max((cur1 / ed - dark) / gain, 0.0))
                        due = min(due, t1 + horizon)
                tol_band = tol * (c1 + edark)
                # saturation folded into the band (check_segments reads no held input): a
                # saturated pixel leaves it below E_sat, an unsaturated one at E_sat
                e_hi[p] = max(hi, c1 + tol_band) if sat1 else min(max(hi, c1 + tol_band), esat_below)
                e_lo[p] = esat if sat1 else min(lo, c1 - tol_band)
            rec[p, L_IN] = l1
            rec[p, L_F] = lf
            rec[p, HP] = hp
            rec[p, REF] = ref
            rec[p, REL] = rel
            rec[p, TN] = tn
            rec[p, RATE] = r0
            rec[p, T_LAST] = t1
            t_safe[p] = ts
            t_due[p] = due
            e_held[p] = c1
            rec[p, CTR] = np.float64(kc)
            stats[3] += 1
        # pass C (branch-free): segment minima on the int64 bit patterns (times >= 0)
        m_due = inf_i
        m_safe = inf_i
        uc = np.uint64(b)
        for j in range(w):
            v = due_i[uc + np.uint64(j)]
            m_due = v if v < m_due else m_due
            v = safe_i[uc + np.uint64(j)]
            m_safe = v if v < m_safe else m_safe
        next_i[sg] = m_due
        safe_seg_i[sg] = m_safe
        cs = 1 - cs
        sg = nxt
    return n, seg_stop, 0


@nb.njit(cache=True, error_model="numpy")  # holds the GIL: ~20 µs, less than waiting to take it back
def chunk_bounds(changed, seg_next, t1, chunks, min_work):
    """Segment bounds [0, …, n] (int64) cutting the segments to visit at ``t1`` [s] (``changed``,
    or ``seg_next`` ≤ t1) into at most ``chunks`` runs of equal numbers to visit, each at least
    ``min_work`` // 2 of them; empty when fewer than ``min_work`` are to be visited."""
    n = changed.size
    total = 0
    for sg in range(n):
        total += changed[sg] | (seg_next[sg] <= t1)
    if total < min_work:
        return np.empty(0, np.int64)
    k = min(chunks, total // max(min_work // 2, 1))
    bounds = np.empty(k + 1, np.int64)
    bounds[0] = 0
    bounds[k] = n
    c = 0
    j = 1
    for sg in range(n):
        c += changed[sg] | (seg_next[sg] <= t1)
        while j < k and c >= (total * j) // k:  # run j − 1 holds its share: it ends here
            bounds[j] = sg + 1
            j += 1
    return bounds


@nb.njit(cache=True, nogil=True, error_model="numpy")
def segment_minima(values, width, height, out):
    """Per-segment minimum of a flat per-pixel array (in place into ``out``)."""
    nsx = (width + SEG - 1) // SEG
    out[:] = np.inf
    for y in range(height):
        for x in range(width):
            sg = y * nsx + x // SEG
            v = values[y * width + x]
            if v < out[sg]:
                out[sg] = v


@nb.njit(cache=True, nogil=True, error_model="numpy")
def pack_sorted(ox, oy, ot, op, n, out):
    """Fill the EVENT_DTYPE array ``out`` (length n) with the buffered events sorted by time.

    Stable counting sort on the µs timestamps (the buffers are in row-major pixel order, so the
    result is ordered by time, then pixel, then emission order, like the reference).
    """
    if n == 0:
        return
    t_lo = ot[0]
    t_hi = ot[0]
    for i in range(n):
        t_lo = min(t_lo, ot[i])
        t_hi = max(t_hi, ot[i])
    span = t_hi - t_lo + 1
    if span > 8 * n + 1024:  # sparse times: a comparison sort is cheaper
        order = np.argsort(ot[:n], kind="mergesort")
    else:
        count = np.zeros(span + 1, np.int64)
        for i in range(n):
            count[ot[i] - t_lo + 1] += 1
        for k in range(span):
            count[k + 1] += count[k]
        order = np.empty(n, np.int64)
        for i in range(n):
            k = ot[i] - t_lo
            order[count[k]] = i
            count[k] += 1
    for k in range(n):
        i = order[k]
        out[k].x = ox[i]
        out[k].y = oy[i]
        out[k].t = ot[i]
        out[k].p = op[i]
