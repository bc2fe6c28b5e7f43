"""The text reader's compiled block parser gives the events a correctly rounded parser gives
(v2e's ``str(float)`` times, half-µs ties, every separator and line ending), streams in blocks,
hands odd blocks to the general reader and names a damaged line."""

from __future__ import annotations

import numpy as np
import pytest

from sunsim.core.errors import SunsimError
from sunsim.io.formats import open_events
from sunsim.io.formats import text as text_mod
from sunsim.io.formats.textparse import parse_block

V2E_HEAD = "#!events.txt\n# This is a text DVS created by v2e\n# Format is time (float s), x, y, polarity (0=off, 1=on)\n"


def _reference(lines: list[str], scale: float = 1e6) -> list[tuple[int, int, int, int]]:
    """(x, y, t [µs], p) of 't x y p' lines, parsed one by one with Python's float."""
    out = []
    for ln in lines:
        t, x, y, p = ln.split()
        t_us = int(t) if scale == 1.0 else int(np.rint(float(t) * scale))
        out.append((int(x), int(y), t_us, 1 if float(p) > 0 else 0))
    return out


def _rows(ev: np.ndarray) -> list[tuple[int, int, int, int]]:
    return list(zip(ev["x"].tolist(), ev["y"].tolist(), ev["t"].tolist(), ev["p"].tolist(), strict=True))


def test_v2e_text_matches_correctly_rounded_parse(tmp_path, monkeypatch):
    rng = np.random.default_rng(5)
    n = 20_000
    # v2e writes str() of float32 times cast to float64: '1.5424167941091582e-05', '0.0333...'
    t = np.sort(rng.uniform(0, 30, n)).astype(np.float32).astype(np.float64)
    t[:50] = rng.uniform(0, 1e-4, 50).astype(np.float32)  # exponent notation
    t.sort()
    lines = [f"{a} {x} {y} {p}" for a, x, y, p in
             zip(t.tolist(), rng.integers(0, 346, n).tolist(), rng.integers(0, 260, n).tolist(), rng.integers(0, 2, n).tolist(), strict=True)]
    path = tmp_path / "v2e.txt"
    path.write_text(V2E_HEAD + "\n".join(lines) + "\n")
    monkeypatch.setattr(text_mod, "BLOCK_BYTES", 4096)  # many blocks, lines cut at block ends
    src = open_events(path)
    assert src.metadata["time_unit"] == "s"
    assert _rows(src.read()) == _reference(lines)


def test_half_microsecond_ties_and_far_exponents():
    """Times at or within 1e-15 of a half µs, and powers of ten beyond 1e±22: as float() rounds."""
    ties = ["0.0000125", "0.0078125", "2.5e-06", "1.0000005", "0.0000005", "3.0000015", "7.4999995e-06",
            "1234.5678905", "0.000012500000000000001", "12499999999999999e-21", "1e-30", "4e+2", "+0.5e-6",
            "-0.0000035", "5.", ".5e-5"]
    lines = [f"{t} 1 2 1" for t in ties]
    ev = parse_block(("\n".join(lines) + "\n").encode(), None, 4, (0, 1, 2, 3), 1e6)
    assert ev is not None
    assert ev["t"].tolist() == [int(np.rint(float(t) * 1e6)) for t in ties]


@pytest.mark.parametrize(
    "text, unit",
    [
        ("t,x,y,p\n10,1,2,1\n20,3,4,0\n", "us"),
        ("t;x;y;p\r\n10;1;2;1\r\n\r\n20;3;4;0\r\n", "us"),
        ("t\tx\ty\tp\n10\t1\t2\t1\n20\t3\t4\t0", "us"),
        ("# v2e\n0.00001 1 2 1\n   \n0.00002  3  4  0  \n", "s"),
        ("t_ms,x,y,p\n0.01 , 1 , 2 , 1\n0.02,3,4,-1\n", "ms"),
    ],
    ids=["csv", "semicolon-crlf-blank", "tab-no-final-newline", "spaces", "ms-spaced-commas"],
)
def test_separators_and_line_endings(tmp_path, text, unit):
    path = tmp_path / "e.csv"
    path.write_bytes(text.encode())
    src = open_events(path)
    assert src.metadata["time_unit"] == unit
    assert _rows(src.read()) == [(1, 2, 10, 1), (3, 4, 20, 0)]


def test_odd_blocks_go_to_the_general_reader(tmp_path, monkeypatch):
    """Comment lines inside the data, true/false polarity, a fifth column: same events."""
    calls = []
    general = text_mod.TextSource._parse

    def spy(self, block, lineno):
        calls.append(lineno)
        return general(self, block, lineno)

    monkeypatch.setattr(text_mod.TextSource, "_parse", spy)
    path = tmp_path / "odd.csv"
    path.write_text("t,x,y,on,label\n10,1,2,true,1\n% pause\n20,3,4,false,0\n30,5,6,1,1\n")
    assert _rows(open_events(path).read()) == [(1, 2, 10, 1), (3, 4, 20, 0), (5, 6, 30, 1)]
    assert calls == [2]
    calls.clear()
    plain = tmp_path / "plain.csv"
    plain.write_text("t,x,y,on,label\n10,1,2,1,1\n20,3,4,0,0\n")
    assert _rows(open_events(plain).read()) == [(1, 2, 10, 1), (3, 4, 20, 0)] and calls == []


@pytest.mark.parametrize(
    "bad, match",
    [("0.5 3 x 1", "lines"), ("0.5 -3 4 1", "fit uint16"), ("0.5 3 4", "lines"), ("0.5 3 4 maybe", "polarity 'maybe'")],
)
def test_damaged_line_far_into_the_file(tmp_path, monkeypatch, bad, match):
    monkeypatch.setattr(text_mod, "BLOCK_BYTES", 1024)
    lines = [f"{k / 1000} {k % 300} {k % 200} {k % 2}" for k in range(1, 3000)]
    lines[2500] = bad
    path = tmp_path / "bad.txt"
    path.write_text(V2E_HEAD + "\n".join(lines) + "\n")
    with pytest.raises(SunsimError, match=match) as err:
        open_events(path).read()
    if match == "lines":  # the message's line range holds the bad line (file line 2504)
        lo, hi = (int(v) for v in str(err.value).split("lines ")[1].split(":")[0].split("-"))
        assert lo <= 2504 <= hi and hi - lo < 100


def test_blocks_stream(tmp_path, monkeypatch):
    monkeypatch.setattr(text_mod, "BLOCK_BYTES", 2048)
    lines = [f"{k} {k % 50} {k % 40} 1" for k in range(5000)]
    path = tmp_path / "us.txt"
    path.write_text("\n".join(lines) + "\n")
    src = open_events(path)
    sizes = [len(b) for b, _ in src._blocks()]
    assert max(sizes) <= 2048 + 32 and sum(sizes) == path.stat().st_size
    assert src.read()["t"].tolist() == list(range(5000))
