"""Compiled parsing (numba) of a block of event text: one pass over the bytes, ``t x y p`` rows.

:func:`parse_block` reads a block of whole lines (bytes ending in ``\\n``) into EVENT_DTYPE
events. The grammar it takes: blank lines; rows of ``ncols`` fields separated by one delimiter
(``,`` ``;`` tab; spaces around it allowed) or by spaces; integer fields ``[+-]digits`` (x, y, p,
and t in µs); decimal time fields ``[+-]digits[.digits][(e|E)[+-]digits]`` for a time unit
(s, ms, ns). Anything else (comments inside the data, ``true``/``false``, quotes, empty fields,
more than 18 significant digits, coordinates outside uint16) makes it return None, and the caller
parses the block with the general reader (:func:`numpy.loadtxt`), which names the bad line.

Exactness: integers are read exactly. A time with a unit must end as
``rint(float64(text) × scale)`` µs, which is what a correctly rounded float parser followed by
that rounding gives. The kernel reads the digits exactly as an int64 mantissa and a power of ten;
their float64 product is within 2.3e-16 (relative) of the exact value, as is
``float64(text) × scale``, so both round to the same µs unless the value lies within 1e-14
(relative) of a half µs: those times (a few per million, and all times whose power of ten is
beyond 10^±22) are parsed again with Python's correctly rounded ``float``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from sunsim.events.dtype import EVENT_DTYPE

MAX_DIGITS = 18
"""Significant digits an int64 holds without overflow."""

_P10 = np.array([float(10**k) for k in range(23)])
"""Powers of ten exact in float64 (10^0 … 10^22)."""

OK, FALLBACK = 0, 1


@nb.njit(cache=True, inline="always")
def _is_space(c: int, sep: int) -> bool:
    return (c == 32 or c == 13 or c == 9) and c != sep


@nb.njit(cache=True, inline="always")
def _is_token(c: int) -> bool:
    return (48 <= c <= 57) or c == 46 or c == 43 or c == 45 or c == 101 or c == 69


@nb.njit(cache=True, error_model="numpy")
def _scan(buf, sep, ncols, it, ix, iy, ip, decimal, decimal_scale, p10, x, y, t, p, near):
    """Fill x, y, t, p (one entry per row) from ``buf``; returns (status, rows, near ties).
    ``sep``: delimiter byte or -1 (spaces); ``decimal``: t is a decimal in units of
    10^-decimal_scale µs^-1, else integer µs; ``near``: (row, start, end) of times to re-parse."""
    n = buf.size
    pos, row, nnear = 0, 0, 0
    while pos < n:
        while pos < n and _is_space(buf[pos], sep):
            pos += 1
        if pos == n:
            break
        if buf[pos] == 10:  # blank line
            pos += 1
            continue
        for f in range(ncols):
            if f > 0:
                start_gap = pos
                while pos < n and _is_space(buf[pos], sep):
                    pos += 1
                if sep >= 0:
                    if pos == n or buf[pos] != sep:
                        return FALLBACK, row, nnear
                    pos += 1
                    while pos < n and _is_space(buf[pos], sep):
                        pos += 1
                elif pos == start_gap:
                    return FALLBACK, row, nnear
            start = pos
            if pos == n or not _is_token(buf[pos]):
                return FALLBACK, row, nnear
            neg = False
            if buf[pos] == 43 or buf[pos] == 45:
                neg = buf[pos] == 45
                pos += 1
            mant, ndig, sig = 0, 0, 0
            frac, dot = 0, False
            while pos < n:
                c = buf[pos]
                if 48 <= c <= 57:
                    if mant or c != 48:
                        sig += 1
                        if sig > MAX_DIGITS:
                            return FALLBACK, row, nnear
                    mant = mant * 10 + (c - 48)
                    ndig += 1
                    if dot:
                        frac += 1
                elif c == 46 and decimal and f == it and not dot:
                    dot = True
                else:
                    break
                pos += 1
            if ndig == 0:
                return FALLBACK, row, nnear
            expo = 0
            if pos < n and (buf[pos] == 101 or buf[pos] == 69) and decimal and f == it:
                pos += 1
                eneg = False
                if pos < n and (buf[pos] == 43 or buf[pos] == 45):
                    eneg = buf[pos] == 45
                    pos += 1
                edig = 0
                while pos < n and 48 <= buf[pos] <= 57 and edig < 5:
                    expo = expo * 10 + (buf[pos] - 48)
                    edig += 1
                    pos += 1
                if edig == 0 or edig > 4:
                    return FALLBACK, row, nnear
                if eneg:
                    expo = -expo
            if pos < n and _is_token(buf[pos]):
                return FALLBACK, row, nnear  # e.g. "1.5" in an integer field, "1-2"
            value = -mant if neg else mant
            if f == ix or f == iy:
                if value < 0 or value > 65535:
                    return FALLBACK, row, nnear
                if f == ix:
                    x[row] = value
                else:
                    y[row] = value
            elif f == ip:
                p[row] = 1 if value > 0 else 0
            elif f == it:
                if not decimal:
                    t[row] = value
                else:
                    e10 = expo - frac + decimal_scale
                    a = float(mant)
                    if e10 >= 0:
                        a = a * p10[min(e10, 22)]
                    else:
                        a = a / p10[min(-e10, 22)]
                    if neg:
                        a = -a
                    if abs(a) > 9e18:
                        return FALLBACK, row, nnear
                    r = np.floor(a)
                    if e10 > 22 or e10 < -22 or abs(a - r - 0.5) < 1e-9 + 1e-14 * abs(a):
                        near[nnear, 0], near[nnear, 1], near[nnear, 2] = row, start, pos
                        nnear += 1
                    t[row] = np.int64(np.rint(a))
        while pos < n and _is_space(buf[pos], sep):
            pos += 1
        if pos < n:
            if buf[pos] != 10:
                return FALLBACK, row, nnear
            pos += 1
        row += 1
    return OK, row, nnear


def parse_block(block: bytes, sep: bytes | None, ncols: int, cols: tuple[int, int, int, int],
                scale: float) -> np.ndarray | None:
    """EVENT_DTYPE events of ``block`` (whole lines; ``sep``: b"," b";" b"\\t" or None for
    spaces; ``ncols`` fields per line; ``cols``: the t, x, y, p field indices; ``scale``: µs per
    time unit, 1 reads t as integer µs), or None when the block needs the general reader.
    Polarity: positive = ON."""
    buf = np.frombuffer(block, np.uint8)
    rows = block.count(b"\n") + 1
    x, y, p = np.empty(rows, np.uint16), np.empty(rows, np.uint16), np.empty(rows, np.int8)
    t = np.empty(rows, np.int64)
    decimal = scale != 1.0
    k = round(float(np.log10(scale))) if decimal else 0
    if decimal and 10.0**k != scale:
        return None
    near = np.empty((rows if decimal else 1, 3), np.int64)
    it, ix, iy, ip = cols
    status, n, n_near = _scan(buf, sep[0] if sep else -1, ncols, it, ix, iy, ip, decimal, k, _P10, x, y, t, p, near)
    if status != OK:
        return None
    for row, lo, hi in near[:n_near]:  # half-µs ties, far exponents: a correctly rounded float
        t[row] = int(np.rint(float(block[lo:hi].decode("ascii")) * scale))
    ev = np.empty(n, EVENT_DTYPE)
    ev["x"], ev["y"], ev["t"], ev["p"] = x[:n], y[:n], t[:n], p[:n]
    return ev
