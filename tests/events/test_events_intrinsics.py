"""The LLVM intrinsics of the numba kernels (sunsim.events.intrinsics): the bit scan that walks a
segment's candidate mask, and the prefetch hint that must change no value."""

import numba as nb
import numpy as np
import pytest

from sunsim.events.intrinsics import lowest_bit, prefetch


@nb.njit(cache=True)
def _set_bits(m):
    """The indices of the set bits of the uint64 m, lowest first, by the kernel's walk."""
    out = []
    while m != 0:
        out.append(lowest_bit(m))
        m &= m - np.uint64(1)
    return out


@nb.njit(cache=True)
def _sum_with_prefetch(a, stride):
    s = 0.0
    for i in range(a.size):
        if i % stride == 0 and i + stride < a.size:
            prefetch(a, i + stride)
        s += a[i]
    return s


def test_lowest_bit_walk_finds_every_set_bit_in_order():
    rng = np.random.default_rng(5)
    masks = [0, 1, 1 << 63, (1 << 64) - 1, 0x8000000000000001]
    masks += [int(v) for v in rng.integers(0, 2**63, 200, dtype=np.int64)]  # random patterns
    masks += [int(v) << 1 | 1 for v in rng.integers(0, 2**62, 50, dtype=np.int64)]
    masks += [1 << int(k) for k in range(64)]  # every single bit
    for m in masks:
        expected = [k for k in range(64) if m >> k & 1]
        assert _set_bits(np.uint64(m)) == expected, hex(m)


def test_lowest_bit_refuses_a_signed_mask():
    @nb.njit
    def signed(m):
        return lowest_bit(m)

    with pytest.raises(nb.core.errors.TypingError):
        signed(np.int64(4))


def test_prefetch_changes_no_value():
    a = np.random.default_rng(1).random(10_000)
    assert _sum_with_prefetch(a, 16) == pytest.approx(a.sum(), rel=1e-12)
    ref = 0.0
    for v in a:  # the same order of additions: equal to the last bit
        ref += v
    assert _sum_with_prefetch(a, 16) == ref
