"""Running an Amaranth design under its simulator with one async testbench, for the RTL tests."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Any

from amaranth import Elaboratable
from amaranth.sim import Simulator

Bench = Callable[[Any], Awaitable[None]]


def simulate(dut: Elaboratable, bench: Bench, vcd: str | None = None) -> None:
    """Run ``bench(ctx)`` against ``dut`` on a 50 MHz ``sync`` clock until it returns."""
    sim = Simulator(dut)
    sim.add_clock(20e-9)
    sim.add_testbench(bench)
    if vcd:
        with sim.write_vcd(vcd):
            sim.run()
    else:
        sim.run()
