"""The trajectory unit's lookup ROMs: the sine and arcsine tables of firmware_model.luts.

Each ROM has two synchronous read ports (data one cycle after the address), so one read gives
a table word and its successor for the linear interpolation (docs/FIXED_POINT.md, "Lookup
tables").  The words are the model's own tables, the same that tools/export_luts.py writes
as ``$readmemh`` files; tests/rtl/test_traj_rom.py checks every word of both.
"""

from __future__ import annotations

from collections.abc import Sequence

from amaranth import Elaboratable, Module, Signal, signed
from amaranth.lib.memory import Memory

from firmware_model.luts import asin_table, sin_table
from firmware_model.qformats import DANGLE, TRIG


class DualPortRom(Elaboratable):
    """A ROM of signed ``width``-bit words with two synchronous read ports ``a`` and ``b``."""

    def __init__(self, words: Sequence[int], width: int) -> None:
        self.words = [int(w) for w in words]
        self.width = width
        abits = max(1, (len(self.words) - 1).bit_length())
        self.addr_a = Signal(abits)
        self.addr_b = Signal(abits)
        self.data_a = Signal(signed(width))
        self.data_b = Signal(signed(width))
        self.mem = Memory(shape=signed(width), depth=len(self.words), init=self.words)

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.mem = mem = self.mem
        for addr, data in ((self.addr_a, self.data_a), (self.addr_b, self.data_b)):
            port = mem.read_port()
            m.d.comb += [port.addr.eq(addr), data.eq(port.data)]
        return m


def sine_rom() -> DualPortRom:
    """4096 TRIG (s22) words, one full turn."""
    return DualPortRom(sin_table().tolist(), TRIG.bits)


def asin_rom() -> DualPortRom:
    """1025 DANGLE (s32) words, asin(i / 1024)."""
    return DualPortRom(asin_table().tolist(), DANGLE.bits)
