"""The trajectory unit's shared multiplier: sign-magnitude, one 17-bit digit of B per cycle.

``|A|`` (up to 42 bits) times one ``digit``-bit digit of ``|B|`` is the only multiplier array;
B's digits enter most significant first (Horner: P = P·2^17 + |A|·digit), so a product takes
``digits`` cycles: ``load`` forms the top digit's product, each ``step`` the next one.  ``p`` is
the signed product of the digits taken so far (exact once all are in, for ``|B| < 2^(17
digits)``).
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, Value, signed, unsigned


def magnitude(x: Value) -> Value:
    """``|x|`` of a signed value, unsigned of the same width (exact for the minimum too)."""
    return Mux(x < 0, -x, x)[: len(x)]


class DigitMultiplier(Elaboratable):
    """Signed ``a`` (``a_width``) times signed ``b`` (magnitude below 2^(digit·digits))."""

    def __init__(self, a_width: int, digit: int, digits: int) -> None:
        self.a_width, self.digit, self.digits = a_width, digit, digits
        self.a = Signal(signed(a_width))
        self.b = Signal(signed(a_width))
        self.load = Signal()
        self.step = Signal()
        self.p = Signal(signed(a_width + digit * digits + 1))

    def elaborate(self, platform: object) -> Module:
        m = Module()
        width = self.a_width + self.digit * self.digits
        acc = Signal(unsigned(width))
        neg = Signal()
        k = Signal(range(self.digits))
        mag_a = magnitude(self.a)
        mag_b = magnitude(self.b)
        digits = [mag_b[i * self.digit : (i + 1) * self.digit] for i in range(self.digits)]
        sel = Signal(range(self.digits))
        m.d.comb += sel.eq(Mux(self.load, self.digits - 1, k))
        digit = Signal(self.digit)
        with m.Switch(sel):
            for i, d in enumerate(digits):
                with m.Case(i):
                    m.d.comb += digit.eq(d)
        product = Signal(unsigned(self.a_width + self.digit))
        m.d.comb += product.eq(mag_a * digit)
        with m.If(self.load):
            m.d.sync += [acc.eq(product), neg.eq((self.a < 0) ^ (self.b < 0))]
            if self.digits > 1:
                m.d.sync += k.eq(self.digits - 2)
        with m.Elif(self.step):
            m.d.sync += [acc.eq((acc << self.digit) + product), k.eq(k - 1)]
        m.d.comb += self.p.eq(Mux(neg, -acc, acc))
        return m
