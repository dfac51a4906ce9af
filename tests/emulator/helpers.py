"""Shared test material: reference shapes as protocol points, distance of ink to a polyline."""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from protocol import messages as m


def polyline_points(
    corners: list[tuple[float, float]], *, speed_mm_s: float = 20.0, tc_s: float = 0.02
) -> list[m.Point]:
    """Points one Tc apart along ``corners`` (mm), pen down, framed by pen-up points."""
    step = speed_mm_s * tc_s
    pts = [m.Point(round(corners[0][0] * 1000), round(corners[0][1] * 1000), False)]
    pts.append(m.Point(pts[0].x_um, pts[0].y_um, True))
    for (x0, y0), (x1, y1) in itertools.pairwise(corners):
        n = max(1, round(np.hypot(x1 - x0, y1 - y0) / step))
        for k in range(1, n + 1):
            t = k / n
            pts.append(
                m.Point(
                    round((x0 + (x1 - x0) * t) * 1000), round((y0 + (y1 - y0) * t) * 1000), True
                )
            )
    pts.append(m.Point(pts[-1].x_um, pts[-1].y_um, False))
    return pts


def square(side_mm: float = 20.0, **kw: float) -> list[m.Point]:
    s = side_mm
    return polyline_points([(0, 0), (s, 0), (s, s), (0, s), (0, 0)], **kw)


def zigzag(n_legs: int, leg_mm: float = 30.0, **kw: float) -> list[m.Point]:
    """A long drawing: ``n_legs`` legs of a zigzag, 5 mm apart."""
    corners = [(0.0, 0.0)]
    for i in range(n_legs):
        corners.append((leg_mm if i % 2 == 0 else 0.0, 5.0 * (i + 1)))
    return polyline_points(corners, **kw)


def distance_to_polyline(
    pts: NDArray[np.float64], corners: list[tuple[float, float]]
) -> NDArray[np.float64]:
    """Distance (mm) of each point to the nearest segment of the polyline ``corners``."""
    c = np.asarray(corners, dtype=float)
    a, b = c[:-1], c[1:]
    ab = b - a
    t = np.clip(((pts[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    proj = a + t[..., None] * ab
    return np.sqrt(((pts[:, None, :] - proj) ** 2).sum(-1)).min(axis=1)
