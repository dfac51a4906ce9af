"""The RTL controller core against the model, tick by tick (bounded co-simulation for CI).

The long runs are ``python tools/rtl.py cosim --ticks 20000 --seed S --json`` (Verilator);
here, on Amaranth's simulator: the exact L_TRAJ commit cycle, hypothesis stimulus
(firmware_model.rtl.core_stim) over a few law steps, and the closed loop with the plant on the
paper's circle and square for a few law steps; the Verilated core on all four sources of the
tool when asked for (OMNIPEN_VERILATOR=1).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("amaranth")

from amaranth.sim import Simulator

from firmware_model.ctrl_fixed import export
from firmware_model.ctrl_layout import ARCH_REGISTERS, N_ARCH
from firmware_model.datapath import COLUMN, run_counts
from firmware_model.latency import L_TRAJ
from firmware_model.params import fixed_params
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle, square
from firmware_model.rtl import core_stim, cosim, verilate
from firmware_model.rtl.core import ControllerCore

P = DEFAULT_PROFILE
IP = fixed_params(P)
TC_EVERY = P.tc_cycles // P.ts_cycles


def test_trajectory_results_commit_exactly_l_traj_after_the_strobe() -> None:
    stim = cosim.random_stimulus(IP, 1, seed=3, tc_every=1)  # one tick, a Tc strobe
    model = run_counts(IP, stim.enc, stim.traj, stim.target, stim.cs0)[1][0]
    core = ControllerCore()  # the design's L_TRAJ
    start = np.zeros(N_ARCH, dtype=np.int64)
    export(stim.cs0, start)
    traj_regs = [r for r in ARCH_REGISTERS if r.name in ("setpoint1", "x_b", "theta", "n_dmax")]
    seen: dict[str, tuple[list[int], list[int]]] = {}

    async def bench(ctx: Any) -> None:
        for name, value in cosim.param_inputs(IP).items():
            ctx.set(core.params[name], value)
        for r, v in zip(ARCH_REGISTERS, start.tolist(), strict=True):
            ctx.set(core.load_regs[r.name], v)
        ctx.set(core.load, 1)
        await ctx.tick()
        ctx.set(core.load, 0)
        for w in range(2):
            ctx.set(core.enc[w], int(stim.enc[0, w]))
        for sig, v in ((core.tx, 0), (core.ty, 1), (core.control, 2)):
            ctx.set(sig, int(stim.target[0, v]))
        ctx.set(core.ts, 1)
        ctx.set(core.tc, 1)
        await ctx.tick()
        ctx.set(core.ts, 0)
        ctx.set(core.tc, 0)
        await ctx.tick()
        ctx.set(core.law_valid, 1)  # the point selected two cycles later, as rtl/jobfsm.py does
        await ctx.tick()
        ctx.set(core.law_valid, 0)
        await ctx.tick().repeat(L_TRAJ - 4)
        before = [ctx.get(core.regs[r.name]) for r in traj_regs]
        await ctx.tick()
        after = [ctx.get(core.regs[r.name]) for r in traj_regs]
        seen["v"] = (before, after)

    sim = Simulator(core)
    sim.add_clock(1 / 50e6)
    sim.add_testbench(bench)
    sim.run()
    before, after = seen["v"]
    assert before == [int(start[COLUMN[r.name]]) for r in traj_regs]  # cycle c + L_TRAJ - 1
    assert after == [int(model[COLUMN[r.name]]) for r in traj_regs]  # cycle c + L_TRAJ
    assert before != after


@st.composite
def segments(draw: st.DrawFn) -> cosim.Segment:
    """A configuration and 6 ticks from firmware_model.rtl.core_stim (ties, wraps, clamps)."""

    def integers(lo: int, hi: int) -> int:
        return draw(st.integers(lo, hi))

    ip = core_stim.draw_params(integers, IP)
    return cosim.Stimulus(*core_stim.draw_segment(integers, ip, 6)), ip


@settings(max_examples=2, deadline=None)  # ~3-5 s each under load; long runs in tools/
@given(segments())
def test_core_matches_the_model_on_hypothesis_stimulus(seg: cosim.Segment) -> None:
    stim, ip = seg
    out = cosim.compare(cosim.model_rows(stim, ip), cosim.run_rtl([seg])[0])
    assert out.mismatches == 0, out.first


@pytest.mark.parametrize("shape", ["circle", "square"])
def test_core_matches_the_device_in_closed_loop(shape: str) -> None:
    ref = circle(50.0, 50.0) if shape == "circle" else square(100.0, 50.0)
    stim, model = cosim.closed_loop(P.replace(pen_settle_ms=0), ref, 3 * TC_EVERY, seed=2)
    assert np.abs(model[:, COLUMN["dS"]]).max() > 0  # the law moved the robot
    out = cosim.compare(model, cosim.run_rtl([(stim, IP)])[0])
    assert out.mismatches == 0, out.first


@pytest.mark.skipif(
    os.environ.get("OMNIPEN_VERILATOR") != "1" or not verilate.available(),
    reason="opt-in (OMNIPEN_VERILATOR=1; the first run compiles the core for minutes)",
)
def test_core_matches_the_model_under_verilator() -> None:
    """All four sources of tools/rtl.py cosim on the Verilated core (design L_TRAJ)."""
    out = cosim.cosim(800, seed=5, backend="verilator")
    assert out["mismatches"] == 0, out["parts"]
    assert out["registers_compared"] == 800 * N_ARCH
