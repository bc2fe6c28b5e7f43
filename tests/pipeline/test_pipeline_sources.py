"""Irradiance sources by name (sunsim.pipeline.sources): the ``mechanics`` source."""

from __future__ import annotations

import numpy as np
import pytest


def test_mechanics_source_uses_both_mitsuba_tables(scene1, monkeypatch):
    """The ``mechanics`` source renders with the clipping table and the mechanics' scatter table
    (here stand-ins, so that nothing is traced), not the barrel model; its flare scale is
    checked and recorded."""
    from sunsim.core.errors import SunsimError
    from sunsim.optics.trace import clipping, mechanics_scatter
    from sunsim.pipeline.sources import SourceContext, build_source, source_names

    made = []

    def fake_clipping(renderer, **kw):
        made.append("clipping")
        return clipping.ClippingTable(("direct",), np.array([0.0]), np.array([[1.0]]), np.array([[0.0]]), 1, 0)

    def fake_scatter(renderer, **kw):
        made.append("scatter")
        maps = np.zeros((1, 1, 8, 8))
        return mechanics_scatter.ScatterTable(np.array([0.0]), np.array([0.0]), maps, 4.0, np.zeros((1, 1)),
                                              np.zeros((1, 1)), 1, 0, 0.9, 1.0)

    monkeypatch.setattr(clipping, "clipping_table", fake_clipping)
    monkeypatch.setattr(mechanics_scatter, "scatter_table", fake_scatter)
    assert "mechanics" in source_names()
    ctx = SourceContext(scene1, 0.0625, 0.0)
    src = build_source("mechanics", ctx, {"scatter_scale": 0.5})
    assert sorted(made) == ["clipping", "scatter"]
    r = src.renderer
    assert r.scatter_setup is None and r.clipping is not None and r.scatter_table is not None
    assert src.metadata == {"source": "mechanics", "scatter_scale": 0.5}
    assert r.options.scatter_scale == 0.5
    with pytest.raises(SunsimError, match="scatter_scale"):
        build_source("mechanics", ctx, {"scatter_scale": -1.0})
