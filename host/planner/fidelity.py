"""How faithfully the fitted B-splines follow the traced pixels (distances in pixels).

For each traced pixel the distance to its own curve's fitted spline is measured: the spline is
sampled densely (``per_unit`` points per unit parameter, i.e. per pixel step), the nearest
sample of the same curve is found with a KD-tree, and the exact distance to the two polyline
segments next to that sample is taken.  This is never below the true distance to the dense
polyline, so the reported maximum is conservative.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from host.planner.bspline import SplineBatch


@dataclasses.dataclass(frozen=True)
class Fidelity:
    """Distances from traced pixels to the fitted curves."""

    max_px: float
    rms_px: float
    per_point: NDArray[np.float64]


def fit_fidelity(
    points: NDArray[np.float64], offsets: NDArray[np.int64], spline: SplineBatch, per_unit: int = 2
) -> Fidelity:
    """Max/RMS distance from ``points`` (curves as fitted) to ``spline``'s curves."""
    if len(points) == 0:
        return Fidelity(0.0, 0.0, np.zeros(0))
    curve, dense = spline.evaluate_dense(per_unit)
    # a third coordinate far apart per curve keeps every nearest sample on the pixel's own curve
    sep = 4.0 * (np.abs(points).max() + np.abs(dense).max() + 1.0)
    tree = cKDTree(np.column_stack([dense, curve * sep]))
    pix_curve = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    _, idx = tree.query(np.column_stack([points, pix_curve * sep]))
    counts = np.bincount(curve, minlength=spline.count)
    first = (np.cumsum(counts) - counts)[pix_curve]
    last = first + counts[pix_curve] - 1
    best = np.hypot(*(points - dense[idx]).T)
    for nxt in (np.maximum(idx - 1, first), np.minimum(idx + 1, last)):
        best = np.minimum(best, _segment_distance(points, dense[idx], dense[nxt]))
    return Fidelity(float(best.max()), float(np.sqrt(np.mean(best**2))), best)


def _segment_distance(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0)
    t = np.clip(np.where(den > 0, t, 0.0), 0.0, 1.0)
    closest = a + t[:, None] * ab
    return np.asarray(np.hypot(*(p - closest).T))


#: Distance (in pixels, at the plan's mm scale) within which ink counts as on an edge.
EDGE_RADIUS_PX = 1.5


@dataclasses.dataclass(frozen=True)
class InkFidelity:
    """How well ink matches the picture's Canny edges (see :func:`ink_fidelity`)."""

    coverage: float  # fraction of edge pixels with ink within the radius of their centre
    excess: float  # fraction of ink samples farther than the radius from every edge pixel


def ink_fidelity(
    strokes_mm: list[NDArray[np.float64]],
    edge_centres_mm: NDArray[np.float64],
    scale_mm_per_px: float,
    radius_px: float = EDGE_RADIUS_PX,
) -> InkFidelity:
    """``coverage`` and ``excess`` of the ink polylines ``strokes_mm`` against the edge pixel
    centres (mm).  The ink is resampled every 0.1 px of arc length, so "ink within r of a
    centre" is judged on those samples (a pessimism of at most 0.05 px); ``excess`` is the
    fraction of those uniform samples (not of the plan's points, which are time-spaced)."""
    radius = radius_px * scale_mm_per_px
    ink = resample_ink(strokes_mm, 0.1 * scale_mm_per_px)
    if len(ink) == 0 or len(edge_centres_mm) == 0:
        return InkFidelity(0.0 if len(edge_centres_mm) else 1.0, 0.0 if len(ink) == 0 else 1.0)
    d_edge, _ = cKDTree(ink).query(edge_centres_mm, distance_upper_bound=2 * radius)
    d_ink, _ = cKDTree(edge_centres_mm).query(ink, distance_upper_bound=2 * radius)
    return InkFidelity(float(np.mean(d_edge <= radius)), float(np.mean(d_ink > radius)))


def resample_ink(strokes_mm: list[NDArray[np.float64]], spacing: float) -> NDArray[np.float64]:
    """Points every ``spacing`` of arc length along each polyline (ends included)."""
    out = []
    for stroke in strokes_mm:
        pts = np.asarray(stroke, np.float64).reshape(-1, 2)
        if len(pts) == 0:
            continue
        seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        n = max(1, int(np.ceil(s[-1] / spacing)))
        t = np.linspace(0.0, s[-1], n + 1)
        out.append(np.column_stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])]))
    return np.vstack(out) if out else np.zeros((0, 2))
