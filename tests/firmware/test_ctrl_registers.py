"""What single controller steps write, register by register, against oracles outside ctrl_fixed.

These are the ctrl_fixed mutants of the seed-16 mutation sample that the tracking tests let
through: a step whose result is within a count of the right one still tracks, so only the
registers themselves show it.

* Eq. (11)'s numerator is rounded half up before the reciprocal multiply
  (docs/FIXED_POINT.md: ``u = rshift_round(rshift_round(num, 16) · INV_D, 28)``), and the
  step's Δx, Δy registers hold the target difference.  The oracle is that formula in plain
  Python integers on the LUTs and ``rshift_round`` (checked exhaustively in test_luts.py and
  against exact fractions in test_fixedpoint.py).
* ``freeze`` (ESTOP, reset) clears both wheels' integrators and speed filters, nothing else.
* ``servo_run`` (PID and plant, no Tc strobe) leaves odometry and the law untouched.
"""

from __future__ import annotations

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_DOMEGA,
    CS_DX,
    CS_DY,
    CS_ENC,
    CS_FLAGS,
    CS_INTEG,
    CS_ODO_PREV,
    CS_PREV,
    CS_PX,
    CS_PY,
    CS_SIZE,
    CS_SP,
    CS_TH,
)
from firmware_model.fixedpoint import rshift_round
from firmware_model.luts import asin_unit, cos_angle, sin_angle
from firmware_model.params import IP_DMAX, IP_INV_D, fixed_params
from firmware_model.plant import PS_TH, encoder, new_plant_state, plant_params
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.qformats import UNIT_FRAC

IP = fixed_params(DEFAULT_PROFILE)
FP = plant_params(DEFAULT_PROFILE)


def law_step(th: int, tx: int, ty: int, ip: np.ndarray = IP) -> np.ndarray:
    """The registers after one Tc with the law on, from rest at heading ``th`` (no odometry
    increment: counters 0, as latched)."""
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    cs[CS_TH] = th
    ctrl_fixed.traj_step(cs, ip, 0, 0, tx, ty, 1)
    return cs


DMAX = int(IP[IP_DMAX])


# Floor instead of round-half-up moves u by INV_D / 2^28 (0.02 of an LSB), so it changes ΔΩ
# for about 0.8 % of random inputs: the examples are three such inputs, found by search.
@example(th=3368455382, dx=364536, dy=-183264)
@example(th=870224892, dx=98318, dy=-249488)
@example(th=2807522245, dx=23006, dy=-305085)
@given(
    th=st.integers(0, (1 << 32) - 1),
    dx=st.integers(-DMAX, DMAX),
    dy=st.integers(-DMAX, DMAX),
)
def test_eq11_rounds_its_numerator_half_up_and_keeps_the_target_difference(
    th: int, dx: int, dy: int
) -> None:
    cs = law_step(th, 0, 0)
    px, py = int(cs[CS_PX]), int(cs[CS_PY])
    cs = law_step(th, px + dx, py + dy)  # within d_max: the target itself
    assert cs[CS_FLAGS] == 0
    assert (cs[CS_DX], cs[CS_DY]) == (dx, dy)
    s, c = sin_angle(th), cos_angle(th)
    num = dx * s - dy * c
    u = rshift_round(rshift_round(num, 16) * int(IP[IP_INV_D]), 28)
    one = 1 << UNIT_FRAC
    u = max(-one, min(one, u))
    assert cs[CS_DOMEGA] == asin_unit(u)


def test_freeze_clears_both_wheels_integrators_and_filters_and_nothing_else() -> None:
    ps = new_plant_state(3)
    ps[PS_TH] = 12.345  # wheel 1's angle (rad): its count differs from wheel 2's
    cs = np.arange(1, CS_SIZE + 1, dtype=np.int64) * 7
    before = cs.copy()
    ctrl_fixed.freeze(cs, ps, FP)
    expect = before.copy()
    for w in range(2):
        e = encoder(ps, FP, w)
        expect[[CS_SP + w, CS_PREV + w, CS_ENC + w]] = e
        expect[[CS_INTEG + w, CS_DFILT + w]] = 0
    assert encoder(ps, FP, 0) != encoder(ps, FP, 1)
    assert np.array_equal(cs, expect)


def test_servo_run_moves_the_wheels_but_no_odometry_or_law_register() -> None:
    ps = new_plant_state(0)
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.freeze(cs, ps, FP)
    cs[CS_SP] += 2000
    cs[CS_SP + 1] -= 1000
    before = cs.copy()
    path = np.zeros((40, 3))
    ctrl_fixed.servo_run(40, cs, IP, ps, FP, path, 0, 0.0)
    assert encoder(ps, FP, 0) != before[CS_ENC]  # the wheels turned
    untouched = [CS_ODO_PREV, CS_ODO_PREV + 1, CS_TH, CS_PX, CS_PY, CS_DX, CS_DY, CS_DOMEGA]
    assert np.array_equal(cs[untouched], before[untouched])
