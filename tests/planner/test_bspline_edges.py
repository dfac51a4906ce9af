"""Edges of host/planner/bspline.py that the fit tests let through (mutants that survived them).

* Batch sampling at its ends: ``evaluate_dense`` gives (N - 1)·k + 1 samples per curve, from
  its first point to its last (both pinned by the fit).
* Knot refinement: each round adds one knot per straying span, at its worst point.  The refined
  fit still meets its tolerance if a round adds more or other knots, so only the knots of one
  round show it; the residuals come from hand-built cases whose fit is known exactly."""

from __future__ import annotations

import numpy as np

from host.planner.bspline import _new_knots, fit_bspline_batch, fit_bspline_refined


def test_dense_samples_cover_each_curve_exactly_once() -> None:
    t = np.arange(12, dtype=np.float64)
    line = np.column_stack([t[:7], 0.5 * t[:7]])  # 7 points
    arc = np.column_stack([np.cos(t / 3), np.sin(t / 3)]) * 20.0  # 12 points
    points = np.concatenate([line, arc])
    offsets = np.array([0, 7, 19])
    mask = np.zeros(19, dtype=bool)
    mask[[0, 3, 6, 7, 11, 15, 18]] = True  # knots of both curves, ends included
    batch = fit_bspline_batch(points, offsets, mask, 3)
    curve, dense = batch.evaluate_dense(4)
    assert np.array_equal(np.bincount(curve), [6 * 4 + 1, 11 * 4 + 1])
    starts = np.flatnonzero(np.diff(curve, prepend=-1))
    ends = np.append(starts[1:], len(curve)) - 1
    np.testing.assert_allclose(dense[starts], points[[0, 7]], atol=1e-9)
    np.testing.assert_allclose(dense[ends], points[[6, 18]], atol=1e-9)


def _straying_curves() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Three degree-1 curves whose first fit is the x axis: (points, offsets, knot mask, the
    distances from that fit).

    A: 9 points, knots at u = 0, 4, 8, y antisymmetric about u = 4; x = u lies in the span of
    the hat functions and the hat at u = 4 weights y_2 and y_6 (also y_1, y_7) alike, so the
    least-squares control point there is (4, 0).  B: 5 points, knots at its ends only: no free
    control point, the fit is the chord.  C: like B, its bump below the tolerance."""
    ya = [0.0, 0.3, 0.5, 0.0, 0.0, 0.0, -0.5, -0.3, 0.0]
    yb = [0.0, 0.3, 0.5, 0.1, 0.0]
    yc = [0.0, 0.1, 0.0, 0.0]
    ys = [ya, yb, yc]
    points = np.concatenate(
        [
            np.column_stack([x0 + np.arange(len(y)), y])
            for x0, y in zip((0, 20, 40), ys, strict=True)
        ]
    ).astype(np.float64)
    offsets = np.array([0, 9, 14, 18])
    mask = np.zeros(18, dtype=bool)
    mask[[0, 4, 8, 9, 13, 14, 17]] = True
    return points, offsets, mask, np.abs(np.concatenate(ys))


def test_the_hand_built_fit_is_the_x_axis() -> None:
    points, offsets, mask, dist = _straying_curves()
    batch, kept = fit_bspline_refined(points, offsets, mask, 1, 0.2, max_rounds=0)
    assert np.array_equal(kept, mask)
    curve = np.repeat(np.arange(3), np.diff(offsets))
    u = (np.arange(18) - offsets[curve]).astype(np.float64)
    fitted = batch.evaluate(curve, u)
    np.testing.assert_allclose(fitted[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*(fitted - points).T), dist, atol=1e-12)


def test_a_refinement_round_adds_one_knot_per_straying_span_at_its_worst_point() -> None:
    # Distances above 0.2: A's span [0, 4] at u = 1 (0.3) and 2 (0.5), its span [4, 8] at
    # u = 6 (0.5) and 7 (0.3); B's only span at u = 1 (0.3) and 2 (0.5).  C stays within.
    points, offsets, mask, _ = _straying_curves()
    _, kept = fit_bspline_refined(points, offsets, mask, 1, 0.2, max_rounds=1)
    assert sorted(np.flatnonzero(kept & ~mask)) == [2, 6, 9 + 2]


def test_a_stuck_knot_splits_the_nearest_splittable_span_up_to_the_curves_last() -> None:
    # Knots at 0, 1, 2, 6 of one curve of 7 points; the worst point 1 is itself a knot in a
    # span of length 1, and so is its left neighbour [0, 1].  The only span that can take a
    # knot is the curve's last, [2, 6], whose midpoint is 4; on the mirror image the first.
    curve = np.zeros(7, dtype=np.int64)
    resid = np.zeros(7)
    mask = np.zeros(7, dtype=bool)
    mask[[0, 1, 2, 6]] = True
    assert _new_knots(mask, curve, resid, np.array([1])).tolist() == [4]
    assert _new_knots(mask[::-1].copy(), curve, resid, np.array([5])).tolist() == [2]
