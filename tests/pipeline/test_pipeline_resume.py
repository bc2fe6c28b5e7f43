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
