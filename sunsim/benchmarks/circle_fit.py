"""Circle fits: the algebraic least squares of Algorithm 1 (argmin over c, r of Σ(‖pᵢ − c‖² − r²)²)
and its geometric refinement.

Writing ‖p − c‖² − r² = ‖p‖² − 2 p·c + (‖c‖² − r²) makes the residual linear in the unknowns
(cx, cy, k = r² − ‖c‖²), so the minimiser is one linear least-squares solve — no iteration and
no starting guess. The points are shifted to their mean first, which keeps the normal equations
well conditioned for coordinates of hundreds of pixels. (This is the fit known as Kåsa's; it is
unbiased for points on a circle and slightly shrinks the radius of short, noisy arcs.)
"""

from __future__ import annotations

import numpy as np


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Centre (cx, cy) and radius r [px] minimising Σ(‖pᵢ − c‖² − r²)² over points (x, y) [px].

    Needs at least three points not on one line; returns (nan, nan, nan) otherwise.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.size < 3:
        return np.nan, np.nan, np.nan
    mx, my = x.mean(), y.mean()
    u, v = x - mx, y - my
    b = u * u + v * v
    # Normal equations of the residual 2u·cu + 2v·cv + k − (u² + v²); with Σu = Σv = 0 they
    # decouple into a 2×2 system for the centre and k = mean(u² + v²).
    suu, svv, suv = float(u @ u), float(v @ v), float(u @ v)
    rhs_u, rhs_v = 0.5 * float(u @ b), 0.5 * float(v @ b)
    det = suu * svv - suv * suv
    if not det > 1e-12 * max(suu * svv, 1e-300):
        return np.nan, np.nan, np.nan
    cu = (rhs_u * svv - rhs_v * suv) / det
    cv = (rhs_v * suu - rhs_u * suv) / det
    r2 = float(b.mean()) + cu * cu + cv * cv
    if not np.isfinite(r2) or r2 <= 0:
        return np.nan, np.nan, np.nan
    return float(cu + mx), float(cv + my), float(np.sqrt(r2))


def fit_circles(points: list[np.ndarray]) -> np.ndarray:
    """:func:`fit_circle` for many point sets at once: (n, 3) array of (cx, cy, r) [px], one row
    per (k, 2) array of ``points`` (NaN rows where a fit is undefined). The same normal equations,
    summed per set with ``np.add.reduceat`` over the concatenated points (one pass instead of a
    Python call per contour); equal to :func:`fit_circle` up to float rounding."""
    n = len(points)
    out = np.full((n, 3), np.nan)
    if n == 0:
        return out
    counts = np.array([len(p) for p in points], dtype=np.int64)
    ok = counts >= 3
    if not ok.any():
        return out
    sel = [p for p, good in zip(points, ok) if good]
    cnt = counts[ok].astype(np.float64)
    pts = np.concatenate(sel).astype(np.float64, copy=False)
    starts = np.concatenate(([0], np.cumsum(counts[ok])[:-1]))
    mx = np.add.reduceat(pts[:, 0], starts) / cnt
    my = np.add.reduceat(pts[:, 1], starts) / cnt
    idx = np.repeat(np.arange(len(sel)), counts[ok])
    u, v = pts[:, 0] - mx[idx], pts[:, 1] - my[idx]
    b = u * u + v * v
    suu, svv, suv = (np.add.reduceat(a, starts) for a in (u * u, v * v, u * v))
    rhs_u, rhs_v = 0.5 * np.add.reduceat(u * b, starts), 0.5 * np.add.reduceat(v * b, starts)
    det = suu * svv - suv * suv
    good = det > 1e-12 * np.maximum(suu * svv, 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        cu = (rhs_u * svv - rhs_v * suv) / det
        cv = (rhs_v * suu - rhs_u * suv) / det
        r2 = np.add.reduceat(b, starts) / cnt + cu * cu + cv * cv
    good &= np.isfinite(r2) & (r2 > 0)
    res = np.full((len(sel), 3), np.nan)
    res[good] = np.column_stack([cu + mx, cv + my, np.sqrt(np.where(good, r2, 1.0))])[good]
    out[ok] = res
    return out


def refine_circle(
    x: np.ndarray, y: np.ndarray, start: tuple[float, float, float], iterations: int = 10, tol: float = 1e-4
) -> tuple[float, float, float]:
    """Geometric least-squares circle: (cx, cy, r) [px] minimising Σ(‖pᵢ − c‖ − r)², from ``start``.

    The paper fits each contour "using a least squares initialization": the algebraic fit above is
    that initialisation, and this Gauss–Newton refinement on the orthogonal distances is the fit.
    (The algebraic residual weights points by ≈ 2r·distance, which biases the radius of short,
    noisy arcs low; the geometric one does not.) Each step solves the 3×3 normal equations of the
    Jacobian [−(p − c)/‖p − c‖, −1]; iteration stops when the step is below ``tol`` [px]. Falls
    back to ``start`` when it is not finite or a step would leave the data (a degenerate arc).
    """
    cx, cy, r = (float(v) for v in start)
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.size < 3 or not (np.isfinite(cx) and np.isfinite(cy) and np.isfinite(r)):
        return cx, cy, r
    span = float(max(np.ptp(x), np.ptp(y), 1.0))
    c0 = (cx, cy, r)
    for _ in range(iterations):
        dx, dy = x - cx, y - cy
        d = np.hypot(dx, dy)
        d = np.where(d > 1e-9, d, 1e-9)
        res = d - r
        jac = np.stack([-dx / d, -dy / d, -np.ones_like(d)], axis=1)
        try:
            step = np.linalg.solve(jac.T @ jac, -(jac.T @ res))
        except np.linalg.LinAlgError:
            return c0
        cx, cy, r = cx + float(step[0]), cy + float(step[1]), r + float(step[2])
        if not (np.isfinite(r) and 0 < r < 100 * span):
            return c0
        if float(np.abs(step).max()) < tol:
            break
    return cx, cy, abs(r)


def fit_circle_geometric(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Algebraic fit (:func:`fit_circle`) refined geometrically (:func:`refine_circle`) [px]."""
    start = fit_circle(x, y)
    if not np.isfinite(start[2]):
        return start
    return refine_circle(x, y, start)
