"""The published Sun-E figures as targets, and :func:`check_targets` for simulated scenes.

Targets (``validation/sun-e-targets.toml``, from Table 1 and §3 of the paper):

- ``mer.scene<N>``: mean event rate against Table 1 (ratio sim / paper within ``mean_rate_rel``);
- ``duration.scene<N>``: span against Table 1's T;
- ``black_sun.scene<N>``: every scene shows a black sun — black-sun contrast at most
  ``black_sun_max_contrast`` and a black-sun radius of at least ``black_sun_min_radius_px``;
- ``ghosts.scene<N>``: ghosts visible (ghost contrast ≥ ``ghost_min_contrast``) exactly in
  the scenes Table 1 marks (1 and 4); without ghost annotations a scene counts as ghost-free;
- ``flares.scene<N>``: flare regions in at least ``flare_min_window_fraction`` of the
  background windows, both polarities in at least ``flare_min_bipolar_fraction``;
  ``flares.scene5.highlight``: the Figure 5 scene with both polarities in at least
  ``flare_highlight_min_bipolar_fraction``;
- ``[[ratio]]``: a statistic's ratio between groups of scenes (means over each group) against
  the same ratio of a Table 1 column, within ``rel``;
- ``[[order]]``: a statistic lower in one scene than in another.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

from pydantic import Field

from sunsim.analysis.stats import Stats
from sunsim.config.base import StrictModel, load_config
from sunsim.validation.config import VALIDATION_DIR

DEFAULT_TARGETS = VALIDATION_DIR / "sun-e-targets.toml"
"""The shipped Sun-E targets."""


class SceneTarget(StrictModel):
    """One row of Sun-E Table 1 (plus the figure that shows it)."""

    id: int = Field(ge=1)
    alignment: str
    duration_s: float = Field(gt=0)
    f_number: float = Field(gt=0)
    ghosts: bool
    flares: bool
    direction: str
    mean_event_rate_kev_s: float = Field(gt=0)
    biases: str
    figure: str = ""
    flare_highlight: bool = False


class Thresholds(StrictModel):
    """Pass/fail thresholds of the phenomenon targets (our choices; see the TOML)."""

    mean_rate_rel: float = Field(gt=0)
    duration_rel: float = Field(gt=0)
    black_sun_max_contrast: float = Field(gt=0)
    black_sun_min_radius_px: float = Field(ge=0)
    ghost_min_contrast: float = Field(gt=0)
    flare_min_window_fraction: float = Field(ge=0, le=1)
    flare_min_bipolar_fraction: float = Field(ge=0, le=1)
    flare_highlight_min_bipolar_fraction: float = Field(ge=0, le=1)


class RatioTarget(StrictModel):
    """stat(mean over ``numerator``) / stat(mean over ``denominator``) vs the same of ``column``."""

    name: str
    column: str
    statistic: str
    numerator: list[int]
    denominator: list[int]
    rel: float = Field(gt=0)
    note: str = ""


class OrderTarget(StrictModel):
    """stat(``lower``) < stat(``higher``)."""

    name: str
    statistic: str
    lower: int
    higher: int
    note: str = ""


class SunETargets(StrictModel):
    """The whole targets file."""

    source: dict[str, str] = {}
    scene: list[SceneTarget]
    thresholds: Thresholds
    ratio: list[RatioTarget] = []
    order: list[OrderTarget] = []

    def scenes(self) -> dict[int, SceneTarget]:
        """Scenes by id."""
        return {s.id: s for s in self.scene}


def load_targets(path: str | Path | None = None) -> SunETargets:
    """Read the targets file (None: ``validation/sun-e-targets.toml``); ConfigError on problems."""
    return load_config(SunETargets, DEFAULT_TARGETS if path is None else path)


@dataclass(frozen=True)
class TargetResult:
    """One target: its ``expected`` value (or threshold), the ``simulated`` value, their ratio,
    the verdict (None: not checkable, e.g. a scene or statistic missing) and a note."""

    target: str
    scene: int | None
    statistic: str
    expected: float | None
    simulated: float | None
    ratio: float | None
    passed: bool | None
    note: str = ""
    condition: str = ""

    def expected_text(self) -> str:
        """The expectation as text (value or condition)."""
        if self.condition:
            return self.condition
        return "—" if self.expected is None else f"{self.expected:.4g}"

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)


def _val(stats: Mapping[int, Stats], scene: int, name: str) -> float | None:
    st = stats.get(scene)
    return None if st is None else st.value(name)


def _missing(target: str, scene: int | None, stat: str, expected: float | None, cond: str, why: str) -> TargetResult:
    return TargetResult(target, scene, stat, expected, None, None, None, why, cond)


def _scene_targets(sc: SceneTarget, st: Stats | None, th: Thresholds) -> list[TargetResult]:
    i = sc.id
    out: list[TargetResult] = []
    why = f"scene {i} not given"
    # mean event rate and duration against Table 1
    for key, stat, expected, rel in (
        ("mer", "mean_rate_full_kev_s", sc.mean_event_rate_kev_s, th.mean_rate_rel),
        ("duration", "duration_s", sc.duration_s, th.duration_rel),
    ):
        cond = f"{expected:g} ± {rel * 100:g}%"
        v = None if st is None else st.value(stat)
        if v is None:
            out.append(
                _missing(f"{key}.scene{i}", i, stat, expected, cond, why if st is None else f"{stat} not measured")
            )
            continue
        r = v / expected
        out.append(TargetResult(f"{key}.scene{i}", i, stat, expected, v, r, abs(r - 1) <= rel, "Table 1", cond))
    # black sun in every scene
    c = None if st is None else st.value("black_sun_contrast")
    rb = None if st is None else st.value("black_sun_radius_px")
    cond = f"contrast ≤ {th.black_sun_max_contrast:g}, r_b ≥ {th.black_sun_min_radius_px:g} px"
    if c is None:
        out.append(
            _missing(
                f"black_sun.scene{i}",
                i,
                "black_sun_contrast",
                th.black_sun_max_contrast,
                cond,
                why if st is None else "no radial profile (no centroid)",
            )
        )
    else:
        ok = c <= th.black_sun_max_contrast and rb is not None and rb >= th.black_sun_min_radius_px
        note = f"black-sun radius {rb:.1f} px" if rb is not None else "no black-sun radius"
        out.append(
            TargetResult(
                f"black_sun.scene{i}",
                i,
                "black_sun_contrast",
                th.black_sun_max_contrast,
                c,
                c / th.black_sun_max_contrast,
                ok,
                f"§3, Fig. 4; {note}",
                cond,
            )
        )
    # ghosts exactly where Table 1 has them
    g = None if st is None else st.value("ghost_contrast")
    if sc.ghosts:
        cond = f"ghost contrast ≥ {th.ghost_min_contrast:g}"
        if g is None:
            out.append(
                _missing(
                    f"ghosts.scene{i}",
                    i,
                    "ghost_contrast",
                    th.ghost_min_contrast,
                    cond,
                    why if st is None else "ghosts expected but no ghost annotations measured",
                )
            )
        else:
            out.append(
                TargetResult(
                    f"ghosts.scene{i}",
                    i,
                    "ghost_contrast",
                    th.ghost_min_contrast,
                    g,
                    g / th.ghost_min_contrast,
                    g >= th.ghost_min_contrast,
                    "Table 1: ghosts ✓",
                    cond,
                )
            )
    else:
        cond = f"ghost contrast < {th.ghost_min_contrast:g} or none annotated"
        if st is None:
            out.append(_missing(f"ghosts.scene{i}", i, "ghost_contrast", th.ghost_min_contrast, cond, why))
        else:
            ok = g is None or g < th.ghost_min_contrast
            note = "Table 1: no ghosts" + ("; no ghost annotations" if g is None else "")
            out.append(
                TargetResult(
                    f"ghosts.scene{i}",
                    i,
                    "ghost_contrast",
                    th.ghost_min_contrast,
                    g,
                    None if g is None else g / th.ghost_min_contrast,
                    ok,
                    note,
                    cond,
                )
            )
    # flares in every scene, ± regions
    f = None if st is None else st.value("flare_window_fraction")
    b = None if st is None else st.value("flare_bipolar_fraction")
    cond = f"windows ≥ {th.flare_min_window_fraction:g}, bipolar ≥ {th.flare_min_bipolar_fraction:g}"
    if sc.flares:
        if f is None:
            out.append(
                _missing(
                    f"flares.scene{i}",
                    i,
                    "flare_window_fraction",
                    th.flare_min_window_fraction,
                    cond,
                    why if st is None else "flares not measured",
                )
            )
        else:
            ok = f >= th.flare_min_window_fraction and b is not None and b >= th.flare_min_bipolar_fraction
            out.append(
                TargetResult(
                    f"flares.scene{i}",
                    i,
                    "flare_window_fraction",
                    th.flare_min_window_fraction,
                    f,
                    f / th.flare_min_window_fraction if th.flare_min_window_fraction else None,
                    ok,
                    f"Table 1: flares ✓; bipolar fraction {b if b is not None else float('nan'):.2f}",
                    cond,
                )
            )
    if sc.flare_highlight:
        cond = f"bipolar ≥ {th.flare_highlight_min_bipolar_fraction:g}"
        t = th.flare_highlight_min_bipolar_fraction
        if b is None:
            out.append(
                _missing(
                    f"flares.scene{i}.highlight",
                    i,
                    "flare_bipolar_fraction",
                    t,
                    cond,
                    why if st is None else "flares not measured",
                )
            )
        else:
            out.append(
                TargetResult(
                    f"flares.scene{i}.highlight",
                    i,
                    "flare_bipolar_fraction",
                    t,
                    b,
                    b / t if t else None,
                    b >= t,
                    sc.figure or "highlighted scene",
                    cond,
                )
            )
    return out


def _mean(values: list[float | None]) -> float | None:
    return None if not values or any(v is None for v in values) else sum(values) / len(values)


def check_targets(
    per_scene_stats: Mapping[int, Stats], targets: SunETargets | str | Path | None = None
) -> list[TargetResult]:
    """Check simulated scenes (scene id → :class:`Stats`) against the Sun-E targets.

    ``targets``: a loaded :class:`SunETargets`, a path, or None (``validation/sun-e-targets.toml``).
    Returns one :class:`TargetResult` per target (module docstring); a target whose scenes or
    statistics are missing has ``passed`` None.
    """
    tg = targets if isinstance(targets, SunETargets) else load_targets(targets)
    scenes = tg.scenes()
    out: list[TargetResult] = []
    for sid in sorted(scenes):
        out.extend(_scene_targets(scenes[sid], per_scene_stats.get(sid), tg.thresholds))
    for r in tg.ratio:
        col = (
            [getattr(scenes[i], r.column) if i in scenes else None for i in r.numerator],
            [getattr(scenes[i], r.column) if i in scenes else None for i in r.denominator],
        )
        num_e, den_e = _mean(col[0]), _mean(col[1])
        expected = num_e / den_e if num_e is not None and den_e else None
        cond = "—" if expected is None else f"{expected:.4g} ± {r.rel * 100:g}%"
        num_s = _mean([_val(per_scene_stats, i, r.statistic) for i in r.numerator])
        den_s = _mean([_val(per_scene_stats, i, r.statistic) for i in r.denominator])
        if expected is None or num_s is None or not den_s:
            out.append(
                _missing(r.name, None, r.statistic, expected, cond, f"needs scenes {r.numerator} and {r.denominator}")
            )
            continue
        sim = num_s / den_s
        out.append(
            TargetResult(
                r.name, None, r.statistic, expected, sim, sim / expected, abs(sim / expected - 1) <= r.rel, r.note, cond
            )
        )
    for o in tg.order:
        lo, hi = _val(per_scene_stats, o.lower, o.statistic), _val(per_scene_stats, o.higher, o.statistic)
        cond = f"scene {o.lower} < scene {o.higher}"
        if lo is None or hi is None:
            out.append(
                _missing(
                    o.name, None, o.statistic, None, cond, f"needs {o.statistic} of scenes {o.lower} and {o.higher}"
                )
            )
            continue
        out.append(
            TargetResult(
                o.name,
                None,
                o.statistic,
                hi,
                lo,
                lo / hi if hi else None,
                lo < hi,
                f"{o.note} (simulated: scene {o.lower} = {lo:.4g}, scene {o.higher} = {hi:.4g})",
                cond,
            )
        )
    return out
