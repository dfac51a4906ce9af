"""The controller top's wiring: encoder pins -> quadrature count -> PID at the Ts strobe ->
PWM generator duty exactly L_PID cycles later (a small clock so one Ts is cheap to simulate)."""

from __future__ import annotations

from typing import Any

import pytest

pytest.importorskip("amaranth")

from amaranth.sim import Simulator

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import CS_PWM
from firmware_model.latency import L_PID
from firmware_model.params import fixed_params
from firmware_model.profile import RobotProfile
from firmware_model.rtl import cosim
from firmware_model.rtl.pid_sim import fresh_state
from firmware_model.rtl.quadrature import QUAD_LATENCY, gray_phase
from firmware_model.rtl.top import Top

# 1.1 MHz at 9600 baud: Ts = 1100 cycles (the profile rules need Ts > L_TRAJ), Tc = 22 000.
SMALL = RobotProfile(clock_hz=1_100_000, baud=9600, pen_settle_ms=0)


def test_top_drives_the_pwm_l_pid_after_the_strobe() -> None:
    # (Converting the whole top to RTLIL takes ~12 s: tools/rtl.py build does it, not the suite.)
    top = Top(SMALL)
    ts = SMALL.ts_cycles
    seen: dict[str, Any] = {}

    async def bench(ctx: Any) -> None:
        for name, value in cosim.param_inputs(fixed_params(SMALL)).items():
            ctx.set(top.core.params[name], value)
        cycle = 0
        for count in (1, 2, 3):  # wheel 1 turns three counts forwards
            a, b = gray_phase(count)
            ctx.set(top.enc_a, a)
            ctx.set(top.enc_b, b)
            await ctx.tick().repeat(10)
            cycle += 10
        assert ctx.get(top.quad[0].count) == 3
        await ctx.tick().repeat(ts + L_PID - 1 - cycle)  # now in cycle ts + L_PID - 1
        seen["before"] = ctx.get(top.pwm[0].duty_reg)
        await ctx.tick()
        seen["after"] = ctx.get(top.pwm[0].duty_reg)
        seen["prev"] = ctx.get(top.core.regs["pid_prev1"])

    sim = Simulator(top)
    sim.add_clock(1 / SMALL.clock_hz)
    sim.add_testbench(bench)
    sim.run()
    assert QUAD_LATENCY < 10
    cs = fresh_state()
    ctrl_fixed.pid_step(cs, fixed_params(SMALL), 3, 0)  # the model: set-point 0, counts (3, 0)
    assert cs[CS_PWM] != 0
    assert (seen["before"], seen["after"], seen["prev"]) == (0, cs[CS_PWM], 3)
