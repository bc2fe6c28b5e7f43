"""A stable digest of a run's inputs: :func:`fingerprint`.

A resumable event file records the fingerprint of the run that started it (the scene, lens and
sensor files' contents, the options, the window, the scale, the seed and the code version, as a
JSON-able mapping built by the caller); a resume with a different fingerprint is refused before
any compute (:class:`sunsim.io.events_h5.EventWriter`).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

PREFIX = "sha256:"


def canonical(obj: Any) -> Any:
    """``obj`` as plain JSON values with a fixed form: mapping keys as strings (sorted when
    dumped), tuples/arrays as lists, numpy scalars as Python numbers, floats by ``repr`` (exact),
    paths as strings, bytes as hex; NaN and infinities as strings."""
    if isinstance(obj, dict):
        return {str(k): canonical(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [canonical(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return canonical(obj.tolist())
    if isinstance(obj, np.generic):
        return canonical(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return repr(obj) if not math.isfinite(obj) else float(repr(obj))
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (bytes, bytearray)):
        return bytes(obj).hex()
    if hasattr(obj, "model_dump"):  # pydantic models
        return canonical(obj.model_dump(mode="json"))
    raise TypeError(f"fingerprint: cannot digest a {type(obj).__name__}")


def fingerprint(obj: Any) -> str:
    """``"sha256:<hex>"`` of the canonical JSON of ``obj`` (sorted keys, no whitespace); equal
    for equal content whatever the key order, different as soon as any value differs."""
    text = json.dumps(canonical(obj), sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return PREFIX + hashlib.sha256(text.encode("ascii")).hexdigest()


def file_digest(path: str | Path) -> str:
    """sha256 hex digest of a file's bytes (for the files a run reads)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
