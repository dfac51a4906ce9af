"""Motor PWM: a signed duty (the PID's PWM register, s12, |duty| <= pwm_max) to an H-bridge.

The period is ``pwm_max`` clock cycles (2047 at 50 MHz: 24.4 kHz) and the output is high for
``|duty|`` cycles of each period, so its mean is exactly ``duty / pwm_max`` of the supply:
the quantisation the plant assumes (``V = supply · pwm / pwm_max``,
:mod:`firmware_model.plant`).  ``load`` takes ``duty`` into the duty register at the clock
edge ending that cycle; the PID drives it so that the new duty is in the register L_PID cycles
after its Ts sample.  A duty change acts at once (the comparison runs every cycle), not at
the next period start.  Outputs: ``out`` (PWM), ``dir`` (1 = reverse), and the bridge inputs
``in1 = out & ~dir``, ``in2 = out & dir``.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, signed

from firmware_model.qformats import PWM


class PwmGenerator(Elaboratable):
    """Sign-magnitude PWM with period ``pwm_max`` cycles."""

    def __init__(self, pwm_max: int) -> None:
        if not 1 <= pwm_max <= PWM.max_int:
            raise ValueError(f"pwm_max must be 1 .. {PWM.max_int}")
        self.pwm_max = pwm_max
        self.duty = Signal(signed(PWM.bits))
        self.load = Signal()
        self.duty_reg = Signal(signed(PWM.bits))
        self.phase = Signal(range(pwm_max))
        self.out = Signal()
        self.dir = Signal()
        self.in1 = Signal()
        self.in2 = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        with m.If(self.phase == self.pwm_max - 1):
            m.d.sync += self.phase.eq(0)
        with m.Else():
            m.d.sync += self.phase.eq(self.phase + 1)
        with m.If(self.load):
            m.d.sync += self.duty_reg.eq(self.duty)
        mag = Signal(PWM.bits - 1)
        m.d.comb += [
            mag.eq(Mux(self.duty_reg < 0, -self.duty_reg, self.duty_reg)),
            self.dir.eq(self.duty_reg < 0),
            self.out.eq(self.phase < mag),
            self.in1.eq(self.out & ~self.dir),
            self.in2.eq(self.out & self.dir),
        ]
        return m
