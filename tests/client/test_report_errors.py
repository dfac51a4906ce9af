"""report.json's two-sided error when the ink saw only part of the job (a resumed client).

Oracle: the plan is two straight 20 mm strokes 10 mm apart, so the distances are known by
hand: ink that retraces only the second stroke lies on the plan (0 mm, up to the metric's
1 µm sampling), and every point of the first stroke is 10 mm from it.
"""

from __future__ import annotations

import numpy as np
import pytest

from host.client.outputs import set_two_sided
from host.client.report import Report


def _plan() -> tuple[np.ndarray, np.ndarray]:
    x = np.linspace(0.0, 20.0, 51)
    first = np.c_[x, np.zeros_like(x)]
    second = np.c_[x, np.full_like(x, 10.0)]
    pts = np.vstack([first, second])
    pen = np.ones(len(pts), bool)
    pen[51] = False  # the pen lifts to travel to the second stroke's start
    return pts, pen


def test_ink_of_the_second_stroke_only_is_far_from_the_whole_plan() -> None:
    pts, pen = _plan()
    rep = Report()
    set_two_sided(rep, [pts[51:].copy()], pts, pen)
    assert rep.error_from_point == 0
    assert rep.ink_to_plan_mm == pytest.approx(0.0, abs=0.002)  # measured 0.0010
    assert rep.plan_to_ink_mm == pytest.approx(10.0, abs=1e-3)
    assert rep.max_error_mm == rep.plan_to_ink_mm


def test_points_drawn_before_the_ink_was_seen_are_left_out() -> None:
    pts, pen = _plan()
    rep = Report()
    set_two_sided(rep, [pts[51:].copy()], pts, pen, from_point=51)
    assert rep.error_from_point == 51
    assert rep.ink_to_plan_mm == pytest.approx(0.0, abs=0.002)
    assert rep.plan_to_ink_mm == pytest.approx(0.0, abs=0.005)  # measured 0.0024
    assert rep.ink_to_plan_mm is not None and rep.plan_to_ink_mm is not None
    assert rep.max_error_mm == max(rep.ink_to_plan_mm, rep.plan_to_ink_mm)


def test_no_ink_leaves_the_error_unknown() -> None:
    pts, pen = _plan()
    rep = Report()
    set_two_sided(rep, [], pts, pen)
    assert rep.max_error_mm is None and rep.ink_to_plan_mm is None and rep.plan_to_ink_mm is None
