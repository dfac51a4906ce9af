"""Virtual-time constants of one emulated robot, derived from its profile (integers only).

The time base is the device's 50 MHz cycle count.  The serial line runs 8N1 with the integer
baud divisor of the profile (:class:`firmware_model.uart.UartTiming`), so one byte (start
bit, 8 data bits, stop bit) occupies the line ``10 * divisor`` cycles: 4340 cycles = 86.8 µs
at 115200 baud (the true rate is 50 MHz / 434 = 115207 baud), and the receiver has it when
it samples the middle of the stop bit, ``divisor // 2 + 9 * divisor`` = 4123 cycles after
the start edge.  The link core counts microseconds; the emulator passes it
``cycle // cycles_per_us``.
"""

from __future__ import annotations

from dataclasses import dataclass

from firmware_model.profile import RobotProfile
from firmware_model.uart import UartTiming


@dataclass(frozen=True)
class Timing:
    """Cycle counts the emulator schedules with."""

    clock_hz: int
    tc_cycles: int
    ts_cycles: int
    byte_cycles: int  # one 8N1 frame on the line
    ready_cycles: int  # start edge to the receiver's stop-bit sample

    @classmethod
    def of(cls, profile: RobotProfile) -> Timing:
        if profile.clock_hz % 1_000_000:
            raise ValueError("the emulator needs a clock that is a whole number of MHz")
        uart = UartTiming.from_rates(profile.clock_hz, profile.baud)
        return cls(
            clock_hz=profile.clock_hz,
            tc_cycles=profile.tc_cycles,
            ts_cycles=profile.ts_cycles,
            byte_cycles=uart.frame_cycles,
            ready_cycles=uart.rx_ready_offset,
        )

    @property
    def cycles_per_us(self) -> int:
        return self.clock_hz // 1_000_000

    def us(self, cycle: int) -> int:
        """Link-core time (µs) of a cycle."""
        return cycle // self.cycles_per_us

    def cycle_of_us(self, us: int) -> int:
        """First cycle at which link-core time ``us`` has been reached."""
        return us * self.cycles_per_us

    def ms(self, ms: float) -> int:
        """Cycles in ``ms`` milliseconds (rounded)."""
        return round(ms * self.clock_hz / 1000)
