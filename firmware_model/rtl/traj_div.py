"""The trajectory unit's iterative divider: ``n / d`` truncated toward zero, one bit a cycle.

Restoring division on magnitudes (the sign is applied last, as ``fixedpoint.div_trunc``):
``load`` latches ``|n|`` and ``|d| << (qbits - 1)``; each of ``qbits`` ``step`` cycles tries one
quotient bit, most significant first.  Exact when ``|n| < |d| · 2^qbits`` (the d_max rule and
the ΔΘmax clamp divide ``v · limit`` by ``max >= |v|``, so ``|q| <= limit < 2^qbits``).
"""

from __future__ import annotations

from amaranth import Cat, Elaboratable, Module, Mux, Signal, signed, unsigned

from firmware_model.rtl.traj_mul import magnitude


class Divider(Elaboratable):
    """Signed ``n`` (``n_width``) over signed ``d`` (``d_width``), ``qbits`` quotient bits."""

    def __init__(self, n_width: int, d_width: int, qbits: int) -> None:
        self.n_width, self.d_width, self.qbits = n_width, d_width, qbits
        self.n = Signal(signed(n_width))
        self.d = Signal(signed(d_width))
        self.load = Signal()
        self.step = Signal()
        self.q = Signal(signed(qbits + 1))

    def elaborate(self, platform: object) -> Module:
        m = Module()
        rem_width = self.d_width + self.qbits
        rem = Signal(unsigned(rem_width))
        div = Signal(unsigned(rem_width))
        quo = Signal(unsigned(self.qbits))
        neg = Signal()
        with m.If(self.load):
            m.d.sync += [
                rem.eq(magnitude(self.n)[:rem_width]),
                div.eq(magnitude(self.d) << (self.qbits - 1)),
                quo.eq(0),
                neg.eq((self.n < 0) ^ (self.d < 0)),
            ]
        with m.Elif(self.step):
            fits = rem >= div
            m.d.sync += [
                rem.eq(Mux(fits, rem - div, rem)),
                quo.eq(Cat(fits, quo)),
                div.eq(div >> 1),
            ]
        m.d.comb += self.q.eq(Mux(neg, -quo, quo))
        return m
