"""B-spline batch sampling at its ends (a mutant of host/planner/bspline.py that sampled past
the parameter range survived the fit tests): ``evaluate_dense`` gives (N - 1)·k + 1 samples
per curve, from its first point to its last (both pinned by the fit)."""

from __future__ import annotations

import numpy as np

from host.planner.bspline import fit_bspline_batch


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
