"""The trajectory unit's micro-sequencer: program counter, micro-op phase and the program ROM.

On ``start`` (while idle) it runs the micro-program of :mod:`firmware_model.rtl.traj_ucode`
from word 0: each word is held for :func:`~firmware_model.rtl.traj_ucode.op_cycles` cycles
(``phase`` counts them, ``last`` marks the write-back cycle), then the next word follows; at
END ``busy`` falls and ``done`` rises (and stays until the next ``start``).  The schedule is
static: :data:`~firmware_model.rtl.traj_ucode.TOTAL_CYCLES` cycles from the strobe to ``done``.

For 50 MHz the current word (``fields``) and ``last`` are registers: the next word is read
from the ROM at ``pc + 1`` and loaded with the last cycle of the current one, and ``last`` is
set one cycle ahead (every micro-op but END takes at least two cycles).
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Signal
from amaranth.lib.memory import Memory

from firmware_model.rtl.traj_ucode import FIELDS, WORD_BITS, WORDS, Op, op_cycles

#: Widest micro-op, in cycles (sizes the phase counter).
_MAX_CYCLES = max(op_cycles(op) for op in Op)
assert all(op_cycles(op) >= 2 for op in Op if op != Op.END)


class Sequencer(Elaboratable):
    """Fetch and time the micro-ops; ``fields[name]`` are the current word's fields."""

    def __init__(self) -> None:
        self.start = Signal()
        self.busy = Signal()
        self.done = Signal()
        self.pc = Signal(range(len(WORDS)))
        self.phase = Signal(range(_MAX_CYCLES))
        self.last = Signal()
        self.word = Signal(WORD_BITS)
        self.fields = {name: Signal(bits, name=f"uop_{name}") for name, bits in FIELDS}

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.rom = rom = Memory(shape=WORD_BITS, depth=len(WORDS), init=WORDS)
        port = rom.read_port(domain="comb")
        m.d.comb += port.addr.eq(self.pc + 1)
        shift = 0
        for name, bits in FIELDS:
            m.d.comb += self.fields[name].eq(self.word[shift : shift + bits])
            shift += bits
        op = self.fields["op"]
        length = Signal(range(_MAX_CYCLES + 1))
        with m.Switch(op):
            for o in Op:
                with m.Case(int(o)):
                    m.d.comb += length.eq(op_cycles(o))
        with m.If(~self.busy), m.If(self.start):
            m.d.sync += [
                self.busy.eq(1),
                self.done.eq(0),
                self.pc.eq(0),
                self.phase.eq(0),
                self.word.eq(WORDS[0]),
                self.last.eq(0),
            ]
        with m.Elif(op == Op.END):
            m.d.sync += [self.busy.eq(0), self.done.eq(1), self.last.eq(0)]
        with m.Elif(self.last):
            m.d.sync += [
                self.pc.eq(self.pc + 1),
                self.phase.eq(0),
                self.word.eq(port.data),
                self.last.eq(0),
            ]
        with m.Else():
            m.d.sync += [self.phase.eq(self.phase + 1), self.last.eq(self.phase == length - 2)]
        return m
