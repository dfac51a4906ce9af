"""Co-simulation: a :class:`ScriptedHost` on a *simulated* wall clock, as a Runner endpoint.

This runs the real emulator loop (:class:`~firmware_model.emulator.runner.Runner`: pacing,
hold rule, idle pacing) against a scripted host with no pty and no real clock, so tests can
check end-to-end behaviour deterministically and fast.  The simulated wall clock advances
only when the runner waits; the host's link timers (retransmission, keepalive) run on it.
At ``--speed max`` this models a host that answers instantly, and a device that computes
infinitely fast except where the hold rule makes it wait for the host.

:meth:`SimulatedHost.cut` models a lost link: for a while, nothing passes in either
direction and the bytes in flight are lost; then the host reconnects (new session) and
resumes, as a client does after EIO.
"""

from __future__ import annotations

from dataclasses import dataclass

from firmware_model.emulator.device import EmulatedDevice
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.runner import Runner
from firmware_model.emulator.scripted_host import ScriptedHost


class SimulatedHost:
    """An :class:`~firmware_model.emulator.runner.Endpoint` around a scripted host."""

    def __init__(self, host: ScriptedHost, start: float = 0.0) -> None:
        self.host = host
        self.t = start
        self._down_until: float | None = None
        self.cuts = 0
        host.start(self.t)

    def now(self) -> float:
        return self.t

    @property
    def link_up(self) -> bool:
        return self._down_until is None

    def read(self) -> bytes:
        out = self.host.output()
        return out if self.link_up else b""

    def write(self, data: bytes) -> None:
        if self.link_up:
            self.host.receive(data, self.t)

    def wait(self, timeout: float) -> None:
        t_new = self.t + (max(timeout, 1e-6) if timeout > 0 else 0.0)
        deadline = self.host.next_deadline()
        if deadline is not None and self.link_up and deadline > self.t:
            # A timer already due does not pin the clock (its output may be waiting for
            # the runner to read it, as a blocked write() would).
            t_new = min(t_new, deadline)
        if self._down_until is not None:
            t_new = min(t_new, max(self._down_until, self.t))
        self.t = t_new
        if self._down_until is not None and self.t >= self._down_until:
            self._down_until = None
            self.host.reconnect(self.t)
        if self.link_up:
            self.host.tick(self.t)

    def cut(self, device: EmulatedDevice, seconds: float) -> None:
        """Break the link for ``seconds`` of wall time; the host then reconnects."""
        self.cuts += 1
        device.drop_link()
        self.host.output()  # what the host had queued is lost with the link
        self._down_until = self.t + seconds


@dataclass
class CosimResult:
    host: ScriptedHost
    device: EmulatedDevice
    runner: Runner
    wall_s: float  # simulated wall time used
    finished: bool


def cosimulate(
    device: EmulatedDevice,
    host: ScriptedHost,
    *,
    speed: float | None = None,
    hold: HoldPolicy | None = None,
    max_cycles: int | None = None,
    cut_at_cycle: int | None = None,
    cut_seconds: float = 0.5,
    until_done: bool = True,
) -> CosimResult:
    """Run until the host saw DONE (and the SIM_REPORT) or ``max_cycles`` of virtual time."""
    endpoint = SimulatedHost(host)
    runner = Runner(device, endpoint, speed=speed, hold=hold or HoldPolicy())
    limit = max_cycles if max_cycles is not None else 3600 * device.timing.clock_hz
    cut_pending = cut_at_cycle
    while device.now < limit:
        if until_done and host.done:
            break
        if cut_pending is not None and device.now >= cut_pending:
            endpoint.cut(device, cut_seconds)
            cut_pending = None
        runner.step(until=limit)
    return CosimResult(host, device, runner, endpoint.t, host.done)
