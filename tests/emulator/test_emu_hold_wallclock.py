"""The hold rule against a host on its own wall clock (two simulated processes, no pty).

Regression for the stall behind the CI failure of
test_emu_pty.py::test_record_then_omnipen_replay_is_bit_identical: on a faulty line, a go-back-N
retransmission at the start of a job (2 points buffered) took more line time than was left
before the underrun deadline; the emulator then waited the whole grace period for bytes that
were already on the line while the host kept retransmitting behind them.
"""

from __future__ import annotations

from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.runner import Runner
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.emulator.wallsim import run_two_clocks

from .fakecore import FakeCore
from .helpers import square, zigzag

NOISY = FaultSpec(flip=0.01, drop=0.005, dup=0.001)


def _device(faults: FaultSpec | None = None, seed: int = 0) -> EmulatedDevice:
    return EmulatedDevice(DeviceConfig(), faults=faults, seed=seed, core=FakeCore(capacity=256))


def test_noisy_line_slow_emulator_never_waits_for_bytes_already_sent() -> None:
    # Fault seed 0, an emulator computing 2x real time: before the fix the grace expired 7
    # times, the device underran 4 times and 28 of 203 points were acknowledged in 40 s.
    clean = cosimulate(_device(), ScriptedHost(square(20.0)), speed=None)
    run = run_two_clocks(_device(NOISY, seed=0), ScriptedHost(square(20.0), batch=2), rate=2.0)
    gate = run.runner.gate
    assert run.finished and gate.expired == 0, (run.wall_s, gate.expired, run.host.describe())
    assert [e["kind"] for e in run.device.event_log] == ["done"]
    assert run.device.link.stats.crc_errors > 0 and run.host.link.stats.retransmits > 0
    assert run.device.core.ink_digest() == clean.device.core.ink_digest()
    assert run.wall_s < 40  # measured 20.2 s of simulated wall time (the host's 200 ms RTOs)


def test_watchdog_margin_longer_than_the_watchdog_does_not_freeze_virtual_time() -> None:
    # The resume test's emulator held 2 s before a 1 s watchdog: virtual time then moved only
    # with host bytes (a point per second of wall time once the buffer was full).
    hold = HoldPolicy(watchdog_margin_cycles=100_000_000)
    run = run_two_clocks(_device(), ScriptedHost(square(20.0)), rate=20.0, hold=hold)
    assert run.finished and run.runner.gate.expired == 0
    assert run.wall_s < 2.0  # measured


class _Babbler:
    """A host that sent a job and then only writes ``byte`` (no frame) once a second."""

    def __init__(self, first: bytes, byte: bytes) -> None:
        self.t = 0.0
        self.first = first
        self.byte = byte
        self.next = 1.0

    def now(self) -> float:
        return self.t

    def read(self) -> bytes:
        out, self.first = self.first, b""
        if self.t >= self.next:
            out += self.byte
            self.next += 1.0
        return out

    def write(self, data: bytes) -> None:
        pass

    def wait(self, timeout: float) -> None:
        self.t = min(self.t + timeout, self.next)


def test_a_host_that_writes_only_noise_is_as_silent_as_one_that_writes_nothing() -> None:
    # Before the fix each noise byte, hurried onto the device, moved virtual time by a cycle
    # and so restarted the grace: virtual time stood at the watchdog's hold for good (30 s
    # of wall time, 30 holds, no event).
    outcome = {}
    for byte in (b"\x55", b""):
        dev = _device()
        host = ScriptedHost(zigzag(20))
        cosimulate(dev, host, speed=None, max_cycles=10_000_000, until_done=False)
        ep = _Babbler(host.output(), byte)
        runner = Runner(dev, ep, speed=None, hold=HoldPolicy())
        while ep.t < 30 and not dev.event_log:
            runner.step()
        outcome[byte] = (runner.gate.expired, round(ep.t, 3), dev.event_log)
    assert outcome[b"\x55"] == outcome[b""]
    expired, wall_s, events = outcome[b""]
    assert expired == 1 and wall_s == 5.0 and [e["kind"] for e in events] == ["watchdog"]
