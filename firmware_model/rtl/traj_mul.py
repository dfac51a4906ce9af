"""The trajectory unit's shared multiplier: sign-magnitude, one 17-bit digit of B per cycle.

``|A|`` (up to 42 bits) times one ``digit``-bit digit of ``|B|`` is the only multiplier array;
B's digits enter most significant first (Horner: P = P·2^17 + |A|·digit).  Pipelined for
50 MHz: the magnitudes of ``a`` and ``b`` (and the product's sign ``neg``) are registered every
cycle; ``go`` (with the magnitude registers valid) registers the top digit's product, the next
cycles the lower digits' while the accumulator adds the previous one, so ``mag`` (``|A·B|``)
and ``neg`` hold the product ``digits + 1`` cycles after ``go`` (exact for ``|B| < 2^(17
digits)``) and keep it until the next ``go``.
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
        self.go = Signal()
        self.mag = Signal(unsigned(a_width + digit * digits))
        self.neg = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        mag_a = Signal(unsigned(self.a_width))
        mag_b = Signal(unsigned(self.a_width))
        m.d.sync += [mag_a.eq(magnitude(self.a)), mag_b.eq(magnitude(self.b))]
        neg_in = Signal()
        m.d.sync += neg_in.eq((self.a < 0) ^ (self.b < 0))
        digits = [mag_b[i * self.digit : (i + 1) * self.digit] for i in range(self.digits)]
        # cnt: cycles since go (0: idle); the product register takes digit digits-1-cnt, the
        # top digit while idle, so the digit select is a register, not go (a shorter path).
        cnt = Signal(range(self.digits + 1))
        sel = Signal(range(self.digits))
        m.d.comb += sel.eq(self.digits - 1 - cnt)
        digit = Signal(self.digit)
        with m.Switch(sel):
            for i, d in enumerate(digits):
                with m.Case(i):
                    m.d.comb += digit.eq(d)
        product = Signal(unsigned(self.a_width + self.digit))
        m.d.sync += product.eq(mag_a * digit)
        with m.If(self.go):
            m.d.sync += [cnt.eq(1), self.neg.eq(neg_in)]
        with m.Elif(cnt != 0):
            m.d.sync += cnt.eq(Mux(cnt == self.digits, 0, cnt + 1))
            with m.If(cnt == 1):
                m.d.sync += self.mag.eq(product)
            with m.Else():
                m.d.sync += self.mag.eq((self.mag << self.digit) + product)
        return m
