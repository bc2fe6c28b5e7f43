"""Prophesee DAT files (.dat, CD events): read with ``faery``.

Format source: Prophesee, "DAT File Format" (https://docs.prophesee.ai/stable/data/file_formats/dat.html):
a ``%`` text header (``% Version 2``, ``% Width``, ``% Height``, ...), two bytes (event type,
event size = 8), then little-endian 8-byte records: u32 timestamp [µs], u32 with x in bits
0–13, y in bits 14–27, polarity in bits 28–31. Cross-checked in tests/io against a
spec-literal decoder on files written by faery's DAT encoder.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack
from sunsim.io.formats.prophesee_raw import header_resolution, read_header


class DatSource(EventSource):
    """Events of a Prophesee DAT file; ``metadata['header']`` holds the header fields."""

    format = "dat"

    def __init__(self, path: str | Path):
        fields, body = read_header(path)
        with open(path, "rb") as fh:
            fh.seek(body)
            kind = fh.read(2)
        if len(kind) == 2 and (kind[0] != 0x0C or kind[1] != 8):
            raise SunsimError(f"{path}: DAT event type {kind[0]:#x} / size {kind[1]} is not CD events (0xc / 8 bytes)")
        version = fields.get("Version", "2").strip()
        self._version = "dat1" if version == "1" else "dat2"
        super().__init__(path, header_resolution(fields), {"header": fields, "version": self._version})

    def _batches(self) -> Iterator[np.ndarray]:
        import faery

        with faery.dat.Decoder(self.path, self._resolution or (16384, 16384), self._version) as dec:
            for ev in dec:
                if ev.size:
                    yield pack(ev["x"], ev["y"], ev["t"].astype(np.int64), ev["payload"])
