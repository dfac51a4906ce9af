"""The emulator loop and a scripted host as two processes on one simulated wall clock.

:mod:`firmware_model.emulator.cosim` models an instant host.  Over a real pty the host is
another process: its link timers run on the wall clock while the emulator computes, and each
side sees the other's bytes only when it next polls.  Here both are sans-I/O and a
discrete-event loop always runs the process whose simulated wall time is earliest:

* the emulator is the real :class:`~firmware_model.emulator.runner.Runner`; computing virtual
  time costs ``1 / rate`` wall seconds per virtual second (``rate`` = its speed at
  ``--speed max`` on a loaded machine) plus ``step_cost`` per loop step, and its waits end
  early when the host writes;
* the host does what :meth:`ScriptedHost.run_over` does with a 5 ms port timeout: write what
  its link queued, read what has arrived (or wait for it up to 5 ms), receive, tick, each
  round costing ``host_cost``.

Nothing reads a clock, so a run is a pure function of its arguments.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from firmware_model.emulator.device import EmulatedDevice
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.runner import RX_BACKLOG, Runner
from firmware_model.emulator.scripted_host import ScriptedHost

PORT_TIMEOUT_S = 0.005


class _Pipe:
    """One direction of the pty: chunks with the wall time they were written."""

    def __init__(self) -> None:
        self.chunks: deque[tuple[float, bytes]] = deque()

    def put(self, t: float, data: bytes) -> None:
        if data:
            self.chunks.append((t, data))

    def ready(self, t: float) -> bool:
        return bool(self.chunks) and self.chunks[0][0] <= t

    def take(self, t: float) -> bytes:
        out = bytearray()
        while self.chunks and self.chunks[0][0] <= t:
            out += self.chunks.popleft()[1]
        return bytes(out)

    def next_after(self, t: float) -> float | None:
        return next((tt for tt, _ in self.chunks if tt > t), None)


class _EmulatorSide:
    """The runner's endpoint: the emulator's own simulated clock and its end of the pty."""

    def __init__(self, to_emu: _Pipe, to_host: _Pipe) -> None:
        self.t = 0.0
        self.wake = 0.0
        self.to_emu, self.to_host = to_emu, to_host

    def now(self) -> float:
        return self.t

    def read(self) -> bytes:
        return self.to_emu.take(self.t)

    def write(self, data: bytes) -> None:
        self.to_host.put(self.t, data)

    def wait(self, timeout: float) -> None:
        self.wake = self.t + max(0.0, timeout)


@dataclass
class WallRun:
    finished: bool
    wall_s: float  # the host's simulated wall time at the end
    device: EmulatedDevice
    host: ScriptedHost
    runner: Runner


def run_two_clocks(
    device: EmulatedDevice,
    host: ScriptedHost,
    *,
    rate: float,
    step_cost: float = 50e-6,
    host_cost: float = 200e-6,
    hold: HoldPolicy | None = None,
    wall_limit_s: float = 60.0,
) -> WallRun:
    """Run until the host is done, the wall limit passes or the hold's grace expires (the
    host was never silent here, so an expiry means the emulator waited for nothing)."""
    to_emu, to_host = _Pipe(), _Pipe()
    emu = _EmulatorSide(to_emu, to_host)
    runner = Runner(device, emu, speed=None, hold=hold or HoldPolicy())
    run_until = device.run_until
    clock_hz = device.timing.clock_hz

    def costed(target: int, **kw: bool) -> None:
        c0 = device.now
        run_until(target, **kw)
        emu.t += (device.now - c0) / clock_hz / rate

    device.run_until = costed  # type: ignore[method-assign]
    t_host, host_reading = 0.0, False
    host.start(t_host)
    while not host.done and runner.gate.expired == 0 and min(t_host, emu.t) < wall_limit_s:
        emu_at = max(emu.t, emu.wake)
        wrote = to_emu.next_after(emu.t)
        if wrote is not None and device.rx.pending() < RX_BACKLOG:
            emu_at = min(emu_at, max(wrote, emu.t))
        host_at = t_host
        if host_reading and not to_host.ready(t_host):
            arrives = to_host.next_after(t_host)
            host_at = t_host + PORT_TIMEOUT_S
            if arrives is not None:
                host_at = min(host_at, arrives)
        if emu_at <= host_at:
            emu.t = emu.wake = emu_at
            runner.step()
            emu.t += step_cost
            continue
        t_host = host_at
        if not host_reading:
            to_emu.put(t_host, host.output())
            host_reading = True
            continue
        host_reading = False
        data = to_host.take(t_host)
        if data:
            host.receive(data, t_host)
        host.tick(t_host)
        t_host += host_cost
    return WallRun(host.done, t_host, device, host, runner)
