"""Prophesee RAW files (.raw): EVT 2.0, EVT 2.1 and EVT 3.0 streams behind a ``%`` text header.

Format sources: Prophesee, "EVT 3.0 Format", "EVT 2.0 Format" and "EVT 2.1 Format"
(https://docs.prophesee.ai/stable/data/encoding_formats/evt3.html, .../evt2.html, .../evt21.html)
and "RAW File Format" (header: lines ``% key value``, optionally closed by ``% end``).

Decoders: EVT 3.0 with the ``evt3`` package (matches a spec-literal decoder event by event on
the shared Gen4.1 and 640x480 recordings; faery 0.7.1 and expelliarmus 1.1.12 do not);
EVT 2.0 with ``faery`` (matches the spec-literal decoder on both shared Gen3 recordings).
EVT 2.1 is refused: faery 0.7.1 leaves it unimplemented and no sample file was at hand to
verify a decoder. EVT 3.0 export writes with faery's encoder, checked by decoding back with
``evt3`` and the spec-literal decoder (tests/io).
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import EventSource, pack, parse_geometry

TIME_LOOP_US = 1 << 24
"""EVT 3.0 timestamps are 24 bits: they wrap every 16.777216 s."""

_GENERATION_SIZES = (
    ("imx636", (1280, 720)),
    ("gen41", (1280, 720)),
    ("gen4", (1280, 720)),
    ("evk4", (1280, 720)),
    ("genx320", (320, 320)),
    ("gen31", (640, 480)),
    ("gen3", (640, 480)),
)
"""Sensor size by plugin / generation name, for old headers without a geometry line."""


_HEADER_LINE = re.compile(rb"[ -~\t]*")
"""A header line is printable ASCII (the body after a header without ``% end`` is binary)."""


def read_header(path: str | Path, max_bytes: int = 1 << 16) -> tuple[dict[str, str], int]:
    """Parse the ``%`` header of a Prophesee RAW or DAT file: ``(fields, body_offset [bytes])``.

    Keys are as written (``evt``, ``format``, ``geometry``, ``Width``, ...); a line without a
    value maps to ``""``. Raises SunsimError when the file does not start with ``%``.
    """
    with open(path, "rb") as fh:
        head = fh.read(max_bytes)
    if not head.startswith(b"%"):
        raise SunsimError(f"{path}: no Prophesee '%' header (not a RAW/DAT file, or the header was stripped)")
    fields: dict[str, str] = {}
    pos = 0
    while pos < len(head) and head[pos : pos + 1] == b"%":
        nl = head.find(b"\n", pos)
        if nl < 0:
            raise SunsimError(f"{path}: header longer than {max_bytes} bytes or not terminated")
        raw = head[pos + 1 : nl].rstrip(b"\r")
        if not _HEADER_LINE.fullmatch(raw):  # binary data that happens to start with '%'
            break
        line = raw.decode("ascii").strip()
        pos = nl + 1
        if line == "end":
            break
        key, _, value = line.partition(" ")
        if key:
            fields[key] = value.strip()
    return fields, pos


def header_resolution(fields: dict[str, str]) -> tuple[int, int] | None:
    """Sensor (width, height) [px] from header fields: ``format ...;width=;height=``,
    ``geometry WxH``, ``Width``/``Height`` lines, or the sensor generation; None if unknown."""
    fmt = dict(re.findall(r"(\w+)=(\d+)", fields.get("format", "")))
    if "width" in fmt and "height" in fmt:
        return int(fmt["width"]), int(fmt["height"])
    if "geometry" in fields and (g := parse_geometry(fields["geometry"])):
        return g
    low = {k.lower(): v for k, v in fields.items()}
    if low.get("width", "").isdigit() and low.get("height", "").isdigit():
        return int(low["width"]), int(low["height"])
    names = " ".join(low.get(k, "") for k in ("plugin_name", "sensor_generation", "sensor_name")).lower()
    names = names.replace("4.1", "gen41").replace("3.1", "gen31").replace("3.0", "gen3").replace("4.0", "gen4")
    for key, size in _GENERATION_SIZES:
        if key in names:
            return size
    return None


def header_encoding(fields: dict[str, str]) -> str | None:
    """``"evt3"``, ``"evt2"``, ``"evt2.1"`` from the header (``evt`` or ``format`` line), else None."""
    fmt = fields.get("format", "").split(";")[0].strip().upper()
    evt = fields.get("evt", "").strip()
    code = {"EVT3": "evt3", "EVT2": "evt2", "EVT21": "evt2.1", "3.0": "evt3", "2.0": "evt2", "2.1": "evt2.1"}
    return code.get(fmt) or code.get(evt)


class RawSource(EventSource):
    """Events of a Prophesee RAW file (EVT 2.0 / 3.0); ``metadata['header']`` holds the header."""

    def __init__(self, path: str | Path):
        fields, self._body = read_header(path)
        enc = header_encoding(fields)
        if enc is None:
            raise SunsimError(
                f"{path}: RAW header names no known encoding (expected '% evt 2.0/3.0' or '% format EVT3')"
            )
        if enc == "evt2.1":
            raise SunsimError(
                f"{path}: EVT 2.1 RAW files are not supported yet (no verified decoder); "
                "convert with Metavision's metavision_file_to_hdf5 or record in EVT 3.0"
            )
        self.format = enc
        try:
            self._offset = int(fields.get("sunsim_t_offset_us", "0") or 0)
        except ValueError:
            raise SunsimError(f"{path}: header line 'sunsim_t_offset_us {fields['sunsim_t_offset_us']}' is not an integer") from None
        if "geometry" in fields and parse_geometry(fields["geometry"]) is None:
            raise SunsimError(f"{path}: header 'geometry {fields['geometry']}' is not WIDTHxHEIGHT (e.g. 1280x720)")
        meta: dict[str, Any] = {"header": fields, "encoding": enc}
        trailing = (Path(path).stat().st_size - self._body) % 4  # EVT 2.0 and 3.0: 32- / 16-bit words
        if enc == "evt2" and trailing:
            import warnings

            meta["truncated"] = True
            warnings.warn(f"{path}: EVT 2.0 data ends inside a 32-bit word ({trailing} trailing bytes ignored): "
                          "the file is truncated", stacklevel=2)
        super().__init__(path, header_resolution(fields), meta)

    def _batches(self) -> Iterator[np.ndarray]:
        if self.format == "evt3":
            import evt3

            for b in evt3.FileDecoder(str(self.path)):
                yield pack(b.x, b.y, b.timestamp.astype(np.int64) + self._offset, b.polarity)
        else:
            import faery

            dims = self._resolution or (2048, 2048)  # the format's largest sensor
            with faery.evt.Decoder(self.path, dims, self.format) as dec:
                for packet in dec:
                    ev = packet.get("events")
                    if ev is not None and ev.size:
                        yield pack(ev["x"], ev["y"], ev["t"].astype(np.int64) + self._offset, ev["on"])


def write_evt3(
    chunks: Iterator[np.ndarray], dst: Path, resolution: tuple[int, int], extra_header: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write EVENT_DTYPE chunks (sorted by t [µs]) as an EVT 3.0 RAW file with faery's encoder.

    EVT 3.0 keeps 24-bit time: a stream starting at or after 2^24 µs is shifted down by a
    multiple of 2^24 µs, recorded in the header as ``% sunsim_t_offset_us`` (added back by
    :class:`RawSource`). Returns ``{"t_offset_us": ...}``.
    """
    import faery

    body = dst.with_name(dst.name + ".body")
    offset = None
    try:
        with faery.evt.Encoder(body, "evt3", False, tuple(resolution), True) as enc:
            for ev in chunks:
                if ev.size == 0:
                    continue
                if offset is None:
                    offset = int(ev["t"][0]) // TIME_LOOP_US * TIME_LOOP_US
                packet = np.empty(ev.size, faery.EVENTS_DTYPE)
                packet["t"] = ev["t"] - offset
                packet["x"], packet["y"], packet["on"] = ev["x"], ev["y"], ev["p"] == 1
                enc.write({"events": packet})
        lines = {"sunsim_t_offset_us": offset or 0, **(extra_header or {})}
        with open(body, "rb") as src, open(dst, "wb") as out:
            header = b""
            while (line := src.readline()).startswith(b"%") and _HEADER_LINE.fullmatch(line[1:].rstrip(b"\r\n")):
                if line.strip() != b"% end":
                    header += line
            out.write(header + "".join(f"% {k} {v}\n" for k, v in lines.items()).encode() + b"% end\n")
            out.write(line)  # first line of the body (read to find the header's end)
            shutil.copyfileobj(src, out, 1 << 20)
    except RuntimeError as exc:
        raise SunsimError(f"cannot write EVT 3.0: {exc} (events must be sorted by t)") from exc
    finally:
        body.unlink(missing_ok=True)
    return {"t_offset_us": offset or 0}
