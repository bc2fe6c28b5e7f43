"""Scene configs: the nine shipped Sun-E scenes match Table 1; bad input gives one clear error."""

import copy
import csv

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sunsim_testpaths import SCENES, SHARED, scene_path

import sunsim
from sunsim.config.scene import ALIGNMENT_PRESETS
from sunsim.core.errors import ConfigError
from sunsim.scene.loader import build_scene

TABLE1 = SHARED / "reference" / "sun-e-table1.csv"


def table1_rows():
    if not TABLE1.is_file():
        pytest.skip("shared/reference/sun-e-table1.csv not present")
    with TABLE1.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("i", range(1, 10))
def test_sun_e_scene_matches_table1(i):
    row = table1_rows()[i - 1]
    assert int(row["id"]) == i
    sc = sunsim.load_scene(scene_path(i))
    cfg = sc.config
    assert cfg.scene.sun_e_id == i
    assert cfg.scene.duration == float(row["duration_s"])
    assert cfg.camera.f_number == float(row["f_number"])
    assert cfg.alignment.preset == row["alignment"]
    assert cfg.gimbal.direction == row["direction"]
    assert cfg.camera.bias_set == row["biases"]
    # Sun-E: 1 deg/s and 1.0 solar constant in every scene.
    assert all(s.rate == 1.0 for s in cfg.gimbal.segments if s.rate is not None)
    assert cfg.sun.irradiance == pytest.approx(1361.0)
    # The programmed sweep lasts the whole recording.
    assert sc.rig().gimbal.plan.end_time == pytest.approx(cfg.scene.duration)


def test_every_scene_file_in_scenes_loads():
    files = sorted(SCENES.glob("*.toml"))
    assert len(files) >= 9
    for f in files:
        sunsim.load_scene(f)


def write(tmp_path, text, name="scene.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def scene_text(**overrides):
    base = {
        "duration": '"60 s"',
        "f_number": "5",
        "rate": '"1 deg/s"',
        "lens": f'"{(SCENES.parent / "lens_models" / "sun-e-40mm.toml").as_posix()}"',
        "sensor": f'"{(SCENES.parent / "sensors" / "imx636.toml").as_posix()}"',
        "extra": "",
        "bias": '"default"',
    }
    base.update(overrides)
    return f"""
[scene]
name = "t"
duration = {base["duration"]}
seed = 1
{base["extra"]}
[camera]
lens = {base["lens"]}
sensor = {base["sensor"]}
f_number = {base["f_number"]}
bias_set = {base["bias"]}

[gimbal]
[[gimbal.segments]]
axis = "azimuth"
start = "30 deg"
rate = {base["rate"]}
end = "-30 deg"
"""


def test_minimal_scene_file_loads(tmp_path):
    sc = sunsim.load_scene(write(tmp_path, scene_text()))
    assert sc.duration == 60.0
    assert sc.config.alignment.offsets == ALIGNMENT_PRESETS["center"]


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ({"extra": "colour = 3"}, "scene.colour", "unknown key"),
        ({"duration": '"60 deg"'}, "scene.duration", "unit 'deg' is not a time"),
        ({"duration": '"-5 s"'}, "scene.duration", "greater than 0"),
        ({"rate": '"1 m"'}, "gimbal.segments[0].rate", "is not an angular rate"),
        ({"f_number": "1.0"}, "camera.f_number", "faster than the lens"),
        ({"lens": '"nowhere/lens.toml"'}, "camera.lens", "lens file 'nowhere/lens.toml' not found"),
        ({"sensor": '"missing.toml"'}, "camera.sensor", "sensor file 'missing.toml' not found"),
        ({"bias": '"turbo"'}, "camera.bias_set", "unknown bias set 'turbo'"),
    ],
)
def test_bad_scene_gives_one_clear_error_naming_file_and_key(tmp_path, override, key, fragment):
    path = write(tmp_path, scene_text(**override))
    with pytest.raises(ConfigError) as info:
        sunsim.load_scene(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    assert f": {key}: " in msg, msg
    assert fragment in msg, msg


def test_toml_syntax_error_names_the_file(tmp_path):
    path = write(tmp_path, "[scene\nname=1")
    with pytest.raises(ConfigError, match=r"scene.toml: not valid TOML"):
        sunsim.load_scene(path)


def test_missing_scene_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        sunsim.load_scene(tmp_path / "nope.toml")


# --- fuzz: random corruptions of a valid scene are either accepted or rejected with ConfigError ---

_SCALAR_BAD = st.one_of(
    st.just(-1),
    st.just(0),
    st.just("12 parsecs"),
    st.just("fast"),
    st.just(True),
    st.just([]),
    st.just({}),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.integers(-(10**12), 10**12),
)


def _leaf_paths(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaf_paths(v, (*prefix, k))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for i, item in enumerate(v):
                yield from _leaf_paths(item, (*prefix, k, i))
        else:
            yield (*prefix, k)


def _set(d, path, value):
    for p in path[:-1]:
        d = d[p]
    d[path[-1]] = value


def _delete(d, path):
    for p in path[:-1]:
        d = d[p]
    del d[path[-1]]


@pytest.fixture(scope="module")
def scene1_base():
    import tomllib

    with scene_path(1).open("rb") as fh:
        return tomllib.load(fh)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzzed_scene_is_accepted_or_rejected_with_config_error(scene1_base, data):
    d = copy.deepcopy(scene1_base)
    paths = list(_leaf_paths(d))
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        action = data.draw(st.sampled_from(["set", "delete", "extra"]))
        try:
            if action == "set":
                _set(d, path, data.draw(_SCALAR_BAD))
            elif action == "delete":
                _delete(d, path)
            else:
                _set(d, (*path[:-1], "unexpected_key"), 1)
        except (KeyError, TypeError, IndexError):
            continue
    try:
        sc = build_scene(d, "fuzz.toml", base_dir=SCENES)
    except ConfigError as exc:
        text = str(exc)
        assert text.startswith("fuzz.toml") or "problems in fuzz.toml" in text or ".toml" in text
        assert "Traceback" not in text
    else:
        # Whatever was accepted must still describe a usable scene.
        assert sc.duration > 0
        sunsim.telemetry(sc, [0.0, sc.duration])


@pytest.mark.parametrize(
    ("path", "value", "key"),
    [
        (("scene", "duration"), "-1 s", "scene.duration"),
        (("scene", "duration"), "10 Hz", "scene.duration"),
        (("scene", "seed"), -3, "scene.seed"),
        (("camera", "f_number"), 0, "camera.f_number"),
        (("sun", "angular_diameter"), "0.5 m", "sun.angular_diameter"),
        (("sun", "irradiance"), "5 sun", "sun.irradiance"),
        (("sun", "nonuniformity", "value"), 0.9, "sun.nonuniformity.value"),
        (("gimbal", "segments", 0, "rate"), "-1 deg/s", "gimbal.segments[0].rate"),
        (("gimbal", "segments", 0, "axis"), "roll", "gimbal.segments[0].axis"),
        (("gimbal", "vibration", "jitter_band"), ["40 Hz", "5 Hz"], "gimbal.vibration.jitter_band"),
        (("alignment", "preset"), "sideways", "alignment.preset"),
        (("gimbal", "direction"), "right", "gimbal"),
    ],
)
def test_specific_bad_values_name_their_key(scene1_base, path, value, key):
    d = copy.deepcopy(scene1_base)
    _set(d, path, value)
    with pytest.raises(ConfigError) as info:
        build_scene(d, "s.toml", base_dir=SCENES)
    assert f"s.toml: {key}" in str(info.value) or f"  s.toml: {key}" in str(info.value), str(info.value)
