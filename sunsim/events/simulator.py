"""`EventSimulator`: irradiance(t) → IMX636 events, in time-sorted chunks, with adaptive time steps.

Pipeline per chunk: pixel array (:class:`~sunsim.events.model.PixelArray`) → readout limit
(:class:`~sunsim.events.readout.ReadoutLimiter`) → online hot-pixel filter
(:class:`~sunsim.events.stream.hot_pixels.OnlineHotPixelFilter`, on by default, as in Sun-E). The filter
releases events one window (1 s by default) at a time, so with it on the first chunks are empty
and later chunks carry a whole window; every event comes out exactly once, in time order.

Step policy (:class:`StepPolicy`). Each step [t, t + dt] is first *proposed*: the irradiance is
evaluated at t + dt and compared with the held input (``PixelArray.check``), giving the largest
change Δ = max |Δ ln I| over pixels. The step is rejected and retried shorter when
Δ > reject_slack · max_dlog, or when anything changed (Δ > 0) and dt > timing_tolerance. Steps
are further cut to end at ``PixelArray.earliest_crossing()`` + timing_tolerance at the latest
(the first time a relaxing filter could make some pixel fire). After a step, the next dt is
safety · max_dlog · dt / max(Δ, Δs_fire) (Δs_fire: the largest filtered change among pixels that
fired), capped by timing_tolerance while anything changes and by ``growth`` · dt; with nothing
changing and no pixel able to fire, dt grows up to dt_max (noise events are scheduled exactly and
need no small steps).

Frame policy (:class:`FrameSteps`, the default of :func:`sunsim.pipeline.simulate`). The irradiance is
evaluated at frames only (≈ 1 ms apart while the sun moves, up to ``dt_max`` while the input only
drifts); every pixel that needs it is advanced in its own substeps (``max_dlog`` per substep,
``timing_tolerance`` long while it may fire), its input a linear ramp in ln I between frames, so
the bound below holds per substep. Only substeps that may contain a crossing need that length:
the fast path takes a substep whole when a bound on the filtered signal's rate proves that no
threshold is reached in it, or when the substep's own result shows the signal monotone and
inside the thresholds throughout (:func:`sunsim.events.kernel_math.stays_inside`), and
otherwise jumps to just before the earliest possible crossing (:mod:`sunsim.events.substeps`),
so fine substeps sit only around crossings. The ramp adds the error of linearising ln I over a whole frame
(ε ≲ frame_dlog²/32 ln for a blurred edge): measured against 5 µs fixed steps on a moving spot
(tests/events/test_events_frames.py), median 6–10 µs, 99 % of rim events within the timing
tolerance, none later than one frame (slow, dim photoreceptors in the trailing relaxation), with
13× fewer irradiance evaluations than the global policy below.

Timing-error bound: a threshold crossing is timed by linear interpolation of the filtered
signal inside its step, so for the signal as computed its error is below the step length; and
steps that contain signal events are ≤ timing_tolerance (they involve an input change or a
possible crossing; exception: input changes below a non-zero static tolerance of the fast path,
which are deferred until they accumulate past it).
Linearising ln I inside each step also perturbs the signal level by some ε (≤ max_dlog; ~1e-3 ln
for smooth motion), which shifts a crossing by ε/|ds/dt|. Hence

    |t_event − t_true| < timing_tolerance + ε/|ds/dt| (+ the 1 µs timestamp quantum),

With a static tolerance δ (relative input change; ``sunsim.pipeline.simulate`` uses 0.01 × threshold)
the held input lags the true one by ≤ δ in ln units, so the signal by ≤ 2δ, adding
2δ/|ds/dt| (≈ 2δ/C of the pixel's event interval: 2 % for δ = 0.01 C); entering or leaving
saturation is never deferred. The bound is then < timing_tolerance + 40 µs on the sun's rim
(tests/events/test_events_static_tolerance.py). Without a static tolerance it
is < timing_tolerance for pixels changing by a threshold within a few ms (the sun's rim),
while the last events of slow relaxation tails (intervals ≫ 1 ms) can shift by a fraction of
their interval. Both are checked in the tests against a run with 5 µs fixed steps. Δ ≤ max_dlog
also bounds what a step can hide of a non-monotonic input.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from sunsim.config.sensor import BiasSet, SensorConfig
from sunsim.events.biases import PixelParams, pixel_params
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.events.model import PixelArray
from sunsim.events.readout import ReadoutLimiter
from sunsim.events.stream.hot_pixels import HotPixelFilterConfig, OnlineHotPixelFilter

AHEAD = 4
"""Frames asked ahead of the pixel model (``render_ahead``): the next proposal and guesses of the
ones after it, so that a slow frame (a background knot) is absorbed by fast ones. Measured on 1 s
of scene 1 at 1280×720 (2 cores): 1 frame ahead 15.1 s, 2 13.7 s, 3 13.2 s, 4 12.4 s (serial
16.8 s); keyframes (~0.4 s each, 4 per second) still stall it, and rendering them on a third
thread was slower (15.3 s: the threads then compete for the cores and the memory)."""

Irradiance = Callable[[float], np.ndarray]
"""irradiance(t [s]) → float32 (H, W) sensor-plane irradiance [W/m²]."""


@dataclass(frozen=True)
class StepPolicy:
    """Adaptive step parameters (times in s, log changes in ln units)."""

    max_dlog: float = 0.1
    """Largest change of any pixel's ln I per step (≈ half a threshold)."""
    timing_tolerance: float = 200e-6
    """Longest step while the input changes or a pixel can fire = the event-timing error bound."""
    dt_min: float = 1e-6
    """Shortest step (the timestamp quantum): an input discontinuity is resolved to this."""
    dt_max: float = 10e-3
    """Longest step when nothing changes."""
    dt_first: float = 100e-6
    growth: float = 2.0
    safety: float = 0.8
    reject_slack: float = 1.25

    def __post_init__(self) -> None:
        if not (0 < self.dt_min <= self.timing_tolerance <= self.dt_max and self.max_dlog > 0 and self.growth > 1):
            raise ValueError("need 0 < dt_min <= timing_tolerance <= dt_max, max_dlog > 0 and growth > 1")


@dataclass(frozen=True)
class FrameSteps(StepPolicy):
    """Frame-to-frame steps with per-pixel substeps (the policy :func:`sunsim.pipeline.simulate` uses).

    The irradiance is evaluated only at frame times; between two frames each pixel's input
    ramps linearly in ln I, and a pixel is advanced in substeps of at most ``max_dlog`` change
    and, while its input changes or it may cross a threshold, at most ``timing_tolerance`` long
    (:class:`~sunsim.events.model.PixelArray` ``sub_dlog``/``sub_dt``): the event-timing bound
    of the module docstring then holds per pixel, and the frames themselves are limited only by
    how well a linear ramp in ln I follows the true input: a frame changes no pixel's ln I by
    more than ``frame_dlog`` and lasts at most ``frame_interval`` while anything changes.
    """

    frame_dlog: float = 1.0
    """Largest change of any pixel's ln I per frame [ln]."""
    frame_interval: float = 1e-3
    """Longest frame while the input changes by more than ``slow_dlog`` per frame [s]."""
    slow_dlog: float = 0.05
    """Frames whose largest change is below this [ln] may grow up to ``dt_max`` (slow flare and
    ghost drift: a linear ramp in ln I follows it closely over the longer frame)."""
    defer_dlog: float = 0.1
    """Half-width [ln] of the per-pixel deferral bands of the fast path (0 = off): with a static
    tolerance, a pixel whose input stays inside a band where it provably cannot fire is not
    updated; see :func:`sunsim.events.fast.process_step`."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (0 <= self.slow_dlog < self.frame_dlog and self.dt_min <= self.frame_interval <= self.dt_max):
            raise ValueError("need 0 <= slow_dlog < frame_dlog and dt_min <= frame_interval <= dt_max")


@dataclass(frozen=True)
class FrameTimes(FrameSteps):
    """Steps exactly at given frame times [s] with :class:`FrameSteps`' per-pixel substeps
    (frames given by the user: :func:`sunsim.pipeline.frames.events_from_frames`).

    The irradiance is evaluated at each frame time (and at chunk boundaries that fall between
    two frames); nothing is rejected, since no finer input exists: between two frames each
    pixel's input is the linear ramp in ln I of :class:`FrameSteps`, advanced in substeps of
    at most ``max_dlog`` and, while it changes or may fire, ``timing_tolerance``. Fed the frames
    a :class:`FrameSteps` run evaluated at the times it accepted, it repeats that run's steps.
    """

    times: np.ndarray = field(default_factory=lambda: np.zeros(0), compare=False, repr=False)
    """Frame times [s], strictly increasing."""

    def __post_init__(self) -> None:
        super().__post_init__()
        times = np.array(self.times, dtype=np.float64).reshape(-1)
        if times.size and not (np.isfinite(times).all() and (np.diff(times) > 0).all()):
            raise ValueError("frame times must be finite and strictly increasing")
        times.setflags(write=False)
        object.__setattr__(self, "times", times)

    def next_time(self, t: float) -> float:
        """The first frame time after ``t`` [s] (inf after the last frame)."""
        k = int(np.searchsorted(self.times, t, side="right"))
        return float(self.times[k]) if k < self.times.size else math.inf


@dataclass(frozen=True)
class FixedSteps(StepPolicy):
    """Fixed steps of ``dt`` [s] (for references and tests); nothing is rejected."""

    dt: float = 10e-6


@dataclass
class SimStats:
    """Counters of a run."""

    steps: int = 0
    rejected: int = 0
    evaluations: int = 0
    pixel_events: int = 0
    readout_dropped: int = 0
    hot_pixel_removed: int = 0
    pixels_updated: int = 0
    """Pixel updates summed over steps (divide by steps × pixels for the visited fraction)."""
    segments_flagged: int = 0
    """Changed row segments summed over steps (fast path only)."""
    substeps: int = 0
    """Substeps of the pixel updates summed over steps (fast path only; see sunsim.events.substeps)."""
    step_lengths: list[float] = field(default_factory=list, repr=False)


class EventSimulator:
    """Drive a :class:`PixelArray` with an irradiance callable and yield event chunks.

    Parameters
    ----------
    irradiance:
        ``irradiance(t_s) -> float32 (H, W)`` [W/m²] at any time in [t_start, t_end].
    params:
        Pixel parameters (:func:`~sunsim.events.pixel_params`).
    t_end, t_start:
        Simulated interval [s] (t_start ≥ 0).
    seed:
        Seed of mismatch, hot pixels and noise.
    policy:
        :class:`StepPolicy` or :class:`FixedSteps`.
    chunk:
        Length of the yielded chunks [s] (steps end on chunk boundaries).
    hot_pixel_filter:
        ``True`` (default config), a :class:`HotPixelFilterConfig`, or ``False``/``None`` for off.
    readout:
        Apply the sensor's readout limit (``params.max_event_rate``, ``params.readout_policy``).
    backend, static_tolerance:
        Passed to :class:`PixelArray`.
    record_steps:
        Keep every step length in ``stats.step_lengths`` [s].
    render_ahead:
        If ``irradiance`` has a ``prefetch(*t)`` method (:class:`~sunsim.events.ahead.AheadIrradiance`),
        ask it for the next proposals' frames (:data:`AHEAD`) before advancing the pixels, so that
        the two run concurrently (frame and fixed-step policies, whose next proposal is known
        then; the events are the same).
    pixel_threads:
        1, or 2 to split the fast path's change check and pixel updates over two threads
        (:class:`~sunsim.events.model.PixelArray` ``threads``; the events are the same).
    finish_ahead:
        Apply the readout limit and the hot-pixel filter to each chunk on a thread of their own
        while the next chunk is simulated (each chunk is then yielded once the next one is
        done; the events are the same). Off: each chunk is finished and yielded in turn.
    """

    def __init__(
        self,
        irradiance: Irradiance,
        params: PixelParams,
        t_end: float,
        *,
        t_start: float = 0.0,
        seed: int = 0,
        policy: StepPolicy = StepPolicy(),
        chunk: float = 0.05,
        hot_pixel_filter: bool | HotPixelFilterConfig | None = True,
        readout: bool = True,
        backend: str = "auto",
        static_tolerance: float = 0.0,
        record_steps: bool = False,
        render_ahead: bool = True,
        pixel_threads: int = 1,
        finish_ahead: bool = True,
    ):
        if not (0 <= t_start < t_end):
            raise ValueError(f"need 0 <= t_start < t_end, got {t_start}, {t_end}")
        if not chunk > 0:
            raise ValueError("chunk must be > 0 s")
        self.irradiance, self.params = irradiance, params
        self.t_start, self.t_end, self.chunk = float(t_start), float(t_end), float(chunk)
        self.policy = policy
        self.static_tolerance = float(static_tolerance)
        sub = (dict(sub_dlog=policy.max_dlog, sub_dt=policy.timing_tolerance, defer_dlog=policy.defer_dlog)
               if isinstance(policy, FrameSteps) else {})
        self.pixels = PixelArray(params, seed=seed, backend=backend, static_tolerance=static_tolerance,
                                 threads=pixel_threads, **sub)
        self.readout = ReadoutLimiter(params.max_event_rate, params.readout_policy, params.drop_window) if readout else None
        cfg = HotPixelFilterConfig() if hot_pixel_filter is True else (hot_pixel_filter or None)
        self.hot_filter = OnlineHotPixelFilter(params.width, params.height, cfg) if cfg else None
        self.record_steps = record_steps
        self.finish_ahead = bool(finish_ahead)
        prefetch = getattr(irradiance, "prefetch", None)
        self._prefetch = prefetch if render_ahead and isinstance(policy, (FrameSteps, FixedSteps)) else None
        self.stats = SimStats()

    @classmethod
    def from_sensor(cls, sensor: SensorConfig, bias: BiasSet | str, irradiance: Irradiance, t_end: float, **kw) -> EventSimulator:
        """Build from a loaded sensor file and one of its bias sets (name or :class:`BiasSet`)."""
        return cls(irradiance, pixel_params(sensor, bias), t_end, **kw)

    @property
    def n_chunks(self) -> int:
        """Number of chunks :meth:`run` yields (the last may be shorter than ``chunk``)."""
        return max(1, math.ceil((self.t_end - self.t_start) / self.chunk - 1e-9))

    # -------------------------------------------------------------------------------------
    def run(self) -> Iterator[np.ndarray]:
        """Simulate; yield one time-sorted EVENT_DTYPE array per chunk (possibly empty)."""
        pol, arr = self.policy, self.pixels
        arr.reset(self._frame(self.t_start), self.t_start)
        t = self.t_start
        dt = pol.dt if isinstance(pol, FixedSteps) else pol.dt_first
        n_chunks = self.n_chunks
        try:
            yield from self._chunks(t, dt, n_chunks)
        finally:
            arr.close()  # the fast path's second thread, if any (a later run starts it again)

    def _chunks(self, t: float, dt: float, n_chunks: int) -> Iterator[np.ndarray]:
        # The readout limit and the hot-pixel filter of chunk c run on a thread of their own while
        # chunk c + 1 is simulated (they hold state of their own only, in chunk order): chunk c
        # comes out when chunk c + 1 is done.
        post = ThreadPoolExecutor(1, thread_name_prefix="sunsim-finish") if self.finish_ahead and n_chunks > 1 else None
        pending: Future | None = None
        try:
            for c in range(n_chunks):
                t_chunk_end = min(self.t_end, self.t_start + (c + 1) * self.chunk)
                t, dt, parts = self._chunk(c, t_chunk_end, t, dt)
                args = (parts, t_chunk_end, c == n_chunks - 1)
                if post is None:
                    yield self._finish(*args)
                    continue
                done, pending = pending, post.submit(self._finish, *args)
                if done is not None:
                    yield done.result()
            if pending is not None:
                done, pending = pending, None
                yield done.result()
        finally:
            if post is not None:
                post.shutdown(wait=True, cancel_futures=True)

    def _chunk(self, c: int, t_chunk_end: float, t: float, dt: float) -> tuple[float, float, list[np.ndarray]]:
        """Advance the pixels from ``t`` to ``t_chunk_end`` [s], the end of chunk ``c`` (next step
        proposed with length ``dt`` [s]); returns (t, dt, the chunk's pixel events) for the next chunk."""
        arr, st = self.pixels, self.stats
        parts = []
        while t < t_chunk_end - 1e-12:
            t1, e1, dlog = self._propose(t, dt, t_chunk_end)
            if self._prefetch is not None and t1 < self.t_end:
                self._prefetch(*self._next_proposals(t, t1, dlog, t_chunk_end, c))
            ev, s = arr.step(e1, t1, checked=True)
            st.steps += 1
            st.pixel_events += len(ev)
            st.pixels_updated += s.pixels_updated
            flags = getattr(arr, "_changed", None)
            if flags is not None:
                st.segments_flagged += int(np.count_nonzero(flags))
                st.substeps = arr.substeps
            if self.record_steps:
                st.step_lengths.append(t1 - t)
            if len(ev):
                parts.append(ev)
            dt = self._next_dt(t1 - t, dlog, s.ds_fire, s.n_signal)
            t = t1
        return t, dt, parts

    def events(self) -> np.ndarray:
        """Run to the end and return all events in one array."""
        chunks = [c for c in self.run() if c.size]
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype=EVENT_DTYPE)

    # -------------------------------------------------------------------------------------
    def _frame(self, t: float) -> np.ndarray:
        self.stats.evaluations += 1
        e = np.asarray(self.irradiance(t), dtype=np.float32)
        if e.shape != (self.params.height, self.params.width):
            raise ValueError(f"irradiance({t}) has shape {e.shape}, expected {(self.params.height, self.params.width)}")
        return e

    def _step_end(self, t: float, dt: float, t_limit: float) -> float:
        """The end of a step proposed from ``t`` [s] with length ``dt`` [s] (frame times: the next
        frame), cut at ``t_limit`` (the chunk boundary), without leaving a sliver before it."""
        pol = self.policy
        t1 = min(pol.next_time(t) if isinstance(pol, FrameTimes) else t + dt, t_limit)
        if t_limit - t1 < pol.dt_min:
            t1 = t_limit
        return t1

    def _next_proposals(self, t: float, t1: float, dlog: float, t_chunk_end: float, c: int) -> list[float]:
        """Ends of the next :data:`AHEAD` first proposals after the step [t, t1] of chunk ``c``
        (frame and fixed-step policies): the first depends only on the step and its checked change
        ``dlog`` and holds unless it is rejected; later ones assume each next frame changes by
        the same ``dlog`` (exact while the frame interval caps the steps, as when the sun moves)."""
        out: list[float] = []
        step, prev, cc, end = t1 - t, t1, c, t_chunk_end
        for _ in range(AHEAD):
            if prev >= self.t_end:
                break
            if not prev < end - 1e-12:  # the next step starts the next chunk
                cc += 1
                end = min(self.t_end, self.t_start + (cc + 1) * self.chunk)
            nxt = self._step_end(prev, self._next_dt(step, dlog, 0.0, 0), end)
            out.append(nxt)
            step, prev = nxt - prev, nxt
        return out

    def _propose(self, t: float, dt: float, t_limit: float) -> tuple[float, np.ndarray, float]:
        """Choose and check the next step end: (t1, irradiance at t1, max |Δ ln I|)."""
        pol, arr = self.policy, self.pixels
        if isinstance(pol, FrameTimes):
            return self._propose_frame_time(t, t_limit)
        fixed = isinstance(pol, FixedSteps)
        frames = isinstance(pol, FrameSteps)
        max_dlog = pol.frame_dlog if frames else pol.max_dlog
        longest = pol.frame_interval if frames else pol.timing_tolerance
        if not (fixed or frames):  # per-pixel substeps find relaxation crossings themselves
            crossing = arr.earliest_crossing()
            if crossing < t + dt:
                dt = min(dt, max(crossing - t, 0.0) + pol.timing_tolerance)
        while True:
            t1 = self._step_end(t, dt, t_limit)
            e1 = self._frame(t1)
            # the run's last step takes every deferred input change (exact final state: no
            # crossing is left hidden below the static tolerance at the end of the run)
            arr.static_tolerance = 0.0 if t1 >= self.t_end else self.static_tolerance
            dlog = math.log1p(arr.check(e1))
            step = t1 - t
            # at the shortest step accept (the sliver rule may have stretched it to < 2 dt_min,
            # which must not be rejected again: that would propose the same step for ever)
            if fixed or step <= pol.dt_min * 1.000001 or dt <= pol.dt_min * 1.000001:
                return t1, e1, dlog
            too_big = dlog > pol.reject_slack * max_dlog
            too_long = dlog > (pol.slow_dlog if frames else 0.0) and step > longest * 1.000001
            if not (too_big or too_long):
                return t1, e1, dlog
            self.stats.rejected += 1
            shrink = pol.safety * max_dlog / dlog if too_big else 1.0
            dt = max(pol.dt_min, min(step * min(0.5, shrink), longest if too_long else step))

    def _propose_frame_time(self, t: float, t_limit: float) -> tuple[float, np.ndarray, float]:
        """The next step of :class:`FrameTimes`: to the next frame time, or to ``t_limit`` (the
        chunk boundary; the sliver rule of :meth:`_propose` applies); never rejected."""
        pol, arr = self.policy, self.pixels
        t1 = self._step_end(t, 0.0, t_limit)
        e1 = self._frame(t1)
        arr.static_tolerance = 0.0 if t1 >= self.t_end else self.static_tolerance
        return t1, e1, math.log1p(arr.check(e1))

    def _next_dt(self, step: float, dlog: float, ds_fire: float, n_signal: int) -> float:
        pol = self.policy
        if isinstance(pol, FixedSteps):
            return pol.dt
        if isinstance(pol, FrameSteps):
            if dlog < pol.slow_dlog:
                # a slow frame may grow, but only as far as its change is predicted to stay slow
                # (growing straight to dt_max made every other proposal a rejection when the
                # change is just below slow_dlog)
                dt = pol.dt_max if dlog <= 0 else min(pol.dt_max, max(pol.frame_interval, pol.safety * pol.slow_dlog * step / dlog))
            else:
                dt = min(pol.frame_interval, pol.safety * pol.frame_dlog * step / dlog)
            return min(max(dt, pol.dt_min), pol.dt_max, pol.growth * step)
        change = max(dlog, ds_fire)
        if dlog > 0 or n_signal > 0:
            dt = pol.timing_tolerance if change == 0 else min(pol.timing_tolerance, pol.safety * pol.max_dlog * step / change)
        else:
            dt = pol.dt_max
        return min(max(dt, pol.dt_min), pol.dt_max, pol.growth * step)

    def _finish(self, parts: list[np.ndarray], t_chunk_end: float, last: bool) -> np.ndarray:
        ev = np.concatenate(parts) if parts else np.zeros(0, dtype=EVENT_DTYPE)
        if self.readout is not None:
            ev = self.readout(ev)
            self.stats.readout_dropped = self.readout.dropped
        if self.hot_filter is not None:
            ev = self.hot_filter.push(ev, now_us=t_chunk_end * 1e6)
            if last:
                rest = self.hot_filter.flush()
                ev = np.concatenate([ev, rest]) if rest.size else ev
            self.stats.hot_pixel_removed = self.hot_filter.removed
        return ev
