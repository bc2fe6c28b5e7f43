"""Soak: kill -9 at random points, then --resume, repeated; and random bad numbers (hypothesis).

Each trial kills the writer of tests/io/kill_writer.py one to three times at random chunks
(seeded), resumes to the end and compares the file with an uninterrupted run: events, index,
statistics. A second writer started while one runs must be refused without touching its file.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sunsim.cli import app
from sunsim.io import events_h5 as E

WRITER = Path(__file__).resolve().parents[1] / "io" / "kill_writer.py"
TRIALS = 8


def _writer(path: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(WRITER), str(path), "300", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    ref = tmp_path_factory.mktemp("ref") / "ref.h5"
    assert _writer(ref).wait() == 0
    return ref


@pytest.mark.parametrize("trial", range(TRIALS))
def test_kill_at_random_points_then_resume_gives_the_same_file(tmp_path, reference, trial):
    rng = np.random.default_rng(1000 + trial)
    concurrent = bool(trial % 2)  # slow writer (50 ms a chunk), killed early: a second one starts meanwhile
    kills = sorted(int(k) for k in rng.integers(5, 30 if concurrent else 290, int(rng.integers(1, 4))))
    out = tmp_path / "k.h5"
    for k in kills:
        proc = _writer(out, "resume", "0.05" if concurrent else "0.002")
        for line in proc.stdout:
            if line.startswith("wrote") and int(line.split()[1]) >= k:
                break
        if concurrent:  # a second writer meanwhile: refused, the running one goes on unharmed
            second = _writer(out, "resume")
            _, err = second.communicate(timeout=60)
            assert second.returncode != 0 and "being written by another sunsim process" in err
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert not out.exists() and E.partial_path(out).exists()
    proc = _writer(out, "resume")
    proc.communicate(timeout=120)
    assert proc.returncode == 0
    assert np.array_equal(E.read_events(out), E.read_events(reference))
    assert E.read_metadata(out)["stats"] == E.read_metadata(reference)["stats"]
    with h5py.File(out) as a, h5py.File(reference) as b:
        assert np.array_equal(a["events_index"][:], b["events_index"][:])


runner = CliRunner()
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6).map(float))


@settings(max_examples=40, deadline=None)
@given(scale=NUMBERS)
def test_any_scale_is_accepted_only_in_range(tmp_path_factory, scale):
    from sunsim.cli.common import SCALE_MIN, scale_option
    from sunsim.core.errors import SunsimError

    ok = math.isfinite(scale) and SCALE_MIN <= scale <= 1
    try:
        assert scale_option(scale) == scale and ok
    except SunsimError as exc:
        assert not ok and "--scale" in str(exc)


@settings(max_examples=12, deadline=None)
@given(t0=st.one_of(st.floats(-1e3, 1e3), st.sampled_from(["nan", "inf", "-inf", "1e9", "abc", "5 deg"])))
def test_show_t0_is_checked_against_the_file(tmp_path_factory, t0):
    sys.path.insert(0, str(Path(__file__).parent))
    from test_cli_safety import write_file

    d = tmp_path_factory.mktemp("show")
    f = write_file(d / "F.h5", n=2000)
    r = runner.invoke(app, ["show", str(f), "-o", str(d / "e.png"), "--t0", str(t0), "--window", "10ms"])
    inside = isinstance(t0, float) and 28.99 < t0 < 29.2
    assert r.exit_code == (0 if inside else 2), r.output
    assert "Traceback" not in r.output
