"""iniVation AEDAT 4.0 files (.aedat4): read with ``aedat``, write with ``faery``.

Format source: iniVation, "AEDAT 4.0" file format (https://docs.inivation.com/software/software-advanced-usage/file-formats/aedat-4.0.html):
``#!AER-DAT4.0`` magic, a FlatBuffers IOHeader with an XML stream description, then LZ4/ZSTD
compressed packets per stream. Timestamps are Unix time [µs]. On the shared DVXplorer file
``aedat`` 2.3.0 and iniVation's own ``dv-processing`` decode identical events (tests/io).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sunsim.core.errors import SunsimError
from sunsim.io.formats.base import DECODE_ERRORS, EventSource, pack

MAGIC = b"#!AER-DAT4.0"


class Aedat4Source(EventSource):
    """Events of the first event stream of an AEDAT 4.0 file; ``metadata['streams']`` lists all."""

    format = "aedat4"

    def __init__(self, path: str | Path):
        import aedat

        try:
            streams = aedat.Decoder(str(path)).id_to_stream()
        except DECODE_ERRORS as exc:
            raise SunsimError(f"{path}: corrupt or unreadable AEDAT 4.0 file: {exc}") from exc
        events = [i for i, s in sorted(streams.items()) if s.get("type") == "events"]
        if not events:
            raise SunsimError(f"{path}: AEDAT 4.0 file without an event stream")
        self._stream = events[0]
        s = streams[self._stream]
        res = (int(s["width"]), int(s["height"])) if "width" in s and "height" in s else None
        meta = {"streams": {str(k): dict(v) for k, v in streams.items()}, "event_stream_id": self._stream}
        super().__init__(path, res, meta)

    def _batches(self) -> Iterator[np.ndarray]:
        import aedat

        for packet in aedat.Decoder(str(self.path)):
            if packet["stream_id"] == self._stream and "events" in packet:
                ev = packet["events"]
                yield pack(ev["x"], ev["y"], ev["t"].astype(np.int64), ev["on"])


def write_aedat4(
    chunks: Iterator[np.ndarray], dst: Path, resolution: tuple[int, int], source: str = "sunsim"
) -> dict[str, Any]:
    """Write EVENT_DTYPE chunks (t [µs], sorted) as AEDAT 4.0 (one LZ4-compressed event stream)
    with faery's encoder; ``source`` names the camera in the stream description."""
    import faery
    from faery import aedat as fa

    def node(name: str, path: str, attrs: dict[str, Any], nodes: list) -> Any:
        kinds = {str: "string", int: "int"}
        return fa.DescriptionNode(
            name, path, {k: fa.DescriptionAttribute(kinds[type(v)], v) for k, v in attrs.items()}, nodes
        )

    info = node(
        "info",
        "/mainloop/Recorder/outInfo/0/info/",
        {"sizeX": int(resolution[0]), "sizeY": int(resolution[1]), "source": source},
        [],
    )
    stream = node(
        "0",
        "/mainloop/Recorder/outInfo/0/",
        {"compression": "LZ4", "originalOutputName": "events", "typeIdentifier": "EVTS"},
        [info],
    )
    description = [node("outInfo", "/mainloop/Recorder/outInfo/", {}, [stream])]
    n = 0
    try:
        with fa.Encoder(dst, description, fa.LZ4_DEFAULT) as enc:
            for ev in chunks:
                if ev.size == 0:
                    continue
                if (ev["t"] < 0).any():
                    raise SunsimError("AEDAT 4.0 needs non-negative timestamps")
                packet = np.empty(ev.size, faery.EVENTS_DTYPE)
                packet["t"], packet["x"], packet["y"], packet["on"] = ev["t"], ev["x"], ev["y"], ev["p"] == 1
                enc.write(0, packet)
                n += ev.size
    except RuntimeError as exc:
        raise SunsimError(f"cannot write AEDAT 4.0: {exc}") from exc
    return {"n_events": n}
