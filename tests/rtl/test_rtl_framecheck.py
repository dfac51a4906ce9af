"""FrameChecker against protocol.framing (decode_frame, FrameDecoder), cobs and zlib: for every
delimited chunk of random and damaged streams, the accept/reject decision, the reason and
the decoded header + payload equal the software's."""

from __future__ import annotations

import random
import zlib
from typing import Any

from amaranth import Module, Signal
from amaranth.sim import Simulator
from cobs import cobs

from firmware_model.rtl.framecheck import COBS, CRC, OK, SIZE, FrameChecker, crc32_byte
from protocol import framing
from protocol import messages as m
from protocol.errors import CobsError, CrcError, FrameSizeError
from tests.rtl.simutil import simulate

REASON = {FrameSizeError: SIZE, CobsError: COBS, CrcError: CRC}


def sealed(inner: bytes) -> bytes:
    return bytes(cobs.encode(inner + zlib.crc32(inner).to_bytes(4, "little"))) + b"\x00"


def edge_frames(rng: random.Random) -> list[bytes]:
    """Real messages and the size, COBS and CRC edges, in the order of EDGE_REASONS."""
    batch = m.TrajectoryBatch(7, tuple(m.Point(i, -i, i % 2 == 0) for i in range(16)))
    return [
        framing.encode(m.Hello(host_nonce=0x12345678)),
        framing.encode(batch, 3),
        sealed(bytes(range(1, 255))[:250]),  # 254-byte body, all non-zero: code 0xFF, 255 enc.
        sealed(bytes(range(1, 252))),  # 255-byte body: 256 encoded bytes, over the limit
        sealed(b"\x10\x01\x00"),  # 7-byte body: too short
        bytes(cobs.encode(b"\x01\x02\x03\x04\x05\x06\x07\x08")) + b"\x00",  # bad CRC
        b"\x05\x01\x02\x00",  # COBS code past the end
        bytes(rng.randrange(1, 256) for _ in range(300)) + b"\x00",  # oversize run
    ]


EDGE_REASONS = [OK, OK, OK, SIZE, SIZE, CRC, COBS, SIZE]


def random_stream(rng: random.Random, n: int) -> bytes:
    """``n`` frames: the edge frames and random bodies (zeros included, 0..246 payload bytes),
    each possibly damaged (bit flip, drop, insert, truncation), with idle fill between."""
    frames = edge_frames(rng)
    out = bytearray(b"\x00")
    for _ in range(n):
        if rng.random() < 0.2:
            f = bytearray(rng.choice(frames))
        else:
            size = rng.choice((0, 1, 5, 20, 60, rng.randrange(247)))
            f = bytearray(
                sealed(
                    bytes(rng.randrange(256) if rng.random() < 0.8 else 0 for _ in range(4 + size))
                )
            )
        kind = rng.random()
        if kind < 0.15:
            i = rng.randrange(len(f) - 1)
            f[i] ^= 1 << rng.randrange(8)
        elif kind < 0.25:
            del f[rng.randrange(len(f) - 1)]
        elif kind < 0.3:
            f.insert(rng.randrange(len(f)), rng.randrange(1, 256))
        elif kind < 0.35:
            f = f[: rng.randrange(1, len(f))] + b"\x00"
        out += f
        if rng.random() < 0.2:
            out += b"\x00" * rng.randint(1, 2)
    return bytes(out)


def software(stream: bytes) -> list[tuple[int, bytes]]:
    """(reason, header + payload if accepted) per non-empty chunk, from protocol.framing."""
    out = []
    for chunk in stream.split(b"\x00")[:-1]:
        if not chunk:
            continue
        result = framing.decode_frame(chunk)
        reason = REASON.get(type(result), OK)
        out.append((reason, cobs.decode(chunk)[:-4] if reason == OK else b""))
    decoder = framing.FrameDecoder()
    assert [REASON.get(type(r), OK) for r in decoder.feed(stream)] == [r for r, _ in out]
    return out


def hardware(stream: bytes) -> list[tuple[int, bytes]]:
    dut = FrameChecker()
    out: list[tuple[int, bytes]] = []

    async def bench(ctx: Any) -> None:
        for byte in stream:
            ctx.set(dut.in_valid, 1)
            ctx.set(dut.in_data, byte)
            await ctx.tick()
            ctx.set(dut.in_valid, 0)
            if byte or not ctx.get(dut.done):  # done: the cycle after the delimiter
                continue
            body = bytearray()
            if ctx.get(dut.accept):
                for a in range(ctx.get(dut.body_len)):
                    ctx.set(dut.rd_addr, a)
                    await ctx.tick()
                    body.append(ctx.get(dut.rd_data))
            out.append((ctx.get(dut.error), bytes(body)))

    simulate(dut, bench)
    return out


def test_random_and_damaged_streams() -> None:
    stream = random_stream(random.Random(10), 28)  # 1626 bytes
    expected = software(stream)
    reasons = [r for r, _ in expected]
    assert [reasons.count(k) for k in (OK, SIZE, COBS, CRC)] == [12, 4, 8, 4]  # seed 10
    assert hardware(stream) == expected


def test_edge_frames_back_to_back() -> None:
    stream = b"".join(edge_frames(random.Random(0)))
    expected = software(stream)
    assert [r for r, _ in expected] == EDGE_REASONS
    assert hardware(stream) == expected


def test_crc_step_matches_zlib_exhaustive_bytes() -> None:
    """The unrolled byte step against zlib for all 256 byte values from two registers."""
    mod = Module()
    crc_in, byte_in, crc_out = Signal(32), Signal(8), Signal(32)
    mod.d.comb += crc_out.eq(crc32_byte(mod, crc_in, byte_in))
    sim = Simulator(mod)
    bad: list[tuple[int, int]] = []

    async def bench(ctx: Any) -> None:
        for init in (0xFFFFFFFF, 0x1234ABCD):
            for b in range(256):
                ctx.set(crc_in, init)
                ctx.set(byte_in, b)
                # zlib's running value v is the register ~v
                if ctx.get(crc_out) ^ 0xFFFFFFFF != zlib.crc32(bytes([b]), init ^ 0xFFFFFFFF):
                    bad.append((init, b))

    sim.add_testbench(bench)
    sim.run()
    assert bad == []
