"""Tracking with the discrete law (eqs. 10-13) at 50 mm/s on the paper's circle and square.

Acceptance target: the true pen path within 0.5 mm of the reference (the paper measured 3.0 mm
on hardware).  The assertions are regression margins about 2x the figures measured on the
ideal plant (``simulate``'s default), so a many-fold regression fails.  Both measures are
printed (``pytest -s -k tracking``): e(k) at the ticks and the largest distance of the inked
1 ms path from the reference segments.
"""

from __future__ import annotations

import math

import pytest

from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle, square
from firmware_model.sim import simulate

SHAPES = {"circle R=50": circle(50.0, 50.0), "square 100": square(100.0, 50.0)}
#: Measured over the six runs below (ideal plant): max e(k) 0.0106-0.0132 mm, path deviation
#: 0.0048-0.0165 mm.
ERROR_MARGIN_MM = 0.025
DEVIATION_MARGIN_MM = 0.035
#: After the 8 mm start error, second half of the circle: measured 0.0093 mm.
LATE_MARGIN_MM = 0.02


@pytest.mark.parametrize("name", SHAPES)
@pytest.mark.parametrize("theta0", [0.0, math.pi / 2, 4.0])
def test_tracking_error_at_50_mm_s(name: str, theta0: float) -> None:
    res = simulate(SHAPES[name], theta0=theta0)
    dev = res.path_deviation_mm()
    print(
        f"\n{name} theta0={theta0:.3f}: max e(k) {res.ek_max_mm:.4f} mm, "
        f"rms {res.rms_error_mm:.4f} mm, path deviation {dev:.4f} mm"
    )
    assert res.done and res.underruns == 0 and res.overflow_flags == 0
    assert res.dmax_steps == 0 and res.clamp_steps == 0  # 1 mm per Tc is inside the limits
    assert res.ek_max_mm <= ERROR_MARGIN_MM
    assert dev <= DEVIATION_MARGIN_MM


def test_initial_position_error_converges_through_d_max() -> None:
    res = simulate(circle(50.0, 50.0), start_mm=(45.0, -8.0), theta0=1.0)
    assert res.dmax_steps > 0  # 8 mm away: intermediate targets first
    late = res.error_mm[len(res.error_mm) // 2 :]
    worst = max(e for e in late if e == e)
    print(f"\nafter an 8 mm start error: max e(k) over the second half {worst:.4f} mm")
    assert res.done and worst <= LATE_MARGIN_MM


def test_orientation_estimate_error_biases_the_drawing() -> None:
    # Section 3.1: with an estimate error δ the errors are bounded but no longer small.
    base = simulate(square(100.0, 50.0), theta0=0.5)
    off = simulate(square(100.0, 50.0), theta0=0.5, delta=0.05)
    print(
        f"\nsquare, delta 0.05 rad: max e(k) {off.ek_max_mm:.3f} mm "
        f"(delta 0: {base.ek_max_mm:.3f} mm)"
    )
    assert off.done and off.ek_max_mm > 10 * base.ek_max_mm


def test_papers_first_order_odometry_is_worse() -> None:
    paper = DEFAULT_PROFILE.replace(odometry_heading="start")
    res = simulate(SHAPES["circle R=50"], paper, theta0=math.pi / 2)
    mid = simulate(SHAPES["circle R=50"], theta0=math.pi / 2)
    print(
        f"\ncircle, eq. 15 heading theta(k-1): max e(k) {res.ek_max_mm:.3f} mm; "
        f"mid-step heading: {mid.ek_max_mm:.3f} mm"
    )
    assert res.ek_max_mm > 5 * mid.ek_max_mm
