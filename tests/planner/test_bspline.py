"""Least-squares B-spline (eqs. 17-25): agreement with a dense solve, end conditions,
degenerate inputs, batching and knot refinement."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.interpolate import BSpline

from host.planner.bspline import (
    eval_bspline,
    fit_bspline,
    fit_bspline_batch,
    fit_bspline_refined,
    open_knot_vector,
)
from host.planner.simplify import douglas_peucker


def dense_fit(points: NDArray[np.float64], knots: NDArray[np.int64], d: int) -> NDArray:
    """Eqs. 21-25 with a dense design matrix from SciPy and numpy's lstsq."""
    n_ctrl = len(knots) + d - 1
    fixed = (d + 1) // 2
    ctrl = np.zeros((n_ctrl, 2))
    ctrl[:fixed] = points[0]
    ctrl[n_ctrl - fixed :] = points[-1]
    if len(points) == 2 or n_ctrl == 2 * fixed:
        return ctrl
    u = np.arange(1, len(points) - 1, dtype=float)
    a = BSpline.design_matrix(u, open_knot_vector(knots, d), d).toarray()
    pinned = list(range(fixed)) + list(range(n_ctrl - fixed, n_ctrl))
    b = points[1:-1] - a[:, pinned] @ ctrl[pinned]
    x, *_ = np.linalg.lstsq(a[:, fixed : n_ctrl - fixed], b, rcond=None)
    ctrl[fixed : n_ctrl - fixed] = x
    return ctrl


@st.composite
def curves(draw: st.DrawFn) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    n_points = draw(st.integers(2, 300))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["walk", "noise", "repeated"]))
    if kind == "walk":
        pts = np.cumsum(rng.integers(-1, 2, (n_points, 2)), axis=0).astype(float)
    elif kind == "noise":
        pts = rng.normal(0, 100, (n_points, 2))
    else:
        pts = np.repeat(rng.normal(0, 10, (max(1, n_points // 5), 2)), 5, axis=0)[:n_points]
        if len(pts) < 2:
            pts = np.vstack([pts, pts])
    n = len(pts)
    inner = rng.random(max(n - 2, 0)) < draw(st.floats(0.0, 1.0))
    knots = np.concatenate(([0], 1 + np.flatnonzero(inner), [n - 1])) if n > 2 else np.array([0, 1])
    return pts, knots.astype(np.int64)


@given(curves(), st.sampled_from([1, 3]))
def test_agrees_with_dense_least_squares(
    curve: tuple[NDArray[np.float64], NDArray[np.int64]], degree: int
) -> None:
    pts, knots = curve
    ours = fit_bspline(pts, knots, degree)
    want = dense_fit(pts, knots, degree)
    assert ours.shape == (len(knots) + degree - 1, 2)
    scale = max(1.0, float(np.abs(pts).max()))
    np.testing.assert_allclose(ours, want, rtol=0, atol=1e-9 * scale)


@given(curves(), st.sampled_from([1, 3]))
def test_end_points_fixed_and_cubic_end_speed_zero(
    curve: tuple[NDArray[np.float64], NDArray[np.int64]], degree: int
) -> None:
    pts, knots = curve
    ctrl = fit_bspline(pts, knots, degree)
    ends = eval_bspline(ctrl, knots, degree, [0.0, float(len(pts) - 1)])
    np.testing.assert_allclose(ends, pts[[0, -1]], rtol=0, atol=1e-9)
    assert np.isfinite(ctrl).all()
    if degree == 3:
        np.testing.assert_array_equal(ctrl[0], ctrl[1])
        np.testing.assert_array_equal(ctrl[-1], ctrl[-2])
        speed = BSpline(open_knot_vector(knots, 3), ctrl, 3).derivative()
        np.testing.assert_allclose(speed([0.0, float(len(pts) - 1)]), 0.0, atol=1e-9)


def test_eval_matches_scipy_bspline() -> None:
    rng = np.random.default_rng(3)
    pts = np.cumsum(rng.normal(size=(80, 2)), axis=0)
    knots = np.array([0, 3, 10, 11, 30, 55, 79])
    for d in (1, 3):
        ctrl = fit_bspline(pts, knots, d)
        u = np.linspace(0, 79, 500)
        want = BSpline(open_knot_vector(knots, d), ctrl, d)(u)
        np.testing.assert_allclose(eval_bspline(ctrl, knots, d, u), want, atol=1e-12)


@pytest.mark.parametrize("degree", [1, 3])
def test_degenerate_inputs(degree: int) -> None:
    # N = 2: a segment / cubic with zero end speed, no free control points
    seg = np.array([[0.0, 0.0], [3.0, 4.0]])
    ctrl = fit_bspline(seg, [0, 1], degree)
    assert ctrl.tolist() == ([[0, 0], [3, 4]] if degree == 1 else [[0, 0], [0, 0], [3, 4], [3, 4]])
    # n = 2 on a long curve: only the end knots
    line = np.column_stack([np.arange(50.0), np.zeros(50)])
    assert fit_bspline(line, [0, 49], degree).shape == (degree + 1, 2)
    # every point the same
    same = np.full((20, 2), 7.0)
    np.testing.assert_allclose(fit_bspline(same, [0, 5, 6, 19], degree), 7.0, atol=1e-12)
    # a knot at every point: the span [0, 1) holds only the pinned first point (no equation
    # rows) and the fit interpolates the inner points
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(12, 2))
    ctrl = fit_bspline(pts, np.arange(12), degree)
    assert np.isfinite(ctrl).all()
    np.testing.assert_allclose(
        eval_bspline(ctrl, np.arange(12), degree, np.arange(12)), pts, atol=1e-9
    )


def test_normal_equations_full_rank_for_every_knot_choice_up_to_n8() -> None:
    rng = np.random.default_rng(0)
    for n_pts in range(3, 9):
        pts = rng.normal(size=(n_pts, 2))
        for r in range(n_pts - 1):
            for inner in itertools.combinations(range(1, n_pts - 1), r):
                knots = np.array((0, *inner, n_pts - 1))
                for d in (1, 3):
                    np.testing.assert_allclose(
                        fit_bspline(pts, knots, d), dense_fit(pts, knots, d), atol=1e-9
                    )


def test_rejects_bad_knots() -> None:
    pts = np.zeros((5, 2))
    for knots in ([0, 2], [1, 4], [0, 2, 2, 4], [0.0, 4.0]):
        with pytest.raises(ValueError, match="knots"):
            fit_bspline(pts, knots, 3)
    with pytest.raises(ValueError, match="degree"):
        fit_bspline(pts, [0, 4], 2)


def test_batch_equals_one_curve_at_a_time() -> None:
    rng = np.random.default_rng(5)
    parts = [np.cumsum(rng.integers(-1, 2, (n, 2)), axis=0).astype(float) for n in (2, 3, 40, 7)]
    points = np.vstack(parts)
    offsets = np.concatenate(([0], np.cumsum([len(p) for p in parts])))
    mask = np.zeros(len(points), bool)
    for a, p in zip(offsets[:-1], parts, strict=True):
        mask[a + douglas_peucker(p, 1.0)] = True
    for d in (1, 3):
        batch = fit_bspline_batch(points, offsets, mask, d)
        for i, p in enumerate(parts):
            k = douglas_peucker(p, 1.0)
            np.testing.assert_allclose(batch.control_points(i), fit_bspline(p, k, d), atol=1e-12)


def test_refinement_meets_the_tolerance_and_keeps_dp_knots() -> None:
    # a square outline: the C2 cubic through DP's four corner knots cuts the corners badly
    side = np.arange(40.0)
    sq = np.vstack(
        [
            np.column_stack([side, np.zeros(40)]),
            np.column_stack([np.full(40, 40.0), side]),
            np.column_stack([40 - side, np.full(40, 40.0)]),
            np.column_stack([np.zeros(40), 40 - side]),
            [[0.0, 0.0]],
        ]
    )
    offsets = np.array([0, len(sq)])
    dp = np.zeros(len(sq), bool)
    dp[douglas_peucker(sq, 1.0)] = True
    plain, _ = fit_bspline_refined(sq, offsets, dp, 3, tolerance=0.0)
    u = np.arange(len(sq), dtype=float)
    zero = np.zeros(len(sq), np.int64)
    assert np.hypot(*(plain.evaluate(zero, u) - sq).T).max() > 3.0
    refined, mask = fit_bspline_refined(sq, offsets, dp, 3, tolerance=0.5)
    assert (mask >= dp).all() and mask.sum() > dp.sum()
    assert np.hypot(*(refined.evaluate(zero, u) - sq).T).max() <= 0.5
