"""Operations on event streams (sorted :data:`~sunsim.events.dtype.EVENT_DTYPE` arrays or
iterables of such chunks), as pure functions with thin stateful wrappers where a stream is
processed chunk by chunk: windowing (:mod:`~.windows`), event frames, per-pixel counts and the
ON/OFF image (:mod:`~.frames`), the hot-pixel filter (:mod:`~.hot_pixels`). The pixel model, the
sun-sensing methods, the statistics and the figures all use these.
"""

from sunsim.events.stream.frames import event_frame, on_off_image, pixel_counts
from sunsim.events.stream.hot_pixels import (
                                             HotPixelFilterConfig,
                                             OnlineHotPixelFilter,
                                             detect_hot_pixels,
                                             event_counts,
                                             filter_hot_pixels,
)
from sunsim.events.stream.windows import Window, Windower, iter_windows

__all__ = ["HotPixelFilterConfig", "OnlineHotPixelFilter", "Window", "Windower", "detect_hot_pixels", "event_counts",
           "event_frame", "filter_hot_pixels", "iter_windows", "on_off_image", "pixel_counts"]
