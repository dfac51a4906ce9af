"""UMBmark's formulas (host/client/calibration.py) against an independent kinematic robot.

The oracle below is a differential-drive robot written out here, sharing no code with the
firmware model: it executes UMBmark's square as a sequence of wheel rotations computed from
the *believed* geometry (legs: both wheels S/r; turns on the spot: ±L (π/2)/r) and moves by
the *true* geometry (exact arcs).  The pen sits at -D along the heading.  Sign derivation in
this frame (heading +x at the start, counter-clockwise = left turns), to first order, with
α the turn deficit of each 90° turn and β the heading change along each leg:

    ccw: x = 2 S (β - α)        cw: x = -2 S (α + β)

so x_cw + x_ccw = -4 S α and x_cw - x_ccw = -4 S β, Borenstein & Feng's formulas.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from host.client.calibration import (
    LEAD_OUT_MM,
    Geometry,
    half_turn_pattern,
    pen_offset_from_half_turn,
    square_pattern,
    umbmark,
)


def _move(pose: list[float], r1: float, r2: float, half: float, p1: float, p2: float) -> None:
    ds, dth = (r1 * p1 + r2 * p2) / 2, (r1 * p1 - r2 * p2) / (2 * half)
    h = dth / 2
    chord = ds * (math.sin(h) / h if h else 1.0)
    pose[0] += chord * math.cos(pose[2] + h)
    pose[1] += chord * math.sin(pose[2] + h)
    pose[2] += dth


def oracle_return(believed: Geometry, true: Geometry, size: float, cw: bool) -> tuple[float, float]:
    """Pen return error of one UMBmark run of the kinematic robot (lead-out removed)."""
    b, t = believed, true
    pose = [t.d_mm, 0.0, 0.0]  # axle, with the pen at the origin
    sign = -1.0 if cw else 1.0
    for _ in range(4):
        _move(pose, t.r1_mm, t.r2_mm, t.l_mm, size / b.r1_mm, size / b.r2_mm)
        turn = b.l_mm * math.pi / 2
        _move(pose, t.r1_mm, t.r2_mm, t.l_mm, sign * turn / b.r1_mm, -sign * turn / b.r2_mm)
    _move(pose, t.r1_mm, t.r2_mm, t.l_mm, LEAD_OUT_MM / b.r1_mm, LEAD_OUT_MM / b.r2_mm)
    pen_x = pose[0] - t.d_mm * math.cos(pose[2])
    pen_y = pose[1] - t.d_mm * math.sin(pose[2])
    return pen_x - LEAD_OUT_MM, pen_y


NOMINAL = Geometry(56.25, 56.25, 12.25, 50.0)
# A unit like firmware_model's realistic plant, seed 0: radii -0.21 % / +0.56 %, L +1.2 %.
TRUE = Geometry(56.25 * 0.99791, 56.25 * 1.00565, 12.25 * 1.01229, 49.33)


def _bench(believed: Geometry, size: float = 100.0) -> tuple[list, list]:
    return (
        [oracle_return(believed, TRUE, size, True)],
        [oracle_return(believed, TRUE, size, False)],
    )


def _truth() -> tuple[float, float]:
    # E_b absorbs the common radius scale, which UMBmark cannot see (turn = r/L).
    mean_r = (TRUE.r1_mm + TRUE.r2_mm) / 2
    return TRUE.r1_mm / TRUE.r2_mm, (TRUE.l_mm / NOMINAL.l_mm) * (NOMINAL.r1_mm / mean_r)


def test_published_x_formulas_recover_most_of_the_errors() -> None:
    cw, ccw = _bench(NOMINAL)
    res = umbmark(cw, ccw, 100.0, 2 * NOMINAL.l_mm)  # x only
    true_ed, true_eb = _truth()
    print(f"\nx only: Ed {res.ed:.6f} (true {true_ed:.6f}), Eb {res.eb:.6f} (true {true_eb:.6f})")
    # First order: the measured shortfalls are 11 % of 1 - E_d and 26 % of 1 - E_b.
    assert abs(res.ed - true_ed) <= 0.15 * abs(1 - true_ed)
    assert abs(res.eb - true_eb) <= 0.3 * abs(1 - true_eb)
    assert res.alpha_rad == pytest.approx((cw[0][0] + ccw[0][0]) / (-400.0), rel=1e-12)
    assert res.beta_rad == pytest.approx((cw[0][0] - ccw[0][0]) / (-400.0), rel=1e-12)


def test_least_squares_with_y_recovers_the_diameter_ratio_and_wheel_base() -> None:
    res = umbmark(*_bench(NOMINAL), 100.0, 2 * NOMINAL.l_mm, d_mm=NOMINAL.d_mm)
    true_ed, true_eb = _truth()
    print(f"\nx and y: Ed {res.ed:.6f} (true {true_ed:.6f}), Eb {res.eb:.6f} (true {true_eb:.6f})")
    assert res.ed == pytest.approx(true_ed, abs=1e-4)  # measured 4.1e-5
    assert res.eb == pytest.approx(true_eb, abs=5e-4)  # measured 1.1e-4


@pytest.mark.parametrize(("d_mm", "passes", "limit_mm"), [(None, 2, 0.2), (50.0, 1, 0.3)])
def test_correction_cuts_e_max_syst_on_the_kinematic_robot(
    d_mm: float | None, passes: int, limit_mm: float
) -> None:
    # Measured: x only 20.619 -> 3.303 -> 0.091 mm (two passes); x and y 20.619 -> 0.147 mm.
    g = NOMINAL
    before = after = umbmark(*_bench(g), 100.0, 2 * g.l_mm, d_mm=d_mm)
    for _ in range(passes):
        g = g.corrected(after)
        after = umbmark(*_bench(g), 100.0, 2 * g.l_mm, d_mm=d_mm)
    print(f"\nE_max,syst {before.e_max_syst_mm:.3f} -> {after.e_max_syst_mm:.4f} mm")
    assert before.e_max_syst_mm > 15.0 and after.e_max_syst_mm <= limit_mm
    once = NOMINAL.corrected(before)  # UMBmark's D_L, D_R corrections keep the mean radius
    assert (once.r1_mm + once.r2_mm) / 2 == pytest.approx(NOMINAL.r1_mm, rel=1e-12)


def test_patterns_drive_the_axle_around_the_square_and_half_turn() -> None:
    pat = square_pattern(40.0, 50.0, clockwise=False, step_mm=1.0)
    assert not pat.pen_down[:5].any() and pat.pen_down[5:].all()  # 5 mm pen-up lead-in
    xy = pat.xy[5:]
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert steps.max() <= 1.0 + 1e-9 and np.allclose(xy[-1], (LEAD_OUT_MM, 0.0))
    # Pen at -D: after the 40 mm leg, the first corner is an arc about the axle at (40 + D, 0),
    # the pen swinging to the right while the robot turns left, to (90, -50).
    arc = xy[41 : 41 + math.ceil(50.0 * math.pi / 2)]
    assert np.allclose(np.hypot(arc[:, 0] - 90.0, arc[:, 1]), 50.0, atol=1e-9)
    assert np.allclose(arc[-1], (90.0, -50.0))
    half = half_turn_pattern(50.0, 1.0)
    ink = half.xy[half.pen_down]
    assert not half.pen_down[0] and np.allclose(np.hypot(*(half.xy - (50.0, 0.0)).T), 50.0)
    assert np.hypot(*(ink[-1] - ink[0])) == pytest.approx(100.0)  # a diameter: chord = 2 D
    assert pen_offset_from_half_turn(100.0) == 50.0
