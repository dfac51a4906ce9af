"""Time base: the Ts (PID) and Tc (trajectory) strobes from the 50 MHz clock.

Cycle 0 is the first clock cycle after reset.  ``ts`` is high for exactly one cycle at every
positive multiple of Ts (``RobotProfile.ts_cycles``, 50 000) and ``tc`` at every positive
multiple of Tc (``tc_cycles``, 1 000 000), as :class:`firmware_model.device.DeviceCore`
schedules its ticks; at a cycle that is both, both strobes are high (the trajectory unit takes
its sample first, as in the model).  Both strobes are register outputs (no latency to declare:
the strobe *is* the tick cycle).
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Signal


def check_periods(ts_cycles: int, tc_cycles: int) -> None:
    """ValueError unless Ts and Tc are at least 2 cycles and Tc is a multiple of Ts."""
    if ts_cycles < 2 or tc_cycles < 2:
        raise ValueError("Ts and Tc must be at least 2 cycles")
    if tc_cycles % ts_cycles:
        raise ValueError("Tc must be a whole multiple of Ts")


class TimeBase(Elaboratable):
    """Two free-running modulo counters with registered strobes."""

    def __init__(self, ts_cycles: int, tc_cycles: int) -> None:
        check_periods(ts_cycles, tc_cycles)
        self.ts_cycles = ts_cycles
        self.tc_cycles = tc_cycles
        self.ts = Signal()
        self.tc = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        for period, strobe in ((self.ts_cycles, self.ts), (self.tc_cycles, self.tc)):
            # cnt holds c mod period during cycle c; the strobe register is set in the cycle
            # after cnt reaches period - 1, i.e. at c = k * period, k >= 1.
            cnt = Signal(range(period))
            last = cnt == period - 1
            m.d.sync += strobe.eq(last)
            with m.If(last):
                m.d.sync += cnt.eq(0)
            with m.Else():
                m.d.sync += cnt.eq(cnt + 1)
        return m
