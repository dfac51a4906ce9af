"""TimeBase against the model's tick schedule (DeviceCore: PID at k·Ts, trajectory at k·Tc)."""

from __future__ import annotations

from typing import Any

import pytest
from amaranth.hdl import Fragment

from firmware_model.device import DeviceCore
from firmware_model.profile import RobotProfile
from firmware_model.rtl.timebase import TimeBase, check_periods
from tests.rtl.simutil import simulate

# A slow-clock profile: Ts = 20 cycles, Tc = 400 cycles, so whole Tc periods simulate fast.
SMALL = RobotProfile(clock_hz=20_000, baud=1200)


def model_ticks(profile: RobotProfile, cycles: int) -> tuple[set[int], set[int]]:
    """Cycles of the PID and trajectory ticks, as the device core schedules them."""
    core = DeviceCore(profile)
    pid, traj = set(), set()
    while core.next_tick_cycle() < cycles:
        pid.add(core.next_tick_cycle())
        if core.next_traj_tick_cycle() < cycles:
            traj.add(core.next_traj_tick_cycle())
        core.run_until(core.next_tick_cycle())
    return pid, traj


def test_strobes_match_device_schedule() -> None:
    cycles = 3 * SMALL.tc_cycles + 7
    pid, traj = model_ticks(SMALL, cycles)
    assert len(pid) == 60 and len(traj) == 3
    dut = TimeBase(SMALL.ts_cycles, SMALL.tc_cycles)
    seen: tuple[set[int], set[int]] = (set(), set())

    async def bench(ctx: Any) -> None:
        for c in range(cycles):  # during cycle c, before its clock edge
            if ctx.get(dut.ts):
                seen[0].add(c)
            if ctx.get(dut.tc):
                seen[1].add(c)
            await ctx.tick()

    simulate(dut, bench)
    assert seen == (pid, traj)


def test_paper_profile_elaborates() -> None:
    p = RobotProfile()
    tb = TimeBase(p.ts_cycles, p.tc_cycles)
    Fragment.get(tb, None)
    assert (tb.ts_cycles, tb.tc_cycles) == (50_000, 1_000_000)
    with pytest.raises(ValueError, match="multiple"):
        check_periods(3, 10)
