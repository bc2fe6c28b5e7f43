"""Windowing of chunked streams and binary event frames."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.events.dtype import as_events, empty_events
from sunsim.events.stream import Windower, event_frame, iter_windows, pixel_counts


def _events(t_us):
    t = np.asarray(t_us, dtype=np.int64)
    n = t.size
    return as_events(np.arange(n) % 7, np.arange(n) % 5, t, np.arange(n) % 2)


def test_windows_independent_of_chunking():
    rng = np.random.default_rng(0)
    ev = _events(np.sort(rng.integers(0, 95_000, 2000)))
    whole = list(iter_windows([ev], 10_000))
    for cuts in ([1], [3, 700, 701, 1999], list(range(0, 2000, 37))):
        chunks = np.split(ev, cuts)
        parts = list(iter_windows(chunks, 10_000))
        assert [w.index for w in parts] == [w.index for w in whole] == list(range(10))
        for a, b in zip(parts, whole, strict=True):
            assert np.array_equal(a.events, b.events)
            assert (a.t_start_us, a.t_end_us) == (b.t_start_us, b.t_end_us)
    for w in whole:
        assert np.all((w.events["t"] >= w.t_start_us) & (w.events["t"] < w.t_end_us))
    assert sum(w.events.size for w in whole) == ev.size


def test_gaps_yield_empty_windows_and_alignment_to_zero():
    ev = _events([25_000, 25_001, 61_000])
    ws = list(iter_windows([ev[:2], empty_events(), ev[2:]], 10_000))
    assert [w.index for w in ws] == [0, 1, 2, 3, 4, 5, 6]
    assert [w.events.size for w in ws] == [0, 0, 2, 0, 0, 0, 1]
    assert ws[2].t_centre_s == pytest.approx(0.025)
    assert ws[2].duration_s == pytest.approx(0.01)


def test_events_on_a_boundary_belong_to_the_later_window():
    ws = list(iter_windows([_events([9_999, 10_000])], 10_000))
    assert [w.events["t"].tolist() for w in ws] == [[9_999], [10_000]]


def test_unsorted_input_is_rejected():
    with pytest.raises(ValueError, match="sorted"):
        list(iter_windows([_events([5, 3])], 10))
    with pytest.raises(ValueError, match="sorted"):
        list(iter_windows([_events([50, 60]), _events([40])], 10))
    with pytest.raises(ValueError, match="positive"):
        Windower(0)


def test_foreign_dtype_is_converted():
    rec = np.zeros(3, dtype=[("t", "<i8"), ("x", "<i4"), ("y", "<i4"), ("p", "<i2"), ("extra", "f4")])
    rec["t"] = [1, 2, 3]
    (w,) = iter_windows([rec], 10)
    assert w.events.dtype.names == ("x", "y", "t", "p")


def test_event_frame_and_pixel_counts():
    x = np.array([0, 3, 3, 10], dtype=np.uint16)
    y = np.array([0, 1, 1, 2], dtype=np.uint16)
    frame = event_frame(x, y, 5, 4)  # (10, 2) is off the 5×4 sensor
    assert frame.shape == (4, 5) and frame.dtype == np.uint8
    assert np.argwhere(frame == 255).tolist() == [[0, 0], [1, 3]]
    px, py, counts = pixel_counts(x[:3], y[:3], 5)
    assert list(zip(px, py, counts, strict=True)) == [(0, 0, 1), (3, 1, 2)]
