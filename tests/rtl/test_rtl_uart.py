"""UART RX and TX against firmware_model.uart: the bit-level SamplingReceiver and line_levels
on random streams with framing errors, glitches and bit flips (small divisors, so many bytes
fit the simulator's budget), and the byte-level UartRx/UartTx schedule at the paper's 434."""

from __future__ import annotations

import random
from typing import Any

from amaranth import Elaboratable, Module

from firmware_model.rtl.uart import RX_LATENCY, TX_LATENCY, UartRx, UartTx
from firmware_model.uart import SamplingReceiver, UartTiming, frame_bits, line_levels
from firmware_model.uart import UartRx as ModelRx
from firmware_model.uart import UartTx as ModelTx
from tests.rtl.simutil import simulate


def random_line(
    rng: random.Random, div: int, n: int, *, stop_errors: bool, flips: bool
) -> tuple[list[int], list[int], int]:
    """Levels per cycle of ``n`` frames with random idle gaps; returns (levels, the bytes whose
    frames are intact, number of frames sent with a low stop bit).  Idle gaps may hold
    glitches shorter than half a bit; ``flips`` inverts random bit cells anywhere."""
    levels: list[int] = [1] * 5
    intact: list[int] = []
    bad_stops = 0
    for _ in range(n):
        byte = rng.randrange(256)
        bits = list(frame_bits(byte))
        broken = stop_errors and rng.random() < 0.2
        if broken:
            bits[9] = 0
            bad_stops += 1
        else:
            intact.append(byte)
        for b in bits:
            levels.extend([b] * div)
        gap = rng.randint(1 if broken else 0, 3 * div)
        if gap > div and rng.random() < 0.3:  # a glitch, then high for over half a bit
            g = rng.randint(1, div // 2 - 1)
            levels.extend([1] * 2 + [0] * g + [1] * (gap - g - 2))
        else:
            levels.extend([1] * gap)
    levels.extend([1] * (2 * div))
    if flips:
        for _ in range(n // 3):
            at = rng.randrange(len(levels) - div)
            levels[at : at + div] = [1 - v for v in levels[at : at + div]]
    return levels, intact, bad_stops


def changes_of(levels: list[int]) -> list[tuple[int, int]]:
    out, prev = [], 1
    for t, v in enumerate(levels):
        if v != prev:
            out.append((t, v))
            prev = v
    return out


def run_rx(div: int, levels: list[int]) -> tuple[list[tuple[int, int]], int]:
    """(model-time ready cycle, byte) for each ``valid`` and the number of framing errors."""
    dut = UartRx(div)
    got: list[tuple[int, int]] = []
    errors = [0]

    async def bench(ctx: Any) -> None:
        for t, v in enumerate(levels + [1] * (RX_LATENCY + 1)):
            ctx.set(dut.rx, v)
            if ctx.get(dut.valid):
                got.append((t - RX_LATENCY, ctx.get(dut.data)))
            errors[0] += ctx.get(dut.frame_error)
            await ctx.tick()

    simulate(dut, bench)
    return got, errors[0]


def test_rx_framing_errors_and_glitches() -> None:
    div = 13  # odd: the half-bit sample rounds down as the model's does
    levels, intact, bad = random_line(random.Random(1), div, 60, stop_errors=True, flips=False)
    model = SamplingReceiver(UartTiming(div)).decode(changes_of(levels), len(levels))
    got, errors = run_rx(div, levels)
    assert got == model
    assert [b for _, b in got] == intact
    assert errors == bad == 10  # 10 of the 60 frames carry a low stop bit (seed 1)


def test_rx_bit_flips_anywhere() -> None:
    div = 16
    levels, _, _ = random_line(random.Random(2), div, 45, stop_errors=True, flips=True)
    model = SamplingReceiver(UartTiming(div)).decode(changes_of(levels), len(levels))
    got, _ = run_rx(div, levels)
    assert got == model and len(model) == 41  # 41 bytes survive the flips (seed 2)


class Loopback(Elaboratable):
    def __init__(self, div: int) -> None:
        self.tx = UartTx(div)
        self.rx = UartRx(div)

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.tx = self.tx
        m.submodules.rx = self.rx
        m.d.comb += self.rx.rx.eq(self.tx.tx)
        return m


def run_tx(div: int, queued: list[tuple[int, int]], cycles: int) -> tuple[list[int], list[Any]]:
    """Feed bytes queued at given cycles through a FIFO into the TX (looped back to an RX);
    returns the tx level per cycle and the RX's (model-time ready cycle, byte) list."""
    dut = Loopback(div)
    line: list[int] = []
    rx: list[tuple[int, int]] = []

    async def bench(ctx: Any) -> None:
        fifo: list[int] = []
        pending = list(queued)
        for t in range(cycles):
            while pending and pending[0][0] == t:
                fifo.append(pending.pop(0)[1])
            ctx.set(dut.tx.valid, bool(fifo))
            if fifo:
                ctx.set(dut.tx.data, fifo[0])
            line.append(ctx.get(dut.tx.tx))
            if ctx.get(dut.rx.valid):
                rx.append((t - RX_LATENCY, ctx.get(dut.rx.data)))
            if fifo and ctx.get(dut.tx.ready):
                fifo.pop(0)
            await ctx.tick()

    simulate(dut, bench)
    return line, rx


def test_tx_schedule_and_levels_random() -> None:
    div = 11
    rng = random.Random(3)
    queued, t = [], 3
    for _ in range(40):
        t += rng.choice((0, 0, 1, 5 * div, 12 * div))
        queued.append((t, rng.randrange(256)))
    model = ModelTx(UartTiming(div))
    for c, b in queued:
        model.send(bytes([b]), c + TX_LATENCY)
    end = model.busy_until + 3 * div
    line, rx = run_tx(div, queued, end)
    departures = model.pop_departed(end)
    expected = [1] * end
    # line_levels per back-to-back run: start each byte where the model starts it
    for c, b in departures:
        for k, lv in enumerate(frame_bits(b)):
            s = c - 10 * div + k * div
            expected[s : s + div] = [lv] * div
    assert line == expected
    assert [b for _, b in rx] == [b for _, b in queued]


def test_paper_divisor_loopback() -> None:
    """Two bytes back to back at divisor 434 (8 680 cycles): TX departures as UartTx, RX ready
    cycles as UartRx, line levels as line_levels."""
    timing = UartTiming.from_rates(50_000_000, 115_200)
    assert timing.divisor == 434
    data = bytes([0x00, 0xA5])  # random bytes at small divisors: test_tx_schedule_and_levels_random
    line, rx = run_tx(434, [(0, b) for b in data], 2 * 4340 + 20)
    start = TX_LATENCY
    expected_line = [1] * len(line)
    level, prev = 1, 0
    for c, v in line_levels(data, start, timing):
        expected_line[prev:c] = [level] * (c - prev)
        level, prev = v, c
    expected_line[prev:] = [level] * (len(line) - prev)
    assert line == expected_line
    model_rx = ModelRx(timing)
    model_rx.feed(data, start)
    assert rx == model_rx.pop_received(len(line))
    model_tx = ModelTx(timing)
    assert model_tx.send(data, start) == start + 2 * 4340
