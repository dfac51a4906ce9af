"""Watchdog: trips when the link has been silent for ``watchdog_ms`` while a job runs.

As :meth:`firmware_model.device.DeviceCore.run_until` checks it: at each Ts strobe, if
``armed`` (state RUNNING) and ``timeout`` (cycles, ``RobotProfile.cycles(watchdog_ms)``;
0 = off) is non-zero and at least ``timeout`` cycles have passed since the last ``kick``
(a valid frame, RESUME or a job start), ``trip`` is high in that cycle.  ``since`` holds
``cycle - last kick`` during every cycle (saturating at 2^32 - 1); a kick in cycle X counts
from X, after that cycle's strobe, as a command in the model acts after the tick of its
cycle.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Signal

WIDTH = 32


class Watchdog(Elaboratable):
    """``kick``, ``ts``, ``armed``, ``timeout`` in; ``trip`` out."""

    def __init__(self) -> None:
        self.kick = Signal()
        self.ts = Signal()
        self.armed = Signal()
        self.timeout = Signal(WIDTH)
        self.since = Signal(WIDTH)
        self.trip = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        with m.If(self.kick):
            m.d.sync += self.since.eq(1)
        with m.Elif(self.since != 2**WIDTH - 1):
            m.d.sync += self.since.eq(self.since + 1)
        m.d.comb += self.trip.eq(
            self.ts & self.armed & (self.timeout != 0) & (self.since >= self.timeout)
        )
        return m
