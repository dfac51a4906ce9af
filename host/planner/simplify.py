"""Douglas–Peucker line simplification (paper section 4.1): the knot indices of each curve.

The first and last points are always kept.  For the span between two kept points, the point
farthest from the segment joining them (ties: the first) is kept when its distance exceeds
``epsilon``, and the two halves are treated the same way; otherwise the span's inner points are
dropped.  The distance is to the segment (to the point itself when the two ends coincide, as
for a closed curve), so every dropped point lies within ``epsilon`` of the simplified polyline.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray


def douglas_peucker(points: ArrayLike, epsilon: float) -> NDArray[np.int64]:
    """Sorted indices (0-based, first and last included) of the points DP keeps."""
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"points must have shape (N, 2) with N >= 2, got {pts.shape}")
    if not epsilon >= 0:
        raise ValueError(f"epsilon must be >= 0, got {epsilon}")
    keep = douglas_peucker_batch(pts, np.array([0, len(pts)], np.int64), epsilon)
    return np.flatnonzero(keep)


def douglas_peucker_batch(
    points: NDArray[np.float64], offsets: NDArray[np.int64], epsilon: float
) -> NDArray[np.bool_]:
    """Keep-mask over concatenated curves (curve i = ``points[offsets[i]:offsets[i+1]]``)."""
    return _dp_batch(np.ascontiguousarray(points, dtype=np.float64), offsets, float(epsilon))


@njit(cache=True)
def _dp_batch(
    pts: NDArray[np.float64], offsets: NDArray[np.int64], eps: float
) -> NDArray[np.bool_]:
    keep = np.zeros(len(pts), np.bool_)
    stack = np.empty((max(len(pts), 1), 2), np.int64)
    for c in range(len(offsets) - 1):
        first, last = offsets[c], offsets[c + 1] - 1
        keep[first] = True
        keep[last] = True
        top = 0
        stack[0, 0] = first
        stack[0, 1] = last
        top = 1
        while top > 0:
            top -= 1
            i, j = stack[top, 0], stack[top, 1]
            if j - i < 2:
                continue
            ax, ay = pts[i, 0], pts[i, 1]
            dx, dy = pts[j, 0] - ax, pts[j, 1] - ay
            den = dx * dx + dy * dy
            best, far = -1.0, -1
            for k in range(i + 1, j):
                px, py = pts[k, 0] - ax, pts[k, 1] - ay
                if den > 0.0:
                    t = (px * dx + py * dy) / den
                    t = min(max(t, 0.0), 1.0)
                    px -= t * dx
                    py -= t * dy
                d2 = px * px + py * py
                if d2 > best:
                    best, far = d2, k
            if best > eps * eps:
                keep[far] = True
                stack[top, 0], stack[top, 1] = i, far
                stack[top + 1, 0], stack[top + 1, 1] = far, j
                top += 2
    return keep
