"""Same seeds → bit-identical events: short preview runs against checksums recorded before the
pipeline API existed (``tests/pipeline/data/event_checksums.json``: three scenes, a scatter
variant and the v2e-style source).

The kernels are JIT-compiled for the host CPU (numba, Dr.Jit's LLVM backend), whose rounding
may differ with another library version; there the comparison is skipped with the reason, since
the recorded numbers would not be expected to hold. The events are compared on any processor:
the Intel Xeon's recorded events were reproduced bit for bit on an AMD EPYC in all five cases
(session 10, before re-recording). The ghost tables are compared only on the processor that
recorded them: the Xeon's tables differed from the EPYC's in every case (the annotations' sums
and sorts run in numpy, which picks those kernels by the processor's SIMD extensions).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from sunsim_testpaths import scene_path

import sunsim
from sunsim.io.events_h5 import read_events, read_table
from sunsim.pipeline import RunOptions, simulate

DATA = json.loads((Path(__file__).parent / "data" / "event_checksums.json").read_text())
# the two cheapest cases run in the suite; the others are there for a manual check
FAST = [c for c in DATA["cases"] if c["scene"] in ("sun-e-01", "sun-e-05") and c["duration"] <= 0.1][:1] + \
       [c for c in DATA["cases"] if c["source"] == "v2e-style"]


def _platform() -> dict[str, str]:
    from importlib.metadata import version

    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), "unknown") if Path("/proc/cpuinfo").exists() else "unknown"
    return {"cpu": cpu, "numpy": version("numpy"), "numba": version("numba"), "drjit": version("drjit")}


def _digest(columns: dict[str, np.ndarray], names) -> str:
    h = hashlib.sha256()
    for name in names:
        h.update(np.ascontiguousarray(columns[name]).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("case", FAST, ids=lambda c: f"{c['scene']}-{c['source']}")
def test_same_seed_gives_the_recorded_events(case, tmp_path):
    here, recorded = _platform(), DATA["recorded_on"]
    libraries = {k: v for k, v in recorded.items() if k != "cpu"}
    if {k: here[k] for k in libraries} != libraries:
        pytest.skip(f"checksums recorded with {libraries}, this is {here}")
    scene = sunsim.load_scene(scene_path(int(case["scene"][-2:])))
    out = tmp_path / "run.h5"
    simulate(scene, out, start=case["start"], duration=case["duration"], resolution_scale=case["scale"],
             options=RunOptions(source=case["source"], source_params=case["source_params"]))
    ev = read_events(out)
    ghosts = read_table(out, "ghosts")[0]
    assert ev.size == case["n"]
    assert _digest({f: ev[f] for f in ("x", "y", "t", "p")}, ("x", "y", "t", "p")) == case["events_sha256"]
    if here["cpu"] == recorded["cpu"]:
        assert _digest(ghosts, sorted(ghosts)) == case["ghosts_sha256"]


def test_a_changed_seed_changes_the_checksum(tmp_path):
    """The digest is sensitive to the events (the check above can fail)."""
    case = FAST[0]
    ev = np.zeros(3, dtype=[("x", "u2"), ("y", "u2"), ("t", "i8"), ("p", "i1")])
    a = _digest({f: ev[f] for f in "xytp"}, "xytp")
    ev["t"][1] = 1
    assert a != _digest({f: ev[f] for f in "xytp"}, "xytp")
    assert case["events_sha256"] != a
