"""Event text files (.csv, .txt): one event per line, as v2e, the RPG ``events.txt`` and faery write.

Format sources: v2e's DVS text output (``#`` comment lines, then ``t x y p`` separated by
spaces, t in float seconds, p 0/1; https://github.com/SensorsINI/v2e), the RPG event-camera
dataset ``events.txt`` (https://rpg.ifi.uzh.ch/davis_data.html, same layout), and faery's CSV
(header ``t,x@W,y@H,on``, t integer µs). The reader detects the separator (comma, semicolon,
tab or spaces), an optional header row naming the columns (any order; ``@W``/``@H`` give the
resolution; a unit in the name such as ``t_us``/``timestamp(s)`` sets the time unit), and
otherwise the time unit: a decimal point or exponent means seconds, integers mean µs.
"""

from __future__ import annotations

import io
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack

_UNIT_SCALE = {"s": 1e6, "sec": 1e6, "ms": 1e3, "us": 1.0, "µs": 1.0, "ns": 1e-3}
_ALIASES = {
    "t": ("t", "ts", "time", "timestamp", "timestamps"),
    "x": ("x",),
    "y": ("y",),
    "p": ("p", "pol", "polarity", "on"),
}
_BLOCK_LINES = 1 << 18


def _split(line: str, sep: str | None) -> list[str]:
    return [v.strip() for v in (line.split(sep) if sep else line.split())]


class TextSource(EventSource):
    """Events of a text/CSV file; ``metadata`` records the detected layout and time unit."""

    format = "csv"

    def __init__(self, path: str | Path, time_unit: str | None = None):
        path = self.path = Path(path)
        comments, first = [], None
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if not s:
                    continue
                if s.startswith(("#", "%", "//")):
                    comments.append(s)
                    continue
                first = s
                break
        if first is None:
            raise SunsimError(f"{path}: no events (empty text file)")
        self._sep = next((c for c in (",", ";", "\t") if c in first), None)
        cells = _split(first, self._sep)
        res = None
        self._header = not re.fullmatch(r"[-+0-9.eE]+", cells[0])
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
        if unit is None:  # no header unit: decide from the first data row
            sample = first if not self._header else next(self._data_lines(), None)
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
        with open(self.path, encoding="utf-8", errors="replace") as fh:
            seen_header = not self._header
            for line in fh:
                s = line.strip()
                if not s or s.startswith(("#", "%", "//")):
                    continue
                if not seen_header:
                    seen_header = True
                    continue
                yield s

    def _batches(self) -> Iterator[np.ndarray]:
        block: list[str] = []
        for line in self._data_lines():
            block.append(line)
            if len(block) == _BLOCK_LINES:
                yield self._parse(block)
                block = []
        if block:
            yield self._parse(block)

    def _parse(self, lines: list[str]) -> np.ndarray:
        o = self._order
        cols = [o["t"], o["x"], o["y"], o["p"]]
        try:
            data = np.loadtxt(io.StringIO("\n".join(lines)), delimiter=self._sep, usecols=cols, dtype=str, ndmin=2)
        except ValueError as exc:
            raise SunsimError(f"{self.path}: malformed line in event text ({exc})") from exc
        t = data[:, 0].astype(np.float64) if self._scale != 1.0 else data[:, 0].astype(np.int64)
        t_us = np.rint(t * self._scale).astype(np.int64) if self._scale != 1.0 else t
        pol = data[:, 3]
        p = np.isin(pol, ("1", "+1", "True", "true", "1.0"))
        return pack(data[:, 1].astype(np.int64), data[:, 2].astype(np.int64), t_us, p)
