"""The Mitsuba forward reference: converged irradiance on the sensor plane, path class by class.

Light of the sun simulator (a collimated beam with the solar disk's angular spread, uniform
radiance) is traced *forward and non-sequentially* through the lens as a Mitsuba scene
(:mod:`sunsim.optics.mitsuba_scene`: triangulated surface caps, the fast tracer's mount or the
lens mechanics of :mod:`sunsim.optics.mechanics`, the barrel, the sensor disk). Every ray is
intersected with the whole scene by Mitsuba (``Scene.ray_intersect``, Embree on ``llvm``,
OptiX on ``cuda``): whatever part it meets next is what it meets, so vignetting and clipping by
rings, spacers, iris blades, barrel and sensor package come from the geometry, not from a
sequence of apertures.

Path classes are estimated separately by *forced decisions*: a ray traced for class

* ``direct`` transmits at every glass surface (weight × T = 1 − R);
* ``ghost i-j`` reflects at the first meeting of surface i while travelling towards the sensor
  and at the next meeting of surface j while travelling back (weight × R), transmits elsewhere;
* ``scatter`` is scattered once by the first mechanical part it meets (Mitsuba's BSDF of the
  finish, sampled by ``BSDF.sample``; weight × f·cos/pdf) and transmits at glass,

and is recorded where it lands on the sensor plane; anything else it meets absorbs it. R is the
same coating/Fresnel table as the fast tracer's (:class:`~sunsim.optics.trace.lens_data.TraceLens`,
unpolarised, per band: the same physics shortcuts), so a difference between the two renderers
is a difference of geometry, colour and image formation. With ``dispersion`` (the default) each
ray carries one wavelength band and refracts with that band's indices (lateral and axial
colour, which the fast tracer leaves out); without, every ray refracts at the geometry band and
carries all bands, as in the fast tracer.

Sampling (seeded, :func:`sunsim.core.rng.component_rng`): ray directions uniform over the solar
disk; crossing points uniform over the plane z = 0 within the front face, mixed with a disk
around where a pilot batch found the class's contributing rays (defensive mixture: unbiased).
Each ray carries E·cos θ·A/(N·p) [W] for a 1 W/m² beam, split by the band weights (without
dispersion) or in one band drawn with probability ∝ its weight (with it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from sunsim.backend import mitsuba
from sunsim.core.errors import SunsimError
from sunsim.core.rng import component_rng
from sunsim.optics.trace.lens_data import TABLE_SIZE

MISS, GLASS, SENSOR, MECH = 0, 1, 2, 3
_SPAWN_MM = 2e-4
"""Offset [mm] of a new ray's origin off the surface it leaves (towards its side)."""


@dataclass(frozen=True)
class PathClass:
    """A path class: ``direct``, ``ghost i-j`` (first reflection at i, then at j < i) or ``scatter``."""

    name: str
    i: int = -1
    j: int = -1

    @classmethod
    def parse(cls, name: str) -> PathClass:
        """The class named ``name`` (``"direct"``, ``"ghost 12-11"``, ``"scatter"``)."""
        if name in ("direct", "scatter"):
            return cls(name)
        try:
            i, j = (int(x) for x in name.removeprefix("ghost ").split("-"))
        except ValueError:
            raise SunsimError(f"path class {name!r}: expected 'direct', 'scatter' or 'ghost I-J'") from None
        if not j < i:
            raise SunsimError(f"path class {name!r}: a ghost reflects at i, then at an earlier j < i")
        return cls(f"ghost {i}-{j}", i, j)


@dataclass(frozen=True, eq=False)
class ReferenceImage:
    """One class's converged image: ``image`` (H, W) irradiance [W/m²] for a 1 W/m² beam,
    ``power_w`` and its Monte-Carlo standard error ``power_se_w`` [W] on the sensor, ``rays``
    traced, ``hits`` landing on the sensor."""

    name: str
    image: NDArray[np.float64]
    power_w: float
    power_se_w: float
    rays: int
    hits: int
    extra: dict = field(default_factory=dict)


class ReferenceScene:
    """The lens as a Mitsuba scene for the forward reference, built from a fast
    :class:`~sunsim.optics.render.Renderer` (its lens, stop, bands, band weights, sensor grid).

    ``mechanics``: None / False = the fast tracer's mount (rims, annular stop, barrel); True or a
    :class:`~sunsim.optics.mechanics.MechanicsSpec` = the lens mechanics.

    ``dispersion``: each sun ray carries one wavelength band, drawn with the band weights, and
    refracts with that band's indices (the glass dispersion: lateral and axial colour); False =
    every ray refracts at the geometry band and carries all bands, as the fast tracer does.
    """

    def __init__(self, renderer, mechanics=None, *, rings: int = 48, sectors: int = 192, dispersion: bool = True):
        from sunsim.optics.mitsuba_scene import scene_dict

        mi = mitsuba()
        import drjit as dr

        self.renderer = renderer
        self.lens = renderer.lens
        self.grid = renderer.grid
        self.alpha_rad = float(renderer.alpha_rad)
        self.band_weights = np.asarray(renderer.band_weights, np.float64)
        self.mechanics = bool(mechanics)
        model = renderer.scene.lens
        stop_r = float(self.lens.semi_aperture[self.lens.stop_index])
        d = scene_dict(model, stop_r, rings=rings, sectors=sectors, lights=False,
                       mechanics=mechanics if mechanics else None)
        sa = float(self.lens.semi_aperture[-1])
        d["sensor"] = {"type": "disk", "id": "sensor",
                       "to_world": mi.ScalarTransform4f().translate([0.0, 0.0, float(self.lens.sensor_z)]).scale([sa, sa, 1.0]),
                       "bsdf": {"type": "diffuse"}}
        self.scene = mi.load_dict(d)
        shapes = self.scene.shapes()
        ids = [int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0]) for s in shapes]
        self.role = np.zeros(max(ids) + 1, np.int8)
        self.surface = np.full(max(ids) + 1, -1, np.int32)
        for sid, s in zip(ids, shapes):
            name = s.id()
            if name.startswith("surface_"):
                self.role[sid], self.surface[sid] = GLASS, int(name.split("_")[1])
            elif name == "sensor":
                self.role[sid], self.surface[sid] = SENSOR, self.lens.sensor_index
            else:
                self.role[sid] = MECH
        g = self.lens.geometry_band
        self.n_before = self.lens.n_before[:, g].astype(np.float64)
        self.n_after = self.lens.n_after[:, g].astype(np.float64)
        self.dispersion = bool(dispersion)
        self.n_before_bands = self.lens.n_before.astype(np.float64)
        """Refractive index before each surface per band (S, bands)."""
        self.n_after_bands = self.lens.n_after.astype(np.float64)
        self.table = np.stack([self.lens.r_forward, self.lens.r_backward]).astype(np.float64)  # (2, S, B, T)
        zmin = [float(v.bbox().min.z) for v in d.values() if isinstance(v, mi.Mesh)]
        self.start_z = min([0.0, *zmin]) - 0.5
        """Axial position [mm] where sun rays start (in front of every part)."""
        self.entry_radius = float(self.lens.barrel_radius) + 1.0

    # -- one step ------------------------------------------------------------------------------
    def intersect(self, o: NDArray[np.float64], d: NDArray[np.float64]):
        """(role, surface, hit point (n, 3) [mm], unit normal (n, 3), si) of rays o + t d."""
        mi = mitsuba()
        import drjit as dr

        f32 = np.float32
        ray = mi.Ray3f(mi.Point3f(*(np.ascontiguousarray(o[:, i], f32) for i in range(3))),
                       mi.Vector3f(*(np.ascontiguousarray(d[:, i], f32) for i in range(3))))
        si = self.scene.ray_intersect(ray)
        sid = dr.reinterpret_array(mi.UInt32, si.shape)
        dr.eval(sid, si.p, si.sh_frame.n)
        sid = sid.numpy()
        p = np.stack([si.p.x.numpy(), si.p.y.numpy(), si.p.z.numpy()], -1).astype(np.float64)
        n = np.stack([si.sh_frame.n.x.numpy(), si.sh_frame.n.y.numpy(), si.sh_frame.n.z.numpy()], -1).astype(np.float64)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        return self.role[sid], self.surface[sid], p, n, si

    def reflectance(self, k: NDArray[np.int32], cos_i: NDArray[np.float64], forward: NDArray[np.bool_]) -> NDArray[np.float64]:
        """R (n, bands) of surfaces ``k`` at cos(AOI) ``cos_i`` for the direction of travel."""
        u = np.clip(cos_i, 0.0, 1.0) * (TABLE_SIZE - 1)
        i0 = np.minimum(np.floor(u).astype(np.int64), TABLE_SIZE - 2)
        fr = (u - i0)[:, None]
        _, ns, nb, nt = self.table.shape
        side = np.where(forward, 0, 1)
        flat = (((side * ns + k)[:, None] * nb + np.arange(nb)[None, :]) * nt + i0[:, None])
        t = self.table.reshape(-1)
        a, b = t[flat], t[flat + 1]
        return a + (b - a) * fr

    def aim_targets(self, p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """For points ``p`` (n, 3) [mm] on the mechanics: the bounding sphere (centre z [mm],
        radius [mm], on the axis) of the next refracting surface's clear cap, or of the sensor,
        towards the sensor (+z); radius 0 where there is none."""
        z_lo, cz, rad = self._aim
        k = np.searchsorted(z_lo, p[:, 2] + 1e-3, side="right")
        has = k < len(z_lo)
        kk = np.minimum(k, len(z_lo) - 1)
        return np.where(has, cz[kk], 0.0), np.where(has, rad[kk], 0.0)

    @cached_property
    def _aim(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        from sunsim.optics.mitsuba_scene import _sag

        lens = self.lens
        rows = []
        for k in range(lens.count):
            optic = k == lens.sensor_index or self.n_before[k] != self.n_after[k]
            if not optic:
                continue
            c, sa, z = float(lens.curvature[k]), float(lens.semi_aperture[k]), float(lens.z[k])
            sag = float(_sag(c, np.float64(sa)))
            rows.append((min(z, z + sag), z + 0.5 * sag, math.hypot(sa, 0.5 * sag)))
        rows.sort()
        a = np.array(rows, np.float64)
        return np.maximum.accumulate(a[:, 0]), a[:, 1], a[:, 2]

    def scatter_sample(self, si, sel: NDArray[np.bool_], rng: np.random.Generator, p: NDArray[np.float64] | None = None,
                       aim: float = 0.0):
        """Scattered directions at the hits ``sel`` (n, 3) and their weights f·cos/pdf (n,).

        ``aim`` = 0: Mitsuba's BSDF sampling alone. ``aim`` > 0 (needs the hit points ``p``): a
        one-sample mixture — with probability ``aim`` a direction uniform in the cone towards the
        next refracting surface's (or the sensor's) bounding sphere (:meth:`aim_targets`), else a
        BSDF sample — weighted by f·cos over the mixture's pdf (balance heuristic). Unbiased for
        any ``aim`` < 1 (every direction the BSDF can scatter into keeps a positive pdf); most of
        the cone's samples head where light can still reach the sensor, which BSDF sampling
        alone hits a few times in 10³."""
        mi = mitsuba()
        import drjit as dr

        n = len(sel)
        ctx = mi.BSDFContext()
        bsdf = si.bsdf()
        m = np.zeros(n)
        use_cone = np.zeros(n, bool)
        if aim > 0 and p is not None:
            cz, rad = self.aim_targets(p)
            axis = np.c_[-p[:, :2], cz - p[:, 2]]
            dist = np.linalg.norm(axis, axis=1)
            ok = sel & (rad > 0) & (dist > 1.0001 * rad)
            axis = axis / np.maximum(dist, 1e-30)[:, None]
            cos_max = np.sqrt(np.clip(1.0 - (rad / np.maximum(dist, 1e-30)) ** 2, 0.0, 1.0))
            m = np.where(ok, float(aim), 0.0)
            use_cone = rng.random(n) < m
            cz_ = 1.0 - rng.random(n) * (1.0 - cos_max)
            sz_ = np.sqrt(np.maximum(0.0, 1.0 - cz_ * cz_))
            ph = 2 * math.pi * rng.random(n)
            helper = np.where((np.abs(axis[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
            e1 = np.cross(axis, helper)
            e1 /= np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-30)
            e2 = np.cross(axis, e1)
            cone_dir = (sz_ * np.cos(ph))[:, None] * e1 + (sz_ * np.sin(ph))[:, None] * e2 + cz_[:, None] * axis
        s1 = mi.Float(rng.random(n).astype(np.float32))
        s2 = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
        bs, weight = bsdf.sample(ctx, si, s1, s2, mi.Bool(sel & ~use_cone))
        wo = si.to_world(bs.wo)
        dr.eval(wo, weight, bs.pdf)
        dirs = np.stack([wo.x.numpy(), wo.y.numpy(), wo.z.numpy()], -1).astype(np.float64)
        w = (weight.x.numpy() + weight.y.numpy() + weight.z.numpy()).astype(np.float64) / 3.0
        if not use_cone.any() and not m.any():
            return dirs, np.where(sel & np.isfinite(w), w, 0.0)
        pdf_b = bs.pdf.numpy().astype(np.float64)
        value = w * pdf_b  # f·cos of the BSDF samples
        if use_cone.any():
            f32 = np.float32
            cw = mi.Vector3f(*(np.ascontiguousarray(cone_dir[:, i], f32) for i in range(3)))
            local = si.to_local(cw)
            act = mi.Bool(use_cone)
            ev = bsdf.eval(ctx, si, local, act)
            pc = bsdf.pdf(ctx, si, local, act)
            dr.eval(ev, pc)
            ev = (ev.x.numpy() + ev.y.numpy() + ev.z.numpy()).astype(np.float64) / 3.0
            dirs = np.where(use_cone[:, None], cone_dir, dirs)
            value = np.where(use_cone, ev, value)
            pdf_b = np.where(use_cone, pc.numpy().astype(np.float64), pdf_b)
        inside = np.sum(dirs * axis, axis=1) >= cos_max
        pdf_c = np.where(inside & (m > 0), 1.0 / (2 * math.pi * np.maximum(1.0 - cos_max, 1e-300)), 0.0)
        mix = (1.0 - m) * pdf_b + m * pdf_c
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(mix > 0, value / mix, 0.0)
        return dirs, np.where(sel & np.isfinite(out), out, 0.0)


def _policy(ci, cj, phase, k, forward, at_sensor):
    """Which glass/sensor meetings reflect for rays of classes (ci, cj) (−1: direct or scatter;
    forced decisions, module docstring)."""
    return (((phase == 0) & (k == ci) & forward) | ((phase == 1) & (k == cj) & ~forward & ~at_sensor)) & (ci >= 0)


def trace_class(ref: ReferenceScene, cls: PathClass | list[PathClass], o, d, w, rng: np.random.Generator,
                max_events: int = 64, ray_class: NDArray[np.integer] | None = None, aim: float = 0.0):
    """Trace rays (origins o, directions d (n, 3) [mm], powers w (n, bands) [W]) for ``cls``
    (or, with ``ray_class``, ray r for ``cls[ray_class[r]]``: many classes in one wavefront).

    ``aim``: the scatter class's direction sampling (:meth:`ReferenceScene.scatter_sample`).

    Returns (index of each recorded ray, x, y [mm] on the sensor plane, power (m, bands) [W])."""
    o, d, w = o.copy(), d.copy(), w.copy()
    n = len(o)
    band = np.argmax(w, axis=1) if ref.dispersion else None  # a dispersive ray carries one band
    classes = cls if isinstance(cls, list) else [cls]
    rc = np.zeros(n, np.int64) if ray_class is None else np.asarray(ray_class, np.int64)
    ci_all = np.array([c.i for c in classes])[rc]
    cj_all = np.array([c.j for c in classes])[rc]
    done_all = np.array([0 if c.name == "direct" else 2 for c in classes], np.int8)[rc]  # phase in which a landing counts
    scatter_all = np.array([c.name == "scatter" for c in classes])[rc]
    phase = np.zeros(n, np.int8)
    alive = np.ones(n, bool)
    rec_i, rec_x, rec_y, rec_w = [], [], [], []
    for _ in range(max_events):
        idx = np.nonzero(alive)[0]
        if idx.size == 0:
            break
        oo, dd, ww, ph = o[idx], d[idx], w[idx], phase[idx]
        role, k, p, nrm, si = ref.intersect(oo, dd)
        keep = np.zeros(idx.size, bool)
        new_d = dd.copy()
        at_sensor = role == SENSOR
        forward = dd[:, 2] > 0
        cosn = np.sum(nrm * dd, axis=1)
        nrm = np.where((cosn > 0)[:, None], -nrm, nrm)  # normal against the ray
        cos_i = np.clip(np.abs(cosn), 0.0, 1.0)
        optic = (role == GLASS) | at_sensor
        kk = np.where(optic, k, 0)
        r = ref.reflectance(kk, cos_i, forward)
        refl = optic & _policy(ci_all[idx], cj_all[idx], ph, kk, forward, at_sensor)
        # landings that count
        land = at_sensor & ~refl & (ph == done_all[idx])
        if land.any():
            rec_i.append(idx[land])
            rec_x.append(p[land, 0])
            rec_y.append(p[land, 1])
            rec_w.append(ww[land])
        # reflections
        d_r = dd + 2.0 * cos_i[:, None] * nrm
        new_d[refl] = d_r[refl]
        ww[refl] *= r[refl]
        ph[refl] += 1
        keep |= refl
        # transmissions through glass
        glass_t = (role == GLASS) & ~refl
        if glass_t.any():
            if band is None:
                nb, na = ref.n_before[kk], ref.n_after[kk]
            else:
                bb = band[idx]
                nb, na = ref.n_before_bands[kk, bb], ref.n_after_bands[kk, bb]
            n_from = np.where(forward, nb, na)
            n_to = np.where(forward, na, nb)
            eta = n_from / n_to
            k2 = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
            ok = glass_t & (k2 >= 0)
            d_t = eta[:, None] * dd + (eta * cos_i - np.sqrt(np.maximum(k2, 0.0)))[:, None] * nrm
            new_d[ok] = d_t[ok]
            ww[ok] *= 1.0 - r[ok]
            keep |= ok
        # mechanics: scattered once for the scatter class, else absorbed
        if scatter_all.any():
            sc = (role == MECH) & (ph == 0) & scatter_all[idx]
            if sc.any():
                dirs, bw = ref.scatter_sample(si, sc, rng, p, aim)
                good = sc & (bw > 0)
                new_d[good] = dirs[good]
                ww[good] *= bw[good, None]
                ph[good] = 2
                keep |= good
        # move on
        new_d /= np.linalg.norm(new_d, axis=1, keepdims=True)
        side = np.sign(np.sum(new_d * nrm, axis=1))[:, None]
        o[idx] = p + side * _SPAWN_MM * nrm
        d[idx], w[idx], phase[idx] = new_d, ww, ph
        alive[idx] = keep & (ww.max(axis=1) > 0)
    if not rec_i:
        z = np.zeros(0)
        return np.zeros(0, np.int64), z, z, np.zeros((0, w.shape[1]))
    return np.concatenate(rec_i), np.concatenate(rec_x), np.concatenate(rec_y), np.concatenate(rec_w)


def _sun_rays(ref: ReferenceScene, sun_cam, count: int, rng: np.random.Generator, focus: tuple[float, float, float] | None,
              mix: float = 0.85):
    """Sun rays crossing z = 0 within the entry disk (and, with weight ``mix``, within the
    ``focus`` disk (x, y, radius) [mm]); powers for a 1 W/m² beam [W] per band."""
    from sunsim.optics.trace.sampling import camera_to_lens, offset_direction

    a = ref.alpha_rad
    # directions uniform over the solar disk (tangent-plane offsets, exact on the sphere)
    rr = a * np.sqrt(rng.random(count))
    ph = 2 * math.pi * rng.random(count)
    delta = np.stack([rr * np.cos(ph), rr * np.sin(ph)], -1)
    d = camera_to_lens(offset_direction(np.asarray(sun_cam, np.float64), delta))
    big = ref.entry_radius

    def disk(n, r):
        t = r * np.sqrt(rng.random(n))
        q = 2 * math.pi * rng.random(n)
        return np.stack([t * np.cos(q), t * np.sin(q)], -1)

    xy = disk(count, big)
    a_big = math.pi * big * big
    dens = np.full(count, (1.0 if focus is None else 1.0 - mix) / a_big)
    if focus is not None:
        fx, fy, fr = focus
        pick = rng.random(count) < mix
        xy[pick] = disk(int(pick.sum()), fr) + (fx, fy)
        inside_big = np.hypot(xy[:, 0], xy[:, 1]) <= big
        inside_f = np.hypot(xy[:, 0] - fx, xy[:, 1] - fy) <= fr
        dens = np.where(inside_big, (1.0 - mix) / a_big, 0.0) + np.where(inside_f, mix / (math.pi * fr * fr), 0.0)
    z0 = ref.start_z
    o = np.c_[xy, np.zeros(count)] + d * (z0 / d[:, 2])[:, None]  # back along d to z = z0
    cell_m2 = 1e-6 / (count * dens)
    bw = ref.band_weights
    if ref.dispersion:  # one band per ray, drawn with the band weights (unbiased for every band)
        band = rng.choice(len(bw), size=count, p=bw / bw.sum())
        w = np.zeros((count, len(bw)))
        w[np.arange(count), band] = np.abs(d[:, 2]) * cell_m2 * bw.sum()
    else:
        w = (np.abs(d[:, 2]) * cell_m2)[:, None] * bw[None, :]
    return o, d, w, xy


def trace_class_rays(ref: ReferenceScene, sun_cam, cls: PathClass | str, rays: int = 200_000, seed: int = 0,
                     aim: float = 0.0, skip_if_pilot_empty: bool = False):
    """Sun rays of one path class traced to the sensor plane for the camera-frame sun vector
    ``sun_cam`` and a 1 W/m² beam: a pilot of ``rays``/4 rays finds the contributing part of
    the entry plane, then ``rays`` rays are traced (``aim``: the scatter class's direction
    sampling, :meth:`ReferenceScene.scatter_sample`). Returns (index of each landing ray, x, y
    [mm] in the lens frame's sensor plane, power (m, bands) [W]); with
    ``skip_if_pilot_empty`` no main rays are traced when the pilot found none (empty arrays)."""
    cls = PathClass.parse(cls) if isinstance(cls, str) else cls
    rng = component_rng(seed, f"mitsuba-reference {cls.name}")
    pilot = max(rays // 4, 1000)
    o, d, w, xy = _sun_rays(ref, sun_cam, pilot, rng, None)
    i, *_ = trace_class(ref, cls, o, d, w, rng, aim=aim)
    if skip_if_pilot_empty and i.size == 0:
        z = np.zeros(0)
        return np.zeros(0, np.int64), z, z, np.zeros((0, len(ref.band_weights)))
    o, d, w, _ = _sun_rays(ref, sun_cam, rays, rng, _focus(xy[i], ref.entry_radius))
    return trace_class(ref, cls, o, d, w, rng, aim=aim)


def render_class(ref: ReferenceScene, sun_cam, cls: PathClass | str, rays: int = 200_000, seed: int = 0,
                 aim: float = 0.0) -> ReferenceImage:
    """The converged image of one path class for the camera-frame sun vector ``sun_cam`` and a
    1 W/m² beam (rays as :func:`trace_class_rays`)."""
    cls = PathClass.parse(cls) if isinstance(cls, str) else cls
    i, x, y, pw = trace_class_rays(ref, sun_cam, cls, rays, seed, aim)
    g = ref.grid
    px, py = g.to_pixels(x, y)
    col, row = np.floor(px + 0.5).astype(np.int64), np.floor(py + 0.5).astype(np.int64)
    on = (col >= 0) & (col < g.width) & (row >= 0) & (row < g.height)
    power = pw.sum(axis=1)
    img = np.bincount(row[on] * g.width + col[on], weights=power[on], minlength=g.width * g.height)
    img = img.reshape(g.height, g.width) / (g.pitch_mm * 1e-3) ** 2
    total, se = power_and_error(i[on], power[on], rays)
    return ReferenceImage(cls.name, img, total, se, rays, int(on.sum()),
                          {"mechanics": ref.mechanics, "aim": aim})


def power_and_error(index: NDArray[np.int64], power: NDArray[np.float64], rays: int) -> tuple[float, float]:
    """Total power [W] of landings (ray ``index``, ``power`` [W]) of ``rays`` sun rays and its
    Monte-Carlo standard error [W] (from the per-ray sums)."""
    per_ray = np.zeros(rays)
    np.add.at(per_ray, index, power)
    return float(per_ray.sum()), float(np.std(per_ray) * math.sqrt(rays))


def image_stats(img: NDArray[np.floating], pitch_mm: float) -> dict[str, float]:
    """Power [W] (for an image in W/m²), centroid (cx, cy) [px] and RMS radius [px] of an image."""
    img = np.asarray(img, np.float64)
    tot = float(img.sum())
    if tot <= 0:
        return {"power_w": 0.0, "cx": math.nan, "cy": math.nan, "rms_px": math.nan}
    yy, xx = np.mgrid[: img.shape[0], : img.shape[1]]
    cx, cy = float((img * xx).sum() / tot), float((img * yy).sum() / tot)
    rms = math.sqrt(float((img * ((xx - cx) ** 2 + (yy - cy) ** 2)).sum() / tot))
    return {"power_w": tot * (pitch_mm * 1e-3) ** 2, "cx": cx, "cy": cy, "rms_px": rms}


def _focus(xy: NDArray[np.float64], entry_radius: float) -> tuple[float, float, float] | None:
    """The disk (x, y, r) [mm] around pilot crossing points ``xy`` of contributing rays."""
    if len(xy) < 20:
        return None
    c = xy.mean(axis=0)
    rad = float(np.max(np.hypot(*(xy - c).T))) * 1.15 + 0.3
    return (float(c[0]), float(c[1]), rad) if rad < entry_radius else None


def transmission_factors(plain: ReferenceScene, mech: ReferenceScene, sun_cam, classes: list[PathClass | str],
                         rays: int = 20_000, seed: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per class: (factor, standard error) of its power on the sensor's active area with the mechanics
    over that without (the fast tracer's mount), the same rays traced through both scenes (so
    the ratio's noise is only that of the rays the mechanics change); NaN where none lands.
    All classes go through one wavefront per scene."""
    cls = [PathClass.parse(c) if isinstance(c, str) else c for c in classes]
    rng = component_rng(seed, "mitsuba-clipping " + " ".join(c.name for c in cls))
    m = len(cls)
    npilot = max(rays // 4, 4000)
    parts = [_sun_rays(plain, sun_cam, npilot, rng, None) for _ in cls]
    rc = np.repeat(np.arange(m), npilot)
    i, *_ = trace_class(plain, cls, *(np.concatenate([p[q] for p in parts]) for q in range(3)), rng, ray_class=rc)
    xy = np.concatenate([p[3] for p in parts])
    parts = [_sun_rays(plain, sun_cam, rays, rng, _focus(xy[i[rc[i] == c]], plain.entry_radius)) for c in range(m)]
    o, d, w = (np.concatenate([p[q] for p in parts]) for q in range(3))
    rc = np.repeat(np.arange(m), rays)
    per = []
    g = plain.grid
    for ref in (plain, mech):
        i, x, y, pw = trace_class(ref, cls, o, d, w, rng, ray_class=rc)
        px, py = g.to_pixels(x, y)
        on = (px > -0.5) & (px < g.width - 0.5) & (py > -0.5) & (py < g.height - 0.5)  # the active area
        v = np.zeros(m * rays)
        np.add.at(v, i[on], pw[on].sum(axis=1))
        per.append(v.reshape(m, rays))
    a, b = per
    sa = a.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(sa > 0, b.sum(axis=1) / sa, np.nan)
        se = np.where(sa > 0, np.std(b - f[:, None] * a, axis=1) * math.sqrt(rays) / sa, np.nan)
    return f, se


def transmission_factor(plain: ReferenceScene, mech: ReferenceScene, sun_cam, cls: PathClass | str, rays: int = 50_000,
                        seed: int = 0) -> tuple[float, float]:
    """:func:`transmission_factors` of one class."""
    f, se = transmission_factors(plain, mech, sun_cam, [cls], rays, seed)
    return float(f[0]), float(se[0])
