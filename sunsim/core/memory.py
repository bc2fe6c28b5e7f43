"""Handing freed heap memory back to the operating system.

glibc's allocator keeps memory freed by Python and numpy in its arenas (one per thread that
allocates) and reuses it for later blocks; when blocks of a few MB are freed on one thread
and allocated on another, the arenas grow and the resident set with them. ``malloc_trim(0)``
returns the free pages of every arena. Measured on 20 s of scene 1 at 1280×720 with keyframe
reuse (renders packed and unpacked on the render thread): resident set 882 → ~760 MiB at its
plateau, peak 962 → 916 MiB, when called after each change of the renderer's keyframe cache.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import lru_cache


@lru_cache(maxsize=1)
def _malloc_trim():
    """glibc's ``malloc_trim``, or None on another C library."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        fn = libc.malloc_trim
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_size_t]
    fn.restype = ctypes.c_int
    return fn


def release_free_memory() -> bool:
    """Return the allocator's free pages to the operating system (glibc ``malloc_trim(0)``);
    False where the C library has no such call. Changes no data."""
    fn = _malloc_trim()
    if fn is None:
        return False
    fn(0)
    return True
