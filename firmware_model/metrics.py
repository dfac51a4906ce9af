"""Accuracy measures of a simulated drawing against its reference.

* :func:`drawn_polyline`: the segments the reference asks to draw (point i-1 to point i when
  point i is pen-down), densified.
* :func:`path_deviation`: the largest distance from any pen-down sample of the true 1 ms path
  to those segments (how far the ink strays from where it should be, whatever the timing).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


def drawn_polyline(
    xy: NDArray[np.float64], pen_down: NDArray[np.bool_], spacing_mm: float = 0.002
) -> NDArray[np.float64]:
    """Points every ``spacing_mm`` along the reference's pen-down segments (and lone points)."""
    parts: list[NDArray[np.float64]] = []
    for i in np.flatnonzero(pen_down):
        if i == 0:
            parts.append(xy[i : i + 1])
            continue
        a, b = xy[i - 1], xy[i]
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / spacing_mm)))
        parts.append(a + (b - a) * (np.arange(n + 1)[:, None] / n))
    if not parts:
        return np.zeros((0, 2))
    return np.concatenate(parts)


def path_deviation(
    path_xy: NDArray[np.float64],
    contact: NDArray[np.bool_],
    ref_xy: NDArray[np.float64],
    ref_pen: NDArray[np.bool_],
) -> float:
    """Max distance (mm) from the pen-down path samples to the reference's drawn segments."""
    ink = path_xy[contact]
    target = drawn_polyline(ref_xy, ref_pen)
    if len(ink) == 0 or len(target) == 0:
        return 0.0
    dist, _ = cKDTree(target).query(ink)
    return float(dist.max())
