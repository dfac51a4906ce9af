"""Timing on the 50 MHz cycle count: PID and trajectory ticks, run_until chunking, UART 8N1."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from firmware_model.device import TICK_FIELDS, DeviceCore
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.uart import (
    SamplingReceiver,
    UartRx,
    UartTiming,
    UartTx,
    frame_bits,
    line_levels,
)

TS = DEFAULT_PROFILE.ts_cycles
TC = DEFAULT_PROFILE.tc_cycles
CYCLE = TICK_FIELDS.index("cycle")
PTS = [(i * 700, (i % 3) * 300, i % 5 != 4) for i in range(30)]


def test_pid_and_trajectory_ticks_land_on_exact_cycles() -> None:
    core = DeviceCore(record=True)
    core.push_points(0, PTS, True)
    assert core.next_tick_cycle() == 50_000 and core.next_traj_tick_cycle() == 1_000_000
    core.run_until(49_999)
    assert len(core.true_path()[0]) == 0  # no PID tick before cycle 50 000
    core.run_until(50_000)
    assert core.next_tick_cycle() == 100_000
    core.run_until(999_999)
    assert len(core.tick_records()) == 0
    core.run_until(3_000_000)
    cycles, _ = core.true_path()
    # One pen sample per PID tick, taken at the tick: 50 000 k for k = 1, 2, ...
    assert np.array_equal(cycles, 50_000 * np.arange(1, len(cycles) + 1))
    assert cycles[-1] == 3_000_000  # the tick at 3 000 000 has run
    rows = core.tick_records()
    assert rows[:, CYCLE].tolist() == [1_000_000, 2_000_000, 3_000_000]


@given(st.lists(st.integers(1, 3 * TC), min_size=1, max_size=12))
def test_run_until_in_any_chunks_is_identical(steps: list[int]) -> None:
    whole = DeviceCore(record=True)
    chunked = DeviceCore(record=True)
    for core in (whole, chunked):
        core.push_points(0, PTS, True)
    end = sum(steps)
    whole.run_until(end)
    t = 0
    for s in steps:
        t += s
        chunked.run_until(t)
    assert np.array_equal(whole.tick_records(), chunked.tick_records(), equal_nan=True)
    assert np.array_equal(whole.true_path()[1], chunked.true_path()[1])
    assert whole.status() == chunked.status()


def test_uart_divisor_and_frame() -> None:
    t = UartTiming.from_rates(50_000_000, 115_200)
    assert t.divisor == 434 and t.frame_cycles == 4340
    assert t.rx_ready_offset == 217 + 9 * 434
    assert frame_bits(0xA5) == (0, 1, 0, 1, 0, 0, 1, 0, 1, 1)


def test_uart_tx_back_to_back_departures() -> None:
    t = UartTiming(434)
    tx = UartTx(t)
    assert tx.send(b"abc", 1000) == 1000 + 3 * 4340
    assert tx.send(b"d", 2000) == 1000 + 4 * 4340  # queued behind the line
    assert tx.pop_departed(1000 + 4340 - 1) == []
    assert tx.pop_departed(1000 + 2 * 4340) == [(5340, ord("a")), (9680, ord("b"))]
    assert tx.next_cycle() == 1000 + 3 * 4340
    later = tx.send(b"e", 10**6)  # line idle again: starts at once
    assert later == 10**6 + 4340


@given(st.binary(min_size=1, max_size=20), st.integers(0, 10**7), st.integers(16, 2000))
def test_uart_rx_matches_a_bit_level_receiver(data: bytes, start: int, divisor: int) -> None:
    t = UartTiming(divisor)
    rx = UartRx(t)
    rx.feed(data, start)
    expected = rx.pop_received(start + len(data) * t.frame_cycles)
    changes = line_levels(data, start, t)
    decoded = SamplingReceiver(t).decode(changes, start + len(data) * t.frame_cycles)
    assert decoded == expected
    assert [c for c, _ in expected] == [
        start + k * t.frame_cycles + t.rx_ready_offset for k in range(len(data))
    ]
    assert bytes(b for _, b in expected) == data
