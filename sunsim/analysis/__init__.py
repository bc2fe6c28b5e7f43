"""Statistics of one event sequence, with uncertainties, from one streaming pass.

Scripting API::

    from sunsim.analysis import summarize
    st = summarize("scene.h5")        # Stats of one file (any readable format), or of arrays
    st.value("mean_rate_kev_s"), st.sigma("mean_rate_kev_s")

Modules: :mod:`~.config` (how each statistic is measured), :mod:`~.summary` (the streaming
pass), :mod:`~.stats` and :mod:`~.measures` (what is measured), :mod:`~.radial` (ring shape of
the sun image), :mod:`~.background`, :mod:`~.ghosts`, :mod:`~.iei` (inter-event intervals),
:mod:`~.annotations` (ground truth read from a file), :mod:`~.blocks` (time bins, bootstrap),
:mod:`~.sources` (arrays or files as event sources). Comparing sequences and the paper's targets
are :mod:`sunsim.validation`; definitions and sources: ``validation/README.md``.
"""

from sunsim.analysis.blocks import Measure
from sunsim.analysis.config import AnalysisConfig, load_analysis_config
from sunsim.analysis.radial import RingShape, ring_shape
from sunsim.analysis.sources import ArraySource, as_source
from sunsim.analysis.stats import STATISTICS, Stats
from sunsim.analysis.summary import summarize

__all__ = ["STATISTICS", "AnalysisConfig", "ArraySource", "Measure", "RingShape", "Stats", "as_source",
           "load_analysis_config", "ring_shape", "summarize"]
