"""Path images: one light path's irradiance on (part of) the sensor at some binning level, and
how they are shifted and added into full-resolution sensor images (numba).

A path image stores a crop of a *level grid*: level pixel (I, J) of level b covers the b × b
sensor pixels whose centre is at sensor pixel ``(b·I + (b − 1)/2, b·J + (b − 1)/2)``. Values
are irradiance [W/m²] averaged over the level pixel. A full-resolution image is the sum over
paths of their crops, the levels added coarse to fine, each upsampled ×2 bilinearly into the
next (shortcut: detail finer than a level pixel is lost; the renderer puts each path on the
finest level its size allows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class SensorGrid:
    """The sensor's pixel grid: ``width`` × ``height`` pixels of ``pitch_mm`` [mm], principal
    point (``cx``, ``cy``) [px] (where the optical axis meets the sensor)."""

    width: int
    height: int
    pitch_mm: float
    cx: float
    cy: float

    def to_pixels(self, x_mm: NDArray[np.floating], y_mm: NDArray[np.floating]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pixel coordinates of lens-frame sensor-plane points [mm] (the image is read out
        rotated by 180°, so that the picture is upright)."""
        return self.cx - np.asarray(x_mm, np.float64) / self.pitch_mm, self.cy - np.asarray(y_mm, np.float64) / self.pitch_mm

    def level_shape(self, level: int) -> tuple[int, int]:
        """(rows, columns) of the sensor at binning ``level``."""
        return math.ceil(self.height / level), math.ceil(self.width / level)

    @staticmethod
    def to_level(px: NDArray[np.floating], level: int) -> NDArray[np.float64]:
        """Level-grid coordinate of sensor pixel coordinate(s) ``px``."""
        return (np.asarray(px, np.float64) - 0.5 * (level - 1)) / level


@dataclass(frozen=True)
class PathImage:
    """One path's image: ``data`` [W/m²] is the crop of the level-``level`` grid starting at
    level pixel (``x0``, ``y0``).

    ``jacobian`` (2 × 2) is how far the image moves [sensor px] per unit change of the sun's
    pinhole coordinates q = (s_x/s_z, s_y/s_z) (used to move it between rendered directions);
    ``power_w`` the power inside the crop [W].
    """

    name: str
    kind: str
    i: int | None
    j: int | None
    level: int
    x0: int
    y0: int
    data: NDArray[np.float32]
    jacobian: NDArray[np.float64]
    power_w: float
    extra: dict = field(default_factory=dict, compare=False)

    def full(self, grid: SensorGrid) -> NDArray[np.float32]:
        """This path alone on the full-resolution sensor (H × W) [W/m²]."""
        return compose([self], grid)


@dataclass(frozen=True)
class Placed:
    """A path image placed on the sensor: shifted by ``shift`` (dx, dy) [px] and scaled by
    ``weight`` (the beam irradiance it is scaled to [W/m²], or a blend weight for a 1 W/m² beam)."""

    image: PathImage
    shift: tuple[float, float]
    weight: float

    def scaled(self, factor: float) -> Placed:
        """The same placement with its weight × ``factor``."""
        return Placed(self.image, self.shift, self.weight * factor)



@numba.njit(cache=True, nogil=True)
def _add_shifted(canvas, crop, ox, oy, scale):
    """canvas[y, x] += scale · crop sampled at (x − ox, y − oy), bilinear (ox, oy may be
    fractional).

    Written as a gather over the canvas pixels the shifted crop reaches (vectorised): each
    canvas pixel adds its four taps in the order a scatter over the crop in row-major order
    would (the crop pixel above-left first), so the sums are those of the scatter bit for bit
    (a zero tap, inside the crop or on the zero border around it, adds ±0, which changes no sum:
    a canvas that starts at +0 never holds −0).
    """
    h, w = canvas.shape
    ch, cw = crop.shape
    fx, fy = math.floor(ox), math.floor(oy)
    ax, ay = ox - fx, oy - fy
    ix, iy = int(fx), int(fy)
    w00, w10, w01, w11 = scale * (1 - ax) * (1 - ay), scale * ax * (1 - ay), scale * (1 - ax) * ay, scale * ax * ay
    y_lo, y_hi = max(iy, 0), min(iy + ch + 1, h)
    x_lo, x_hi = max(ix, 0), min(ix + cw + 1, w)
    if y_lo >= y_hi or x_lo >= x_hi:
        return
    pad = np.zeros((ch + 2, cw + 2), np.float64)  # pad[j + 1, i + 1] = crop[j, i]
    for j in range(ch):
        prow, crow = pad[j + 1, 1:cw + 1], crop[j]
        for i in range(cw):
            prow[i] = crow[i]
    n = x_hi - x_lo
    for y in range(y_lo, y_hi):
        up = pad[y - iy, x_lo - ix:x_lo - ix + n + 1]  # crop row y − iy − 1
        dn = pad[y - iy + 1, x_lo - ix:x_lo - ix + n + 1]  # crop row y − iy
        row = canvas[y, x_lo:x_hi]
        for k in range(n):
            c = row[k]
            c += w11 * up[k]
            c += w01 * up[k + 1]
            c += w10 * dn[k]
            c += w00 * dn[k + 1]
            row[k] = c


@numba.njit(cache=True, nogil=True)
def _upsample_taps(n, nc, m):
    """Per fine index (0..n-1, margins included): the first coarse tap, its two weights, and
    whether both taps lie inside the coarse array (``nc`` long); see :func:`_upsample2_add`."""
    i0 = np.empty(n, np.int64)
    w0 = np.empty(n, np.float64)
    w1 = np.empty(n, np.float64)
    ok = np.empty(n, np.bool_)
    for x in range(n):
        q = x - m
        if q % 2 == 0:
            i0[x], w0[x], w1[x] = q // 2 + m - 1, 0.25, 0.75
        else:
            i0[x], w0[x], w1[x] = (q - 1) // 2 + m, 0.75, 0.25
        ok[x] = i0[x] >= 0 and i0[x] + 1 < nc
    return i0, w0, w1, ok


@numba.njit(cache=True, nogil=True)
def _ok_range(ok):
    """[lo, hi) of the True entries of ``ok`` (they are contiguous: the taps grow with the index)."""
    n = ok.size
    lo = 0
    while lo < n and not ok[lo]:
        lo += 1
    hi = lo
    while hi < n and ok[hi]:
        hi += 1
    return lo, hi


@numba.njit(cache=True, nogil=True)
def _hinterp(crow, i0s, b0s, b1s, lo, hi, out):
    """out[x] = b0·crow[i0] + b1·crow[i0 + 1] for x in [lo, hi): one coarse row upsampled ×2
    along x (the inner sums of :func:`_upsample2_add`)."""
    o, i0, b0, b1 = out[lo:hi], i0s[lo:hi], b0s[lo:hi], b1s[lo:hi]
    for k in range(hi - lo):
        o[k] = b0[k] * crow[i0[k]] + b1[k] * crow[i0[k] + 1]


@numba.njit(cache=True, nogil=True)
def _row_pair(coarse, j0, i0s, b0s, b1s, lo, hi, h0, h1, held):
    """(h0, h1) = coarse rows j0 and j0 + 1 upsampled along x, reusing the rows already held
    (``held`` = [row in h0, row in h1], updated): each coarse row is interpolated once per
    pass, and the fine rows blend two of them."""
    if held[0] != j0:
        if held[1] == j0:
            h0, h1 = h1, h0
            held[0], held[1] = held[1], held[0]
        else:
            _hinterp(coarse[j0], i0s, b0s, b1s, lo, hi, h0)
            held[0] = j0
    if held[1] != j0 + 1:
        _hinterp(coarse[j0 + 1], i0s, b0s, b1s, lo, hi, h1)
        held[1] = j0 + 1
    return h0, h1


@numba.njit(cache=True, nogil=True)
def _upsample2_add(fine, coarse, margin):
    """fine += coarse upsampled ×2 (bilinear; level-b/2 pixel i sits at level-b coordinate
    i/2 − 1/4, so the weights are ¼ and ¾); both arrays carry ``margin`` pixels around their
    level grid. Separable: each coarse row is interpolated along x once, and each fine row adds
    a0·(row j0) + a1·(row j0 + 1), the same float64 operations in the same order as the
    four-tap sum a0·(b0·c00 + b1·c01) + a1·(b0·c10 + b1·c11)."""
    h, w = fine.shape
    ch, cw = coarse.shape
    m = int(margin)
    j0s, a0s, a1s, rows_ok = _upsample_taps(h, ch, m)
    i0s, b0s, b1s, cols_ok = _upsample_taps(w, cw, m)
    lo, hi = _ok_range(cols_ok)
    h0 = np.empty(w, np.float64)
    h1 = np.empty(w, np.float64)
    held = np.array([-1, -1], np.int64)
    for y in range(h):
        if not rows_ok[y]:
            continue
        h0, h1 = _row_pair(coarse, j0s[y], i0s, b0s, b1s, lo, hi, h0, h1, held)
        a0, a1 = a0s[y], a1s[y]
        row, g0, g1 = fine[y, lo:hi], h0[lo:hi], h1[lo:hi]  # slices: the loop vectorises
        for k in range(hi - lo):
            row[k] += a0 * g0[k] + a1 * g1[k]


@numba.njit(cache=True, nogil=True)
def _add_row(orow, frow):
    """orow += frow (float32 ← float64 sum), where the coarse level adds nothing."""
    for k in range(orow.size):
        orow[k] = np.float32(np.float64(orow[k]) + frow[k])


@numba.njit(cache=True, nogil=True)
def _add_zero(orow):
    """orow += 0.0, as the fused sum does where neither canvas adds anything (it folds −0 to +0)."""
    for k in range(orow.size):
        orow[k] = np.float32(np.float64(orow[k]) + 0.0)


@numba.njit(cache=True, nogil=True)
def _upsample2_finish(out, fine, have_fine, coarse, margin):
    """The last step of :func:`compose`, fused: out += (fine + coarse upsampled ×2) over the
    sensor (``out`` float32 (H, W), ``fine`` the level-1 canvas with ``margin``, all zero when
    ``have_fine`` is False and then not read). The same float64 arithmetic as upsampling into
    the level-1 canvas (separably, as :func:`_upsample2_add`) and adding it to ``out``, without
    the canvas pass."""
    hh, ww = out.shape
    ch, cw = coarse.shape
    m = int(margin)
    j0s, a0s, a1s, rows_ok = _upsample_taps(hh + 2 * m, ch, m)
    i0s, b0s, b1s, cols_ok = _upsample_taps(ww + 2 * m, cw, m)
    lo, hi = _ok_range(cols_ok)
    lo, hi = max(lo, m), min(hi, m + ww)  # the taps inside the sensor's columns
    hi = max(hi, lo)
    h0 = np.empty(ww + 2 * m, np.float64)
    h1 = np.empty(ww + 2 * m, np.float64)
    held = np.array([-1, -1], np.int64)
    for yy in range(hh):
        y = yy + m
        orow = out[yy]
        frow = fine[y if have_fine else 0, m:m + ww]  # not read without a fine canvas
        if rows_ok[y]:
            h0, h1 = _row_pair(coarse, j0s[y], i0s, b0s, b1s, lo, hi, h0, h1, held)
            a0, a1 = a0s[y], a1s[y]
            i_lo, i_hi = lo - m, hi - m
        else:  # the coarse level adds nothing on this row
            i_lo = i_hi = ww
            a0 = a1 = 0.0
        # slices, so that the loops index from 0 and vectorise (an offset index did not)
        mid, fmid = orow[i_lo:i_hi], frow[i_lo:i_hi]
        g0, g1 = h0[i_lo + m:i_hi + m], h1[i_lo + m:i_hi + m]
        n = i_hi - i_lo
        if have_fine:
            _add_row(orow[:i_lo], frow[:i_lo])
            for k in range(n):
                mid[k] = np.float32(np.float64(mid[k]) + (fmid[k] + (a0 * g0[k] + a1 * g1[k])))
            _add_row(orow[i_hi:], frow[i_hi:])
        else:
            _add_zero(orow[:i_lo])
            for k in range(n):
                mid[k] = np.float32(np.float64(mid[k]) + (0.0 + (a0 * g0[k] + a1 * g1[k])))
            _add_zero(orow[i_hi:])


def compose_window(images: list[PathImage], grid: SensorGrid, shifts_px: list[tuple[float, float]],
                   weights: list[float], out: NDArray[np.float32]) -> NDArray[np.float32]:
    """Add path images into ``out`` (H × W float32) in place, each composed (as by
    :func:`compose`) on a window of the sensor that covers only its support: the window's origin
    is a multiple of the image's level, so the level grids and the upsampling inside it are
    those of the full sensor, and the result equals :func:`compose` up to float32 rounding
    (compose is linear in the images). Cheap for small, fine-level images (the direct image,
    focused ghosts); when the windows add up to more than half the sensor it composes all the
    images on the whole sensor at once instead (the same sum, cheaper)."""
    groups: dict[tuple[str, int], list[int]] = {}
    for n, im in enumerate(images):  # one window per path (its images at both keyframes)
        groups.setdefault((im.name, im.level), []).append(n)
    windows = []
    for (_, b), members in groups.items():
        x_lo = y_lo = 1 << 60
        x_hi = y_hi = -(1 << 60)
        for n in members:
            im, (sx, sy) = images[n], shifts_px[n]
            h, w = im.data.shape
            ix, iy = math.floor(im.x0 + sx / b), math.floor(im.y0 + sy / b)
            x_lo, y_lo = min(x_lo, b * (ix - 2)), min(y_lo, b * (iy - 2))
            x_hi, y_hi = max(x_hi, b * (ix + w + 3)), max(y_hi, b * (iy + h + 3))
        x_lo, y_lo = max(0, x_lo), max(0, y_lo)
        x_hi, y_hi = min(grid.width, x_hi), min(grid.height, y_hi)
        if x_lo < x_hi and y_lo < y_hi:
            windows.append((b, members, x_lo, y_lo, x_hi, y_hi))
    windows = _merge_overlapping(windows)
    if sum((w[4] - w[2]) * (w[5] - w[3]) for w in windows) > grid.width * grid.height // 2:
        # the windows cover much of the sensor: one canvas per level for all is cheaper
        return compose(images, grid, shifts_px, weights, out=out)
    for b, members, x_lo, y_lo, x_hi, y_hi in windows:
        sub = SensorGrid(x_hi - x_lo, y_hi - y_lo, grid.pitch_mm, grid.cx - x_lo, grid.cy - y_lo)
        moved = [PathImage(im.name, im.kind, im.i, im.j, b, im.x0 - x_lo // b, im.y0 - y_lo // b, im.data,
                           im.jacobian, im.power_w, im.extra) for im in (images[n] for n in members)]
        compose(moved, sub, [shifts_px[n] for n in members], [weights[n] for n in members],
                out=out[y_lo:y_hi, x_lo:x_hi])
    return out


def _merge_overlapping(windows: list[tuple]) -> list[tuple]:
    """Windows (level, members, x_lo, y_lo, x_hi, y_hi) with those of one level that overlap
    joined into their bounding box: one canvas and one upsampling pass instead of several over
    the same pixels (the halos around the sun image overlap it and each other)."""
    windows = list(windows)
    merged = True
    while merged:
        merged = False
        for i in range(len(windows)):
            for k in range(i + 1, len(windows)):
                a, c = windows[i], windows[k]
                if a[0] == c[0] and a[2] < c[4] and c[2] < a[4] and a[3] < c[5] and c[3] < a[5]:
                    windows[i] = (a[0], a[1] + c[1], min(a[2], c[2]), min(a[3], c[3]), max(a[4], c[4]), max(a[5], c[5]))
                    del windows[k]
                    merged = True
                    break
            if merged:
                break
    return windows


_MARGIN = 2  # level pixels around the sensor on each level canvas


def compose(images: list[PathImage], grid: SensorGrid, shifts_px: list[tuple[float, float]] | None = None,
            weights: list[float] | None = None, out: NDArray[np.float32] | None = None) -> NDArray[np.float32]:
    """Sum path images on the full-resolution sensor [W/m²] (H × W, float32).

    Parameters
    ----------
    images:
        The path images.
    grid:
        The sensor.
    shifts_px:
        Optional per-image displacement (dx, dy) [sensor px] (bilinear, fractional allowed).
    weights:
        Optional per-image factors.
    out:
        Optional array to add into.
    """
    if out is None:
        out = np.zeros((grid.height, grid.width), dtype=np.float32)
    if not images:
        return out
    canvases: dict[int, np.ndarray] = {}

    def canvas(b: int) -> np.ndarray:
        if b not in canvases:
            rows, cols = grid.level_shape(b)
            canvases[b] = np.zeros((rows + 2 * _MARGIN, cols + 2 * _MARGIN), dtype=np.float64)
        return canvases[b]

    for n, im in enumerate(images):
        b = im.level
        sx, sy = shifts_px[n] if shifts_px is not None else (0.0, 0.0)
        scale = 1.0 if weights is None else float(weights[n])
        _add_shifted(canvas(b), im.data, im.x0 + _MARGIN + sx / b, im.y0 + _MARGIN + sy / b, scale)
    # Coarse to fine: each level is upsampled ×2 into the next finer one (a tent of tents); the
    # last step adds level 2 and the level-1 images straight into ``out``.
    b = max(canvases)
    while b > 2:
        if b in canvases:
            _upsample2_add(canvas(b // 2), canvases[b], float(_MARGIN))
        b //= 2
    if 2 in canvases:
        fine = canvases.get(1)
        _upsample2_finish(out, fine if fine is not None else canvases[2], fine is not None, canvases[2], float(_MARGIN))
    else:
        out += canvases[1][_MARGIN: _MARGIN + grid.height, _MARGIN: _MARGIN + grid.width]
    return out


def compose_placed(placed: list[Placed], grid: SensorGrid, out: NDArray[np.float32] | None = None,
                   factor: float = 1.0) -> NDArray[np.float32]:
    """Sum of placed path images on ``grid`` [W/m²] (× ``factor``): the whole grid, or added into
    ``out`` over each image's window only (see :func:`compose` and :func:`compose_window`)."""
    images, shifts, weights = [p.image for p in placed], [p.shift for p in placed], [p.weight * factor for p in placed]
    if out is None:
        return compose(images, grid, shifts, weights)
    compose_window(images, grid, shifts, weights, out)
    return out
