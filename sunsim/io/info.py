"""``info(path)``: what an event file of any supported format holds, as a JSON-ready dict.

Counts, ON/OFF split, time span and mean rate come from one streaming pass over the events
(:class:`sunsim.io.formats.stats.StreamStats`), or from the statistics a complete sunsim HDF5
file stores; formats and their sources: :mod:`sunsim.io.formats`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sunsim.io.formats import open_events
from sunsim.io.formats.h5tree import to_jsonable
from sunsim.io.formats.stats import StreamStats


def info(path: str | Path, chunk_size: int = 1_000_000) -> dict[str, Any]:
    """Summary of an event file: ``format``, ``resolution`` [width, height] px, ``n_events``,
    ``n_on``, ``n_off``, ``t_first_us``/``t_last_us`` [µs], ``span_s`` [s], ``duration_s`` [s]
    (the recorded duration where the file states one, else the span), ``mean_rate_ev_s``
    [events/s], ``peak_rate_ev_s`` [events/s per 0.1 s bin], ``sorted`` and ``metadata``.

    Raises SunsimError for an unknown or damaged file.
    """
    src = open_events(path)
    meta = dict(src.metadata)
    stored = meta.get("stats", {}) if src.format == "sunsim-h5" and meta.get("complete") else {}
    if stored:
        src.verify_sorted()  # the stored flag is what the writer saw; check what the file holds
        meta["stats"] = {k: v for k, v in stored.items() if k != "rate"}
        summary = {
            k: stored.get(k)
            for k in (
                "n_events",
                "n_on",
                "n_off",
                "t_first_us",
                "t_last_us",
                "span_s",
                "duration_s",
                "mean_rate_ev_s",
                "peak_rate_ev_s",
                "sorted",
            )
        }
    else:
        stats = StreamStats(index_period_us=None)
        for ev in src.chunks(chunk_size):
            stats.add(ev)
        summary = stats.summary()
    summary.pop("rate_bin_s", None)
    return to_jsonable(
        {"path": str(path), "format": src.format, "resolution": list(src.resolution), **summary, "metadata": meta}
    )
