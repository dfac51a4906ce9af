"""Quadrature decoder and 32-bit up/down counter per wheel, with a snapshot at each Ts strobe.

The encoder's A and B lines pass a two-flop synchroniser, then each change of the Gray-coded
phase (00 → 01 → 11 → 10 → 00 forwards) counts ±1 (4x decoding).  A jump of two phases in
one cycle (both lines changed: an edge was missed) does not count and raises the sticky
``missed`` flag.  ``count`` is the model's COUNT register (s32, wraps like
:func:`firmware_model.plant.encoder`); at a ``ts`` strobe ``snapshot`` takes ``count`` so the
PID reads all samples of one tick at one instant.

Latency: a phase change on the pins during cycle t is in ``count`` from cycle
t + :data:`QUAD_LATENCY` (two synchroniser flops and the counter register).  ``preset`` loads
``preset_value`` into the counter (bring-up and tests; it overrides a count in that cycle).
"""

from __future__ import annotations

from amaranth import Cat, Elaboratable, Module, Signal, signed
from amaranth.lib.cdc import FFSynchronizer

from firmware_model.qformats import COUNT_BITS

#: Cycles from a pin change to the counter.
QUAD_LATENCY = 3


def gray_phase(count: int) -> tuple[int, int]:
    """The (A, B) levels of an encoder whose counter reads ``count`` (phase count mod 4)."""
    return ((0, 0), (0, 1), (1, 1), (1, 0))[count % 4]


class QuadratureCounter(Elaboratable):
    """One wheel: pins ``a``, ``b`` in; ``count``, ``snapshot`` and ``missed`` out."""

    def __init__(self) -> None:
        self.a = Signal()
        self.b = Signal()
        self.ts = Signal()
        self.preset = Signal()
        self.preset_value = Signal(signed(COUNT_BITS))
        self.count = Signal(signed(COUNT_BITS))
        self.snapshot = Signal(signed(COUNT_BITS))
        self.missed = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        a_s = Signal()
        b_s = Signal()
        m.submodules.sync_a = FFSynchronizer(self.a, a_s)
        m.submodules.sync_b = FFSynchronizer(self.b, b_s)
        # phase = 2a + (a xor b): 00 → 0, 01 → 1, 11 → 2, 10 → 3
        phase = Signal(2)
        m.d.comb += phase.eq(Cat(a_s ^ b_s, a_s))
        prev = Signal(2)
        m.d.sync += prev.eq(phase)
        step = Signal(2)
        m.d.comb += step.eq(phase - prev)
        with m.If(self.preset):
            m.d.sync += self.count.eq(self.preset_value)
        with m.Elif(step == 1):
            m.d.sync += self.count.eq(self.count + 1)
        with m.Elif(step == 3):
            m.d.sync += self.count.eq(self.count - 1)
        with m.Elif(step == 2):
            m.d.sync += self.missed.eq(1)
        with m.If(self.ts):
            m.d.sync += self.snapshot.eq(self.count)
        return m
