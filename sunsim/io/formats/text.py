"""Event text files (.csv, .txt): one event per line, as v2e, the RPG ``events.txt`` and faery write.

Format sources: v2e's DVS text output (``#`` comment lines, then ``t x y p`` separated by
spaces, t in float seconds, p 0/1; https://github.com/SensorsINI/v2e), the RPG event-camera
dataset ``events.txt`` (https://rpg.ifi.uzh.ch/davis_data.html, same layout), and faery's CSV
(header ``t,x@W,y@H,on``, t integer µs). The reader detects the separator (comma, semicolon,
tab or spaces), an optional header row naming the columns (any order; ``@W``/``@H`` give the
resolution; a unit in the name such as ``t_us``/``timestamp(s)`` sets the time unit), and
otherwise the time unit: a decimal point or exponent means seconds, integers mean µs.
Polarity: a positive number or ``true`` is ON; 0, a negative number or ``false`` is OFF.

The file is read in blocks of whole lines (:data:`BLOCK_BYTES`), so memory stays at a few
blocks whatever the file's size; each block is parsed by :func:`.textparse.parse_block`
(vectorised NumPy, exact) and, when it holds anything else (comment lines inside the data,
``true``/``false``, quotes, damaged lines), by :func:`numpy.loadtxt`, which names a bad line.
"""

from __future__ import annotations

import io
import re
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack
from sunsim.io.formats.textparse import parse_block

_UNIT_SCALE = {"s": 1e6, "sec": 1e6, "ms": 1e3, "us": 1.0, "µs": 1.0, "ns": 1e-3}
_ALIASES = {
    "t": ("t", "ts", "time", "timestamp", "timestamps"),
    "x": ("x",),
    "y": ("y",),
    "p": ("p", "pol", "polarity", "on"),
}
BLOCK_BYTES = 1 << 22
"""Bytes of text read at a time (about 200 000 v2e-style lines)."""
_COMMENTS = ("#", "%", "//")
_TRUE, _FALSE = ("true", "on"), ("false", "off")


def _split(line: str, sep: str | None) -> list[str]:
    return [v.strip() for v in (line.split(sep) if sep else line.split())]


class TextSource(EventSource):
    """Events of a text/CSV file; ``metadata`` records the detected layout and time unit."""

    format = "csv"

    def __init__(self, path: str | Path, time_unit: str | None = None):
        path = self.path = Path(path)
        comments, first, offset, lineno = [], None, 0, 0
        with open(path, "rb") as fh:
            for raw in fh:
                lineno += 1
                s = raw.decode("utf-8", errors="replace").strip()
                if s and not s.startswith(_COMMENTS):
                    first = s
                    break
                if s:
                    comments.append(s)
                offset += len(raw)
        if first is None:
            raise SunsimError(f"{path}: no events (empty text file)")
        self._sep = next((c for c in (",", ";", "\t") if c in first), None)
        cells = _split(first, self._sep)
        self._ncols = len(cells)
        res = None
        self._header = not re.fullmatch(r"[-+0-9.eE]+", cells[0])
        # where the data start: the first data line, or the line after the header row
        self._offset, self._first_line = (offset + len(raw), lineno + 1) if self._header else (offset, lineno)
        if self._header:
            order, unit, res = self._parse_header(cells, path)
        else:
            order, unit = {"t": 0, "x": 1, "y": 2, "p": 3}, None
            if len(cells) < 4:
                raise SunsimError(f"{path}: expected at least 4 columns (t x y p), got {len(cells)}: {first!r}")
            if any("float s" in c or "time (s" in c for c in comments):
                unit = "s"
        if time_unit is not None:
            unit = time_unit
        sample = first if not self._header else next(self._data_lines(), None)
        if sample is not None:
            self._ncols = len(_split(sample, self._sep))
        if unit is None:  # no header unit: decide from the first data row
            t_cell = _split(sample, self._sep)[order["t"]] if sample else "0"
            unit = "s" if re.search(r"[.eE]", t_cell) else "us"
        if unit not in _UNIT_SCALE:
            raise SunsimError(f"{path}: unknown time unit {unit!r} (use one of {', '.join(_UNIT_SCALE)})")
        self._order, self._scale = order, _UNIT_SCALE[unit]
        meta = {
            "separator": self._sep or "whitespace",
            "header": self._header,
            "time_unit": unit,
            "columns": order,
            "comments": comments[:20],
        }
        super().__init__(path, res, meta)

    @staticmethod
    def _parse_header(cells: list[str], path: Path) -> tuple[dict[str, int], str | None, tuple[int, int] | None]:
        order: dict[str, int] = {}
        unit, dims = None, {}
        for i, cell in enumerate(cells):
            m = re.fullmatch(r"([A-Za-z_ ]+?)\s*(?:[_\[(]\s*(s|sec|ms|us|µs|ns)\s*[\])]?)?\s*(?:@(\d+))?", cell.strip())
            if not m:
                continue
            name = m.group(1).strip().lower()
            for key, names in _ALIASES.items():
                if name in names and key not in order:
                    order[key] = i
                    if key == "t" and m.group(2):
                        unit = m.group(2)
                    if m.group(3):
                        dims[key] = int(m.group(3))
        missing = [k for k in _ALIASES if k not in order]
        if missing:
            raise SunsimError(f"{path}: header {cells} lacks column(s) {missing}")
        res = (dims["x"], dims["y"]) if "x" in dims and "y" in dims else None
        return order, unit, res

    def _data_lines(self) -> Iterator[str]:
        with open(self.path, "rb") as fh:
            fh.seek(self._offset)
            for raw in fh:
                s = raw.decode("utf-8", errors="replace").strip()
                if s and not s.startswith(_COMMENTS):
                    yield s

    def _blocks(self) -> Iterator[tuple[bytes, int]]:
        """Blocks of whole lines of the data (bytes ending in a newline) and the file line
        number each starts at."""
        lineno = self._first_line
        with open(self.path, "rb") as fh:
            fh.seek(self._offset)
            rest = b""
            while chunk := fh.read(BLOCK_BYTES):
                data = rest + chunk
                cut = data.rfind(b"\n") + 1
                if cut:
                    yield data[:cut], lineno
                    lineno += data.count(b"\n", 0, cut)
                rest = data[cut:]
            if rest.strip():
                yield rest + b"\n", lineno

    def _batches(self) -> Iterator[np.ndarray]:
        o = self._order
        cols = (o["t"], o["x"], o["y"], o["p"])
        sep = self._sep.encode() if self._sep else None
        for block, lineno in self._blocks():
            ev = parse_block(block, sep, self._ncols, cols, self._scale)
            yield ev if ev is not None else self._parse(block, lineno)

    def _parse(self, block: bytes, lineno: int) -> np.ndarray:
        """The general reader of a block (comments, true/false, odd spacing); a bad line is a
        SunsimError naming the block's line range."""
        o = self._order
        cols = [o["t"], o["x"], o["y"], o["p"]]
        text = block.decode("utf-8", errors="replace")
        where = f"{self.path}: lines {lineno}-{lineno + text.count(chr(10)) - 1}"
        try:
            with warnings.catch_warnings():  # numpy's note on comment lines and max_rows
                warnings.simplefilter("ignore", UserWarning)
                data = np.loadtxt(io.StringIO(text), delimiter=self._sep, usecols=cols, dtype=str, ndmin=2,
                                  comments=_COMMENTS)
            if self._scale != 1.0:
                t_us = np.rint(data[:, 0].astype(np.float64) * self._scale).astype(np.int64)
            else:
                t_us = data[:, 0].astype(np.int64)
            return pack(data[:, 1].astype(np.int64), data[:, 2].astype(np.int64), t_us, _polarity(data[:, 3]))
        except ValueError as exc:
            raise SunsimError(f"{where}: malformed event text ({exc})") from None


def _polarity(cells: np.ndarray) -> np.ndarray:
    """ON (True) for a positive number or true/on, OFF for 0, a negative number or false/off."""
    low = np.char.lower(np.char.strip(cells))
    named = np.isin(low, _TRUE + _FALSE)
    out = np.isin(low, _TRUE)
    if not named.all():
        for i in np.flatnonzero(~named):
            try:
                out[i] = float(low[i]) > 0
            except ValueError:
                raise ValueError(f"polarity {str(cells[i])!r} is not a number or true/false") from None
    return out
