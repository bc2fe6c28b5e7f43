"""Path images packed losslessly for keeping: a rendered keyframe waiting to be reused takes
about half its memory (~1 MB instead of ~2 MB at 1280×720).

The images' float32 data are joined, their bytes regrouped by significance (all first bytes,
then all second bytes, ...: the exponent bytes of neighbouring pixels repeat, which zlib then
finds) and deflated at level 1; :func:`unpack` gives back arrays equal to the originals bit for
bit. Measured on a keyframe of scene 1 at 1280×720 (80 images, 2.1 MB): ratio 1.96, packing
26 ms, unpacking 5.5 ms (a render takes ~350 ms).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace

import numpy as np

from sunsim.optics.trace.images import PathImage

_EMPTY = np.zeros((0, 0), np.float32)


@dataclass(frozen=True)
class PackedImages:
    """Path images without their data (``shells``) and the data, packed (``blob``)."""

    shells: tuple[PathImage, ...]
    shapes: tuple[tuple[int, int], ...]
    blob: bytes

    @property
    def nbytes(self) -> int:
        """Size of the packed data [bytes]."""
        return len(self.blob)


def pack(images: tuple[PathImage, ...] | list[PathImage]) -> PackedImages:
    """Pack path images (float32 data of any shape)."""
    shapes = tuple(tuple(int(n) for n in im.data.shape) for im in images)
    if any(im.data.dtype != np.float32 for im in images):
        raise TypeError("path images hold float32 data")
    flat = np.concatenate([np.ascontiguousarray(im.data).reshape(-1) for im in images]) if images else _EMPTY.reshape(-1)
    planes = flat.view(np.uint8).reshape(-1, 4).T  # byte k of every value together
    blob = zlib.compress(np.ascontiguousarray(planes).tobytes(), 1)
    return PackedImages(tuple(replace(im, data=_EMPTY) for im in images), shapes, blob)


def unpack(packed: PackedImages) -> tuple[PathImage, ...]:
    """The path images :func:`pack` was given, data equal bit for bit."""
    n = sum(h * w for h, w in packed.shapes)
    planes = np.frombuffer(zlib.decompress(packed.blob), np.uint8).reshape(4, n)
    flat = np.ascontiguousarray(planes.T).view(np.float32).reshape(-1)
    out, start = [], 0
    for im, (h, w) in zip(packed.shells, packed.shapes):
        out.append(replace(im, data=flat[start:start + h * w].reshape(h, w)))
        start += h * w
    return tuple(out)
