"""What fixed point costs, against the float64 reference on the square and the circle.

Printed (``pytest -s -k fixed_vs_float``): the closed-loop true pen difference (target 5 µm),
the encoder-phase noise floor it should be compared with, and the lockstep differences on
identical inputs (odometry and commanded pen position), which isolate the arithmetic.
"""

from __future__ import annotations

import pytest

from firmware_model.compare import compare
from firmware_model.reference import circle, square

SHAPES = {"circle R=50": circle(50.0, 50.0), "square 100": square(100.0, 50.0)}


@pytest.mark.parametrize("name", SHAPES)
def test_fixed_point_against_float_reference(name: str) -> None:
    c = compare(SHAPES[name], theta0=0.8)
    print(
        f"\n{name}: closed loop {c.closed_loop_tick_um:.2f} µm at ticks, "
        f"{c.closed_loop_path_um:.2f} µm on the 1 ms path (noise floor {c.noise_floor_um:.2f} µm); "
        f"lockstep odometry {c.odometry_um:.3f} µm, command {c.command_um:.3f} µm"
    )
    assert c.fixed.done and c.float_.done
    assert len(c.fixed.t_s) == len(c.float_.t_s)
    assert c.odometry_um <= 1.0
    assert c.command_um <= 5.0
    assert c.closed_loop_tick_um <= 5.0
    assert c.closed_loop_path_um <= 2 * c.noise_floor_um
