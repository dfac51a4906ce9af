"""Pen-servo PWM: a hobby servo's 50 Hz pulse train, pulse width by the pen command.

One period is ``period_cycles`` (20 ms = 1 000 000 cycles at 50 MHz); the pulse is
``up_cycles`` (1.0 ms) with the pen up and ``down_cycles`` (2.0 ms) with it down.  The command
``pen_down`` is taken at each period start, so a pulse is never cut short or stretched; the
mechanical move that follows is what the device's ``pen_settle_ms`` hold covers.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal

#: Paper clock: 20 ms period, 1.0 ms (up) and 2.0 ms (down) pulses.
PERIOD_CYCLES = 1_000_000
UP_CYCLES = 50_000
DOWN_CYCLES = 100_000


class PenServo(Elaboratable):
    """``pen_down`` in, ``pulse`` out."""

    def __init__(
        self,
        period_cycles: int = PERIOD_CYCLES,
        up_cycles: int = UP_CYCLES,
        down_cycles: int = DOWN_CYCLES,
    ) -> None:
        if not 0 < up_cycles < period_cycles or not 0 < down_cycles < period_cycles:
            raise ValueError("pulse widths must lie inside the period")
        self.period_cycles = period_cycles
        self.up_cycles = up_cycles
        self.down_cycles = down_cycles
        self.pen_down = Signal()
        self.pulse = Signal()
        self.period_start = Signal()  # high in the first cycle of each period

    def elaborate(self, platform: object) -> Module:
        m = Module()
        cnt = Signal(range(self.period_cycles))
        down = Signal()  # the command latched for this period
        start = cnt == self.period_cycles - 1
        with m.If(start):
            m.d.sync += [cnt.eq(0), down.eq(self.pen_down)]
        with m.Else():
            m.d.sync += cnt.eq(cnt + 1)
        m.d.comb += self.period_start.eq(cnt == 0)
        m.d.comb += self.pulse.eq(cnt < Mux(down, self.down_cycles, self.up_cycles))
        return m
