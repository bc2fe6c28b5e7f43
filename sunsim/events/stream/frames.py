"""Frames of events: binary event frames, per-pixel counts and the ON/OFF colour image.

Pure functions over :data:`~sunsim.events.dtype.EVENT_DTYPE` arrays (or their x, y columns),
used by the sun-sensing methods, the statistics and the figures alike.
"""

from __future__ import annotations

import numpy as np

ON_RGB = (0.3, 0.85, 1.0)
"""Colour of a pixel with ON events in an event-frame image (cyan)."""
OFF_RGB = (1.0, 0.35, 0.25)
"""Colour of a pixel with OFF events (red)."""
BOTH_RGB = (1.0, 1.0, 1.0)
"""Colour of a pixel with events of both polarities (white) in :func:`on_off_image`."""


def event_frame(x: np.ndarray, y: np.ndarray, width: int, height: int, out: np.ndarray | None = None) -> np.ndarray:
    """Binary event frame (uint8, 255 where at least one event fell, else 0), shape (height, width).

    ``x``, ``y`` are pixel columns and rows; events outside the sensor are ignored. ``out``, if
    given, must be an all-zero uint8 buffer of that shape and is filled in place.
    """
    frame = np.zeros((height, width), dtype=np.uint8) if out is None else out
    inside = (x < width) & (y < height)
    if not inside.all():
        x, y = x[inside], y[inside]
    frame[y, x] = 255
    return frame


def pixel_counts(x: np.ndarray, y: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct active pixels and their event counts: (columns, rows, counts), counts ≥ 1."""
    lin = y.astype(np.int64) * width + x.astype(np.int64)
    uniq, counts = np.unique(lin, return_counts=True)
    return uniq % width, uniq // width, counts


def on_off_image(events: np.ndarray, width: int, height: int, pool: int = 1,
                 both: tuple[float, float, float] = BOTH_RGB) -> np.ndarray:
    """RGB float32 image (⌈height/pool⌉, ⌈width/pool⌉, 3) of an event frame, like the Sun-E
    paper's Figures 4–7: a pooled pixel is :data:`ON_RGB` where only ON events fell,
    :data:`OFF_RGB` where only OFF events fell, ``both`` where both did, black elsewhere."""
    h, w = -(-height // pool), -(-width // pool)
    img = np.zeros((h, w, 3), dtype=np.float32)
    if events.size == 0:
        return img
    lin = (events["y"] // pool).astype(np.int64) * w + events["x"] // pool
    on = np.bincount(lin[events["p"] == 1], minlength=h * w).reshape(h, w) > 0
    off = np.bincount(lin[events["p"] != 1], minlength=h * w).reshape(h, w) > 0
    img[on] = ON_RGB
    img[off] = OFF_RGB
    img[on & off] = both
    return img
