"""Least-squares B-spline fit time against the number of points N (linear-time check).

For N from 10^2 to 10^6 a pixel-like curve (a rounded, noisy spiral) is simplified with
Douglas–Peucker (epsilon = 1) and fitted with degree 1 and 3 by the banded normal equations
(``host.planner.bspline.fit_bspline``); the median of 3 wall times is printed with the time per
point, which stays flat when the solver is O(N).  For N <= 4000 the dense solve (SciPy design
matrix + numpy lstsq) is timed for comparison.  Prints only; never asserts.

Usage: ``python tools/bspline_scaling.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline

from host.planner.bspline import fit_bspline, open_knot_vector
from host.planner.simplify import douglas_peucker


def spiral(n: int, seed: int = 0) -> NDArray[np.float64]:
    """``n`` points about one pixel apart on a spiral, rounded to the pixel grid plus noise."""
    rng = np.random.default_rng(seed)
    s = np.arange(n, dtype=np.float64)
    theta = np.sqrt(2.0 * s / 0.5)  # arc length of r = 0.5 theta is about theta^2 / 4
    pts = np.column_stack([0.5 * theta * np.cos(theta), 0.5 * theta * np.sin(theta)])
    return np.rint(pts) + rng.normal(0, 0.2, pts.shape)


def dense_fit(pts: NDArray[np.float64], knots: NDArray[np.int64], d: int) -> NDArray:
    n_ctrl = len(knots) + d - 1
    f = (d + 1) // 2
    a = BSpline.design_matrix(np.arange(1.0, len(pts) - 1), open_knot_vector(knots, d), d)
    a = a.toarray()
    ctrl = np.zeros((n_ctrl, 2))
    ctrl[:f], ctrl[n_ctrl - f :] = pts[0], pts[-1]
    b = pts[1:-1] - a[:, :f] @ ctrl[:f] - a[:, n_ctrl - f :] @ ctrl[n_ctrl - f :]
    ctrl[f : n_ctrl - f] = np.linalg.lstsq(a[:, f : n_ctrl - f], b, rcond=None)[0]
    return ctrl


def _time(fn: object, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    print(f"{'N':>9} {'knots':>7} {'d=1 s':>9} {'d=3 s':>9} {'d=3 us/pt':>10} {'dense d=3 s':>12}")
    fit_bspline(spiral(100), douglas_peucker(spiral(100), 1.0), 3)  # load the numba cache
    for n in (100, 1_000, 4_000, 10_000, 100_000, 1_000_000):
        pts = spiral(n)
        knots = douglas_peucker(pts, 1.0)
        t1 = _time(lambda pts=pts, knots=knots: fit_bspline(pts, knots, 1))
        t3 = _time(lambda pts=pts, knots=knots: fit_bspline(pts, knots, 3))
        dense = ""
        if n <= 4000:
            td = _time(lambda pts=pts, knots=knots: dense_fit(pts, knots, 3))
            err = np.abs(dense_fit(pts, knots, 3) - fit_bspline(pts, knots, 3)).max()
            dense = f"{td:12.4f}  (max diff {err:.1e})"
        print(f"{n:9d} {len(knots):7d} {t1:9.4f} {t3:9.4f} {1e6 * t3 / n:10.2f} {dense}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
