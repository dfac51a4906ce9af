"""Douglas–Peucker knot indices (paper section 4.1)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from host.planner.simplify import douglas_peucker, douglas_peucker_batch


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0 else min(max(float((p - a) @ ab) / den, 0.0), 1.0)
    return float(np.hypot(*(p - (a + t * ab))))


def test_straight_line_keeps_only_ends() -> None:
    line = np.column_stack([np.arange(10.0), 2 * np.arange(10.0)])
    assert douglas_peucker(line, 0.1).tolist() == [0, 9]


def test_corner_is_kept_and_small_bumps_dropped() -> None:
    pts = np.array([[0, 0], [1, 0.4], [2, 0], [3, 0], [3, 1], [3, 2], [3, 3]], float)
    assert douglas_peucker(pts, 0.5).tolist() == [0, 3, 6]
    # (2, 0) is 0.196 from the segment (1, 0.4)-(3, 0)
    assert douglas_peucker(pts, 0.3).tolist() == [0, 1, 3, 6]
    assert douglas_peucker(pts, 0.1).tolist() == [0, 1, 2, 3, 6]


def test_closed_curve_uses_distance_to_the_coinciding_ends() -> None:
    ring = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], float)
    # first == last: the farthest point from (0, 0) is (4, 4)
    assert douglas_peucker(ring, 1.0).tolist() == [0, 1, 2, 3, 4]
    assert 2 in douglas_peucker(ring, 5.0).tolist()


def test_two_points_and_bad_input() -> None:
    assert douglas_peucker([[0, 0], [1, 1]], 1.0).tolist() == [0, 1]
    with pytest.raises(ValueError):
        douglas_peucker([[0, 0]], 1.0)
    with pytest.raises(ValueError):
        douglas_peucker([[0, 0], [1, 1]], -1.0)


@given(st.integers(0, 2**32 - 1), st.integers(2, 200), st.floats(0.0, 5.0))
def test_every_dropped_point_is_within_epsilon(seed: int, n: int, eps: float) -> None:
    pts = np.cumsum(np.random.default_rng(seed).integers(-1, 2, (n, 2)), axis=0).astype(float)
    keep = douglas_peucker(pts, eps)
    assert keep[0] == 0 and keep[-1] == n - 1 and (np.diff(keep) > 0).all()
    for a, b in itertools.pairwise(keep):
        for k in range(a + 1, b):
            assert _segment_distance(pts[k], pts[a], pts[b]) <= eps + 1e-12


def test_batch_treats_curves_independently() -> None:
    a = np.array([[0, 0], [1, 3], [2, 0]], float)
    b = np.array([[5, 5], [6, 5], [7, 5]], float)
    mask = douglas_peucker_batch(np.vstack([a, b]), np.array([0, 3, 6]), 1.0)
    assert mask.tolist() == [True, True, True, True, False, True]
