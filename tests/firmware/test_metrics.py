"""firmware_model.metrics: directed_max against the plain k-d tree query it replaces, the
densified points against the per-segment formula, two_sided against both full queries."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from scipy.spatial import cKDTree

from firmware_model.metrics import INK_SPACING_MM, densify, directed_max, drawn_polyline, two_sided


def test_directed_max_equals_the_full_query() -> None:
    # Densely sampled strokes with jumps between them, a stray far point, repeated points
    # and two curves far apart (the slow case for a full query), both ways round.
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 6.0, 40)
    strokes = [np.column_stack([t, np.sin(t) + k]) + rng.normal(0, 0.01, (40, 2)) for k in range(3)]
    a = densify(strokes, 0.002)
    a = np.vstack([a, a[:50], [[30.0, -4.0]]])
    b = densify([np.column_stack([t, np.cos(t) + 5.0]), np.array([[0.0, 0.0], [0.0, 0.0]])], 0.003)
    for src, dst in ((a, b), (b, a), (a[::7], a), (b[:1], b)):
        assert directed_max(src, dst) == float(cKDTree(dst).query(src)[0].max())


def _per_segment(start: np.ndarray, end: np.ndarray, spacing: float, last: bool) -> np.ndarray:
    """The points of one segment, written out plainly (the oracle of the vectorised code)."""
    n = max(1, int(np.ceil(np.hypot(*(end - start)) / spacing)))
    j = np.arange(n + 1 if last else n)[:, None]
    return start + (end - start) * (j / n)


def test_densified_points_are_bit_identical_to_the_per_segment_formula() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    assert drawn_polyline(xy, np.zeros(3, bool)).shape == (0, 2)  # nothing drawn
    assert drawn_polyline(xy, np.array([True, False, False])).tobytes() == xy[:1].tobytes()
    rng = np.random.default_rng(3)
    for trial in range(60):
        n = int(rng.integers(1, 30))
        xy = np.round(rng.normal(0, 3, (n, 2)) * 1000) / 1000
        xy[1:3] = xy[0]  # repeated points: zero-length segments
        pen = rng.random(n) < 0.6
        spacing = float(rng.choice([0.002, 0.05, 0.7]))
        parts = [xy[:1]] if pen[0] else []
        parts += [
            _per_segment(xy[i - 1], xy[i], spacing, True) for i in np.flatnonzero(pen[1:]) + 1
        ]
        want = np.concatenate(parts) if parts else np.zeros((0, 2))
        got = drawn_polyline(xy, pen, spacing)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), trial
        strokes = [xy, xy[:1], xy[::-1][: int(rng.integers(2, n + 2))]]
        per_stroke = [[_per_segment(a, b, spacing, False) for a, b in pairwise(s)] for s in strokes]
        want = np.concatenate(
            [np.vstack([*p, s[-1:]]) for p, s in zip(per_stroke, strokes, strict=True)]
        )
        got = densify(strokes, spacing)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), trial


def test_two_sided_is_both_full_queries_of_the_densified_points() -> None:
    t = np.linspace(0.0, 6.0, 60)
    xy = np.column_stack([t, np.sin(t)])
    pen = np.ones(len(t), bool)
    pen[[0, 20, 21]] = False  # a lift: segments 19-20 and 20-21 are not drawn
    ink = [xy[3:18] + 0.01, xy[25:] - [0.0, 0.02]]  # the start and a stretch are missing
    target = drawn_polyline(xy, pen)
    dense = densify(ink, INK_SPACING_MM)
    want = (
        float(cKDTree(target).query(dense)[0].max()),
        float(cKDTree(dense).query(target)[0].max()),
    )
    assert two_sided(ink, xy, pen) == want
    assert two_sided([], xy, pen) == (0.0, 0.0)
