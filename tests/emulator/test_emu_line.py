"""The serial line model and its fault injector: byte times, FIFO order, seeded faults."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_model.emulator.faults import FaultInjector, FaultSpec
from firmware_model.emulator.line import SerialLine
from protocol.errors import ConfigError

B = 4340  # a byte time at 50 MHz / 434 / 10 bits, used only as a number here
CLOCK = 50_000_000


def test_clean_line_delivers_one_byte_per_byte_time() -> None:
    line = SerialLine(B)
    line.send(b"abc", 1000)
    line.send(b"de", 1000)  # written while the sender is still busy: queued behind
    cycles, data = line.pop_until(10**9)
    assert data == b"abcde"
    assert cycles.tolist() == [1000 + B * k for k in range(1, 6)]
    assert line.pending() == 0 and line.next_arrival() is None


def test_pop_until_is_inclusive_and_resumable() -> None:
    line = SerialLine(B)
    line.send(bytes(range(10)), 0)
    c1, d1 = line.pop_until(3 * B)
    assert d1 == bytes(range(3)) and c1[-1] == 3 * B
    assert line.next_arrival() == 4 * B and line.last_arrival() == 10 * B
    c2, d2 = line.pop_until(3 * B)
    assert d2 == b"" and len(c2) == 0
    _, d3 = line.pop_until(100 * B)
    assert d3 == bytes(range(3, 10))


def test_fault_spec_parsing() -> None:
    spec = FaultSpec.parse("flip=0.01,drop=0.005,dup=0.001,delay=3")
    assert (spec.drop, spec.flip, spec.dup, spec.delay) == (0.005, 0.01, 0.001, 3.0)
    assert FaultSpec.parse(str(spec)) == spec
    assert not FaultSpec.parse("none").active
    for bad in ("flip", "flip=2", "loss=0.1", "drop=x", "drop=0.1,drop=0.2", "delay=-1"):
        with pytest.raises(ConfigError):
            FaultSpec.parse(bad)


@given(
    st.binary(min_size=1, max_size=600),
    st.lists(st.integers(1, 50), min_size=1, max_size=20),
    st.integers(0, 2**32),
)
def test_fault_pattern_does_not_depend_on_chunking(data: bytes, cuts: list[int], seed: int) -> None:
    spec = FaultSpec(drop=0.05, flip=0.05, dup=0.05, delay=2.0)

    def run(chunks: list[bytes]) -> tuple[bytes, list[int]]:
        line = SerialLine(B, FaultInjector(spec, seed, "host_to_device", CLOCK))
        for ch in chunks:
            line.send(ch, 0)
        c, d = line.pop_until(1 << 60)
        return d, c.tolist()

    pieces, i = [], 0
    for n in cuts:
        pieces.append(data[i : i + n])
        i += n
    pieces.append(data[i:])
    assert run([data]) == run([p for p in pieces if p])


@given(st.binary(min_size=1, max_size=400), st.integers(0, 2**32))
def test_faulty_line_stays_fifo_and_paced(data: bytes, seed: int) -> None:
    spec = FaultSpec(drop=0.1, flip=0.1, dup=0.1, delay=5.0)
    line = SerialLine(B, FaultInjector(spec, seed, "device_to_host", CLOCK))
    line.send(data, 777)
    cycles, out = line.pop_until(1 << 60)
    assert np.all(np.diff(cycles) >= B)  # the receiving UART needs a byte time per byte
    assert len(cycles) == 0 or cycles[0] >= 777 + B
    c = line.faults.counts if line.faults else None
    assert c is not None and len(out) == len(data) - c.dropped + c.duplicated


def test_fault_rates_match_their_probabilities() -> None:
    spec = FaultSpec(drop=0.005, flip=0.01, dup=0.001)
    inj = FaultInjector(spec, 7, "host_to_device", CLOCK)
    n = 400_000
    inj.apply(bytes(n))
    c = inj.counts
    for got, p in ((c.dropped, spec.drop), (c.flipped, spec.flip * (1 - spec.drop))):
        assert abs(got - p * n) < 5 * np.sqrt(p * n)
    assert abs(c.duplicated - spec.dup * (1 - spec.drop) * n) < 5 * np.sqrt(spec.dup * n)


def test_directions_and_seeds_give_different_faults() -> None:
    spec = FaultSpec(flip=0.2)
    outs = {
        (seed, d): FaultInjector(spec, seed, d, CLOCK).apply(bytes(200))[0]
        for seed in (1, 2)
        for d in ("host_to_device", "device_to_host")
    }
    assert len(set(outs.values())) == 4
    again = FaultInjector(spec, 1, "host_to_device", CLOCK).apply(bytes(200))[0]
    assert again == outs[(1, "host_to_device")]


def test_flip_changes_exactly_one_bit() -> None:
    inj = FaultInjector(FaultSpec(flip=1.0), 3, "host_to_device", CLOCK)
    data = bytes(range(256))
    out, _, _ = inj.apply(data)
    diff = np.bitwise_xor(np.frombuffer(out, np.uint8), np.frombuffer(data, np.uint8))
    assert all(bin(int(x)).count("1") == 1 for x in diff)


def test_clear_loses_what_is_in_flight() -> None:
    line = SerialLine(B)
    line.send(b"hello", 0)
    line.pop_until(2 * B)
    assert line.clear() == 3
    assert line.pop_until(1 << 60)[1] == b""
