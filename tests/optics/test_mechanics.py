"""The optional [mechanics] section of a lens file and the mechanics' meshes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from optics_testdata import SHIPPED, lens_dict

from sunsim.core.errors import ConfigError
from sunsim.optics import lens_from_dict, load_lens
from sunsim.optics.mechanics import MechanicsSpec, blade_polygon, lens_parts, mechanics_of


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_lens_is_valid_without_the_section_and_gets_the_defaults(name):
    from optics_testdata import LENS_DIR

    lens = load_lens(LENS_DIR / f"{name}.toml")
    assert lens.spec.mechanics is None
    assert mechanics_of(lens) == MechanicsSpec()


def test_section_is_read_and_bad_values_name_their_key():
    d = lens_dict("sun-e-40mm")
    d["mechanics"] = {"ring_depth": "2 mm", "stop": {"shape": "annulus"}, "finish": {"diffuse": 0.05}}
    m = mechanics_of(lens_from_dict(d))
    assert m.ring_depth == 2.0 and m.stop.shape == "annulus" and m.finish.diffuse == 0.05 and m.finish.ior == 1.65
    d["mechanics"] = {"stop": {"blades": 2}}
    with pytest.raises(ConfigError, match=r"mechanics\.stop\.blades"):
        lens_from_dict(d)
    d["mechanics"] = {"spacer": 1.0}
    with pytest.raises(ConfigError, match="spacer"):
        lens_from_dict(d)


def test_blade_polygon_keeps_the_stop_area():
    for n in (5, 7, 9):
        p = blade_polygon(2.0, n)
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        assert area == pytest.approx(math.pi * 4.0, rel=1e-12)


def test_parts_lie_outside_the_clear_apertures():
    from optics_testdata import LENS_DIR

    lens = load_lens(LENS_DIR / "sun-e-40mm.toml")
    stop = lens.stop_radius_for(5.0)
    parts = {p.name: p for p in lens_parts(lens, stop)}
    assert {"front_ring", "rear_ring", "iris_front", "iris_rear", "package_frame", "package_wall"} <= set(parts)
    for name, p in parts.items():
        r = np.hypot(p.vertices[:, 0], p.vertices[:, 1])
        if name.startswith("seat_"):
            k = int(name.split("_")[1])
            assert r.min() >= lens.surfaces[k].semi_aperture_mm - 1e-9
        if name.startswith("iris"):
            assert r.min() >= stop * math.cos(math.pi / 7) * 0.99  # the polygon's inradius
        assert p.faces.max() < len(p.vertices)
