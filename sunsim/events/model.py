"""`PixelArray`: the pixel model as an object — parameters, seeded constants, state and a backend.

Two backends with the same results (see :mod:`sunsim.events.fast` for the tolerance):

- ``"numpy"``: :func:`sunsim.events.reference.reference_step`, every pixel every step;
- ``"numba"``: the compiled segment-skipping path (needs the ``numba`` package);
- ``"cuda"``: the same events from GPU kernels (:mod:`sunsim.events.gpu`, state on the device).

``backend="auto"`` takes cuda when ``SUNSIM_VARIANT`` names a cuda variant
(:func:`sunsim.backend.pixel_backend`), else numba when it imports, else numpy.

Use: ``arr.reset(e0, t0)``; then per step ``arr.check(e1)`` (largest relative input change, for
a step-size policy; optional) and ``arr.step(e1, t1)`` → (events, :class:`StepStats`).
Irradiance images are (H, W) [W/m²], finite and ≥ 0; times are seconds ≥ 0.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from sunsim.backend import pixel_backend
from sunsim.events.biases import PixelParams
from sunsim.events.dtype import EVENT_DTYPE
from sunsim.events.noise import PixelConstants, draw_constants, noise_table
from sunsim.events.pixel import (
    RAW_SLOT,
    ModelConstants,
    PixelState,
    clipped_irradiance,
    current_of,
    init_state,
)
from sunsim.events.reference import StepStats, max_relative_change, reference_step


SPLIT_MIN_SEGMENTS = 64
"""With ``threads=2`` a step's updates are shared between the threads only when at least this
many segments are visited (below, handing work to the second thread costs more than it saves),
in chunks of at least half this many."""
SPLIT_MIN_PIXELS = 1 << 18
"""... and its change check only on sensors of at least this many pixels (a 1280×720 check takes
~1 ms; a 320×180 preview's, ~60 µs, less than the hand-over)."""
SPLIT_CHUNKS = 8
"""With ``threads=2`` a split step (or check) is cut into this many chunks of equal work, and the
two threads take the next chunk in turn until none is left: when the second core is busy (the
renderer ahead runs there), the calling thread does more of the chunks instead of waiting for
a fixed half. The chunks are joined in segment order, so the events are those of one thread."""


def numba_available() -> bool:
    """True if the numba fast path can be used."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _choose(backend: str) -> str:
    if backend == "auto":
        backend = "cuda" if pixel_backend() == "cuda" else "numba" if numba_available() else "numpy"
    if backend not in ("numpy", "numba", "cuda"):
        raise ValueError(f"backend must be 'auto', 'numpy', 'numba' or 'cuda', got {backend!r}")
    if backend in ("numba", "cuda") and not numba_available():
        raise ImportError(f"backend {backend!r} needs the numba package (pip install numba)")
    return backend


class PixelArray:
    """The IMX636 pixel array of :class:`PixelParams` with seeded fixed-pattern constants.

    Parameters
    ----------
    params:
        SI parameters (biases applied), see :func:`sunsim.events.pixel_params`.
    seed:
        Seed of threshold mismatch, hot pixels and the noise streams.
    backend:
        ``"auto"``, ``"numpy"``, ``"numba"`` or ``"cuda"`` (a clear error if CUDA is missing).
    static_tolerance:
        Fast path only: relative input change [dimensionless, ≈ ln units] below which a pixel's
        input is held (0 = exact). Use > 0 for noisy (Monte-Carlo) irradiance; the held input then
        lags the true one by at most this much.
    sub_dlog, sub_dt:
        Substep limits [ln], [s] (``inf`` = off): within a step the input ramps linearly in
        ln I, and a pixel is advanced in substeps of at most ``sub_dlog`` change and, while its
        input changes or it may cross a threshold, at most ``sub_dt`` long. The fast path
        chooses them per pixel (:func:`sunsim.events.fast.process_step`); the numpy reference
        splits the whole step into the largest count any pixel needs (same model, finer steps).
    defer_dlog:
        Fast path with a static tolerance only: per-pixel deferral bands at most ``defer_dlog``
        [ln] wide on each side, inside which a pixel provably cannot fire and is left alone
        (0 = off; see :func:`sunsim.events.fast.process_step`).
    threads:
        Fast path only: 2 shares each step's change check (blocks of rows) and pixel updates
        (runs of segments with equal numbers to visit), :data:`SPLIT_CHUNKS` chunks each, between
        the calling thread and a second one, each taking the next chunk until none is left; the
        kernels release the GIL and the chunks touch disjoint pixels, and the event buffers are
        joined in segment order, so the events are identical to one thread's
        (tests/events/test_events_threads.py). :meth:`close` stops the thread.
    """

    def __init__(self, params: PixelParams, seed: int = 0, backend: str = "auto", static_tolerance: float = 0.0,
                 sub_dlog: float = math.inf, sub_dt: float = math.inf, defer_dlog: float = 0.0, threads: int = 1):
        self.params = params
        if not (isinstance(threads, int) and not isinstance(threads, bool) and threads in (1, 2)):
            raise ValueError(f"threads must be 1 or 2, got {threads!r}")
        self._helper = None
        self.seed = int(seed)
        self.backend = _choose(backend)
        self.threads = threads if self.backend == "numba" else 1
        self.static_tolerance = float(static_tolerance)
        if not (sub_dlog > 0 and sub_dt > 0):
            raise ValueError("sub_dlog and sub_dt must be > 0 (inf = no substeps)")
        self.sub_dlog, self.sub_dt = float(sub_dlog), float(sub_dt)
        if not defer_dlog >= 0:
            raise ValueError("defer_dlog must be >= 0 ln")
        self.defer_dlog = float(defer_dlog)
        self.consts: PixelConstants = draw_constants(params, self.seed)
        self.state: PixelState | None = None
        self.substeps = 0
        """Substeps taken by the fast path's pixel updates so far (a cost figure)."""
        self._checked = False
        if self.backend != "numpy":
            self._setup_fast()
        if self.backend == "cuda":
            from sunsim.events.gpu_array import GpuStepper

            self._gpu = GpuStepper(self)

    # ---- public -------------------------------------------------------------------------
    def reset(self, e0_w_m2: np.ndarray, t0: float = 0.0) -> None:
        """Start settled under irradiance ``e0_w_m2`` (H, W) [W/m²] at time ``t0`` [s]."""
        self.state = init_state(e0_w_m2, t0, self.params, self.consts)
        self._checked = False
        if self.backend != "numpy":
            from sunsim.events.fast import segment_minima

            p = self.params
            segment_minima(self.state.t_due, p.width, p.height, self._seg_next)
            self._seg_safe[:] = np.inf
            # deferral bands start empty (any change updates) and the previous frame is e0
            self._e_lo = self.state.e_held.copy()
            self._e_hi = self.state.e_held.copy()
            self._e_prev = self._flat(e0_w_m2).copy()
            self._e_next = np.empty_like(self._e_prev)  # the band check's copy of the frame it checks
            self._copied = False
        if self.backend == "cuda":
            self._gpu.upload()

    @property
    def t(self) -> float:
        """Time the state is valid at [s]."""
        return self._require().t

    def check(self, e1_w_m2: np.ndarray) -> float:
        """Largest relative change e^|Δln I| − 1 of any pixel's input vs the held input (dimensionless)."""
        st = self._require()
        if self.backend == "numpy":
            return max_relative_change(e1_w_m2, st, self.params)
        from sunsim.events.fast import check_segments

        e1 = self._flat(e1_w_m2)
        p = self.params
        bands = self._bands_on()
        mr = check_segments(
            e1, st.e_held, self._esat32, self._edark32, np.float32(self.static_tolerance), p.width, p.height,
            self._changed, self._e_lo if bands else None, self._e_hi if bands else None,
            self._e_prev if bands else None,
            share=self._share if self.threads > 1 and p.n_pixels >= SPLIT_MIN_PIXELS else None,
            chunks=SPLIT_CHUNKS, e_copy=self._e_next if bands else None)
        self._copied = bands  # the band check copied the frame into _e_next
        self._checked = True
        return float(mr)

    def step(self, e1_w_m2: np.ndarray, t1: float, checked: bool = False) -> tuple[np.ndarray, StepStats]:
        """Advance to ``t1`` [s] with irradiance ``e1_w_m2`` [W/m²] at t1: events (sorted) and stats.

        ``checked=True`` reuses the segment flags of the preceding :meth:`check`, which must have
        been given this same frame (unchanged since); otherwise the frame is checked again.
        """
        st = self._require()
        if not t1 > st.t:
            raise ValueError(f"step must end after {st.t} s, got {t1}")
        if self.backend == "numpy":
            return self._reference_step(e1_w_m2, float(t1))
        if self.backend == "cuda":
            e1 = self._flat(e1_w_m2)
            if not (checked and self._checked):
                self.check(e1)
            return self._gpu.step(e1, float(t1))
        return self._fast_step(e1_w_m2, t1, checked)

    def earliest_crossing(self) -> float:
        """Earliest time [s] any pixel could cross a threshold if the input stayed constant."""
        st = self._require()
        if self.backend == "numpy":
            return float(st.t_safe.min())
        return float(self._seg_safe.min())

    # ---- reference path -----------------------------------------------------------------
    def _reference_step(self, e1_w_m2: np.ndarray, t1: float) -> tuple[np.ndarray, StepStats]:
        """The numpy step; with substeps, the whole array in n equal substeps, the input
        interpolated linearly in ln I (n = the most any pixel needs, see the class docstring)."""
        st, p = self.state, self.params
        t0 = st.t
        e1 = np.asarray(e1_w_m2, dtype=np.float32).reshape(-1)
        c1, sat1 = clipped_irradiance(e1, p)
        ch = st.e_held
        raw = st.record[:, RAW_SLOT]
        moved = c1 != ch
        n = 1
        if math.isfinite(self.sub_dlog) or math.isfinite(self.sub_dt):
            # the ln-I ramp of the substeps runs on the unclipped irradiance (see fast.process_step)
            u0 = np.log(current_of(np.where(moved & (raw > ch), raw, ch).astype(np.float32), p))
            u1 = np.where(moved, np.log(current_of(np.where(sat1, e1, c1), p)), u0)
            if math.isfinite(self.sub_dlog):
                n = max(n, math.ceil(float(np.max(np.abs(u1 - u0), initial=0.0)) / self.sub_dlog))
            if t1 - t0 > self.sub_dt and (np.any(moved) or float(st.t_safe.min(initial=np.inf)) <= t1):
                n = max(n, math.ceil((t1 - t0) / self.sub_dt))
        parts, totals = [], np.zeros(5)
        for k in range(1, n + 1):
            if k == n:
                e_k, t_k = c1, t1
            else:
                g = k / n
                cur = np.exp(u0 + (u1 - u0) * g)  # photocurrent [A] on the ln ramp
                e_k = np.where(moved, ((cur - p.dark_current) / p.gain).astype(np.float32), ch)
                t_k = t0 + (t1 - t0) * g
            ev, s = reference_step(st, e_k, t_k, p, self.consts)
            parts.append(ev)
            totals += (s.n_signal, s.n_noise, 0.0, 0.0, s.pixels_updated)
            totals[2] = max(totals[2], s.ds_fire)
        update_raw = moved | sat1
        raw[update_raw] = e1[update_raw]
        events = parts[0] if n == 1 else np.concatenate(parts)
        return events, StepStats(int(totals[0]), int(totals[1]), float(totals[2]), float(st.t_safe.min(initial=np.inf)),
                                 int(totals[4]) // n)

    # ---- fast path ----------------------------------------------------------------------
    def _setup_fast(self) -> None:
        from sunsim.events import fast

        p = self.params
        nseg = fast.n_segments(p.width, p.height)
        self._changed = np.zeros(nseg, dtype=np.bool_)
        self._seg_next = np.full(nseg, np.inf)
        self._seg_safe = np.full(nseg, np.inf)
        self._esat32 = np.float32(p.saturation_irradiance)
        self._edark32 = np.float32(p.dark_irradiance)
        k = ModelConstants.of(p)
        self._prm = np.concatenate([np.array([getattr(k, name) for name in fast.PRM_FIELDS], dtype=np.float64),
                                    noise_table(p)])  # the noise-rate table follows the scalars (fast.P_TAB)
        self._tau_hp = k.tau_hp
        cap = 4 * fast.SEG * fast.PIXEL_MAX
        self._bufs = [(np.empty(cap, np.uint16), np.empty(cap, np.uint16), np.empty(cap, np.int64), np.empty(cap, np.int8))
                      for _ in range(self.threads)]

    def _bands_on(self) -> bool:
        return self.defer_dlog > 0 and self.static_tolerance > 0

    def _flat(self, e: np.ndarray) -> np.ndarray:
        e = np.ascontiguousarray(e, dtype=np.float32).reshape(-1)
        if e.size != self.params.n_pixels:
            raise ValueError(f"irradiance has {e.size} pixels, the sensor {self.params.width}x{self.params.height}")
        return e

    def _fast_step(self, e1_w_m2: np.ndarray, t1: float, checked: bool) -> tuple[np.ndarray, StepStats]:
        from sunsim.events.fast import pack_sorted

        st = self.state
        e1 = self._flat(e1_w_m2)
        if not (checked and self._checked):
            self.check(e1)
        t1 = float(t1)
        n_seg = self._changed.size
        bounds = self._split_bounds(t1) if self.threads > 1 else None
        if bounds is None:
            cols, stats = self._run_range(0, n_seg, t1, e1, self._bufs[0])
        else:
            parts = self._share([lambda bufs, lo=lo, hi=hi: self._run_range(lo, hi, t1, e1, bufs)
                                 for lo, hi in zip(bounds[:-1], bounds[1:])])
            # the chunks' buffers joined in segment order are the one-thread buffer
            cols = [np.concatenate([c[k] for c, _ in parts]) for k in range(4)]
            stats = parts[0][1].copy()
            for _, b in parts[1:]:
                stats[:2] += b[:2]
                stats[2] = max(stats[2], b[2])
                stats[3:] += b[3:]
        st.t = t1
        self.substeps += int(stats[4])
        self._checked = False
        if self.defer_dlog > 0:
            self._keep_previous(e1)
        n = cols[0].size
        events = np.empty(n, dtype=EVENT_DTYPE)
        if n:
            pack_sorted(*cols, n, events)
        out = StepStats(int(stats[0]), int(stats[1]), float(stats[2]), float(self._seg_safe.min()), int(stats[3]))
        return events, out

    def _keep_previous(self, e1: np.ndarray) -> None:
        """Make ``e1``, the frame just stepped (flat), the previous frame where the next step's
        ramps start: the band check's copy of it swapped in, or else a copy."""
        if self._copied:
            self._e_prev, self._e_next = self._e_next, self._e_prev
        else:
            np.copyto(self._e_prev, e1)

    def _split_bounds(self, t1: float) -> list[int] | None:
        """Segment bounds [0, …, n] cutting this step's work (the segments to visit: changed, or
        holding a pixel due by ``t1``) into :data:`SPLIT_CHUNKS` chunks of equal work for
        :meth:`_share`; None when too little to split."""
        from sunsim.events.fast import chunk_bounds

        bounds = chunk_bounds(self._changed, self._seg_next, float(t1), SPLIT_CHUNKS, SPLIT_MIN_SEGMENTS)
        return bounds.tolist() if bounds.size else None

    def _share(self, jobs: list) -> list:
        """Run ``jobs`` (each called with a thread's event buffers) on this thread and the second
        one, each thread taking the next job until none is left; the results in job order. A
        job's arrays must be disjoint from the others' (the chunks' segments or rows are)."""
        results = [None] * len(jobs)
        order = itertools.count()  # next() is atomic under the GIL

        def work(bufs) -> None:
            while (k := next(order)) < len(jobs):
                results[k] = jobs[k](bufs)

        fut = self._helper_pool().submit(work, self._bufs[1])
        try:
            work(self._bufs[0])
        finally:
            fut.result()
        return results

    def _helper_pool(self):
        """The second thread of ``threads=2`` (started on first use)."""
        if self._helper is None:
            from concurrent.futures import ThreadPoolExecutor

            self._helper = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sunsim-pixels")
        return self._helper

    def close(self) -> None:
        """Stop the second thread of ``threads=2`` (a later step starts it again)."""
        if self._helper is not None:
            self._helper.shutdown(wait=True)
            self._helper = None

    def _run_range(self, seg_lo: int, seg_hi: int, t1: float, e1: np.ndarray, bufs) -> tuple[list, np.ndarray]:
        """Advance segments [seg_lo, seg_hi) to ``t1``: the raw event columns (x, y, t, p) in
        buffer order (segment order) and the kernel's statistics."""
        from sunsim.events.fast import PIXEL_MAX, process_step

        st, p, c = self.state, self.params, self.consts
        ox, oy, ot, op = bufs
        stats = np.zeros(5)
        em1h = math.expm1(-(t1 - st.t) / self._tau_hp)  # the reference's expression
        chunks = []
        seg = seg_lo
        while True:
            n, seg, err = process_step(
                e1, st.t, t1, em1h, np.float32(self.static_tolerance), self._edark32,
                st.record, st.e_held, st.t_due, st.t_safe, c.key,
                self._prm, p.width, p.height, self._changed, self._seg_next, self._seg_safe,
                ox, oy, ot, op, 0, seg, stats, self.sub_dlog, self.sub_dt,
                self._e_lo, self._e_hi, self._e_prev, self.defer_dlog, seg_hi)
            if err:
                raise RuntimeError(f"a pixel emitted more than {PIXEL_MAX} events in one step; use a shorter maximum step")
            if n or not chunks:
                chunks.append([ox[:n].copy(), oy[:n].copy(), ot[:n].copy(), op[:n].copy()])
            if seg >= seg_hi:
                break
        cols = chunks[0] if len(chunks) == 1 else [np.concatenate([ch[k] for ch in chunks]) for k in range(4)]
        return cols, stats

    def _require(self) -> PixelState:
        if self.state is None:
            raise RuntimeError("call reset(e0, t0) first")
        return self.state
