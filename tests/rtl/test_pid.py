"""The RTL wheel PIDs against the model's ``ctrl_fixed.pid_step``, update by update.

One simulator runs for the whole module (Amaranth's simulator is slow to start); each example
first loads both the model and the unit with the same registers, so examples are independent.
The stimulus reaches rounding ties, the 32-bit counter wrap, the integrator clamp and PWM
saturation (the hand-picked cases below check that those conditions really occur).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("amaranth")

from firmware_model.params import (
    IP_DSHIFT,
    IP_INTEG_MAX,
    IP_KD,
    IP_KI,
    IP_KP,
    IP_PWM_MAX,
    fixed_params,
)
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.qformats import GAIN, SPEED
from firmware_model.rtl.pid_sim import (
    PidBench,
    PidRegs,
    PidUpdate,
    fresh_state,
    model_update,
)

IP = fixed_params(DEFAULT_PROFILE)
BENCH = PidBench(IP)
S32 = (-(2**31), 2**31 - 1)
PMAX = int(IP[IP_PWM_MAX])
IMAX = int(IP[IP_INTEG_MAX])


def _wrap32(x: int) -> int:
    return (x + 2**31) % 2**32 - 2**31


counts = st.one_of(
    st.integers(-20_000, 20_000),
    st.integers(S32[1] - 20_000, S32[1]),  # just below the wrap ...
    st.integers(S32[0], S32[0] + 20_000),  # ... and just past it
    st.integers(*S32),
)
deltas = st.one_of(
    st.integers(-3000, 3000), st.integers(-(2**24), 2**24), st.integers(*S32)
)  # small, saturating DCOUNT, anything (wrap)
gains = st.one_of(
    st.sampled_from([0, 1, 0x8000, 0x18000, 0x10000, GAIN.max_int]),  # 0x8000: ties
    st.integers(0, GAIN.max_int),
)


@st.composite
def registers(draw: st.DrawFn, enc: tuple[int, int]) -> PidRegs:
    def pair(s: st.SearchStrategy[int]) -> tuple[int, int]:
        return draw(s), draw(s)

    integ = st.one_of(st.integers(-IMAX, IMAX), st.sampled_from([-IMAX, IMAX, IMAX - 1]))
    return PidRegs(
        prev=(_wrap32(enc[0] - draw(deltas)), _wrap32(enc[1] - draw(deltas))),
        speed=pair(
            st.one_of(st.integers(-(2**20), 2**20), st.integers(SPEED.min_int, SPEED.max_int))
        ),
        integ=pair(integ),
        pwm=pair(st.integers(-PMAX, PMAX)),
        flag=draw(st.integers(0, 1)),
    )


@st.composite
def updates(draw: st.DrawFn) -> list[PidUpdate]:
    out = []
    for i in range(draw(st.integers(1, 5))):
        enc = (draw(counts), draw(counts))
        sp = (_wrap32(enc[0] + draw(deltas)), _wrap32(enc[1] + draw(deltas)))
        out.append(PidUpdate(enc, sp, draw(registers(enc)) if i == 0 else None))
    return out


@st.composite
def params(draw: st.DrawFn) -> np.ndarray:
    ip = IP.copy()
    ip[IP_KP], ip[IP_KI], ip[IP_KD] = draw(gains), draw(gains), draw(gains)
    ip[IP_DSHIFT] = draw(st.integers(0, 8))  # the speed filter
    return ip


def _compare(ups: list[PidUpdate], ip: np.ndarray) -> None:
    cs = fresh_state()
    rtl = BENCH.run(ups, ip)
    for k, (up, got) in enumerate(zip(ups, rtl, strict=True)):
        assert got == model_update(cs, ip, up), f"update {k}: {up}"


@settings(max_examples=40, deadline=None)
@given(updates(), params())
def test_rtl_pid_matches_the_model_on_every_update(ups: list[PidUpdate], ip: np.ndarray) -> None:
    _compare(ups, ip)


def test_hand_picked_edges_reach_ties_wrap_clamp_and_saturation() -> None:
    ip = IP.copy()
    ip[IP_KP], ip[IP_KI], ip[IP_KD] = 0x8000, 0x10000, 0  # kp = 1/2: odd errors are ties
    top = S32[1]

    def at(enc: tuple[int, int], integ: tuple[int, int] = (0, 0)) -> PidRegs:
        return PidRegs(enc, (0, 0), integ, (0, 0), 0)

    ups = [
        PidUpdate((0, 0), (3, -3), at((0, 0))),  # kp e = ±1.5: ties round up, to 2 and -1
        PidUpdate((top, top - 5), (S32[0] + 2, top), at((top, top - 5))),  # across the wrap
        PidUpdate((0, 0), (1, 0), at((0, 0), (IMAX - 10, 0))),  # u = pwm_max: integrates, clamps
        PidUpdate((0, 0), (2**23, -(2**23)), at((0, 0))),  # saturated error and PWM
    ]
    model = [model_update(fresh_state(), ip, up) for up in ups]
    assert model[0].pwm == (2, -1)  # round half up: 1.5 -> 2, -1.5 -> -1
    assert model[1].integ == (3 << 16, 5 << 16)  # errors +3, +5 after the 32-bit wrap
    assert model[2].integ[0] == IMAX and model[2].pwm[0] == PMAX  # IMAX - 10 + 2^16 clamped
    assert model[3].pwm == (PMAX, -PMAX) and model[3].integ == (0, 0)  # no wind-up
    assert BENCH.run(ups, ip) == model
