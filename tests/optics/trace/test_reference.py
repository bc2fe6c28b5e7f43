"""The fast renderer against the Mitsuba forward reference (sunsim.optics.mitsuba_render).

Four sun directions (on axis, half field, field edge, beyond the field) of scene 4 (f/8) at
320 × 180: the direct image and the two brightest ghosts of the fast renderer agree with the
reference's images of the same path class in energy on the sensor (within 3 % + 3 standard
errors), centroid (0.3 px + 2 % of the RMS radius) and RMS radius (3 %). Measured: energy within
1.3 %, centroid within 0.75 px at RMS 66 px, RMS within 1.5 % (README, Optics stage).
"""

from __future__ import annotations

import numpy as np
import pytest
from trace_helpers import camera_sun

ANGLES = {"on axis": 0.0, "half field": 2.2, "field edge": 4.3, "beyond the field": 6.0}


@pytest.fixture(scope="module")
def fast(scene4):
    from sunsim.optics.render import Renderer

    return Renderer(scene4, 0.25, scatter=False)


@pytest.fixture(scope="module")
def plain(fast):
    """The fast tracer's mount, one ray geometry (the fast tracer's colour shortcut: what is
    compared here is geometry and image formation; the glass dispersion has its own test)."""
    from sunsim.optics.mitsuba_render import ReferenceScene

    return ReferenceScene(fast, None, rings=32, sectors=128, dispersion=False)


@pytest.fixture(scope="module")
def mech(fast):
    from sunsim.optics.mitsuba_render import ReferenceScene

    return ReferenceScene(fast, True, rings=32, sectors=128, dispersion=False)


def _sun(angle):
    return camera_sun(angle, 0.3 * angle)


@pytest.mark.parametrize("where", list(ANGLES))
def test_fast_paths_match_the_mitsuba_reference(fast, plain, where):
    from sunsim.optics.mitsuba_render import image_stats, render_class

    sun = _sun(ANGLES[where])
    res = fast.render(sun, 1.0)
    ghosts = sorted((p for p in res.placed if p.image.kind == "ghost"), key=lambda p: -p.image.power_w)
    assert len(ghosts) >= 2
    pitch = fast.grid.pitch_mm
    for name in ["direct"] + [g.image.name for g in ghosts[:2]]:
        ref = render_class(plain, sun, name, rays=30_000, seed=3)
        a, b = image_stats(res.path_image(name), pitch), image_stats(ref.image, pitch)
        if name == "direct" and where == "beyond the field":
            assert a["power_w"] == 0.0 and b["power_w"] == 0.0
            continue
        assert b["power_w"] > 0, name
        assert abs(a["power_w"] - b["power_w"]) <= 0.03 * b["power_w"] + 3 * ref.power_se_w, (where, name, a, b)
        tol = 0.3 + 0.02 * b["rms_px"]
        assert abs(a["cx"] - b["cx"]) <= tol and abs(a["cy"] - b["cy"]) <= tol, (where, name, a, b)
        assert abs(a["rms_px"] - b["rms_px"]) <= 0.03 * b["rms_px"], (where, name, a, b)


def test_reference_energy_is_conserved_by_the_mechanics_on_axis(plain, mech):
    """On axis nothing in the mechanics stands inside the clear apertures' beam: T = 1."""
    from sunsim.optics.mitsuba_render import transmission_factors

    f, se = transmission_factors(plain, mech, _sun(0.0), ["direct", "ghost 13-12", "ghost 13-9"], rays=8000, seed=1)
    assert np.all(np.abs(f - 1.0) <= 0.01 + 3 * se), (f, se)


def test_package_window_removes_sensor_ghosts_beyond_the_field(plain, mech):
    """Beyond the field the direct light meets the package frame, not the cover glass: the
    cover-glass ghosts (11-9) that the fast tracer's round cover glass keeps are gone."""
    from sunsim.optics.mitsuba_render import transmission_factors

    sun = np.array([np.sin(np.radians(6.0)), 0.0, np.cos(np.radians(6.0))])
    f, _ = transmission_factors(plain, mech, sun, ["ghost 11-9"], rays=8000, seed=2)
    assert f[0] == 0.0


def test_scatter_class_reaches_the_sensor(plain, mech):
    """Light scattered once by the mechanics' finish lands on the sensor (a small, positive flare;
    with the sun 25° off axis the beam reaches the barrel and rings behind the stop)."""
    from sunsim.optics.mitsuba_render import render_class

    out = render_class(mech, _sun(25.0), "scatter", rays=20_000, seed=4)
    assert out.hits > 0 and 0 < out.power_w < 1e-6


def test_clipping_table_is_cached_seeded_and_applied(fast, tmp_path, monkeypatch):
    from dataclasses import replace

    from sunsim.optics.trace import clipping

    monkeypatch.setenv("SUNSIM_CACHE_DIR", str(tmp_path))
    kw = dict(angles_deg=(0.0, 6.0), rays=3000, seed=5, paths=("direct", "ghost 11-9"))
    t1 = clipping.clipping_table(fast, **kw)
    files = list((tmp_path / "clipping").glob("*.npz"))
    assert len(files) == 1
    t2 = clipping.clipping_table(fast, **kw)
    np.testing.assert_array_equal(t1.factors, t2.factors)
    assert clipping.table_key(fast, (0.0, 6.0), 3000, 6, kw["paths"]) != files[0].stem
    assert t1.factor("ghost 11-9", 6.0) == 0.0 and abs(t1.factor("direct", 0.0) - 1.0) < 0.03
    assert t1.factor("ghost 99-1", 3.0) == 1.0
    im = fast.render(np.array([0.0, 0.0, 1.0]), 1.0).placed[0].image
    half = replace(t1, factors=np.full_like(t1.factors, 0.5))
    (out,) = clipping.apply_clipping([im], half, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(out.data, im.data * 0.5, rtol=1e-6)
    assert out.power_w == pytest.approx(im.power_w * 0.5)


def test_tracer_uses_the_backend_variant():
    from sunsim.backend import mitsuba
    from sunsim.optics.trace.kernel import drjit_backend

    _, jit = drjit_backend()
    assert jit.__name__ == ("drjit.cuda" if mitsuba().variant().startswith("cuda") else "drjit.llvm")


def test_reference_frame_npz_and_comparison_figure(fast, tmp_path):
    from sunsim.optics.mitsuba_render import image_stats
    from sunsim.optics.reference_frame import comparison_figure, reference_frame, save_reference_npz

    res = fast.render(_sun(2.2), 700.0)
    frame = reference_frame(fast, res, rays=4000, seed=1, mechanics=False, ghost_floor=0.2, scatter_rays=1000)
    assert frame.ghost_names and "ghost 13-12" in frame.ghost_names
    a, b = image_stats(res.direct, fast.grid.pitch_mm), image_stats(frame.direct, fast.grid.pitch_mm)
    assert b["power_w"] == pytest.approx(a["power_w"], rel=0.03)  # scaled to the frame's beam
    z = np.load(save_reference_npz(frame, tmp_path / "f.reference.npz"))
    np.testing.assert_allclose(z["irradiance"], frame.irradiance.astype(np.float32))
    assert set(z["powers"]["path"]) == {"direct", "scatter", *frame.ghost_names}
    assert comparison_figure(res, frame, tmp_path / "f.png").stat().st_size > 10_000


def test_render_reference_option_checks_rays_before_work(tmp_path):
    from typer.testing import CliRunner

    from sunsim.cli import app

    out = tmp_path / "f.npz"
    r = CliRunner().invoke(app, ["render", "sun-e-04", "-o", str(out), "--reference", "--rays", "0", "--scale", "0.0625"])
    assert r.exit_code == 2 and "--rays" in r.output
    assert not out.exists() and not (tmp_path / "f.reference.npz").exists()


@pytest.mark.parametrize("name", ["direct", "ghost 11-9", "ghost 8-4"])
def test_glass_dispersion_changes_the_images_little(scene1, name):
    """The reference with the glass dispersion (one band per ray, each band's indices: lateral
    and axial colour) against the fast renderer's one-geometry images, scene 1 at f/5, sun 3°
    off axis: power within 2 % + 3 standard errors, centroid within 0.3 px + 2 % of the RMS
    radius, RMS radius within 3 % (measured: ≤ 1.8 %, ≤ 0.2 px, ≤ 1.5 % for the direct image
    and the firing ghosts within 3°; README "Model limits")."""
    from sunsim.optics.mitsuba_render import ReferenceScene, image_stats, render_class
    from sunsim.optics.render import Renderer

    r = Renderer(scene1, 0.25, scatter=False)
    ref = ReferenceScene(r, None, rings=32, sectors=128, dispersion=True)
    sun = _sun(3.0)
    res = r.render(sun, 1.0)
    fast = res.direct if name == "direct" else next(p.image for p in res.placed if p.image.name == name).full(r.grid)
    a = image_stats(fast, r.grid.pitch_mm)
    out = render_class(ref, sun, name, rays=30_000, seed=3)
    b = image_stats(out.image, r.grid.pitch_mm)
    assert abs(a["power_w"] - b["power_w"]) <= 0.02 * b["power_w"] + 3 * out.power_se_w
    tol = 0.3 + 0.02 * b["rms_px"]
    assert abs(a["cx"] - b["cx"]) <= tol and abs(a["cy"] - b["cy"]) <= tol
    assert abs(a["rms_px"] - b["rms_px"]) <= 0.03 * b["rms_px"]
