"""`GpuStepper`: the device side of :class:`~sunsim.events.model.PixelArray` with ``backend="cuda"``.

The pixel array keeps its constructor, ``reset``/``check``/``step``/``earliest_crossing`` and
events (those of the numba fast path; see :mod:`sunsim.events.gpu` for the kernels and what
"same" means on a real GPU). The per-pixel records, due and safe times live on the device; the
host keeps copies of what the CPU-side change check reads (held input, deferral bands, previous
frame, segment minima). The host ``state`` is refreshed only by :meth:`GpuStepper.sync_state`.

``kernels`` chooses the compiled driver: :func:`sunsim.events.gpu.cuda_kernels` (default; a GPU
or numba's CUDA simulator) or :func:`sunsim.events.gpu.cpu_twin` (the same driver on the CPU,
for tests).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np
from numba import cuda

from sunsim.events.dtype import EVENT_DTYPE
from sunsim.events.gpu import N_SCRATCH, _N_STATS, cuda_kernels, launch, pixel_max_error, sort_events
from sunsim.events.reference import StepStats

if TYPE_CHECKING:
    from sunsim.events.model import PixelArray


class GpuStepper:
    """Device state and kernel launches for the pixel array ``arr`` (its fast-path host arrays set up)."""

    def __init__(self, arr: PixelArray, kernels: SimpleNamespace | None = None):
        self.arr = arr
        self._kern = kernels if kernels is not None else cuda_kernels()
        self._cap = max(1 << 16, arr.params.n_pixels // 4)
        """Event buffer capacity per step (grows when a step needs more)."""
        self._dev: dict[str, object] = {}

    # ---- device memory ------------------------------------------------------------------
    def _to_dev(self, a: np.ndarray):
        if self._kern.serial:
            return np.array(a, copy=True)
        return cuda.to_device(np.ascontiguousarray(a))

    def _put(self, dev, host: np.ndarray) -> None:
        if self._kern.serial:
            np.copyto(dev, host)
        else:
            dev.copy_to_device(np.ascontiguousarray(host))

    def _get(self, dev, n: int | None = None) -> np.ndarray:
        if self._kern.serial:
            return np.array(dev[:n] if n is not None else dev, copy=True)
        return (dev[:n] if n is not None else dev).copy_to_host()

    def _alloc_events(self, cap: int) -> None:
        d = self._dev
        d["ox"], d["oy"] = self._to_dev(np.zeros(cap, np.uint16)), self._to_dev(np.zeros(cap, np.uint16))
        d["ot"], d["op"] = self._to_dev(np.zeros(cap, np.int64)), self._to_dev(np.zeros(cap, np.int8))
        d["oq"] = self._to_dev(np.zeros(cap, np.int32))
        self._cap = cap

    # ---- public -------------------------------------------------------------------------
    def upload(self) -> None:
        """Put the freshly reset state of the array on the device."""
        arr = self.arr
        st, n = arr.state, arr.params.n_pixels
        d = self._dev
        d["rec"] = self._to_dev(st.record)
        d["scr"] = self._to_dev(np.zeros((n, N_SCRATCH)))
        d["lohi"] = self._to_dev(np.zeros((n, 2), np.float32))
        d["flag"] = self._to_dev(np.zeros(n, np.int8))
        for name, host in (("e_held", st.e_held), ("t_due", st.t_due), ("t_safe", st.t_safe), ("e_lo", arr._e_lo),
                           ("e_hi", arr._e_hi), ("e_prev", arr._e_prev), ("e1", arr._e_prev),
                           ("seg_next", arr._seg_next), ("seg_safe", arr._seg_safe), ("changed", arr._changed),
                           ("prm", arr._prm)):
            d[name] = self._to_dev(host)
        d["cnt"] = self._to_dev(np.zeros(1, np.int64))
        d["stats"] = self._to_dev(np.zeros(_N_STATS))
        d["err"] = self._to_dev(np.zeros(1, np.int32))
        self._alloc_events(self._cap)

    def step(self, e1: np.ndarray, t1: float) -> tuple[np.ndarray, StepStats]:
        """Advance the array to ``t1`` [s] with flat float32 irradiance ``e1`` [W/m²], already checked."""
        arr = self.arr
        st, p, d, kern = arr.state, arr.params, self._dev, self._kern
        t0, t1 = st.t, float(t1)
        em1h = math.expm1(-(t1 - t0) / arr._tau_hp)  # the reference's expression
        tol = np.float32(arr.static_tolerance)
        band = arr.defer_dlog > 0.0 and tol > 0.0
        ramp_prev = arr.defer_dlog > 0.0
        csat = np.float64(np.float32(arr._prm[2])) * arr._prm[0] + arr._prm[1]
        lsat = math.log(csat)
        self._put(d["e1"], e1)
        self._put(d["changed"], arr._changed)
        n_pix = p.n_pixels
        while True:
            self._put(d["cnt"], np.zeros(1, np.int64))
            self._put(d["stats"], np.zeros(_N_STATS))
            self._put(d["err"], np.zeros(1, np.int32))
            launch(kern, "step", n_pix, d["e1"], d["e_prev"], t0, t1, em1h, tol, arr._edark32, d["rec"], d["scr"],
                   d["lohi"], d["flag"], d["e_held"], d["t_due"], d["t_safe"], d["e_lo"], d["e_hi"], arr.consts.key,
                   d["prm"], csat, lsat, p.width, d["changed"], d["seg_next"], arr.sub_dlog, arr.sub_dt, band,
                   ramp_prev, arr.defer_dlog, d["ox"], d["oy"], d["ot"], d["op"], d["oq"], d["cnt"], d["stats"],
                   d["err"])
            if self._get(d["err"])[0]:
                raise pixel_max_error()
            n_ev = int(self._get(d["cnt"])[0])
            if n_ev <= self._cap:
                break
            self._alloc_events(2 * n_ev)  # the state is untouched until commit: run the step again
        launch(kern, "commit", n_pix, d["rec"], d["scr"], d["lohi"], d["flag"], d["e_held"], d["t_due"], d["t_safe"],
               d["e_lo"], d["e_hi"], band)
        launch(kern, "minima", arr._changed.size, t1, p.width, n_pix, d["changed"], d["seg_next"], d["seg_safe"],
               d["t_due"], d["t_safe"])
        stats = self._get(d["stats"])
        events = sort_events(*(self._get(d[k], n_ev) for k in ("ox", "oy", "ot", "op", "oq")), p.width, EVENT_DTYPE)
        # host copies for the CPU-side change check and the step policy
        np.copyto(st.e_held, self._get(d["e_held"]))
        if band:
            np.copyto(arr._e_lo, self._get(d["e_lo"]))
            np.copyto(arr._e_hi, self._get(d["e_hi"]))
        np.copyto(arr._seg_next, self._get(d["seg_next"]))
        np.copyto(arr._seg_safe, self._get(d["seg_safe"]))
        if ramp_prev:
            arr._keep_previous(e1)
            self._put(d["e_prev"], e1)
        st.t = t1
        arr._checked = False
        if hasattr(arr, "substeps"):
            arr.substeps += int(stats[4])
        return events, StepStats(int(stats[0]), int(stats[1]), float(stats[2]), float(arr._seg_safe.min()),
                                 int(stats[3]))

    def sync_state(self) -> None:
        """Copy the device state into ``self.state`` (records, held input, due and safe times)."""
        st, d = self.arr.state, self._dev
        np.copyto(st.record, self._get(d["rec"]))
        np.copyto(st.e_held, self._get(d["e_held"]))
        np.copyto(st.t_due, self._get(d["t_due"]))
        np.copyto(st.t_safe, self._get(d["t_safe"]))
