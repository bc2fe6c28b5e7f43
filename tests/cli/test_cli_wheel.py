"""The built wheel works outside the checkout: ``check``, ``render`` and ``validate`` find the
shipped scenes, lens, sensor and validation files through ``importlib.resources`` (issue 16).

Builds the wheel (``pip wheel --no-deps``: setuptools and wheel from the project venv when
present, else an isolated build, which needs the package index), installs it with
``--no-deps`` into a fresh venv whose dependencies come from the project venv (a ``.pth`` line
naming its site-packages: that directory's own ``.pth`` files, the editable install among them,
are not run), and runs the commands from an empty directory. About 30-40 s on 2 cores;
deselect with ``-m "not wheel"``.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import sysconfig
import time
import venv
from pathlib import Path

import pytest
from sunsim_testpaths import REPO

pytestmark = pytest.mark.wheel


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: int = 300) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


def test_wheel_installs_and_runs_check_render_validate_outside_the_checkout(tmp_path):
    t0 = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SUNSIM_DATA")}
    dist = tmp_path / "dist"
    offline = importlib.util.find_spec("wheel") is not None
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(REPO)]
    _run(build + (["--no-build-isolation"] if offline else []), tmp_path, env)
    wheel = next(dist.glob("sunsim-*.whl"))
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path,
                     env).stdout.strip())
    (site / "project-deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)], tmp_path, env)
    work = tmp_path / "elsewhere"
    work.mkdir()
    where = _run([str(py), "-c", "import sunsim, sunsim.core.data as d; print(sunsim.__file__); print(d.data_root())"],
                 work, env).stdout.split()
    assert where[0].startswith(str(site)) and where[1].startswith(str(site)), where  # not the checkout
    sunsim = [str(py), "-m", "sunsim"]
    out = _run(sunsim + ["check", "sun-e-01", "sun-e-40mm", "imx636"], work, env).stdout
    assert "Sun-E scene 1" in out and "1280×720" in out
    _run(sunsim + ["render", "sun-e-04", "--time", "30.5", "--scale", "0.125", "-o", "frame.npz"], work, env)
    assert (work / "frame.npz").stat().st_size > 0
    _run(sunsim + ["simulate", "sun-e-01", "--start", "29.5", "--duration", "0.05", "--scale", "0.0625",
                   "-o", "s.h5"], work, env)
    out = _run(sunsim + ["validate", "s.h5", "--no-benchmarks", "--report", "report"], work, env).stdout
    assert (work / "report" / "report.html").is_file(), out
    elapsed = time.perf_counter() - t0
    print(f"wheel build + install + check/render/simulate/validate: {elapsed:.1f} s")
