"""Curve ordering: the paper's greedy rule, the improved order, seams, and the 0.85 figure."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from host.planner.config import PlanConfig
from host.planner.ordering import Order, greedy_order, improve_order, travel_length
from host.planner.pipeline import plan_stages
from host.planner.samples import natural_scene, portrait

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "house.png"
ORIGIN = np.zeros(2)


def test_greedy_takes_the_nearest_end_and_enters_there() -> None:
    starts = np.array([[10.0, 0.0], [2.0, 0.0], [20.0, 0.0]])
    ends = np.array([[5.0, 0.0], [3.0, 0.0], [12.0, 0.0]])
    order = greedy_order(starts, ends, ORIGIN)
    # from 0: curve 1 (start at 2), exit 3; nearest end is curve 0's end (5) -> reversed,
    # exit 10; then curve 2's end at 12 -> reversed
    assert order.curves.tolist() == [1, 0, 2]
    assert order.reversed.tolist() == [False, True, True]
    assert travel_length(order, starts, ends, ORIGIN) == pytest.approx(2 + 2 + 2)


def test_improved_fixes_a_greedy_zigzag() -> None:
    # dot-like curves at x = 1, -2, 5, -10: greedy zig-zags 0 -> 1 -> -2 -> 5 -> -10 (26);
    # the best orders (1, 5, -2, -10 or 5, 1, -2, -10) travel 20
    xs = np.array([1.0, -2.0, 5.0, -10.0])
    starts = ends = np.column_stack([xs, np.zeros(4)])
    greedy = greedy_order(starts, ends, ORIGIN)
    assert greedy.curves.tolist() == [0, 1, 2, 3]
    assert travel_length(greedy, starts, ends, ORIGIN) == pytest.approx(26.0)
    improved, s2, e2 = improve_order(greedy, starts, ends, ORIGIN)
    assert improved.curves.tolist() in ([0, 2, 1, 3], [2, 0, 1, 3])
    assert travel_length(improved, s2, e2, ORIGIN) == pytest.approx(20.0)


@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.booleans())
def test_improved_is_a_permutation_and_never_longer(seed: int, count: int, cheb: bool) -> None:
    rng = np.random.default_rng(seed)
    starts = rng.uniform(0, 100, (count, 2))
    ends = starts + rng.normal(0, 5, (count, 2))
    greedy = greedy_order(starts, ends, ORIGIN)
    assert sorted(greedy.curves.tolist()) == list(range(count))
    improved, s2, e2 = improve_order(greedy, starts, ends, ORIGIN, chebyshev=cheb)
    assert sorted(improved.curves.tolist()) == list(range(count))
    assert (  # never longer in the metric it optimises (Chebyshev: fast sampling's time)
        travel_length(improved, s2, e2, ORIGIN, chebyshev=cheb)
        <= travel_length(greedy, starts, ends, ORIGIN, chebyshev=cheb) + 1e-9
    )


def test_chebyshev_order_prefers_a_diagonal_hop() -> None:
    # from the origin: a dot at (6, 6) (length 8.49, Chebyshev 6) or at (7, 0) (7, 7); then
    # the other one.  Euclidean: (7, 0) first (7 + 6.08); Chebyshev: (6, 6) first (6 + 6).
    starts = ends = np.array([[7.0, 0.0], [6.0, 6.0]])
    greedy = Order(np.array([0, 1]), np.zeros(2, np.bool_))
    euclid, _, _ = improve_order(greedy, starts, ends, ORIGIN)
    cheb, _, _ = improve_order(greedy, starts, ends, ORIGIN, chebyshev=True)
    assert euclid.curves.tolist() == [0, 1] and cheb.curves.tolist() == [1, 0]


def test_seam_of_a_closed_curve_moves_next_to_the_pen() -> None:
    angle = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.column_stack([50 + 10 * np.cos(angle), 10 * np.sin(angle)])  # first pixel (60, 0)
    starts = ends = ring[:1].copy()
    order = Order(np.array([0]), np.array([False]))
    improved, s2, _ = improve_order(order, starts, ends, ORIGIN, {0: ring})
    assert improved.seams == {0: 20}  # the pixel at (40, 0)
    assert travel_length(improved, s2, s2, ORIGIN) == pytest.approx(40.0)


def _ratio(image: np.ndarray) -> float:
    # the travel figures are lengths: order as paper sampling does, by length (fast sampling
    # orders by the Chebyshev hop, its time; test_improved_is_a_permutation_and_never_longer)
    stats = plan_stages(image, PlanConfig(sampling="paper")).plan.stats
    return stats.travel_improved_mm / stats.travel_greedy_mm


@pytest.mark.parametrize(
    "name",
    ["bundled example", "natural scene 1024x768", "portrait 280x210"],
)
def test_improved_travel_at_most_085_of_greedy(name: str) -> None:
    image = {
        "bundled example": lambda: cv2.imread(str(EXAMPLE), cv2.IMREAD_GRAYSCALE),
        "natural scene 1024x768": lambda: natural_scene(1024, 768),
        "portrait 280x210": lambda: portrait(280, 210),
    }[name]()
    assert image is not None
    assert _ratio(image) <= 0.85
