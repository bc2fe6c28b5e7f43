"""The sequential ray tracer: one Dr.Jit loop that walks every ray through its path's events.

Each ray carries the index of its path (a row of a :class:`PathTable`); one loop iteration is
one event of that path — intersect the surface, apply its aperture, refract or reflect, weigh
by Fresnel. Any mix of paths (direct, ghosts, bundles, scatter) runs in one kernel launch; lens
data, event lists and reflectance tables are gathered from packed arrays and the traced
function is frozen (``drjit.freeze``), so new sun directions or ray sets neither recompile
nor re-trace Python.

Geometry (lens frame, mm): surface k is the sphere through its vertex (0, 0, z_k) with
curvature c; with o' = o − (0, 0, z_k) the ray o + t·d meets it where
``c|o' + t d|² − 2(o'_z + t d_z) = 0``; the root on the vertex side is
``t = C / (−B + sign(−B)·√(B² − cC))`` with ``B = c(o'·d) − d_z`` and ``C = c|o'|² − 2o'_z``,
exact and stable for any curvature, flat included. The unit normal there is
``(c x, c y, c z' − 1)``. Refraction is the vector form of Snell's law, reflection the mirror
formula; both keep |d| = 1.

Weights: each ray carries one power [W] per wavelength band; its geometry is traced at the
lens's geometry wavelength (shortcut, README "Model limits": the band weights differ, the
paths do not — lateral and axial colour are left out). At each surface the clear aperture
passes the fraction ``a = smoothstep(clamp((r_ap − r)/w + ½, 0, 1))``: a *soft* edge of width
w = footprint·soft, soft being the ray lattice's spacing and footprint the path's own lattice
scale at that event (:mod:`~sunsim.optics.trace.footprint`), so the edge is about one lattice
cell wide where the rays are. It keeps images smooth in the sun direction as lattice rays
cross an edge; soft = 0 gives a hard edge. The rest is *clipped*
(absorbed by the mount). A transmission passes 1 − R and *splits off* R (what a reflection path
follows); a reflection passes R and leaves 1 − R to its parent path. A ray that misses a
surface, leaves its spherical cap or is totally reflected cannot go on: its weight is clipped
(miss) or split off (TIR). Rays an aperture clipped are still traced geometrically (with zero
weight), so that lattice neighbours of rays that pass have positions to form cells with.

Barrel: in an air gap, a ray that would reach the next surface outside the barrel radius (or
miss it) meets the barrel wall first; its weight is clipped there and, on request, recorded
(position, direction, power per band) as the source of barrel scatter. The wall takes the
same smoothstep share over one soft-edge width about the barrel radius, the rest going to the
surface's mount ring, so the wall power changes smoothly with the sun direction too.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sunsim.backend import mitsuba
from sunsim.optics.trace.lens_data import TABLE_SIZE, TraceLens
from sunsim.optics.trace.paths import Mode, Path

_S = 8  # per-surface stride of the packed parameter array
_EPS_T = 1e-6  # mm: a surface this far behind a ray's origin still counts as ahead


def drjit_backend():
    """``(drjit, array module)``: ``drjit.cuda`` when :func:`sunsim.backend.mitsuba` chose a
    ``cuda`` variant, else ``drjit.llvm`` (the default, also for a ``scalar`` variant: the
    tracer needs a JIT backend). Imported after the backend checked libLLVM / CUDA."""
    mi = mitsuba()
    import drjit as dr

    if mi.variant().startswith("cuda"):
        import drjit.cuda as jit
    else:
        if not mi.variant().startswith("llvm"):
            from sunsim._llvm import ensure_llvm

            ensure_llvm()
        import drjit.llvm as jit
    return dr, jit


drjit_llvm = drjit_backend
"""Former name of :func:`drjit_backend` (it is no longer bound to ``drjit.llvm``)."""


def aligned(values, dtype) -> np.ndarray:
    """A contiguous copy of ``values`` in 64-byte-aligned memory.

    Dr.Jit wraps numpy memory without copying and compiles the buffer's alignment into the
    kernel; arrays of varying alignment would recompile identical kernels.
    """
    a = np.asarray(values, dtype=dtype).ravel()
    buf = np.empty(a.nbytes + 64, dtype=np.uint8)
    off = (-buf.ctypes.data) % 64
    out = buf[off: off + a.nbytes].view(dtype)
    out[:] = a
    return out


@dataclass(frozen=True, eq=False)
class PackedLens:
    """A :class:`TraceLens` as Dr.Jit arrays, built once per lens.

    ``surf``: per surface [c, z, semi-aperture, footprint, air before, air after, n before,
    n after] (indices at the geometry wavelength); ``barrel``: [radius, z start, z end];
    ``table``: reflectance, entry ((side · surfaces + k) · bands + band) · TABLE_SIZE + i.
    """

    lens: TraceLens
    surf: object
    barrel: object
    table: object

    @classmethod
    def pack(cls, lens: TraceLens) -> PackedLens:
        """Pack ``lens`` (one evaluation)."""
        dr, jit = drjit_backend()
        n = lens.count
        g = lens.geometry_band
        p = np.zeros((n, _S), dtype=np.float32)
        p[:, 0], p[:, 1], p[:, 2], p[:, 3] = lens.curvature, lens.z, lens.semi_aperture, lens.footprint
        p[:, 4] = [lens.medium_is_air(k, after=False) for k in range(n)]
        p[:, 5] = [lens.medium_is_air(k, after=True) for k in range(n)]
        p[:, 6], p[:, 7] = lens.n_before[:, g], lens.n_after[:, g]
        barrel = np.array([lens.barrel_radius, *lens.barrel_z], dtype=np.float32)
        table = np.concatenate([lens.r_forward.ravel(), lens.r_backward.ravel()])
        out = cls(lens, jit.Float(aligned(p, np.float32)), jit.Float(aligned(barrel, np.float32)),
                  jit.Float(aligned(table, np.float32)))
        dr.eval(out.surf, out.barrel, out.table)
        return out


@dataclass(frozen=True, eq=False)
class PathTable:
    """Event lists of several paths as Dr.Jit arrays; a ray's path index is a row here.

    ``events``: surface · 4 + mode, rows of ``stride`` entries; ``foot``: the footprint scale
    of each event (:mod:`~sunsim.optics.trace.footprint`), same layout; ``meta``: per path
    [event count, ledger start].
    """

    paths: tuple[Path, ...]
    events: object
    foot: object
    meta: object
    stride: int

    @classmethod
    def pack(cls, paths: list[Path] | tuple[Path, ...], lens: TraceLens) -> PathTable:
        """Pack ``paths`` (any mix of kinds) of ``lens``."""
        from sunsim.optics.trace.footprint import path_footprints

        dr, jit = drjit_backend()
        stride = max(len(p.events) for p in paths)
        ev = np.zeros((len(paths), stride), dtype=np.uint32)
        foot = np.ones((len(paths), stride), dtype=np.float32)
        meta = np.zeros((len(paths), 2), dtype=np.uint32)
        for r, path in enumerate(paths):
            ev[r, : len(path.events)] = [k * 4 + int(m) for k, m in path.events]
            foot[r, : len(path.events)] = path_footprints(lens, path)
            meta[r] = (len(path.events), path.ledger_start)
        out = cls(tuple(paths), jit.UInt32(aligned(ev, np.uint32)), jit.Float(aligned(foot, np.float32)),
                  jit.UInt32(aligned(meta, np.uint32)), stride)
        dr.eval(out.events, out.foot, out.meta)
        return out

    def index(self, path: Path) -> int:
        """Row of ``path``."""
        return self.paths.index(path)


@dataclass(frozen=True)
class Rays:
    """A batch of rays (numpy; lengths in mm, powers in W).

    ``origin``/``direction``: (n, 3) lens-frame origins and unit directions; ``power``:
    (n, bands) power per band; ``path``: (n,) row in the :class:`PathTable`; ``soft``: (n,)
    soft-edge scale [mm] (the lattice spacing; 0 = hard apertures).
    """

    origin: NDArray[np.float32]
    direction: NDArray[np.float32]
    power: NDArray[np.float32]
    path: NDArray[np.uint32]
    soft: NDArray[np.float32]

    @property
    def count(self) -> int:
        """Number of rays."""
        return int(self.power.shape[0])

    @staticmethod
    def concat(batches: list[Rays]) -> Rays:
        """All batches in one."""
        return Rays(*(np.concatenate([getattr(b, f) for b in batches]) for f in ("origin", "direction", "power", "path", "soft")))


@dataclass(frozen=True)
class TraceResult:
    """Per-ray results (numpy; lengths in mm, powers in W, per band as the last axis).

    ``x, y``: landing point on the sensor plane (NaN where the ray did not get there
    geometrically); ``arrived``: power incident on the sensor plane (bundles: power leaving the
    front); ``detected``: the part the sensor absorbs, arrived × (1 − R_sensor). Ledger
    (:mod:`sunsim.optics.trace.ledger`; None unless asked for): ``start``, the power where the
    path's own ledger starts, then ``clipped`` and ``split`` after that. Barrel wall (None
    unless asked for): ``wall_power``, ``wall_pos`` (n, 3), ``wall_dir`` (n, 3).
    """

    x: NDArray[np.float32]
    y: NDArray[np.float32]
    arrived: NDArray[np.float32]
    detected: NDArray[np.float32]
    start: NDArray[np.float32] | None = None
    clipped: NDArray[np.float32] | None = None
    split: NDArray[np.float32] | None = None
    wall_power: NDArray[np.float32] | None = None
    wall_pos: NDArray[np.float32] | None = None
    wall_dir: NDArray[np.float32] | None = None

    def take(self, sel) -> TraceResult:
        """The rays selected by ``sel`` (slice, mask or indices)."""
        return TraceResult(**{k: (None if v is None else v[sel]) for k, v in self.__dict__.items()})


def _walk(surf, barrel, table, events, efoot, meta, stride, nb, ns, o, d, w, path, soft, ledger, wall):
    """The traced loop (Dr.Jit, lazy). ``w`` is a list of ``nb`` Float; see :func:`trace`."""
    dr, jit = drjit_backend()
    Float, UInt32, Bool, Array3f = jit.Float, jit.UInt32, jit.Bool, jit.Array3f
    n = dr.width(path)
    zero = dr.zeros(Float, n)
    rb = dr.gather(Float, barrel, dr.zeros(UInt32, n))
    bz0 = dr.gather(Float, barrel, dr.full(UInt32, 1, n))
    bz1 = dr.gather(Float, barrel, dr.full(UInt32, 2, n))
    n_events = dr.gather(UInt32, meta, path * 2)
    lstart = dr.gather(UInt32, meta, path * 2 + 1)
    w = [Float(v) for v in w]
    start = [dr.select(lstart == 0, v, zero) for v in w]
    clipped = [Float(zero) for _ in range(nb)]
    split = [Float(zero) for _ in range(nb)]
    arrived = [Float(zero) for _ in range(nb)]
    detected = [Float(zero) for _ in range(nb)]
    wall_w = [Float(zero) for _ in range(nb)]
    state = (dr.zeros(UInt32, n), Array3f(o), Array3f(d), w, dr.full(Bool, True, n), start, clipped, split,
             dr.full(Float, dr.nan, n), dr.full(Float, dr.nan, n), arrived, detected,
             wall_w, Array3f(zero, zero, zero), Array3f(zero, zero, zero))

    def cond(step, o, d, w, active, *rest):
        return active

    def body(step, o, d, w, active, start, clipped, split, x, y, arrived, detected, wall_w, wall_p, wall_d):
        code = dr.gather(UInt32, events, path * stride + step)
        foot = dr.gather(Float, efoot, path * stride + step)
        k, mode = code // 4, code & 3
        counted = step >= lstart
        escape = mode == int(Mode.ESCAPE)
        is_t, is_r, is_a = mode == int(Mode.TRANSMIT), mode == int(Mode.REFLECT), mode == int(Mode.ARRIVE)
        ks = k * _S
        c = dr.gather(Float, surf, ks)
        zk = dr.gather(Float, surf, ks + 1)
        sa = dr.gather(Float, surf, ks + 2)
        forward = d.z > 0
        air = dr.gather(Float, surf, ks + dr.select(forward, UInt32(4), UInt32(5))) > 0.5
        n_from = dr.gather(Float, surf, ks + dr.select(forward, UInt32(6), UInt32(7)))
        n_to = dr.gather(Float, surf, ks + dr.select(forward, UInt32(7), UInt32(6)))
        # -- intersect the sphere (vertex side) --------------------------------------------
        ox, oy, oz = o.x, o.y, o.z - zk
        b = c * (ox * d.x + oy * d.y + oz * d.z) - d.z
        cc = c * (ox * ox + oy * oy + oz * oz) - 2.0 * oz
        disc = b * b - c * cc
        den = -b + dr.mulsign(dr.sqrt(dr.maximum(disc, 0.0)), -b)
        t = cc / den
        p = o + t * d
        geom = (disc >= 0) & (t > -_EPS_T) & (c * (p.z - zk) < 1.0) & dr.isfinite(t) & ~escape
        r2 = p.x * p.x + p.y * p.y
        width = dr.maximum(foot * soft, 1e-6)
        r = dr.sqrt(r2)
        ap = dr.clip((sa - r) / width + 0.5, 0.0, 1.0)
        ap = ap * ap * (3.0 - 2.0 * ap)  # smoothstep: no kinks as rays cross the edge
        # -- barrel wall in an air gap: the share beyond the barrel radius (soft, like apertures)
        a2 = d.x * d.x + d.y * d.y
        b2 = o.x * d.x + o.y * d.y
        c2 = o.x * o.x + o.y * o.y - rb * rb
        tw = (-b2 + dr.sqrt(dr.maximum(b2 * b2 - a2 * c2, 0.0))) / dr.maximum(a2, 1e-30)
        zw = o.z + tw * d.z
        wf = dr.clip((r - rb) / width + 0.5, 0.0, 1.0)
        wf = dr.select(geom, wf * wf * (3.0 - 2.0 * wf), 1.0)
        to_wall = air & ~escape & (wf > 0) & (a2 > 1e-12) & (tw > 0) & (zw >= bz0) & (zw <= bz1) & (c2 <= 0)
        wf = dr.select(to_wall, wf, 0.0)
        ap = dr.select(geom, ap * (1.0 - wf), 0.0)
        ap = dr.select(escape, 1.0, ap)
        # -- Fresnel ----------------------------------------------------------------------
        nrm = Array3f(c * p.x, c * p.y, c * (p.z - zk) - 1.0)
        nd = dr.dot(nrm, d)
        nrm = dr.select(nd > 0, -nrm, nrm)
        cos_i = dr.clip(dr.abs(nd), 0.0, 1.0)
        cos_i = dr.select(geom, cos_i, 1.0)
        eta = n_from / n_to
        k2 = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
        tir = is_t & (k2 < 0)
        u = cos_i * (TABLE_SIZE - 1)
        i0 = dr.minimum(UInt32(dr.floor(u)), TABLE_SIZE - 2)
        frac = u - Float(i0)
        base = ((dr.select(forward, UInt32(0), UInt32(1)) * ns + k) * nb) * TABLE_SIZE + i0
        first_wall = to_wall & (wall_w[0] == 0)
        out_w = []
        for bnd in range(nb):
            at = base + bnd * TABLE_SIZE
            refl = dr.lerp(dr.gather(Float, table, at, geom), dr.gather(Float, table, at + 1, geom), frac)
            refl = dr.select(tir, 1.0, dr.select(geom, refl, 0.0))
            w_in = w[bnd] * ap
            clipped[bnd] = dr.select(counted, clipped[bnd] + (w[bnd] - w_in), clipped[bnd])
            split[bnd] = dr.select(counted & (is_t | is_a), split[bnd] + w_in * refl, split[bnd])
            wall_w[bnd] = dr.select(first_wall, w[bnd] * wf, wall_w[bnd])
            arrived[bnd] = dr.select(is_a, w_in, dr.select(escape, w[bnd], arrived[bnd]))
            detected[bnd] = dr.select(is_a, w_in * (1.0 - refl), detected[bnd])
            wo = dr.select(is_t, w_in * (1.0 - refl), dr.select(is_r, w_in * refl, 0.0))
            wo = dr.select(escape, w[bnd], wo)
            start[bnd] = dr.select(step + 1 == lstart, wo, start[bnd])
            out_w.append(wo)
        wall_p = dr.select(first_wall, o + tw * d, wall_p)
        wall_d = dr.select(first_wall, d, wall_d)
        x = dr.select(is_a & geom, p.x, x)
        y = dr.select(is_a & geom, p.y, y)
        # -- move on -----------------------------------------------------------------------
        d_t = eta * d + (eta * cos_i - dr.sqrt(dr.maximum(k2, 0.0))) * nrm
        d_r = d + 2.0 * cos_i * nrm
        d = dr.select(is_r, d_r, dr.select(is_t, d_t, d))
        o = dr.select(escape, o, p)
        dead = ~escape & (~geom | tir)
        w = [dr.select(dead, 0.0, v) for v in out_w]
        step = step + 1
        active = (step < n_events) & ~dead & ~is_a & ~escape
        return step, o, d, w, active, start, clipped, split, x, y, arrived, detected, wall_w, wall_p, wall_d

    out = dr.while_loop(state, cond, body, label="sunsim_trace")
    res = {"x": out[8], "y": out[9], "arrived": out[10], "detected": out[11]}
    if ledger:
        res.update(start=out[5], clipped=out[6], split=out[7])
    if wall:
        res.update(wall_power=out[12], wall_pos=out[13], wall_dir=out[14])
    return res


@functools.cache
def _frozen(stride: int, nb: int, ns: int, ledger: bool, wall: bool):
    """The frozen trace function for one table layout and output set."""
    dr, _ = drjit_backend()

    def run(surf, barrel, table, events, efoot, meta, o, d, w, path, soft):
        return _walk(surf, barrel, table, events, efoot, meta, stride, nb, ns, o, d, w, path, soft, ledger, wall)

    return dr.freeze(run)


def trace(lens: PackedLens, table: PathTable, rays: Rays, *, ledger: bool = False, wall: bool = False) -> TraceResult:
    """Trace a batch of rays, each through its own path (one kernel launch).

    Parameters
    ----------
    lens, table:
        The packed lens and path table (``rays.path`` indexes ``table``).
    rays:
        The rays (numpy), powers per band [W].
    ledger:
        Also return each ray's ledger (start, clipped, split) [W].
    wall:
        Also record barrel-wall hits (power [W], position [mm], direction).

    Returns
    -------
    TraceResult
        Numpy arrays; per-band quantities have shape (n, bands).
    """
    dr, jit = drjit_backend()
    Float, UInt32, Array3f = jit.Float, jit.UInt32, jit.Array3f
    nb = lens.lens.bands.count
    if rays.count == 0:
        e1, e2 = np.zeros(0, np.float32), np.zeros((0, nb), np.float32)
        return TraceResult(e1, e1, e2, e2, *((e2, e2, e2) if ledger else (None,) * 3),
                           *((e2, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32)) if wall else (None,) * 3))
    o = Array3f(*(Float(aligned(rays.origin[:, i], np.float32)) for i in range(3)))
    d = Array3f(*(Float(aligned(rays.direction[:, i], np.float32)) for i in range(3)))
    w = [Float(aligned(rays.power[:, b], np.float32)) for b in range(nb)]
    run = _frozen(table.stride, nb, lens.lens.count, ledger, wall)
    out = run(lens.surf, lens.barrel, lens.table, table.events, table.foot, table.meta, o, d, w,
              UInt32(aligned(rays.path, np.uint32)), Float(aligned(rays.soft, np.float32)))
    dr.eval(out)
    conv = {}
    for key, v in out.items():
        if key in ("wall_pos",) or key == "wall_dir":
            conv[key] = np.stack([v.x.numpy(), v.y.numpy(), v.z.numpy()], axis=-1)
        elif isinstance(v, list):
            conv[key] = np.stack([b.numpy() for b in v], axis=-1)
        else:
            conv[key] = v.numpy()
    return TraceResult(**conv)
