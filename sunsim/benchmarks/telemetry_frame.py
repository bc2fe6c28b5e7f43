"""A telemetry CSV brought into the pixels of the event file it is benchmarked against.

``sunsim telemetry`` writes the ground truth of a scene for the full 1280×720 sensor, with the
camera's K in a ``# K: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` comment line; a binned preview
(``simulate --scale 0.25``, or any export of one) has pixels ``1/scale`` times larger, and its
K (in its metadata or ground-truth sidecar) says so. :func:`telemetry_in_file_pixels` compares
the two Ks and

* uses the CSV as it is when they agree (same pixels);
* maps the centroid columns x, y [px] to the preview's pixels (``c' = (c + 0.5)·s − 0.5``, the
  binning the simulator applies to its own telemetry) when the CSV's K is the full-resolution K
  of the file's scale ``s``, and says so in a note;
* refuses (SunsimError) when the CSV's K matches neither, or when the CSV records no K and the
  file is a preview (its pixel frame cannot be known), rather than report errors in mixed pixels.

Angles (α, β) and the sun vector do not depend on the pixel size and are never changed. Last, the
centroids of the on-sensor samples must lie on the file's sensor (a margin of 2 % of its size
for the Sun's image straddling the edge): a CSV for another sensor is refused even without K.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.core.geometry import binned_coordinate


def csv_intrinsics(path: str | Path) -> np.ndarray | None:
    """The 3×3 K [px] of a telemetry CSV's ``# K: …`` comment line (None when it has none)."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            key, _, value = line[1:].partition(":")
            if key.strip() == "K":
                try:
                    k = np.asarray(json.loads(value), dtype=np.float64)
                except (ValueError, TypeError):
                    raise SunsimError(f"{path}: unreadable K line {line.strip()!r}") from None
                if k.shape != (3, 3) or not np.isfinite(k).all() or k[0, 0] <= 0:
                    raise SunsimError(f"{path}: K line {line.strip()!r} is not a 3x3 intrinsic matrix")
                return k
    return None


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-6 * max(abs(a), abs(b)) + 1e-4  # the CSV rounds K to 6 decimals


def telemetry_in_file_pixels(tel: dict[str, np.ndarray], path: str | Path, camera: Any, assumed: bool,
                             scale: float | None) -> tuple[dict[str, np.ndarray], str | None]:
    """``tel`` (telemetry columns read from the CSV ``path``) in the pixels of an event file whose
    camera is ``camera`` (``assumed``: not from the file) and resolution scale ``scale`` (None: not
    recorded, taken as 1). Returns ``(columns, note)``; see the module docstring for the rules."""
    k_csv = csv_intrinsics(path)
    s = float(scale) if scale else 1.0
    size = f"{camera.width}x{camera.height} px"
    note = None
    if k_csv is not None and not assumed:
        fx, cx, cy = float(k_csv[0, 0]), float(k_csv[0, 2]), float(k_csv[1, 2])
        f_file = camera.focal_px
        if _close(fx, f_file) and _close(cx, camera.cx) and _close(cy, camera.cy):
            pass
        elif s < 1 and _close(fx * s, f_file) and _close(binned_coordinate(cx, s), camera.cx) \
                and _close(binned_coordinate(cy, s), camera.cy):
            tel = {**tel, "x": binned_coordinate(tel["x"], s), "y": binned_coordinate(tel["y"], s)}
            note = (f"--telemetry {path}: centroids converted from full-resolution pixels (K fx {fx:.6g} px) to this "
                    f"file's {s:g}-scale preview pixels ({size}, fx {f_file:.6g} px); angles unchanged")
        else:
            full = f" nor its full-resolution sensor at scale {s:g} (fx {f_file / s:.6g} px)" if s < 1 else ""
            raise SunsimError(
                f"--telemetry {path}: its K (fx {fx:.6g} px, principal point ({cx:.6g}, {cy:.6g})) matches neither this "
                f"file's pixels (fx {f_file:.6g} px, ({camera.cx:.6g}, {camera.cy:.6g}), {size}){full}: "
                "the CSV is for another camera or lens")
    elif k_csv is None and s < 1 and not assumed:
        raise SunsimError(
            f"--telemetry {path} records no K (a '# K: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]' line, as `sunsim "
            f"telemetry` writes), so its pixels cannot be matched to this {s:g}-scale preview ({size}); add that line, "
            "or leave out --telemetry to use the file's own table")
    on = np.asarray(tel["on_sensor"], dtype=bool)
    if on.any():
        x, y = np.asarray(tel["x"])[on], np.asarray(tel["y"])[on]
        m = max(2.0, 0.02 * max(camera.width, camera.height))
        if x.min() < -0.5 - m or y.min() < -0.5 - m or x.max() > camera.width - 0.5 + m \
                or y.max() > camera.height - 0.5 + m:
            raise SunsimError(
                f"--telemetry {path}: on-sensor centroids reach x {x.min():.1f} … {x.max():.1f}, y {y.min():.1f} … "
                f"{y.max():.1f} px, outside this file's {size} sensor: the CSV is for another sensor or resolution")
    return tel, note
