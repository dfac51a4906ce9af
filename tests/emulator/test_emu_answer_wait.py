"""At --speed max virtual time stops for the host's answer before the device would miss it.

A device whose frames go unacknowledged retransmits them after ``rto_us`` and, to a 1.1
host, skips an unsolicited STATUS when its send window is full.  Both happened in a clean
run before the runner waited for the host's answer (83 retransmissions in a 60 s zigzag over
the pty): the host's ACKs arrived whole answer-periods of virtual time late.  Oracles: a
clean link with a host that answers in time needs no retransmission, and every 100 ms
boundary of virtual time carries one STATUS; a host that never answers is waited for once,
then not.  A 1.2 host gets its periodic STATUS unsequenced, so a drawing device owes it no
answer and virtual time does not wait for it.
"""

from __future__ import annotations

import pytest

from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.runner import ANSWER_WAIT_S, Runner
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.emulator.wallsim import run_two_clocks
from protocol.events import LinkConfig

from .fakecore import FakeCore
from .helpers import zigzag

STATUS_PERIOD = 5_000_000  # 10 Hz
TS = 50_000  # STATUS is taken 1 Ts before each period boundary


def _device() -> EmulatedDevice:
    return EmulatedDevice(DeviceConfig(), core=FakeCore(capacity=256))


V1_1 = (1, 1)


def test_a_prompt_host_gets_every_status_and_only_the_job_start_is_retransmitted() -> None:
    pts = zigzag(20)  # about 13 s of drawing
    clean = cosimulate(_device(), ScriptedHost(pts, version=V1_1), speed=None)
    run = run_two_clocks(_device(), ScriptedHost(pts, version=V1_1), rate=200.0)
    dev, stats = run.device, run.runner.stats
    assert run.finished and [e["kind"] for e in dev.event_log] == ["done"]
    # measured 2 (main: 0 here, 15 at rate=1000 with 5 STATUS skipped), both at the job's
    # start, where the host's first batches (576 bytes) were on the line ahead of its ACK
    assert dev.link.stats.retransmits == 2
    assert dev.counters.status_sent == (dev.now + TS) // STATUS_PERIOD
    assert stats.answer_timeouts == 0 and stats.answer_waits > 0
    assert dev.core.ink_digest() == clean.device.core.ink_digest()
    virtual_s = dev.now / dev.timing.clock_hz
    # measured 10.2 polls of the host per virtual second, half of them waits for its answer
    # (main: 23.3, when every device frame ended a run)
    assert stats.steps / virtual_s < 12.0, (stats.steps, virtual_s)


def test_a_1_2_host_gets_every_status_unsequenced_and_is_never_waited_for() -> None:
    pts = zigzag(20)
    clean = cosimulate(_device(), ScriptedHost(pts), speed=None)
    run = run_two_clocks(_device(), ScriptedHost(pts), rate=1000.0)
    dev, stats = run.device, run.runner.stats
    assert run.finished and [e["kind"] for e in dev.event_log] == ["done"]
    assert dev.counters.status_sent == (dev.now + TS) // STATUS_PERIOD  # measured 306
    assert dev.link.stats.retransmits == 0
    assert stats.answer_waits == 0 and stats.answer_timeouts == 0
    assert dev.core.ink_digest() == clean.device.core.ink_digest()
    virtual_s = dev.now / dev.timing.clock_hz
    # measured 2.74 polls per virtual second (1.1 host: 10.2): the 50-tick slices, plus a
    # few at the job's start and end
    assert stats.steps / virtual_s < 3.2, (stats.steps, virtual_s)


class _Deaf:
    """A host that sent a job and then never reads or writes again."""

    def __init__(self, first: bytes) -> None:
        self.t = 0.0
        self.first = first
        self.written = 0

    def now(self) -> float:
        return self.t

    def read(self) -> bytes:
        out, self.first = self.first, b""
        return out

    def write(self, data: bytes) -> None:
        self.written += len(data)

    def wait(self, timeout: float) -> None:
        self.t += timeout


def test_a_host_that_never_answers_is_waited_for_once() -> None:
    dev = _device()
    host = ScriptedHost(zigzag(20), version=V1_1)
    # hand-shake and the first batches through an instant co-simulation of 0.2 s
    cosimulate(dev, host, speed=None, max_cycles=10_000_000, until_done=False)
    assert dev.busy()
    ep = _Deaf(host.output())
    runner = Runner(dev, ep, speed=None, hold=HoldPolicy(enabled=False))
    for _ in range(200):
        runner.step()
    stats = runner.stats
    assert stats.answer_timeouts == 1
    assert ep.t >= ANSWER_WAIT_S and ep.t < 2 * ANSWER_WAIT_S  # one wait, not one per RTO
    assert dev.link.stats.retransmits > 0  # then the device runs on as hardware would


def test_a_1_2_host_with_nothing_to_send_feeds_the_watchdog_by_answering_telemetry() -> None:
    """The host's wall-clock keepalive (here every 5 s) is far too rare for the device's 1 s
    watchdog once every point is sent; its ACK answers to telemetry (every 667 ms at 1.5 Hz)
    keep the watchdog fed.  Without telemetry the same host trips it."""
    kinds = {}
    for hz in (1.5, 0.0):
        dev = EmulatedDevice(DeviceConfig(status_hz=hz), core=FakeCore(capacity=256))
        host = ScriptedHost(
            zigzag(12), config=LinkConfig(ack_interval_us=5_000_000), ask_report=False
        )
        cosimulate(
            dev, host, speed=None, hold=HoldPolicy(enabled=False), max_cycles=30 * 50_000_000
        )
        kinds[hz] = [e["kind"] for e in dev.event_log]
    assert kinds == {1.5: ["done"], 0.0: ["watchdog"]}


def test_an_answer_split_across_two_reads_is_waited_for_whole(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every host write reaches the emulator in two reads 2 ms apart, its first byte first.
    That byte is no frame: counted as the host's answer, it made the runner give up waiting
    once it had arrived and run on into the retransmission; and a valid frame that did not
    move the deadline (the answer to the frame before, arriving late) was taken for it.
    Measured: 26 retransmissions and 231 of 305 STATUS sent before (unsplit: 2 and all);
    17 with only a frame's end counting, 38 with only the second rule; 5 and 289 now."""
    from firmware_model.emulator import wallsim

    made: list[bool] = []

    class _SplitFirstPipe(wallsim._Pipe):
        def __init__(self) -> None:
            super().__init__()
            self.split = not made  # the first pipe run_two_clocks makes is host-to-emulator
            made.append(True)

        def put(self, t: float, data: bytes) -> None:
            if self.split and len(data) > 1:
                super().put(t, data[:1])
                super().put(t + 0.002, data[1:])
            else:
                super().put(t, data)

    monkeypatch.setattr(wallsim, "_Pipe", _SplitFirstPipe)
    pts = zigzag(20)
    run = run_two_clocks(_device(), ScriptedHost(pts, version=V1_1), rate=200.0)
    dev = run.device
    assert run.finished and [e["kind"] for e in dev.event_log] == ["done"]
    assert dev.link.stats.retransmits <= 10, dev.link.stats.retransmits
    assert dev.counters.status_sent >= 0.9 * (dev.now + TS) // STATUS_PERIOD


def test_an_answer_damaged_on_its_way_is_not_waited_for() -> None:
    """A 1.1 host (instant) whose every 4th write from the 5th on has a bit flipped in its
    first frame: the device sees a frame error and no valid frame, so the answer was lost
    and virtual time runs on to the retransmission at once.  Measured: no answer wait; 4
    timeouts of 50 ms if the hand-over's frame count is not kept (waiting for an answer
    that will not come)."""
    from firmware_model.emulator.cosim import SimulatedHost

    class _Garbling(SimulatedHost):
        writes = 0

        def read(self) -> bytes:
            out = super().read()
            if out:
                self.writes += 1
                if self.writes >= 5 and self.writes % 4 == 0:
                    k = 0 if out[0] > 1 else 1
                    out = out[:k] + bytes([out[k] ^ 0x40 if k else out[k] ^ 0x01]) + out[k + 1 :]
            return out

    dev = _device()
    host = ScriptedHost(zigzag(6), version=V1_1)
    runner = Runner(dev, _Garbling(host), speed=None, hold=HoldPolicy())
    for _ in range(20_000):
        if host.done:
            break
        runner.step()
    assert host.done and dev.link.stats.frame_errors > 0  # measured 12
    assert runner.stats.answer_timeouts == 0 and runner.stats.answer_waits == 0
