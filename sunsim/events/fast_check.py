"""Change detection of the fast path: which 64-pixel row segments saw a new input (numba).

The only pass over every pixel of a step. For ``static_tolerance == 0`` it compares float32 bit
patterns (exact, vectorised); otherwise it sums max(|Δc| − tol·(c_held + E_dark), 0) per segment.
The largest relative change, needed by the step policy, is evaluated only in flagged segments.
Inner loops run over slices of constant length: numba then knows the index is non-negative
and LLVM vectorises them (with a runtime-offset index it did not, at half the speed).
"""

from __future__ import annotations

import numba as nb
import numpy as np

SEG = 64
"""Segment length [px]: the unit of change detection and scheduling (64 float32 = 256 bytes)."""


def n_segments(width: int, height: int) -> int:
    """Number of row segments of a width × height array."""
    return height * ((width + SEG - 1) // SEG)


@nb.njit(cache=True, nogil=True, inline="always")
def _largest(buf, n):
    """The largest of the non-negative float32 ``buf[:n]``, taken on their uint32 bit patterns
    (which order like the values; vectorised, where a float maximum is not without fastmath)."""
    bits = buf.view(np.uint32)
    m = np.uint32(0)
    for j in range(n):
        m = max(m, bits[j])
    bits[0] = m
    return buf[0]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _segment_ratio(e1, e_held, esat, edark, tol, i0, i1, buf):
    """Largest |Δc|/(min(c) + E_dark) over pixels i0..i1−1 changed beyond tol (float32).

    Vectorised: ratios go to ``buf`` (float32[SEG]) and their maximum is taken on the uint32 bit
    patterns (the ratios are ≥ 0, so the bits order like the values). Inlined into the
    ``fastmath`` passes :func:`_flag_exact` and :func:`_flag_tol`, its division may come out 1 ulp
    from IEEE float32 (8 of 60 random frames; the band pass, :func:`_flag_band`, is exact). The
    ratio only steers the step length; making these passes exact too would move the steps of
    runs without bands, and with them the recorded checksums, so it is left for a re-recording.
    """
    n = i1 - i0
    ve = e1[i0:i1]
    vh = e_held[i0:i1]
    zero = np.float32(0.0)
    for j in range(n):
        c1 = min(ve[j], esat)
        ch = vh[j]
        d = abs(c1 - ch)
        r = d / (min(c1, ch) + edark)
        buf[j] = r if (d > tol * (ch + edark)) | ((c1 >= esat) != (ch >= esat)) else zero
    return _largest(buf, n)


@nb.njit(cache=True, nogil=True, fastmath=True)
def _flag_exact(e1, e_held, esat_bits, esat, edark, width, height, changed, ratio):
    """Flag segments where min(E, E_sat) differs from the held value in any bit; True if E may be bad.

    For non-negative floats the uint32 bit pattern orders like the value, so min and equality
    work on the bits (vectorised). Returns True if the largest pattern exceeds +inf's (a NaN, a
    negative number or −0.0; a −0.0 pixel is then merely re-flagged every step). ``ratio[0]``
    receives the largest relative change, computed in flagged segments while in cache.
    """
    a = e1.view(np.uint32)
    h = e_held.view(np.uint32)
    nanbits = np.uint32(0x7F800000)
    nsx = (width + SEG - 1) // SEG
    full = width // SEG
    top = np.uint32(0)
    zero = np.float32(0.0)
    buf = np.empty(SEG, np.float32)
    for y in range(height):
        row = y * width
        for sx in range(nsx):
            b = row + sx * SEG
            acc = np.uint32(0)
            if sx < full:
                va = a[b:b + SEG]  # slices: a provably non-negative index keeps the loop vectorised
                vh = h[b:b + SEG]
                for j in range(SEG):
                    v = va[j]
                    top = max(top, v)
                    acc |= min(v, esat_bits) ^ vh[j]
            else:
                for i in range(b, row + width):
                    v = a[i]
                    top = max(top, v)
                    acc |= min(v, esat_bits) ^ h[i]
            changed[y * nsx + sx] = acc != 0
            if acc != 0:
                ratio[0] = max(ratio[0], _segment_ratio(e1, e_held, esat, edark, zero, b, min(b + SEG, row + width), buf))
    return top > nanbits


@nb.njit(cache=True, nogil=True)
def _bad_input(e1):
    """True if ``e1`` holds a NaN or a negative number (−0.0 is fine)."""
    for v in e1:
        if not v >= 0:
            return True
    return False


@nb.njit(cache=True, nogil=True, fastmath=True)
def _flag_tol(e1, e_held, esat, edark, tol, width, height, changed, ratio):
    """Flag segments where some |Δc| > tol·(c_held + E_dark): Σ max(|Δc| − tol·(…), 0) > 0 (exact),
    or where a pixel enters or leaves saturation (never deferred: it resets the pixel)."""
    nsx = (width + SEG - 1) // SEG
    full = width // SEG
    zero = np.float32(0.0)
    one = np.float32(1.0)
    buf = np.empty(SEG, np.float32)
    for y in range(height):
        row = y * width
        for sx in range(nsx):
            b = row + sx * SEG
            acc = zero
            if sx < full:
                ve = e1[b:b + SEG]
                vh = e_held[b:b + SEG]
                for j in range(SEG):
                    ch = vh[j]
                    c1 = min(ve[j], esat)
                    acc += max(abs(c1 - ch) - tol * (ch + edark), zero)
                    acc += one if (c1 >= esat) != (ch >= esat) else zero  # entering/leaving saturation
            else:
                for i in range(b, row + width):
                    ch = e_held[i]
                    c1 = min(e1[i], esat)
                    acc += max(abs(c1 - ch) - tol * (ch + edark), zero)
                    acc += one if (c1 >= esat) != (ch >= esat) else zero
            changed[y * nsx + sx] = acc > zero
            if acc > zero:
                ratio[0] = max(ratio[0], _segment_ratio(e1, e_held, esat, edark, tol, b, min(b + SEG, row + width), buf))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _segment_ratio_band(e1, e_lo, e_hi, e_prev, esat, edark, i0, i1, buf):
    """Largest |Δc|/(min(c) + E_dark) over pixels i0..i1−1 outside their deferral band, Δc taken
    from the previous frame ``e_prev`` (where these pixels' ramps start), not the held input.

    Branch-free and vectorised like :func:`_segment_ratio`: every pixel's ratio is computed, those
    inside their band (and any ratio that is not > 0: a NaN or −0.0 from a bad input, which the
    branchy maximum ignored too) go to ``buf`` (float32[SEG]) as 0, and the maximum is taken on the
    uint32 bit patterns of the non-negative results."""
    n = i1 - i0
    ve = e1[i0:i1]
    vlo = e_lo[i0:i1]
    vhi = e_hi[i0:i1]
    vp = e_prev[i0:i1]
    zero = np.float32(0.0)
    for j in range(n):
        c1 = min(ve[j], esat)
        cp = min(vp[j], esat)
        r = abs(c1 - cp) / (min(c1, cp) + edark)
        buf[j] = r if ((c1 < vlo[j]) | (c1 > vhi[j])) & (r > zero) else zero
    return _largest(buf, n)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _flag_band(e1, e_lo, e_hi, e_prev, esat, edark, width, y_lo, y_hi, changed, ratio, e_copy):
    """Flag segments where some clipped input leaves its pixel's deferral band [e_lo, e_hi]
    (a branch-free count per segment, vectorised over full segments; the bands hold saturation:
    a saturated pixel's starts at E_sat, an unsaturated one's ends below it, so entering or
    leaving saturation leaves the band, and the held input is not needed); ``ratio[0]`` receives the largest |Δc|/(min(c) + E_dark) of those pixels from the
    previous frame, computed in flagged segments while in cache. Rows [``y_lo``, ``y_hi``) only
    (two calls on disjoint rows may run on two threads). The frame is copied into ``e_copy`` on
    the way (the next step's previous frame, without a pass of its own). Compiled without
    ``fastmath``: the count is an integer (it vectorises without reassociation), and the ratio's
    vectorised division, inlined here, must stay IEEE-exact (under fastmath LLVM divided by an
    approximate reciprocal, 1 ulp off; tests/events/test_events_fast_math.py)."""
    nsx = (width + SEG - 1) // SEG
    full = width // SEG
    buf = np.empty(SEG, np.float32)
    for y in range(y_lo, y_hi):
        row = y * width
        for sx in range(nsx):
            b = row + sx * SEG
            acc = 0
            if sx < full:
                ve = e1[b:b + SEG]
                vlo = e_lo[b:b + SEG]
                vhi = e_hi[b:b + SEG]
                vc = e_copy[b:b + SEG]
                for j in range(SEG):
                    v = ve[j]
                    vc[j] = v
                    c1 = min(v, esat)
                    acc += (c1 < vlo[j]) | (c1 > vhi[j])
            else:
                for i in range(b, row + width):
                    e_copy[i] = e1[i]
                    c1 = min(e1[i], esat)
                    acc += (c1 < e_lo[i]) | (c1 > e_hi[i])
            changed[y * nsx + sx] = acc > 0
            if acc > 0:
                ratio[0] = max(ratio[0], _segment_ratio_band(e1, e_lo, e_hi, e_prev, esat, edark, b,
                                                             min(b + SEG, row + width), buf))


def check_segments(e1, e_held, esat, edark, tol, width, height, changed, e_lo=None, e_hi=None, e_prev=None,
                   share=None, chunks=2, e_copy=None):
    """Flag changed segments (bool, in place) and return the largest relative input change.

    ``tol == 0``: exact (any bit of the clipped float32 input differs); otherwise a pixel counts
    as changed when |Δc| > tol · (c_held + E_dark), c the clipped irradiance [W/m²], or, with
    per-pixel deferral bands ``e_lo``/``e_hi`` [W/m²] (see :func:`sunsim.events.fast.process_step`),
    when it leaves its band. The ratio |Δc|/(min(c) + E_dark) is evaluated over the changed pixels
    (with bands: from the previous frame ``e_prev``, where their ramps start — the change a
    step's ramp must follow). With bands and ``share`` (a callable running a list of jobs on two
    threads, :meth:`sunsim.events.model.PixelArray._share`), the rows are checked in ``chunks``
    blocks shared between the threads (the same flags and ratio). With bands, ``e_copy`` (float32,
    the frame's size; required) receives a copy of ``e1`` on the way.
    Raises ValueError for NaN or negative irradiance (checked in the exact pass only).
    """
    ratio = np.zeros(1, np.float32)
    if tol == 0:
        if _flag_exact(e1, e_held, np.float32(esat).view(np.uint32), esat, edark, width, height, changed, ratio) and _bad_input(e1):
            raise ValueError("irradiance must be >= 0 and not NaN")
    elif e_lo is not None:
        if e_copy is None:
            raise ValueError("the band check needs e_copy, the buffer it copies the frame into")
        if share is None:
            _flag_band(e1, e_lo, e_hi, e_prev, esat, edark, width, 0, height, changed, ratio, e_copy)
        else:
            rows = [height * k // chunks for k in range(chunks + 1)]
            parts = np.zeros(chunks, np.float32)
            share([lambda _bufs, k=k: _flag_band(e1, e_lo, e_hi, e_prev, esat, edark, width, rows[k], rows[k + 1],
                                                 changed, parts[k:k + 1], e_copy) for k in range(chunks)])
            ratio[0] = parts.max()
    else:
        _flag_tol(e1, e_held, esat, edark, tol, width, height, changed, ratio)
    return float(ratio[0])
