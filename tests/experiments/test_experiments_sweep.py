"""Ablation sweeps: config validation, point expansion, seeds, a tiny real sweep, resume, pool."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from sunsim_testpaths import REPO, scene_path
from typer.testing import CliRunner

from sunsim.cli import app
from sunsim.core.errors import ConfigError, SunsimError
from sunsim.experiments.sweep import load_sweep
from sunsim.experiments.sweep_run import make_executor, read_table, run_sweep

BASE = scene_path(1)


def write_sweep(tmp: Path, axes: str, sweep: str = "", name: str = "s.toml") -> Path:
    """A sweep file on scene 1 with the given [axes] body and extra [sweep] lines."""
    lines = {"name": '"t"', "base": f'"{BASE}"', "start": '"30 s"', "duration": '"0.02 s"', "resolution_scale": "0.125"}
    for line in sweep.splitlines():  # extra lines override the defaults
        key, _, value = line.partition("=")
        lines[key.strip()] = value.strip()
    path = tmp / name
    body = "".join(f"{k} = {v}\n" for k, v in lines.items())
    path.write_text(f"[sweep]\n{body}\n[axes]\n{axes}\n")
    return path


# ---- config validation -----------------------------------------------------------------------

@pytest.mark.parametrize(
    ("axes", "sweep", "key", "words"),
    [
        ("focus = [1, 2]", "", "axes.focus", "unknown key"),
        ("f_number = [5, 1.2]", "", "axes.f_number[1]", "faster than the lens"),
        ('bias_set = ["default", "nope"]', "", "axes.bias_set[1]", "unknown bias set"),
        ('alignment = ["center", "sideways"]', "", "axes.alignment[1]", "sideways"),
        ('irradiance = ["1 sun", "3 deg"]', "", "axes.irradiance[1]", "irradiance"),
        ('lens = ["missing.toml"]', "", "axes.lens[0]", "not found"),
        ('coating = ["gold"]', "", "axes.coating[0]", "unknown coating"),
        ("f_number = []", "", "axes.f_number", "at least one value"),
        ("f_number = [5]", 'metrics = ["speed"]', "sweep.metrics", "unknown metric"),
        ("f_number = [5]", "resolution_scale = 2", "sweep.resolution_scale", "less than or equal"),
        ("", "", "axes", "at least one axis"),
    ],
)
def test_config_errors_name_file_and_key(tmp_path, axes, sweep, key, words):
    path = write_sweep(tmp_path, axes, sweep)
    with pytest.raises(ConfigError) as exc:
        load_sweep(path)
    msg = str(exc.value)
    assert msg.startswith(str(path)), msg
    assert key in msg and words in msg, msg


def test_bad_base_and_window(tmp_path):
    p = tmp_path / "b.toml"
    p.write_text('[sweep]\nbase = "nowhere.toml"\n[axes]\nf_number = [5]\n')
    with pytest.raises(ConfigError, match="sweep.base"):
        load_sweep(p)
    p2 = tmp_path / "w.toml"
    p2.write_text(f'[sweep]\nbase = "{BASE}"\nstart = "59.5 s"\nduration = "1 s"\n[axes]\nf_number = [5]\n')
    with pytest.raises(ConfigError, match="outside the scene"):
        load_sweep(p2)


# ---- expansion -------------------------------------------------------------------------------

def test_cartesian_product_applies_values(tmp_path):
    path = write_sweep(tmp_path, 'alignment = ["center", "upper", "lower"]\nf_number = [4, 8]\nirradiance = ["0.5 sun"]')
    sw = load_sweep(path)
    assert len(sw.points) == 6
    # application order: f_number before alignment before irradiance (last axis fastest)
    assert [(p.values["f_number"], p.values["alignment"]) for p in sw.points] == [
        (4, "center"), (4, "upper"), (4, "lower"), (8, "center"), (8, "upper"), (8, "lower")]
    for p in sw.points:
        cfg = p.scene().config
        assert cfg.camera.f_number == p.values["f_number"]
        assert cfg.alignment.preset == p.values["alignment"]
        assert cfg.sun.irradiance == pytest.approx(0.5 * 1361)
        assert cfg.scene.seed == p.seed
    assert len({p.key for p in sw.points}) == 6


def test_seeds_deterministic_and_documented_policies(tmp_path):
    a = load_sweep(write_sweep(tmp_path, "f_number = [4, 8]", name="a.toml"))
    again = load_sweep(write_sweep(tmp_path, "f_number = [4, 8]", name="a2.toml"))
    assert [p.seed for p in a.points] == [p.seed for p in again.points]
    assert len({p.seed for p in a.points}) == 2
    # "values": a point keeps its seed when the axis grows
    wider = load_sweep(write_sweep(tmp_path, "f_number = [2.8, 4, 8]", name="b.toml"))
    assert [p.seed for p in wider.points][1:] == [p.seed for p in a.points]
    idx = load_sweep(write_sweep(tmp_path, "f_number = [4, 8]", 'seeds = "index"', name="c.toml"))
    assert [p.seed for p in idx.points] == [1, 2]  # scene 1's seed is 1
    same = load_sweep(write_sweep(tmp_path, "f_number = [4, 8]", 'seeds = "base"', name="d.toml"))
    assert [p.seed for p in same.points] == [1, 1]


def test_coating_and_bias_axes(tmp_path):
    sw = load_sweep(write_sweep(tmp_path, 'coating = ["uncoated", "mgf2"]\nbias_set = ["refractory"]'),
                    lens_dir=tmp_path / "lenses")
    for p in sw.points:
        sc = p.scene()
        assert sc.config.camera.bias_set == "refractory"
        lens = Path(sc.config.camera.lens)
        assert lens.parent == tmp_path / "lenses"
        surfaces = tomllib.loads(lens.read_text())["surfaces"]
        # the first lens surface is air-glass: it takes the point's coating
        assert surfaces[0]["coating"] == p.values["coating"]


def test_shipped_sweeps_load():
    for name, n in (("fnumber.toml", 6), ("alignment-bias.toml", 6)):
        sw = load_sweep(REPO / "validation" / "sweeps" / name)
        assert len(sw.points) == n
        start, duration, scale = sw.window
        assert duration <= 1.0 and scale <= 0.25


def test_dask_missing_or_unreachable_is_a_clear_error():
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        with pytest.raises(SunsimError, match=r'pip install "dask\[distributed\]"'):
            make_executor(scheduler="tcp://127.0.0.1:1")
    else:  # with dask installed, an unreachable scheduler is the clear error
        with pytest.raises(SunsimError, match="cannot reach the Dask scheduler"):
            make_executor(scheduler="tcp://127.0.0.1:1")


# ---- a tiny real sweep -----------------------------------------------------------------------

TINY_METRICS = 'metrics = ["mean_rate_kev_s", "black_sun_radius_px", "on_fraction", "ghost_power_W"]\nbenchmarks = false'


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A 2-point sweep (f/5, f/8; 0.02 s at scale 0.125) interrupted after its first point."""
    tmp = tmp_path_factory.mktemp("sweep")
    path = write_sweep(tmp, "f_number = [5, 8]", TINY_METRICS)
    out = tmp / "out"
    seen = []

    def stop_after_first(row, skipped):
        seen.append(row["key"])
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(load_sweep(path), out, on_point=stop_after_first)
    return path, out, seen


def test_tiny_sweep_interrupt_resume_and_pool(tiny, tmp_path):
    path, out, seen = tiny
    assert len(seen) == 1
    assert len(read_table(out / "sweep.csv")) == 1  # the finished point is kept and tabled
    first_h5 = next((out / "points").glob("p000-*.h5"))
    mtime = first_h5.stat().st_mtime_ns

    runner = CliRunner()
    res = runner.invoke(app, ["sweep", str(path), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "1 simulated, 1 kept" in " ".join(res.output.split())
    assert first_h5.stat().st_mtime_ns == mtime
    rows = read_table(out / "sweep.csv")
    assert [r["f_number"] for r in rows] == [5, 8]
    assert all(r["n_events"] > 0 and r["mean_rate_kev_s"] > 0 and r["ghost_power_W"] > 0 for r in rows)
    assert (out / "f_number.png").stat().st_size > 1000

    stamps = {p: p.stat().st_mtime_ns for p in (out / "points").iterdir()}
    res = runner.invoke(app, ["sweep", str(path), "-o", str(out)])
    assert res.exit_code == 0 and "0 simulated, 2 kept" in " ".join(res.output.split()), res.output
    assert {p: p.stat().st_mtime_ns for p in (out / "points").iterdir()} == stamps

    # the process pool gives the same rows (each point deterministic from its seed)
    pooled = run_sweep(load_sweep(path), tmp_path / "pool", workers=2, figures=False)
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    again = [{k: v for k, v in r.items() if k != "wall_s"} for r in read_table(tmp_path / "pool" / "sweep.csv")]
    diff = [(a["key"], k, a[k], b.get(k)) for a, b in zip(strip, again) for k in a if a[k] != b.get(k)]
    assert not diff, diff
    assert [r["key"] for r in pooled] == [r["key"] for r in rows]


def test_cli_reports_config_errors(tmp_path):
    path = write_sweep(tmp_path, "f_number = [1.0]")
    res = CliRunner().invoke(app, ["sweep", str(path), "-o", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "axes.f_number[0]" in res.output
    assert not (tmp_path / "o").exists()


def test_dask_executor_path_with_a_stand_in_client(monkeypatch):
    """The Dask executor drives the same map_unordered protocol (a stand-in dask.distributed)."""
    import sys
    import types
    from concurrent.futures import Future

    class Client:
        def __init__(self, address, timeout=None):
            self.address, self.cancelled, self.closed = address, [], False

        def submit(self, fn, arg, pure=True, key=None):
            f = Future()
            f.set_result(fn(arg))
            return f

        def cancel(self, futures):
            self.cancelled.extend(futures)

        def close(self):
            self.closed = True

    fake = types.ModuleType("dask.distributed")
    fake.Client, fake.as_completed = Client, lambda fs: iter(fs)
    monkeypatch.setitem(sys.modules, "dask", types.ModuleType("dask"))
    monkeypatch.setitem(sys.modules, "dask.distributed", fake)
    ex = make_executor(scheduler="tcp://head:8786")
    assert ex.client.address == "tcp://head:8786"
    tasks = [types.SimpleNamespace(point=types.SimpleNamespace(key=f"p{i}"), x=i) for i in range(3)]
    assert sorted(r for _, r in ex.map_unordered(lambda t: t.x * 2, tasks)) == [0, 2, 4]
    ex.close(cancel=True)
    assert ex.client.closed and len(ex.client.cancelled) == 3


def test_dask_local_cluster_gives_the_serial_rows(tmp_path):
    """The --scheduler path on a real (local, in-process) Dask cluster: same rows as serial."""
    distributed = pytest.importorskip("dask.distributed")
    path = write_sweep(tmp_path, "f_number = [5]", TINY_METRICS)
    serial = run_sweep(load_sweep(path), tmp_path / "serial", figures=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        viadask = run_sweep(load_sweep(path), tmp_path / "dask", scheduler=cluster.scheduler_address, figures=False)
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in serial]
    again = [{k: v for k, v in r.items() if k != "wall_s"} for r in viadask]
    assert strip == again
