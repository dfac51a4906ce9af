"""Streaming frame checker: COBS decode, CRC-32 and the size rules of docs/PROTOCOL.md §2.

Bytes arrive on ``in_valid``/``in_data`` (at most one per cycle; the UART gives one per 4340).
Between two 0x00 delimiters the checker COBS-decodes on the fly into a 256-byte receive
buffer, runs the CRC-32 (zlib's: reflected 0xEDB88320, init and final XOR 0xFFFFFFFF) over
every decoded byte, and at the delimiter decides, in the order of ``protocol.framing``'s
``decode_frame``:

1. nothing collected: idle fill, no verdict;
2. more than 255 encoded bytes: size error (decoding stops at the 255th byte, so memory is
   bounded; the rest of the run is only counted);
3. a COBS length code pointing past the delimiter: COBS error;
4. a body shorter than 8 bytes: size error;
5. CRC mismatch: CRC error.  The check uses the CRC-32 residue: the register after header,
   payload *and* the little-endian trailer equals 0xDEBB20E3 (zlib value 0x2144DF1C) exactly
   when the trailer is the CRC of what precedes it.

One cycle after the delimiter ``done`` pulses with ``accept``, ``error`` (:data:`OK`,
:data:`SIZE`, :data:`COBS`, :data:`CRC`) and ``body_len`` (header + payload bytes, trailer
excluded); the accepted bytes sit at addresses 0 .. body_len - 1 of the buffer, read through
``rd_addr``/``rd_data`` (one cycle of read latency) until the next frame's bytes arrive.  The
header fields, version, type and payload are left to the soft CPU, which builds replies.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, Value, unsigned
from amaranth.lib.memory import Memory

OK = 0
SIZE = 1
COBS = 2
CRC = 3
MAX_ENCODED = 255
MIN_BODY = 8
CRC_POLY = 0xEDB88320
#: CRC register (before the final XOR) after a body followed by its own CRC trailer.
CRC_RESIDUE = 0xDEBB20E3


def crc32_byte(m: Module, crc: Value, byte: Value) -> Signal:
    """The reflected CRC-32 register after one more byte (eight bit steps, unrolled, one
    net per step so the expression stays linear in size)."""
    c = Signal(32)
    m.d.comb += c.eq(crc ^ byte)
    for k in range(8):
        nxt = Signal(32, name=f"crc_step{k}")
        m.d.comb += nxt.eq((c >> 1) ^ Mux(c[0], CRC_POLY, 0))
        c = nxt
    return c


class FrameChecker(Elaboratable):
    """Byte stream in; verdict strobe and a read port on the decoded body out."""

    def __init__(self) -> None:
        self.in_valid = Signal()
        self.in_data = Signal(8)
        self.done = Signal()
        self.accept = Signal()
        self.error = Signal(2)
        self.body_len = Signal(8)
        self.rd_addr = Signal(8)
        self.rd_data = Signal(8)

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.mem = mem = Memory(shape=unsigned(8), depth=256, init=[])
        wr = mem.write_port()
        rd = mem.read_port()
        m.d.comb += [rd.addr.eq(self.rd_addr), self.rd_data.eq(rd.data)]

        enc = Signal(range(MAX_ENCODED + 2))  # encoded bytes so far, saturating at 256
        left = Signal(8)  # bytes still due in the present COBS block
        zero = Signal()  # the present block ends with an implied 0x00
        dec = Signal(8)  # decoded bytes written
        crc = Signal(32, init=0xFFFFFFFF)

        emit = Signal()
        emit_byte = Signal(8)
        m.d.comb += [wr.addr.eq(dec), wr.data.eq(emit_byte), wr.en.eq(emit)]
        with m.If(emit):
            m.d.sync += [dec.eq(dec + 1), crc.eq(crc32_byte(m, crc, emit_byte))]

        m.d.sync += self.done.eq(0)
        with m.If(self.in_valid & (self.in_data == 0)):
            with m.If(enc != 0):
                error = Mux(
                    enc > MAX_ENCODED,
                    SIZE,
                    Mux(
                        left != 0, COBS, Mux(dec < MIN_BODY, SIZE, Mux(crc != CRC_RESIDUE, CRC, OK))
                    ),
                )
                m.d.sync += [
                    self.done.eq(1),
                    self.error.eq(error),
                    self.accept.eq(error == OK),
                    self.body_len.eq(dec - 4),
                ]
            m.d.sync += [enc.eq(0), left.eq(0), zero.eq(0), dec.eq(0), crc.eq(crc.init)]
        with m.Elif(self.in_valid):
            with m.If(enc <= MAX_ENCODED):
                m.d.sync += enc.eq(enc + 1)
            in_range = enc < MAX_ENCODED
            with m.If(left == 0):  # a code byte: close the previous block, open the next
                m.d.comb += [emit.eq(in_range & zero & (enc != 0)), emit_byte.eq(0)]
                m.d.sync += [left.eq(self.in_data - 1), zero.eq(self.in_data != 0xFF)]
            with m.Else():
                m.d.comb += [emit.eq(in_range), emit_byte.eq(self.in_data)]
                m.d.sync += left.eq(left - 1)
        return m
