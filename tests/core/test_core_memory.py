"""Freed heap memory handed back to the operating system (:mod:`sunsim.core.memory`)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from sunsim.core.memory import release_free_memory


def _rss_bytes() -> int:
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="needs /proc")
def test_free_heap_pages_are_returned():
    # 64 KB blocks come from the heap (below glibc's mmap threshold); keeping the last one pins
    # the heap's top, so freeing the others leaves ~190 MB of free pages inside the heap
    blocks = [np.ones(8192) for _ in range(3000)]
    keep = blocks[-1]
    del blocks
    before = _rss_bytes()
    if not release_free_memory():
        pytest.skip("not glibc: no malloc_trim")
    after = _rss_bytes()
    assert before - after > 100e6, (before, after)
    assert keep.sum() == 8192  # data untouched
