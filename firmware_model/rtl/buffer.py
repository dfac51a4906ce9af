"""Trajectory buffer: the FIFO of points of :class:`firmware_model.buffer.TrajectoryBuffer`.

Points (x, y as POS s32, pen bit) live in one block RAM of ``depth`` words (the capacity, a
power of two; 256 in the paper profile).  Operations, at most one of each per cycle:

* ``push`` (``push_index``, point): appended iff ``push_index == next_index`` and a slot is
  free (a pop in the same cycle frees one: the model's tick runs before a command of the same
  cycle); ``push_taken`` says so in that cycle.  The soft CPU pushes a TRAJECTORY_BATCH point
  by point, so a repeated or overlapping batch is harmless and one beyond a gap is ignored.
* ``mark``, ``mark_index``: the end-of-job rule, issued after a batch's pushes with the index
  of its last point (``first_index - 1`` for an empty batch, modulo 2^32): kept iff
  ``mark_index + 1 == next_index``.
* ``pop``: takes the head if not ``empty``; one cycle later ``pop_ok`` pulses with
  ``pop_index`` and the point (the RAM's read latency).
* ``clear`` (new job: empty, ``next_index`` 0, no end mark) and ``flush`` (ESTOP: empty,
  indices kept) win over pushes and marks of their cycle; a pop of their cycle still
  delivers the head (it acts first, as the model's tick before a command).

``job_complete`` is the model's: the end mark is set and the FIFO is empty (the mark always
names an index below ``next_index``).  ``next_index`` and the indices are u32, as the wire's.
"""

from __future__ import annotations

from amaranth import Cat, Elaboratable, Module, Signal, signed
from amaranth.lib.memory import Memory

from firmware_model.qformats import POS

INDEX_BITS = 32


class TrajectoryBuffer(Elaboratable):
    """FIFO of (x, y, pen) with the model's idempotent append and end-of-job mark."""

    def __init__(self, depth: int = 256) -> None:
        if depth < 2 or depth & (depth - 1):
            raise ValueError("depth must be a power of two >= 2")
        self.depth = depth
        pos = signed(POS.bits)
        self.push = Signal()
        self.push_index = Signal(INDEX_BITS)
        self.push_x = Signal(pos)
        self.push_y = Signal(pos)
        self.push_pen = Signal()
        self.push_taken = Signal()
        self.mark = Signal()
        self.mark_index = Signal(INDEX_BITS)
        self.pop = Signal()
        self.pop_ok = Signal()
        self.pop_index = Signal(INDEX_BITS)
        self.pop_x = Signal(pos)
        self.pop_y = Signal(pos)
        self.pop_pen = Signal()
        self.clear = Signal()
        self.flush = Signal()
        self.level = Signal(range(depth + 1))
        self.free_slots = Signal(range(depth + 1))
        self.next_index = Signal(INDEX_BITS)
        self.empty = Signal()
        self.end_valid = Signal()
        self.end_index = Signal(INDEX_BITS)
        self.job_complete = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        width = 2 * POS.bits + 1
        m.submodules.mem = mem = Memory(shape=width, depth=self.depth, init=[])
        wr = mem.write_port()
        rd = mem.read_port()
        abits = (self.depth - 1).bit_length()
        head = Signal(abits)
        m.d.comb += [
            self.empty.eq(self.level == 0),
            self.free_slots.eq(self.depth - self.level),
            self.job_complete.eq(self.end_valid & self.empty),
        ]
        popping = Signal()
        m.d.comb += [
            popping.eq(self.pop & ~self.empty),
            self.push_taken.eq(
                self.push
                & (self.push_index == self.next_index)
                & ((self.level != self.depth) | popping)
            ),
            wr.addr.eq(head + self.level),
            wr.data.eq(Cat(self.push_x, self.push_y, self.push_pen)),
            wr.en.eq(self.push_taken & ~self.clear & ~self.flush),
            rd.addr.eq(head),
        ]
        m.d.sync += self.pop_ok.eq(popping)  # a pop acts before a clear or flush
        m.d.comb += [
            self.pop_x.eq(rd.data[: POS.bits]),
            self.pop_y.eq(rd.data[POS.bits : 2 * POS.bits]),
            self.pop_pen.eq(rd.data[-1]),
        ]
        with m.If(popping):
            m.d.sync += [self.pop_index.eq(self.next_index - self.level), head.eq(head + 1)]
        m.d.sync += self.level.eq(self.level + self.push_taken - popping)
        with m.If(self.push_taken):
            m.d.sync += self.next_index.eq(self.next_index + 1)
        mark_ok = (self.mark_index + 1)[:INDEX_BITS] == self.next_index
        with m.If(self.mark & mark_ok):
            m.d.sync += [self.end_valid.eq(1), self.end_index.eq(self.mark_index)]
        with m.If(self.flush):
            m.d.sync += [self.level.eq(0), head.eq(0)]
        with m.If(self.clear):
            m.d.sync += [
                self.level.eq(0),
                head.eq(0),
                self.next_index.eq(0),
                self.end_valid.eq(0),
            ]
        return m
