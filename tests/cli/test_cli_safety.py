"""The CLI with users' files: no command writes over an input, results are replaced only with
--force, bad numbers and write failures are one-line errors (exit 2, nothing left behind),
concurrent writers and changed resumes are refused, exit codes mean what they say (issue 16).

Each parametrised case is one of the issue's failure cases (the README counts them). Event files are small synthetic sunsim HDF5 files (no simulation), except where a
command needs a scene (scene loading only: every check here runs before any compute).
"""

from __future__ import annotations

import os
import resource
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sunsim_testpaths import REPO, scene_path
from typer.testing import CliRunner

from sunsim.cli import app
from sunsim.core.errors import SunsimError
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.io import events_h5 as E

runner = CliRunner()
LENS = REPO / "lens_models" / "sun-e-40mm.toml"


def _events(n: int, t0_us: int, t1_us: int, w: int, h: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ev = np.empty(n, EVENT_DTYPE)
    ev["t"] = np.sort(rng.integers(t0_us, t1_us, n))
    ev["x"], ev["y"], ev["p"] = rng.integers(0, w, n), rng.integers(0, h, n), rng.integers(0, 2, n)
    return ev


def write_file(path: Path, n: int = 20_000, seed: int = 1) -> Path:
    """A 0.2 s sunsim file (29.0 .. 29.2 s, 320×180 preview) with K, window and telemetry."""
    k = [[2057.6, 0.0, 159.5], [0.0, 2057.6, 89.5], [0.0, 0.0, 1.0]]
    meta = {"K": k, "pixel_pitch_mm": 0.01944, "resolution_scale": 0.25, "start_s": 29.0, "end_s": 29.2,
            "scene_name": "synthetic"}
    with E.EventWriter(path, (320, 180), metadata=meta, duration_s=0.2) as w:
        t = np.round(np.arange(290, 293) * 0.1, 6)
        w.set_telemetry({"t": t, "x": np.full(3, 160.0), "y": np.full(3, 90.0), "alpha": np.zeros(3),
                         "beta": np.zeros(3), "on_sensor": np.ones(3, bool), "spot_fraction": np.ones(3)})
        w.write(_events(n, 29_000_000, 29_200_000, 320, 180, seed))
    return path


@pytest.fixture()
def evfile(tmp_path):
    return write_file(tmp_path / "F.h5")


@pytest.fixture()
def scene_copy(tmp_path):
    """Scene 1 copied into tmp_path with absolute lens and sensor paths."""
    text = scene_path(1).read_text().replace('"../lens_models/', f'"{REPO}/lens_models/')
    text = text.replace('"../sensors/', f'"{REPO}/sensors/')
    p = tmp_path / "S.toml"
    p.write_text(text)
    return p


def _fails_cleanly(result, *words: str) -> None:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and "error:" in result.output
    for w in words:
        assert w in result.output, result.output


# -- output = input -------------------------------------------------------------------------
SAME_AS_INPUT = {
    "show -o": lambda f, s: ["show", str(f), "-o", str(f), "--t0", "29"],
    "benchmark --json": lambda f, s: ["benchmark", str(f), "--json", str(f)],
    "benchmark --figure": lambda f, s: ["benchmark", str(f), "--figure", str(f)],
    "validate --json": lambda f, s: ["validate", str(f), "--json", str(f), "--no-benchmarks"],
    "validate --report": lambda f, s: ["validate", str(f), "--report", str(f), "--no-benchmarks"],
    "export -o": lambda f, s: ["export", str(f), "-o", str(f)],
    "telemetry -o": lambda f, s: ["telemetry", str(s), "-o", str(s)],
    "telemetry --plot": lambda f, s: ["telemetry", str(s), "-o", str(s.with_suffix(".csv")), "--plot", str(s)],
    "simulate -o scene": lambda f, s: ["simulate", str(s), "-o", str(s)],
    "simulate -o lens": lambda f, s: ["simulate", str(s), "-o", str(LENS)],
    "render -o scene": lambda f, s: ["render", str(s), "-o", str(s)],
    "benchmark --telemetry = --json": lambda f, s: ["benchmark", str(f), "--telemetry", str(s), "--json", str(s)],
}


@pytest.mark.parametrize("case", SAME_AS_INPUT)
def test_no_command_writes_over_its_input(tmp_path, evfile, scene_copy, case):
    before = {p: p.read_bytes() for p in (evfile, scene_copy, LENS)}
    result = runner.invoke(app, SAME_AS_INPUT[case](evfile, scene_copy))
    _fails_cleanly(result, "input")
    assert {p: p.read_bytes() for p in before} == before


@pytest.mark.parametrize("link", ["symlink", "hardlink"])
def test_an_input_reached_through_a_link_is_refused(tmp_path, evfile, link):
    other = tmp_path / "L.png"
    (os.symlink if link == "symlink" else os.link)(evfile, other)
    before = evfile.read_bytes()
    _fails_cleanly(runner.invoke(app, ["show", str(evfile), "-o", str(other), "--t0", "29"]), "input")
    assert evfile.read_bytes() == before


def test_results_are_replaced_only_with_force(tmp_path, evfile, scene_copy):
    out = tmp_path / "x.aedat4"
    assert runner.invoke(app, ["export", str(evfile), "-o", str(out)]).exit_code == 0
    first = out.read_bytes()
    _fails_cleanly(runner.invoke(app, ["export", str(evfile), "-o", str(out)]), "--force")
    assert out.read_bytes() == first
    assert runner.invoke(app, ["export", str(evfile), "-o", str(out), "--force"]).exit_code == 0
    other = write_file(tmp_path / "other.h5", seed=5)  # an event file is not a PNG: kept
    _fails_cleanly(runner.invoke(app, ["show", str(evfile), "-o", str(other), "--t0", "29"]), "--force")
    _fails_cleanly(runner.invoke(app, ["simulate", str(scene_copy), "-o", str(other)]), "--force")
    png = tmp_path / "e.png"  # a PNG over a PNG needs no --force
    for _ in range(2):
        assert runner.invoke(app, ["show", str(evfile), "-o", str(png), "--t0", "29"]).exit_code == 0


# -- numbers ----------------------------------------------------------------------------------
BAD_NUMBERS = {
    "scale 0": ["simulate", "{s}", "-o", "{d}/o.h5", "--scale", "0"],
    "scale -1": ["simulate", "{s}", "-o", "{d}/o.h5", "--scale", "-1"],
    "scale nan": ["simulate", "{s}", "-o", "{d}/o.h5", "--scale", "nan"],
    "scale 7": ["simulate", "{s}", "-o", "{d}/o.h5", "--scale", "7"],
    "scale inf": ["render", "{s}", "-o", "{d}/o.npz", "--scale", "inf"],
    "start past the end": ["simulate", "{s}", "-o", "{d}/o.h5", "--start", "61"],
    "window past the end": ["simulate", "{s}", "-o", "{d}/o.h5", "--start", "59.95", "--duration", "0.5"],
    "duration 0": ["simulate", "{s}", "-o", "{d}/o.h5", "--duration", "0"],
    "start nan": ["simulate", "{s}", "-o", "{d}/o.h5", "--start", "nan"],
    "render time": ["render", "{s}", "-o", "{d}/o.npz", "--time", "-1"],
    "f-number": ["render", "{s}", "-o", "{d}/o.npz", "--f-number", "-2"],
    "interval 0": ["telemetry", "{s}", "-o", "{d}/t.csv", "--interval", "0"],
    "show t0 outside": ["show", "{f}", "-o", "{d}/e.png", "--t0", "100"],
    "show window 0": ["show", "{f}", "-o", "{d}/e.png", "--t0", "29", "--window", "0"],
    "focal length": ["benchmark", "{f}", "--focal-length", "0"],
    "pixel pitch": ["benchmark", "{f}", "--pixel-pitch", "nan"],
    "validate scale": ["validate", "--paper", "--scale", "0"],
    "validate start": ["validate", "--paper", "--start", "-5"],
}


@pytest.mark.parametrize("case", BAD_NUMBERS)
def test_bad_numbers_are_one_line_errors_before_any_work(tmp_path, evfile, scene_copy, case):
    args = [a.format(s=scene_copy, f=evfile, d=tmp_path) for a in BAD_NUMBERS[case]]
    before = sorted(p.name for p in tmp_path.iterdir())
    _fails_cleanly(runner.invoke(app, args))
    assert sorted(p.name for p in tmp_path.iterdir()) == before


# -- write failures ----------------------------------------------------------------------------
def _cli(*args: str, fsize: int | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    def limit() -> None:
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.run([sys.executable, "-m", "sunsim", *args], capture_output=True, text=True, preexec_fn=limit,
                          cwd=cwd, timeout=300)


@pytest.mark.parametrize("ext", [".h5", ".hdf5", ".raw", ".npz", ".aedat4"])
def test_file_too_large_is_one_error_without_a_crash_or_leftovers(tmp_path, evfile, ext):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    proc = _cli("export", str(evfile), "-o", str(out_dir / f"x{ext}"), fsize=16 * 1024)
    assert proc.returncode == 2, proc.stderr  # not 139 (segfault)
    assert "cannot write" in proc.stderr and "Traceback" not in proc.stderr
    assert list(out_dir.iterdir()) == []


def test_event_writer_file_too_large_removes_its_partial_and_lock(tmp_path):
    code = ("import resource, numpy as np\nfrom sunsim.events.dtype import as_events\n"
            "from sunsim.io.events_h5 import EventWriter\nfrom sunsim.core.errors import SunsimError\n"
            "rng = np.random.default_rng(1); n = 400000\n"
            "ev = as_events(rng.integers(0, 320, n), rng.integers(0, 180, n), np.sort(rng.integers(0, 10**6, n)), "
            "rng.integers(0, 2, n) > 0)\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (200000, 200000))\n"
            f"w = EventWriter({str(tmp_path / 'big.h5')!r}, (320, 180), metadata={{'a': 1}}, chunk_events=4096)\n"
            "try:\n    w.write(ev)\nexcept SunsimError as e:\n    print('E', e)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("E cannot write") and "file too large" in proc.stdout
    assert list(tmp_path.iterdir()) == []


def test_output_that_is_a_directory_or_under_a_file_fails_before_the_run(tmp_path, evfile, scene_copy):
    (tmp_path / "d").mkdir()
    _fails_cleanly(runner.invoke(app, ["simulate", str(scene_copy), "-o", str(tmp_path / "d")]), "directory")
    _fails_cleanly(runner.invoke(app, ["show", str(evfile), "-o", str(tmp_path / "d"), "--t0", "29"]), "directory")
    _fails_cleanly(runner.invoke(app, ["export", str(evfile), "-o", str(evfile.with_name("F.h5") / "x.npz")]),
                   "not a directory")
    _fails_cleanly(runner.invoke(app, ["validate", str(evfile), "--report", str(scene_copy), "--no-benchmarks"]),
                   "not a directory")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_is_one_error(tmp_path, evfile):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        _fails_cleanly(runner.invoke(app, ["export", str(evfile), "-o", str(ro / "x.npz")]), "cannot write")
    finally:
        ro.chmod(0o755)


def test_outputs_get_the_umask_permissions(tmp_path, evfile, scene_copy):
    old = os.umask(0o022)
    try:
        assert runner.invoke(app, ["show", str(evfile), "-o", str(tmp_path / "e.png"), "--t0", "29"]).exit_code == 0
        assert runner.invoke(app, ["export", str(evfile), "-o", str(tmp_path / "x.npz")]).exit_code == 0
        assert runner.invoke(app, ["telemetry", str(scene_copy), "-o", str(tmp_path / "t.csv")]).exit_code == 0
    finally:
        os.umask(old)
    for name in ("e.png", "x.npz", "x.npz.sunsim.json", "t.csv"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name


# -- concurrent writers and resume ---------------------------------------------------------------
def test_a_second_writer_is_refused_and_damages_nothing(tmp_path):
    path = tmp_path / "c.h5"
    first = E.EventWriter(path, (320, 180), metadata={"K": [[1.0]]}, chunk_events=1024)
    first.write(_events(5000, 0, 10**6, 320, 180, 2))
    with pytest.raises(SunsimError, match="being written by another sunsim process"):
        E.EventWriter(path, (320, 180), metadata={"K": [[1.0]]})
    proc = _cli("export", str(write_file(tmp_path / "src.h5")), "-o", str(path))
    assert proc.returncode == 2 and "being written by another" in proc.stderr
    first.write(_events(10, 10**6, 2 * 10**6, 320, 180, 3))
    first.close()
    assert E.read_events(path).size == 5010 and E.read_metadata(path)["metadata"]["K"] == [[1.0]]
    assert not (tmp_path / ".c.h5.lock").exists()


def _crash(w: E.EventWriter) -> None:
    w._f.close()  # what a killed process leaves: the committed chunks, no lock
    w._raw.close()
    w._lock.release()


@pytest.mark.parametrize("change", ["fingerprint", "metadata", "resolution"])
def test_resume_with_a_changed_run_is_refused_before_anything_changes(tmp_path, change):
    path = tmp_path / "r.h5"
    w = E.EventWriter(path, (320, 180), metadata={"irradiance_w_m2": 1361.0}, chunk_events=1024, fingerprint=None)
    w.write(_events(5000, 0, 10**6, 320, 180, 4))
    _crash(w)
    partial = E.partial_path(path).read_bytes()
    kw = {"metadata": {"irradiance_w_m2": 1361.0}, "resolution": (320, 180)}
    if change == "fingerprint":
        kw["fingerprint"] = "sha256:other"
    elif change == "metadata":
        kw["metadata"] = {"irradiance_w_m2": 0.9 * 1361.0}  # the 0.9 sun
    else:
        kw["resolution"] = (256, 144)
    with pytest.raises(SunsimError, match="cannot resume .* different run"):
        E.EventWriter(path, kw.pop("resolution"), resume=True, chunk_events=1024, **kw)
    assert E.partial_path(path).read_bytes() == partial
    same = E.EventWriter(path, (320, 180), metadata={"irradiance_w_m2": 1361.0}, resume=True, chunk_events=1024)
    assert same.resumed_events == 4096
    same.abort()


def test_fingerprint_is_stable_and_sensitive():
    from sunsim.io.fingerprint import fingerprint

    a = fingerprint({"scene": "x", "opts": {"scale": 0.25, "start": 29.0}, "K": np.eye(3)})
    assert a == fingerprint({"opts": {"start": 29.0, "scale": 0.25}, "K": np.eye(3).tolist(), "scene": "x"})
    assert a != fingerprint({"scene": "x", "opts": {"scale": 0.25, "start": 29.000001}, "K": np.eye(3)})
    with pytest.raises(TypeError):
        fingerprint({"f": object()})


def test_resume_of_a_complete_result_says_so(tmp_path, evfile, scene_copy):
    _fails_cleanly(runner.invoke(app, ["simulate", str(scene_copy), "-o", str(evfile), "--resume"]), "nothing to resume")


# -- exit codes, help, version ------------------------------------------------------------------
def test_validate_exits_1_on_failed_unless_no_fail(tmp_path, evfile):
    other = write_file(tmp_path / "dense.h5", n=200_000, seed=9)  # 10x the event rate
    r = runner.invoke(app, ["validate", str(evfile), str(other), "--no-benchmarks"])
    assert r.exit_code == 1 and "FAILED" in r.output, r.output
    r = runner.invoke(app, ["validate", str(evfile), str(other), "--no-benchmarks", "--no-fail"])
    assert r.exit_code == 0 and "FAILED" in r.output


def test_version_short_help_module_entry_and_units_in_help():
    from sunsim.core.version import __version__

    assert runner.invoke(app, ["--version"]).output.strip() == f"sunsim {__version__}"
    assert "Usage" in runner.invoke(app, ["-h"]).output
    assert "[mm]" in runner.invoke(app, ["benchmark", "-h"]).output
    proc = _cli("--version")
    assert proc.returncode == 0 and __version__ in proc.stdout


# -- readers that verify --------------------------------------------------------------------------
def test_unsorted_sunsim_file_is_reported_not_trusted(tmp_path, evfile):
    import h5py

    bad = tmp_path / "unsorted.h5"
    shutil.copy(evfile, bad)
    with h5py.File(bad, "r+") as f:
        t = f["events"].fields("t")[:]
        t[100], t[101] = t[101] + 5, t[100]
        ev = f["events"][:]
        ev["t"] = t
        f["events"][:] = ev
    for args in (["info", str(bad)], ["export", str(bad), "-o", str(tmp_path / "u.npz")], ["benchmark", str(bad)]):
        _fails_cleanly(runner.invoke(app, args), "not sorted")


def test_raw_headers_and_truncated_evt2_are_checked(tmp_path, evfile):
    from sunsim.io.formats import open_events
    from sunsim.io.formats.prophesee_raw import RawSource

    raw = tmp_path / "x.raw"
    assert runner.invoke(app, ["export", str(evfile), "-o", str(raw)]).exit_code == 0
    text = raw.read_bytes()
    garbage = tmp_path / "g.raw"
    garbage.write_bytes(text.replace(b"% end\n", b"% geometry garbage\n% end\n", 1))
    with pytest.raises(SunsimError, match="geometry garbage"):
        open_events(garbage)
    evt2 = tmp_path / "cut.raw"
    evt2.write_bytes(b"% evt 2.0\n% geometry 320x180\n% end\n" + b"\0" * 4 * 10 + b"\1\2")
    with pytest.warns(UserWarning, match="truncated"):
        src = RawSource(evt2)
    assert src.metadata["truncated"]


# -- exports keep the ground truth -----------------------------------------------------------------
@pytest.mark.parametrize("ext", [".aedat4", ".raw", ".hdf5", ".npz", ".h5"])
def test_exports_keep_k_scale_window_and_telemetry(tmp_path, evfile, ext):
    from sunsim.io.formats import open_events
    from sunsim.io.formats.scene_meta import sunsim_fields

    out = tmp_path / f"x{ext}"
    assert runner.invoke(app, ["export", str(evfile), "-o", str(out)]).exit_code == 0
    src, ref = open_events(out), open_events(evfile)
    meta = sunsim_fields(src.metadata)
    assert meta["K"] == sunsim_fields(ref.metadata)["K"] and meta["resolution_scale"] == 0.25
    assert meta["start_s"] == 29.0
    assert np.array_equal(src.table("telemetry")["t"], ref.table("telemetry")["t"])
    assert np.array_equal(src.read(), ref.read())


def test_validate_of_a_lossless_export_passes(tmp_path, evfile):
    out = tmp_path / "x.aedat4"
    assert runner.invoke(app, ["export", str(evfile), "-o", str(out)]).exit_code == 0
    r = runner.invoke(app, ["validate", str(evfile), str(out), "--no-benchmarks"])
    assert r.exit_code == 0 and "PASSED" in r.output, r.output

