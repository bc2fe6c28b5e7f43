"""The Mitsuba scene: it loads, has every part, its meshes agree with the analytic caps the
tracer uses, and it renders."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.backend import mitsuba
from sunsim.optics import mitsuba_scene as ms

RINGS, SECTORS = 48, 192


@pytest.fixture(scope="module")
def scene_parts(lens):
    return ms.scene_dict(lens, lens.stop_radius_for(5.0), rings=RINGS, sectors=SECTORS, lights=False)


def test_scene_has_every_part(lens, scene_parts):
    mi = mitsuba()
    scene = mi.load_dict(scene_parts)
    ids = {s.id() for s in scene.shapes()}
    lens_surfaces = {f"surface_{k}" for k in range(len(lens.surfaces) - 1) if k != lens.stop_index}
    assert lens_surfaces | {"stop", "barrel", "sensor"} <= ids
    # Cover glass is there (its two faces).
    assert {f"surface_{k}" for k in lens.cover_glass_indices} <= ids


@pytest.mark.parametrize("k", [0, 2, 3, 4, 6, 8, 10, 11])
def test_cap_meshes_agree_with_analytic_caps(lens, scene_parts, k):
    mi = mitsuba()
    s = lens.surfaces[k]
    one = mi.load_dict({"type": "scene", "cap": scene_parts[f"surface_{k}"]})
    rng = np.random.default_rng(k)
    n = 4000
    r = s.semi_aperture_mm * np.sqrt(rng.uniform(0.0, 0.95, n))
    phi = rng.uniform(0.0, 2 * np.pi, n)
    o = np.stack([r * np.cos(phi), r * np.sin(phi), np.full(n, s.z_mm - 6.0)], -1)
    d = np.array([0.0, 0.0, 1.0]) + rng.normal(0.0, 0.08, (n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    exact = ms.cap_intersect(s.curvature, s.z_mm, o, d)
    inside = np.hypot(exact[:, 0], exact[:, 1]) < 0.97 * s.semi_aperture_mm
    ray = mi.Ray3f(mi.Point3f(*(o[:, i].astype(np.float32) for i in range(3))), mi.Vector3f(*(d[:, i].astype(np.float32) for i in range(3))))
    si = one.ray_intersect(ray)
    hit = si.is_valid().numpy()
    assert hit[inside].all()
    p = np.stack([si.p.x.numpy(), si.p.y.numpy(), si.p.z.numpy()], -1)
    # Distance along the surface normal between the mesh hit and the sphere (the mesh's error).
    c = s.curvature
    normal = np.stack([c * exact[:, 0], c * exact[:, 1], c * (exact[:, 2] - s.z_mm) - 1.0], -1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    gap = np.abs(np.sum((p - exact) * normal, axis=1))[inside]
    tol = ms.cap_tolerance_mm(c, s.semi_aperture_mm, RINGS, SECTORS)
    assert gap.max() <= tol + 2e-5  # float32 rays
    assert np.linalg.norm(p - exact, axis=1)[inside].max() < 20 * tol + 1e-4


def test_cut_away_picture_renders(lens, tmp_path):
    out = ms.render_picture(lens, tmp_path / "lens.png", lens.stop_radius_for(5.0), width=96, height=54, spp=4)
    from PIL import Image

    img = np.asarray(Image.open(out))
    assert img.shape[:2] == (54, 96) and img.std() > 1
