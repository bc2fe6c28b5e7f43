"""Scalar arithmetic of the pixel update that the CPU and GPU kernels share: the exponentials of
the two filters and the width of a deferral band.

Plain Python on scalars (no decorators, no builtin ``min``/``max``, which numba's CUDA target
cannot compile with ``*args``), like :mod:`sunsim.events.substeps`: :mod:`sunsim.events.fast`
compiles these with ``numba.njit`` (inlined) and :mod:`sunsim.events.pixel_update` with its
target's compiler, so both paths run one source.

Why they exist (speed, at the same results): a library call costs the update more than its own
arithmetic (the call spills the kernel's live registers), so

- :func:`expm1_small` evaluates expm1 on the high-pass filter's tiny arguments
  (−Δt/τ_hp with τ_hp ≈ 16 s: |x| ≲ 10⁻²) as a polynomial inline;
- :func:`expm1_neg` takes expm1(−a) of the low-pass filter (a = Δt/τ, 1–40 for a substep of a
  bright pixel) as e^−a − 1, exact to the last bit or one ulp where no cancellation is possible;
- :func:`band_halfwidth` solves the deferral band's condition in closed form instead of
  bisecting it (:func:`sunsim.events.fast.process_step`);
- :func:`stays_inside` proves, after the fact, that a substep taken whole held no threshold
  crossing, where the a-priori bound of :func:`sunsim.events.substeps.substep_end` could not.

tests/events/test_events_kernel_math.py checks each against its definition.
"""

from __future__ import annotations

import math

__all__ = ["EXPM1_FLOOR", "EXPM1_SMALL", "band_halfwidth", "coarse_end", "expm1_neg", "expm1_small", "stays_inside"]

EXPM1_FLOOR = 40.0
"""Beyond this a, expm1(−a) is −1.0 exactly (e^−a < 2^−54, half an ulp of 1; glibc returns −1.0
from a ≈ 37.4 on; tests/events/test_events_fast_math.py)."""
EXPM1_SMALL = 0.03
"""Below this |x| :func:`expm1_small` uses its polynomial (degree 8: the first omitted term,
x⁹/9!, is < 10⁻¹⁸ of x there, far below an ulp)."""


def expm1_small(x: float) -> float:
    """e^x − 1 [dimensionless]: the Taylor polynomial of degree 8 (Horner form) for
    |x| < :data:`EXPM1_SMALL`, ``math.expm1`` beyond (within an ulp of it; tested)."""
    if abs(x) < EXPM1_SMALL:
        return x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0 + x * (
            1.0 / 720.0 + x * (1.0 / 5040.0 + x * (1.0 / 40320.0))))))))
    return math.expm1(x)


def expm1_neg(a: float) -> float:
    """e^−a − 1 [dimensionless] for a ≥ 0: −1.0 beyond :data:`EXPM1_FLOOR` (exactly what expm1
    returns), e^−a − 1 for a > 1 (no cancellation: e^−a < 0.37, so the difference is rounded
    once, within an ulp of expm1), ``math.expm1(−a)`` below."""
    if a > EXPM1_FLOOR:
        return -1.0
    if a > 1.0:
        return math.exp(-a) - 1.0
    return math.expm1(-a)


def band_halfwidth(lf: float, hp: float, l_in: float, ref: float, con: float, coff: float, drift: float) -> float:
    """Supremum of the half-widths d ≥ 0 [ln] of the band [l_in − d, l_in + d] under which the
    pixel provably cannot fire (0 if none), in closed form.

    The condition (:func:`sunsim.events.fast._band_ok`): with the low-pass's hull
    lo = min(l_f, l_in − d), hi = max(l_f, l_in + d) and the high-pass baseline's drift
    bound dh = drift · M, M = max(|lo − b|, |hi − b|) = max(|l_f − b|, |l_in − b| + d), the
    signal s = l_f − b stays inside (ref − c_off, ref + c_on):
    hi − b + dh < ref + c_on and lo − b − dh > ref − c_off. Each side is a maximum of linear
    functions of d with slopes 0, 1, drift or 1 + drift, so it holds below the least root of
    the sloped ones, provided the flat ones hold: six roots and two checks, no iteration.
    """
    p = abs(lf - hp)  # the part of M that does not grow with d
    r = abs(l_in - hp)  # M = max(p, r + d)
    top = ref + con
    bot = ref - coff
    if not (lf - hp + drift * p < top and lf - hp - drift * p > bot):
        return 0.0
    inv1d = 1.0 / (1.0 + drift)
    d = top - l_in + hp - drift * p  # hi = l_in + d, M = p
    v = (top - l_in + hp - drift * r) * inv1d  # hi = l_in + d, M = r + d
    d = v if v < d else d
    v = l_in - hp - drift * p - bot  # lo = l_in - d, M = p
    d = v if v < d else d
    v = (l_in - hp - drift * r - bot) * inv1d  # lo = l_in - d, M = r + d
    d = v if v < d else d
    if drift > 0.0:
        inv_d = 1.0 / drift
        v = (top - lf + hp) * inv_d - r  # hi = l_f, M = r + d
        d = v if v < d else d
        v = (lf - hp - bot) * inv_d - r  # lo = l_f, M = r + d
        d = v if v < d else d
    return d if d > 0.0 else 0.0


def coarse_end(kq1: int, nsub: int, l1: float, cur1: float, u0: float, u1: float) -> tuple[float, float]:
    """ln I [ln] and photocurrent [A] at the end of coarse substep ``kq1`` of ``nsub`` on the
    ramp from ``u0`` to ``u1`` [ln] (the last one ends at the step's input ``l1``, ``cur1``)."""
    if kq1 == nsub:
        return l1, cur1
    x = u0 + (u1 - u0) * (kq1 / nsub)
    return x, math.exp(x)


def stays_inside(lf: float, hp: float, xa: float, xb: float, dt: float, tau: float, lf1: float, hp1: float,
                 ref: float, con: float, coff: float, inv_tau_hp: float) -> bool:
    """True if the signal s = l_f − b provably stays strictly between the thresholds
    (ref − c_off, ref + c_on) [ln] over a substep of ``dt`` [s] in which the input ramps
    linearly from ``xa`` to ``xb`` [ln] under the low-pass time constant ``tau`` [s], from the
    state (``lf``, ``hp``) to (``lf1``, ``hp1``) [ln] (the cascade's result for that substep).

    Both ends inside, and s monotone in between: with the lag e = l_f − x starting at
    e₀ = lf − xa and the ramp's slope β, dl_f/dt = β − (β + e₀/τ)·e^(−t/τ) is linear in
    e^(−t/τ), so it keeps its sign if it has the same one at both ends, and while s is inside
    the baseline moves at |db/dt| = |s|/τ_hp < max(|ref + c_on|, |ref − c_off|)/τ_hp; if
    |dl_f/dt| exceeds that at both ends, ds/dt keeps its sign over the substep. Where this
    holds, one substep is what the fine substeps would have found too: no event in it.
    """
    s0 = lf - hp - ref
    s1 = lf1 - hp1 - ref
    if not (-coff < s0 < con and -coff < s1 < con):
        return False
    beta = (xb - xa) / dt
    k = beta + (lf - xa) / tau
    d0 = beta - k  # dl_f/dt at the start (e^0 = 1)
    d1 = beta - k * math.exp(-dt / tau)  # at the end
    a_on = abs(ref + con)
    a_off = abs(ref - coff)
    hb = (a_on if a_on > a_off else a_off) * inv_tau_hp
    return (d0 > hb and d1 > hb) or (d0 < -hb and d1 < -hb)
