"""Fuzzing lens files: invalid lens dicts give a ConfigError naming the key, never another error."""

import copy
import math
import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from optics_testdata import SHIPPED, lens_dict

from sunsim.core.errors import ConfigError
from sunsim.optics import LensModel, lens_from_dict
from sunsim.optics.glass import catalogue
from sunsim.optics.prescription import _FLAT_WORDS as FLAT_WORDS

BASES = {name: lens_dict(name) for name in SHIPPED}
FUZZ = settings(
    max_examples=int(os.environ.get("SUNSIM_FUZZ_EXAMPLES", "150")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)

non_positive = st.one_of(
    st.floats(max_value=0.0, allow_nan=False), st.integers(max_value=0), st.sampled_from(["-1 mm", "0 um", "-3"])
)
not_a_length = st.one_of(
    st.just(math.nan),
    st.just(math.inf),
    st.text(max_size=8).filter(lambda s: not s.strip().replace(".", "", 1).isdigit()),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
not_a_glass = st.text(min_size=1, max_size=12).filter(lambda s: s.strip().upper() not in set(catalogue()) | {"AIR"})


def _means_flat(value):
    return value == math.inf or (isinstance(value, str) and value.strip().lower() in FLAT_WORDS)


def _sag(surface, h):
    r = surface.get("radius", "inf")
    if not isinstance(r, (int, float)) or r == 0 or not math.isfinite(r):
        return 0.0
    return r - math.copysign(math.sqrt(r * r - h * h), r)


def _edge_thinning(a, b):
    """How much thinner the gap after surface ``a`` is at the clear aperture than on the axis [mm]."""
    h = min(a["semi_aperture"], b["semi_aperture"])
    return _sag(a, h) - _sag(b, h)


@st.composite
def invalid_lens(draw):
    """A shipped lens with one mutation that must make it invalid, and the key the error names."""
    name = draw(st.sampled_from(SHIPPED))
    data = copy.deepcopy(BASES[name])
    surfaces = data["surfaces"]
    n = len(surfaces)
    lens_idx = st.integers(0, n - 2)  # every surface with a thickness
    stop = next(i for i, s in enumerate(surfaces) if s.get("stop"))
    kind = draw(
        st.sampled_from(
            [
                "thickness",
                "bad_length",
                "semi_aperture",
                "beyond_radius",
                "glass",
                "no_stop",
                "two_stops",
                "late_stop",
                "missing",
                "extra_key",
                "overlap",
                "sensor_not_last",
            ]
        )
    )
    if kind == "thickness":
        i = draw(lens_idx)
        surfaces[i]["thickness"] = draw(non_positive)
        return data, f"surfaces[{i}].thickness"
    if kind == "bad_length":
        i = draw(st.integers(0, n - 1))
        field = draw(st.sampled_from(["semi_aperture", "radius"] + (["thickness"] if i < n - 1 else [])))
        surfaces[i][field] = draw(not_a_length.filter(lambda v: not (field == "radius" and _means_flat(v))))
        return data, f"surfaces[{i}].{field}"
    if kind == "semi_aperture":
        i = draw(st.integers(0, n - 1))
        surfaces[i]["semi_aperture"] = draw(non_positive)
        return data, f"surfaces[{i}].semi_aperture"
    if kind == "beyond_radius":
        curved = [
            i
            for i, s in enumerate(surfaces)
            if isinstance(s.get("radius"), (int, float)) and s["radius"] != 0 and math.isfinite(s["radius"])
        ]
        i = draw(st.sampled_from(curved))
        surfaces[i]["semi_aperture"] = abs(surfaces[i]["radius"]) * draw(st.floats(1.0, 50.0))
        return data, f"surfaces[{i}].semi_aperture"
    if kind == "glass":
        i = draw(st.integers(0, n - 2))
        surfaces[i]["glass"] = draw(
            st.one_of(
                not_a_glass, st.fixed_dictionaries({"nd": st.floats(-5, 1.0), "vd": st.floats(5, 100)}), st.integers()
            )
        )
        return data, f"surfaces[{i}].glass"
    if kind == "no_stop":
        del surfaces[stop]["stop"]
        return data, "surfaces"
    if kind == "two_stops":
        flat = [i for i, s in enumerate(surfaces[: n - 3]) if i != stop]
        i = draw(st.sampled_from(flat))
        surfaces[i]["stop"] = True
        return data, f"surfaces[{max(i, stop)}].stop"
    if kind == "late_stop":
        del surfaces[stop]["stop"]
        i = draw(st.sampled_from([n - 3, n - 2]))
        surfaces[i]["stop"] = True
        return data, f"surfaces[{i}].stop"
    if kind == "missing":
        i = draw(st.integers(0, n - 1))
        field = draw(st.sampled_from(["semi_aperture"] + (["thickness"] if i < n - 1 else [])))
        del surfaces[i][field]
        return data, f"surfaces[{i}].{field}"
    if kind == "extra_key":
        i = draw(st.integers(0, n - 1))
        key = draw(st.sampled_from(["thikness", "Radius", "index", "diameter"]))
        surfaces[i][key] = 1.0
        return data, f"surfaces[{i}].{key}"
    if kind == "overlap":
        # squeeze a glass element until its faces cross inside the clear aperture
        thinning = {i: t for i in range(n - 2) if (t := _edge_thinning(surfaces[i], surfaces[i + 1])) > 0.01}
        i = draw(st.sampled_from(sorted(thinning)))
        surfaces[i]["thickness"] = draw(st.floats(0.0001, 0.99)) * thinning[i]
        return data, f"surfaces[{i}].thickness"
    # sensor_not_last
    surfaces.append(copy.deepcopy(surfaces[-1]))
    return data, f"surfaces[{n - 1}].sensor"


@FUZZ
@given(invalid_lens())
def test_invalid_mutations_raise_config_error_naming_the_key(case):
    data, key = case
    try:
        lens_from_dict(data, "lens_models/fuzz.toml")
    except ConfigError as err:
        keys = [k for k, _ in err.problems]
        assert key in keys, (key, err.problems)
        assert all(isinstance(m, str) and m for _, m in err.problems)
    else:
        raise AssertionError(f"no error for an invalid lens ({key})")


leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=10),
    st.sampled_from(["inf", "5 mm", "-2 mm", "550 nm", "N-BK7", "mgf2", "air", "harvey"]),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.sampled_from(["nd", "vd", "model", "n", "x"]), st.floats(-3, 100), max_size=3),
)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


@FUZZ
@given(st.sampled_from(SHIPPED), st.data())
def test_arbitrary_replacements_never_raise_anything_but_config_error(name, data):
    lens = copy.deepcopy(BASES[name])
    paths = [p for p in _paths(lens) if p]
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        target = lens
        try:
            for p in path[:-1]:
                target = target[p]
            if data.draw(st.booleans()) and isinstance(target, dict):
                target.pop(path[-1], None)
            else:
                target[path[-1]] = data.draw(leaf)
        except (KeyError, IndexError, TypeError):
            continue  # the path vanished under an earlier replacement
    try:
        model = lens_from_dict(lens, "lens_models/fuzz.toml")
    except ConfigError as err:
        assert err.problems
    else:
        assert isinstance(model, LensModel) and math.isfinite(model.efl_mm) and model.efl_mm > 0
