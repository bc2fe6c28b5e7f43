"""Resuming a run: only the same run (its fingerprint) may continue a partial file."""

from __future__ import annotations

import pytest
from sunsim_testpaths import scene_path

import sunsim
from sunsim.core.errors import SunsimError
from sunsim.io.events_h5 import partial_path, read_events
from sunsim.pipeline import RunOptions, run, write

ARGS = dict(start=29.0, duration=0.04, resolution_scale=0.0625)


def _interrupted(path, options=None):
    """Write a run but stop after its first chunk, leaving the partial file."""
    r = run(sunsim.load_scene(scene_path(1)), options=options or RunOptions(chunk=0.02), **ARGS)

    class Stop(Exception):
        pass

    def progress(t, n):
        raise Stop

    with pytest.raises(Stop):
        write(r, path, progress=progress)
    assert partial_path(path).exists()


def test_fingerprint_follows_what_the_events_depend_on():
    scene = sunsim.load_scene(scene_path(1))
    base = run(scene, **ARGS).fingerprint()
    assert run(scene, **ARGS).fingerprint() == base
    assert run(scene, **{**ARGS, "duration": 0.05}).fingerprint() != base
    assert run(scene, options=RunOptions(source="no-scatter"), **ARGS).fingerprint() != base
    assert run(scene, options=RunOptions(pixel_overrides={"dark_current": 2e-12}), **ARGS).fingerprint() != base


def test_resume_with_other_options_is_refused_and_the_same_run_completes(tmp_path):
    path = tmp_path / "r.h5"
    _interrupted(path)
    other = run(sunsim.load_scene(scene_path(1)), options=RunOptions(chunk=0.02, source="no-scatter"), **ARGS)
    with pytest.raises(SunsimError, match="(?i)fingerprint|different|another run|changed"):
        write(other, path, resume=True)
    same = run(sunsim.load_scene(scene_path(1)), options=RunOptions(chunk=0.02), **ARGS)
    write(same, path, resume=True)
    fresh = tmp_path / "fresh.h5"
    write(run(sunsim.load_scene(scene_path(1)), options=RunOptions(chunk=0.02), **ARGS), fresh)
    a, b = read_events(path), read_events(fresh)
    assert a.size == b.size and (a == b).all()


def test_progress_follows_the_writes_in_order(tmp_path):
    """The writer thread reports each chunk once it is in the file: simulated times in order, one
    call per chunk, the last with the run's end and every event."""
    calls = []
    r = run(sunsim.load_scene(scene_path(1)), options=RunOptions(chunk=0.01), **ARGS)
    s = write(r, tmp_path / "p.h5", progress=lambda t, n: calls.append((t, n)))
    assert len(calls) == 4
    ts, ns = zip(*calls)
    assert list(ts) == sorted(ts) and ts[-1] == pytest.approx(ARGS["duration"])
    assert list(ns) == sorted(ns) and ns[-1] == s.n_events == read_events(tmp_path / "p.h5").size > 0
    assert s.write_busy_s > 0 and s.stage_s["writing"] >= 0
