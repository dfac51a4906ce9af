"""The 1 ms wheel PID: saturation, anti-windup, derivative on measurement, fixed vs float."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from firmware_model import ctrl_fixed, ctrl_float
from firmware_model.ctrl_layout import CS_INTEG, CS_PWM, CS_SIZE, CS_SP
from firmware_model.params import fixed_params, float_params
from firmware_model.plant import new_plant_state, plant_params
from firmware_model.profile import DEFAULT_PROFILE

P = DEFAULT_PROFILE
IP = fixed_params(P)
CP = float_params(P)
FP = plant_params(P)


def setup(fixed: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ps = new_plant_state(0)
    cs = np.zeros(CS_SIZE, dtype=np.int64 if fixed else np.float64)
    (ctrl_fixed if fixed else ctrl_float).freeze(cs, ps, FP)
    return cs, ps, np.zeros((1000, 3))


def test_derivative_on_measurement_has_no_setpoint_kick() -> None:
    cs, ps, path = setup()
    cs[CS_SP] = 100
    ctrl_fixed.servo_run(1, cs, IP, ps, FP, path, 0, 0.0)
    # The wheel has not moved yet: only kp e acts (rounded half up from Q16).
    assert cs[CS_PWM] == (IP[0] * 100 + 2**15) >> 16
    assert cs[CS_PWM + 1] == 0


def test_output_saturates_and_integrator_does_not_wind_up() -> None:
    cs, ps, path = setup()
    cs[CS_SP] = 200_000  # far away: saturated for many ticks
    ctrl_fixed.servo_run(50, cs, IP, ps, FP, path, 0, 0.0)
    assert cs[CS_PWM] == P.pwm_max
    assert cs[CS_INTEG] == 0  # conditional integration: frozen while saturated toward e
    cs[CS_SP] = -200_000
    ctrl_fixed.servo_run(50, cs, IP, ps, FP, path, 0, 0.0)
    assert cs[CS_PWM] == -P.pwm_max


def test_integrator_acts_when_not_saturated() -> None:
    cs, ps, path = setup()
    cs[CS_SP] = 3
    ctrl_fixed.servo_run(1, cs, IP, ps, FP, path, 0, 0.0)
    assert cs[CS_INTEG] == IP[1] * 3


@given(st.lists(st.integers(-5000, 5000), min_size=1, max_size=5))
def test_fixed_and_float_pid_agree_on_the_same_errors(steps: list[int]) -> None:
    # One tick at a time from the same plant state: while neither output saturates, the outputs
    # differ by rounding and the Q16 gain quantisation only (worst 0.643 PWM LSB over 3000 random
    # cases).  Once one saturates, the two anti-windup decisions may legitimately differ at the
    # boundary (integrators 12.90 vs 12.81 then diverge by ~4), so the comparison stops there.
    cs_i, ps, path = setup(True)
    cs_f, _, _ = setup(False)
    pmax = P.pwm_max
    for s in steps:
        cs_i[CS_SP] += s
        cs_f[CS_SP] += s
        for _ in range(5):
            state = ps.copy()
            ctrl_fixed.servo_run(1, cs_i, IP, ps, FP, path, 0, 0.0)
            ctrl_float.servo_run(1, cs_f, CP, state, FP, path, 0, 0.0)
            outs = (cs_i[CS_PWM], cs_i[CS_PWM + 1], cs_f[CS_PWM], cs_f[CS_PWM + 1])
            if max(abs(v) for v in outs) >= pmax:
                return
            assert abs(cs_i[CS_PWM] - cs_f[CS_PWM]) <= 1.0
            assert abs(cs_i[CS_PWM + 1] - cs_f[CS_PWM + 1]) <= 1.0
