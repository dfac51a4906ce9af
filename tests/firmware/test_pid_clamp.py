"""The PID integrator's ±pwm_max clamp, exercised with high-ki profiles and checked tick by tick
against a plain Python-int transcription of the PID written from docs/FIXED_POINT.md.

With the default ki the integrator peaks at about 3 % of its limit, so nothing else in the
suite reaches the clamp."""

from __future__ import annotations

import numpy as np
import pytest

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import CS_INTEG, CS_PWM, CS_SIZE, CS_SP
from firmware_model.params import fixed_params
from firmware_model.plant import encoder, new_plant_state, plant_params
from firmware_model.profile import DEFAULT_PROFILE

Q16 = 1 << 16


def q16(gain: float) -> int:
    """A gain as the wire's unsigned Q16.16, rounded to nearest."""
    return int(gain * Q16 + 0.5)


class PidOracle:
    """One wheel's PID on Python ints (no widths reached in these scenarios, so no wrap):
    e = sp - enc; u = round_half_up((kp e + I - kd·Δenc·2^16) / 2^16); pwm = clamp(u, ±pwm_max);
    I += ki e, clamped to ±pwm_max·2^16, unless u is saturated in e's direction."""

    def __init__(self, kp: float, ki: float, kd: float, pwm_max: int, enc0: int) -> None:
        self.kp, self.ki, self.kd = q16(kp), q16(ki), q16(kd)
        self.pwm_max = pwm_max
        self.limit = pwm_max * Q16
        self.integ = 0
        self.prev = enc0
        self.clamped = 0  # ticks where the unclamped sum passed the limit

    def tick(self, sp: int, enc: int) -> int:
        e = sp - enc
        dterm = (self.kd * (enc - self.prev) * Q16 + Q16 // 2) // Q16
        self.prev = enc
        u = (self.kp * e + self.integ - dterm + Q16 // 2) // Q16
        pwm = max(-self.pwm_max, min(self.pwm_max, u))
        if not ((u > self.pwm_max and e > 0) or (u < -self.pwm_max and e < 0)):
            raw = self.integ + self.ki * e
            if abs(raw) > self.limit:
                self.clamped += 1
            self.integ = max(-self.limit, min(self.limit, raw))
        return pwm


@pytest.mark.parametrize(
    ("kp", "ki", "kd", "steps"),
    [
        (0.2, 5.0, 0.0, (100, -100)),  # reaches the limit after a few ticks
        (0.05, 200.0, 0.0, (100, -100)),  # one tick is enough
        (1.0, 2.0, 6.0, (400, -900, 300)),  # the default kp and kd, large steps
    ],
)
def test_integrator_saturates_at_exactly_its_limit(
    kp: float, ki: float, kd: float, steps: tuple[int, ...]
) -> None:
    profile = DEFAULT_PROFILE.replace(pid_kp=kp, pid_ki=ki, pid_kd=kd)
    ip, fp = fixed_params(profile), plant_params(profile)
    ps = new_plant_state(3)
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.freeze(cs, ps, fp)
    path = np.zeros((1, 3))
    enc0 = [encoder(ps, fp, w) for w in range(2)]
    oracle = [PidOracle(kp, ki, kd, profile.pwm_max, enc0[w]) for w in range(2)]
    limit = profile.pwm_max << 16
    seen: set[int] = set()
    for k, step in enumerate(steps):
        # Wheel 0 steps by ``step``, wheel 1 the opposite way: both signs of the clamp.
        cs[CS_SP] = enc0[0] + step * (k + 1)
        cs[CS_SP + 1] = enc0[1] - step * (k + 1)
        for _ in range(150):
            sampled = [encoder(ps, fp, w) for w in range(2)]  # what this Ts samples
            ctrl_fixed.servo_run(1, cs, ip, ps, fp, path, 0, 0.0)
            for w in range(2):
                pwm = oracle[w].tick(int(cs[CS_SP + w]), sampled[w])
                assert (int(cs[CS_PWM + w]), int(cs[CS_INTEG + w])) == (pwm, oracle[w].integ)
                assert abs(int(cs[CS_INTEG + w])) <= limit
                seen.add(int(cs[CS_INTEG + w]))
    # The clamp was exercised on both wheels, and both ends were hit exactly.
    assert all(o.clamped > 0 for o in oracle)
    assert limit in seen and -limit in seen


@pytest.mark.parametrize("sign", [1, -1])
def test_integrator_still_runs_at_exactly_full_output(sign: int) -> None:
    # u = ±pwm_max exactly is not saturation: conditional integration keeps integrating there.
    profile = DEFAULT_PROFILE.replace(pid_kp=1.0, pid_ki=0.5, pid_kd=0.0)
    ip, fp = fixed_params(profile), plant_params(profile)
    ps = new_plant_state(3)
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.freeze(cs, ps, fp)
    e = 100 * sign
    cs[CS_SP] = encoder(ps, fp, 0) + e
    integ = sign * (profile.pwm_max - 100) * Q16  # kp e + I = ±pwm_max · 2^16 exactly
    cs[CS_INTEG] = integ
    ctrl_fixed.servo_run(1, cs, ip, ps, fp, np.zeros((1, 3)), 0, 0.0)
    assert cs[CS_PWM] == sign * profile.pwm_max
    assert cs[CS_INTEG] == integ + q16(0.5) * e
