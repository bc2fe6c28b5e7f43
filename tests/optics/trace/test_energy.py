"""Energy: the ledger closes, every interface has R + T = 1, and a plane-parallel window's ghosts
have the analytic intensity and offset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sunsim.optics.coatings import fresnel_rt
from sunsim.optics.trace import (
    Bands,
    Quality,
    SensorGrid,
    TraceLens,
    build_path_set,
    compose,
    render_paths,
)
from sunsim.optics.trace.kernel import PackedLens, PathTable, Rays, trace
from sunsim.optics.trace.ledger import energy_ledger, sun_direction_lens
from sunsim.optics.trace.lens_data import rt_closure_error
from sunsim.optics.trace.paths import direct_path, ghost_path
from sunsim.optics.trace.sampling import Lattice, Rect, sun_rays
from sunsim.optics.trace.scatter import ScatterModel, build_scatter, render_scatter


def test_r_plus_t_is_one_at_every_interface(lens):
    assert rt_closure_error(lens) < 1e-9
    bands = Bands.from_spectrum(_spectrum())
    tl = TraceLens.from_lens(lens, lens.stop_radius_for(5), bands)
    assert tl.rt_error < 1e-9


def _spectrum():
    from sunsim.core.spectrum import load_spectrum

    return load_spectrum("am0").scaled_to(1361.0)


@pytest.mark.parametrize("f_number, field", [(5.0, (1.0, 0.5)), (8.0, (3.5, -1.5))])
def test_ledger_closes(lens, f_number, field):
    bands = Bands.from_spectrum(_spectrum())
    tl = TraceLens.from_lens(lens, lens.stop_radius_for(f_number), bands)
    led = energy_ledger(tl, sun_direction_lens(*field), 1361.0 * np.asarray(bands.fractions), lattice_size=64)
    assert len(led.ghosts) == 78  # 13 reflecting surfaces (the stop does not reflect): 13·12/2
    assert abs(led.closure) < 1e-6
    # The hand-overs of the tree agree: direct → bundles, bundles → ghosts.
    assert led.bundle_start == pytest.approx(led.direct_split, rel=1e-6)
    assert led.ghost_start == pytest.approx(led.bundle_split, rel=1e-6)
    assert 0 < led.direct < led.input
    assert all(v >= 0 for v in led.ghosts.values()) and sum(led.ghosts.values()) > 0
    assert led.higher_orders > 0 and led.escaped > 0 and led.absorbed > 0


def window_lens(thickness=3.0, gap=2.0, n_glass=1.5168, sensor_r=0.05, wavelength=587.56):
    """A bare plane-parallel window (stop in front), then the sensor plane: surfaces
    stop (z = 0), window front (z = 1), window rear (z = 1 + t), sensor (z = 1 + t + g)."""
    z = [0.0, 1.0, 1.0 + thickness, 1.0 + thickness + gap]
    idx = np.array([[1.0], [1.0], [n_glass], [1.0], [1.0]])

    def rt(k, aoi, lam, forward):
        if k == 3:
            return np.full(aoi.shape, sensor_r), np.full(aoi.shape, 1 - sensor_r)
        n1, n2 = (idx[k, 0], idx[k + 1, 0]) if forward else (idx[k + 1, 0], idx[k, 0])
        res = fresnel_rt(n1, n2, aoi)
        return res.r, res.t

    return TraceLens.build([0, 0, 0, 0], z, [2.0, 6.0, 6.0, 6.0], idx, rt, Bands.single(wavelength),
                           stop_index=0, barrel_radius=6.5, barrel_z=(0.0, z[2]))


def test_window_ghosts_are_shifted_copies_with_analytic_weight():
    t, g, n = 3.0, 2.0, 1.5168
    tl = window_lens(t, g, n)
    theta = math.radians(8.0)
    d = np.array([math.sin(theta), 0.0, math.cos(theta)])
    lat = Lattice(tl.barrel_radius, 48)
    o, dd, pw = sun_rays(lat, Rect(0, 48, 0, 48), d[None], np.ones((1, 1)), tl.entrance_z)
    paths = [direct_path(4), ghost_path(4, 2, 1), ghost_path(4, 3, 2)]
    res = [trace(PackedLens.pack(tl), PathTable.pack(paths, tl), Rays(o, dd, pw, np.full(len(pw), k, np.uint32), np.zeros(len(pw), np.float32)))
           for k in range(3)]
    direct, inner, sensor = res
    lit = direct.arrived[:, 0] > 0
    theta_in = math.asin(math.sin(theta) / n)
    r_out = fresnel_rt(1.0, n, theta).r  # air → glass at θ, equal to glass → air at θ'
    # Inner ghost: reflected at the rear, then at the front: 2 t tan θ' further along x.
    np.testing.assert_allclose(inner.x[lit] - direct.x[lit], 2 * t * math.tan(theta_in), atol=2e-5)
    np.testing.assert_allclose(inner.y[lit], direct.y[lit], atol=2e-5)
    np.testing.assert_allclose(inner.arrived[lit, 0] / direct.arrived[lit, 0], r_out * r_out, rtol=2e-5)
    # Sensor ↔ window ghost: sensor reflectance times the rear face's reflectance, 2 g tan θ.
    np.testing.assert_allclose(sensor.x[lit] - direct.x[lit], 2 * g * math.tan(theta), atol=2e-5)
    np.testing.assert_allclose(sensor.arrived[lit, 0] / direct.arrived[lit, 0], 0.05 * r_out, rtol=2e-5)


def test_window_ghost_image_is_the_shifted_direct_image():
    t, n = 3.0, 1.5168
    tl = window_lens(t, 2.0, n)
    grid = SensorGrid(200, 200, 0.05, 99.5, 99.5)  # 10 × 10 mm, 50 µm pixels
    ps = build_path_set(tl, grid, math.radians(0.2665), Quality(probe_size=24, refine=4),
                        paths=[direct_path(4), ghost_path(4, 2, 1)])
    theta = math.radians(5.0)
    sun = np.array([math.sin(theta), 0.0, math.cos(theta)])
    ims = render_paths(ps, sun, np.array([1000.0]))
    by = {im.name: im for im in ims}
    direct, ghost = compose([by["direct"]], grid), compose([by["ghost 2-1"]], grid)
    shift_px = 2 * t * math.tan(math.asin(math.sin(theta) / n)) / 0.05  # light travels to −x: pixel +x
    moved = compose([by["direct"]], grid, [(shift_px, 0.0)])
    r = fresnel_rt(1.0, n, theta).r
    assert ghost.sum() == pytest.approx(r * r * direct.sum(), rel=2e-3)
    assert np.abs(ghost - r * r * moved).sum() / ghost.sum() < 0.02


def test_scatter_energy_is_bounded_by_the_wall_power(lens):
    """Lambertian barrel scatter can put on the sensor at most ρ × the power on the wall."""
    bands = Bands.from_spectrum(_spectrum())
    tl = TraceLens.from_lens(lens, lens.stop_radius_for(5), bands)
    grid = SensorGrid(320, 180, 4 * 4.86e-3, 159.5, 89.5)
    sc = build_scatter(tl, PackedLens.pack(tl), grid, ScatterModel("lambertian", reflectance=0.04), level=4)
    sun = np.array([math.sin(math.radians(20)), 0.0, math.cos(math.radians(20))])
    im = render_scatter(sc, sun, 1361.0 * np.asarray(bands.fractions))
    assert im is not None
    wall = im.extra["wall_power_w"].sum()
    assert 0 < im.power_w < 0.04 * wall
    assert np.all(im.data >= 0)


def test_harvey_scatter_is_peaked_towards_the_specular_direction():
    """The Harvey BSDF falls off with |β − β₀| and equals b0 on the specular direction."""
    m = ScatterModel("harvey", b0=0.5, s=-2.0, l=0.01)
    beta0 = np.array([[0.3, 0.1]])
    beta = np.array([[0.3, 0.1], [0.31, 0.1], [0.5, 0.1], [0.9, -0.4]])
    f = m.bsdf(beta, np.repeat(beta0, 4, axis=0))
    assert f[0] == pytest.approx(0.5)
    assert np.all(np.diff(f) < 0)
    assert f[2] == pytest.approx(0.5 * (1 + (0.2 / 0.01) ** 2) ** -1.0)


def test_harvey_barrel_flare_renders(lens):
    bands = Bands.from_spectrum(_spectrum())
    tl = TraceLens.from_lens(lens, lens.stop_radius_for(5), bands)
    grid = SensorGrid(320, 180, 4 * 4.86e-3, 159.5, 89.5)
    sc = build_scatter(tl, PackedLens.pack(tl), grid, ScatterModel("harvey", b0=0.5, s=-2.0, l=0.01), level=4)
    sun = np.array([math.sin(math.radians(20)), 0.0, math.cos(math.radians(20))])
    im = render_scatter(sc, sun, 1361.0 * np.asarray(bands.fractions))
    assert im is not None and im.power_w > 0 and np.all(im.data >= 0)
