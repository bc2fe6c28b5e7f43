"""Statistics: black-sun radius, time bins and bootstrap, intervals, flares, real recordings."""

from __future__ import annotations

import numpy as np
import pytest
from sunsim_testpaths import REAL_DATA

from sunsim.analysis import AnalysisConfig, ring_shape, summarize
from sunsim.analysis.blocks import TimeBins, bootstrap
from sunsim.analysis.iei import IntervalAccumulator, iei_edges_us, percentile_us
from sunsim.events.dtype import EVENT_DTYPE

RES = (640, 480)
FAST = AnalysisConfig(bootstrap_resamples=40)


def _ring_with_empty_centre(r_in: float, r_out: float, duration: float = 1.0, seed: int = 5) -> tuple[np.ndarray, dict]:
    """A static sun at the sensor centre: events uniform over the annulus [r_in, r_out] px and
    background noise only outside r_in (the saturated centre is silent)."""
    rng = np.random.default_rng(seed)
    cx, cy = 319.3, 239.6
    n = 200_000
    rr = np.sqrt(rng.uniform(r_in**2, r_out**2, n))
    th = rng.uniform(0, 2 * np.pi, n)
    x, y = cx + rr * np.cos(th), cy + rr * np.sin(th)
    m = 100_000
    nx, ny = rng.uniform(-0.5, 639.5, m), rng.uniform(-0.5, 479.5, m)
    out = np.hypot(np.rint(nx) - cx, np.rint(ny) - cy) >= r_in
    x, y = np.concatenate([x, nx[out]]), np.concatenate([y, ny[out]])
    ev = np.zeros(x.size, EVENT_DTYPE)
    ev["x"], ev["y"] = np.rint(x), np.rint(y)
    ev["t"] = np.sort(rng.integers(0, int(duration * 1e6), x.size))
    ev["p"] = rng.random(x.size) < 0.5
    t = np.arange(0, duration + 1e-9, 0.1)
    tel = {"t": t, "x": np.full(t.size, cx), "y": np.full(t.size, cy), "on_sensor": np.ones(t.size, bool)}
    return ev, tel


def test_black_sun_radius_of_a_ring_with_an_empty_centre():
    ev, tel = _ring_with_empty_centre(30.0, 40.0)
    st = summarize(ev, telemetry=tel, config=FAST, benchmarks=False, resolution=RES)
    assert st.value("black_sun_radius_px") == pytest.approx(30.0, abs=1.0)
    assert st.value("ring_width_px") == pytest.approx(10.0, abs=1.5)
    assert st.value("black_sun_contrast") < 0.05  # nothing inside the disk
    assert st.get("black_sun_radius_px").sigma is not None


def test_ring_shape_of_an_analytic_profile():
    edges = np.arange(0, 201, 1.0)
    r = 0.5 * (edges[1:] + edges[:-1])
    rho = np.where(r < 25, 0.01, np.where(r < 35, 5.0, 0.2))  # centre, ring 25–35 px, background
    exposure = 2 * np.pi * r * 1.0
    shape = ring_shape(edges, rho * exposure, exposure)
    assert shape.black_sun_radius == pytest.approx(25.0, abs=0.01)
    assert shape.ring_width == pytest.approx(10.0, abs=0.02)
    assert shape.contrast == pytest.approx(0.05)
    flat = ring_shape(edges, 0.2 * exposure, exposure)
    assert flat.black_sun_radius is None  # no ring above the background


def test_time_bins_keep_totals_when_they_merge():
    tb = TimeBins(0, 10, 8, (2,))
    rng = np.random.default_rng(0)
    t = np.sort(rng.integers(0, 10_000, 5000))
    ch = rng.integers(0, 2, t.size)
    for part in np.array_split(np.arange(t.size), 7):
        tb.add_counts(t[part], ch[part])
    assert tb.width_us == 1280 and tb.n_used == 8  # 10 µs doubled until 8 bins reach t = 9 999 µs
    assert tb.values().sum(axis=0).tolist() == [int((ch == 0).sum()), int((ch == 1).sum())]
    edges = tb.edges_us()
    ref = np.histogram(t, edges)[0]
    assert tb.values().sum(axis=1).tolist() == ref.tolist()


def test_bootstrap_sigma_matches_binomial():
    rng = np.random.default_rng(1)
    on = rng.binomial(1000, 0.3, 64)
    blocks = np.column_stack([on, 1000 - on]).astype(float)
    value, sigma = bootstrap(blocks, lambda s: s[0] / s.sum(), 400, 0)
    assert value == pytest.approx(on.sum() / 64000)
    assert sigma == pytest.approx(np.sqrt(0.3 * 0.7 / 64000), rel=0.25)


def test_intervals_are_exact_across_chunks():
    ev = np.zeros(6, EVENT_DTYPE)
    ev["x"] = [1, 2, 1, 1, 2, 3]
    ev["t"] = [0, 5, 100, 1100, 10_005, 20_000]
    edges = iei_edges_us(1e-6, 1.0, 10)
    acc = IntervalAccumulator(4, 1, edges, 0, 1000, 64)
    acc.add(ev[:3])
    acc.add(ev[3:])  # pixel 1's interval 100 → 1100 spans the chunk boundary
    h = acc.bins.values().sum(axis=0)
    assert h.sum() == 3  # 100 and 1000 µs at x = 1, 10 000 µs at x = 2
    assert percentile_us(edges, h, 1.0) == pytest.approx(100, rel=0.3)
    assert percentile_us(edges, h, 99.0) == pytest.approx(10_000, rel=0.3)


def test_flare_regions_of_both_polarities(make):
    ev, tel, _ = make(seed=7, noise_hz_px=0.2)
    rng = np.random.default_rng(3)
    blobs = []
    for bx, by, pol in ((520, 100, 1), (560, 400, 0)):  # an ON and an OFF patch far from the sun
        n = 20_000
        b = np.zeros(n, EVENT_DTYPE)
        b["x"] = np.clip(np.rint(bx + 12 * rng.standard_normal(n)), 0, 639)
        b["y"] = np.clip(np.rint(by + 12 * rng.standard_normal(n)), 0, 479)
        b["t"] = rng.integers(0, 2_000_000, n)
        b["p"] = pol
        blobs.append(b)
    ev2 = np.concatenate([ev, *blobs])
    ev2 = ev2[np.argsort(ev2["t"], kind="stable")]
    plain = summarize(ev, telemetry=tel, config=FAST, benchmarks=False, resolution=RES)
    flared = summarize(ev2, telemetry=tel, config=FAST, benchmarks=False, resolution=RES)
    assert plain.value("flare_window_fraction") == 0
    assert flared.value("flare_window_fraction") == 1.0
    assert flared.value("flare_bipolar_fraction") == 1.0
    assert flared.value("flare_on_fraction") == pytest.approx(0.5, abs=0.2)
    assert flared.flare_regions.shape[0] >= 2 * 4  # ON and OFF regions in each of the 4 windows
    assert flared.value("noise_rate_hz_px") == pytest.approx(0.2, rel=0.1)  # flares kept out of the noise


REAL = (
    sorted(p for p in REAL_DATA.glob("*") if p.suffix in (".raw", ".aedat4", ".dat", ".h5", ".hdf5"))
    if REAL_DATA.is_dir()
    else []
)


@pytest.mark.skipif(not REAL, reason="shared real recordings not present")
@pytest.mark.parametrize("path", REAL, ids=lambda p: p.name)
def test_real_recordings_give_sane_numbers(path):
    from sunsim.io.formats import open_events

    src = open_events(path)
    st = summarize(src, config=FAST)
    assert st.resolution == src.resolution and st.n_events > 1000
    dur = st.value("duration_s")
    assert 0 < dur < 10
    assert st.value("mean_rate_kev_s") == pytest.approx(st.n_events / dur / 1e3, rel=1e-3)
    assert 0 < st.value("on_fraction") < 1
    assert st.value("on_fraction") + st.value("off_fraction") == pytest.approx(1.0)
    p01, p05, med = (st.value(k) for k in ("iei_p01_us", "iei_p05_us", "iei_median_us"))
    assert 0 <= p01 <= p05 <= med < dur * 1e6
    assert 0 <= st.value("noise_rate_hz_px") < st.value("peak_density_ev_px_s")
    assert st.benchmark is not None and set(st.benchmark.methods) == {"sun-e", "tfs"}
    assert st.centroid_source in ("sun-e track", "none")
    for m in st.values.values():
        assert m.sigma is None or m.sigma >= 0


def test_sunsim_file_brings_its_own_telemetry_and_ghosts(sequence, tmp_path):
    from sunsim.io.events_h5 import EventWriter

    ev, tel, gh = sequence
    path = tmp_path / "scene.h5"
    with EventWriter(path, RES) as w:
        w.write(ev)
        w.set_telemetry(tel)
        w.set_ghosts(gh)
    st = summarize(path, config=FAST, benchmarks=False)
    assert st.format == "sunsim-h5" and st.label == "scene"
    assert st.centroid_source == "telemetry" and st.ghost_annotations == 1
    assert st.value("ghost_contrast") > 1.5
    npz = tmp_path / "scene.npz"
    np.savez(npz, x=ev["x"], y=ev["y"], t=ev["t"], p=ev["p"], resolution=np.array(RES))
    plain = summarize(npz, config=FAST, benchmarks=False)
    assert plain.centroid_source == "sun-e track" and plain.ghost_annotations == 0
    assert plain.value("mean_rate_kev_s") == pytest.approx(st.value("mean_rate_kev_s"))
    assert plain.value("ring_peak_radius_px") == pytest.approx(st.value("ring_peak_radius_px"), abs=2.0)
