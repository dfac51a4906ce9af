"""The trajectory unit's write-back stage: rounding shift, wrap, checks and saturation.

In this order, as ``ctrl_fixed.traj_tick`` applies the helpers of
:mod:`firmware_model.fixedpoint`: an optional check of X to ACC (``_checked(.., ACC_BITS)``),
``rshift_round`` by one of :data:`~firmware_model.rtl.traj_ucode.ROUND_SHIFTS`, the arcsine
override (a quarter turn at ``|u| >= 1``, then the sign), an optional ``wrap_s``/``wrap_u`` to 32
bits, then an optional ``_checked`` to s24/s26/s32/s33 or ``sat_sym`` to the UNIT range ±2^22.
``ovf`` is 1 when a check saturated (the sequencer ORs the micro-op's flag into the sticky flags).

Pipelined for 50 MHz in :data:`~firmware_model.rtl.traj_ucode.POST_STAGES` = 3 stages, two
registered every cycle (no enable): (1) the ACC check and the rounding add, (2) the shift, the
arcsine override and the negation, (3) combinational into the register file: wrap, check and
saturation.  ``y`` and ``ovf`` follow ``x`` two cycles later (the controls ``rnd`` ... ``chk``
held meanwhile, as a micro-op holds its word).
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, Value, signed

from firmware_model.luts import QUARTER_TURN
from firmware_model.qformats import ACC_BITS, UNIT_FRAC
from firmware_model.rtl.traj_ucode import ACC_WIDTH, CHECKS, RF_WIDTH, ROUND_SHIFTS, WRAPS

_CHECK_BITS = {"s24": 24, "s26": 26, "s32": 32, "s33": 33}


def _limits(bits: int) -> tuple[int, int]:
    return -(1 << (bits - 1)), (1 << (bits - 1)) - 1


def _bound(x: Value, lo: int, hi: int) -> Value:
    """The saturation bound on ``x``'s side."""
    return Mux(x[-1], lo, hi)


def _fits(x: Value, bits: int) -> Value:
    """``x`` is in the signed ``bits``-bit range: its bits from ``bits - 1`` up are all equal
    (a reduction, no comparator carry chain)."""
    top = x[bits - 1 :]
    return top.all() | ~top.any()


class PostUnit(Elaboratable):
    """``y = post(x)`` for the micro-op fields ``rnd``, ``preacc``, ``wrap``, ``chk``."""

    def __init__(self) -> None:
        self.x = Signal(signed(ACC_WIDTH))
        self.rnd = Signal(3)
        self.preacc = Signal()
        self.wrap = Signal(2)
        self.chk = Signal(3)
        self.asin_sat = Signal()
        self.asin_neg = Signal()
        self.y = Signal(signed(RF_WIDTH))
        self.ovf = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        # Stage 1: check to ACC, add half an output LSB (one adder for every shift).
        x1 = Signal(signed(ACC_WIDTH))
        pre_ovf = Signal()
        lo, hi = _limits(ACC_BITS)
        m.d.comb += [pre_ovf.eq(self.preacc & ~_fits(self.x, ACC_BITS)), x1.eq(self.x)]
        with m.If(pre_ovf):
            m.d.comb += x1.eq(_bound(self.x, lo, hi))
        half = Signal(max(ROUND_SHIFTS))
        with m.Switch(self.rnd):
            for code, n in enumerate(ROUND_SHIFTS):
                with m.Case(code):
                    m.d.comb += half.eq((1 << (n - 1)) if n else 0)
        biased = Signal(signed(ACC_WIDTH + 1))
        ovf1 = Signal()
        m.d.sync += [biased.eq(x1 + half), ovf1.eq(pre_ovf)]
        # Stage 2: select the shift (wiring), arcsine override and sign.
        rounded = Signal(signed(ACC_WIDTH + 1))
        with m.Switch(self.rnd):
            for code, n in enumerate(ROUND_SHIFTS):
                with m.Case(code):
                    m.d.comb += rounded.eq(biased >> n)
        y2 = Signal(signed(ACC_WIDTH + 1))
        m.d.comb += y2.eq(rounded)
        with m.If(self.asin_sat):
            m.d.comb += y2.eq(QUARTER_TURN)
        y3 = Signal(signed(ACC_WIDTH + 1))
        ovf2 = Signal()
        m.d.sync += [y3.eq(Mux(self.asin_neg, -y2, y2)), ovf2.eq(ovf1)]
        # Stage 3: wrap, check and saturate.
        y4 = Signal(signed(ACC_WIDTH + 1))
        with m.Switch(self.wrap):
            for code, w in enumerate(WRAPS):
                with m.Case(code):
                    if w == "s32":
                        m.d.comb += y4.eq(y3[:32].as_signed())
                    elif w == "u32":
                        m.d.comb += y4.eq(y3[:32])
                    else:
                        m.d.comb += y4.eq(y3)
        chk_ovf = Signal()
        m.d.comb += self.y.eq(y4)
        with m.Switch(self.chk):
            for code, c in enumerate(CHECKS):
                with m.Case(code):
                    if c in _CHECK_BITS:
                        bits = _CHECK_BITS[c]
                        lo, hi = _limits(bits)
                        m.d.comb += chk_ovf.eq(~_fits(y4, bits))
                        with m.If(chk_ovf):
                            m.d.comb += self.y.eq(_bound(y4, lo, hi))
                    elif c == "unit":
                        one = 1 << UNIT_FRAC
                        with m.If(y4 > one):
                            m.d.comb += self.y.eq(one)
                        with m.Elif(y4 < -one):
                            m.d.comb += self.y.eq(-one)
        m.d.comb += self.ovf.eq(ovf2 | chk_ovf)
        return m
