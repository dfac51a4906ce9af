"""A minimal scripted host on the protocol's link core, for the emulator's tests and tools.

It is *not* the robot client (that is :mod:`host.client`): it connects, optionally sends
CONFIGURE, streams a fixed list of points in TRAJECTORY_BATCHes under the device's credit
with the link core's retransmission, and records what the device reports (events,
STATUS, SIM_REPORT).  It is sans-I/O like the link core: times are wall-clock seconds
passed in by the caller, bytes go through :meth:`receive` and :meth:`output`.

Reconnecting (:meth:`reconnect`) opens a new session with a fresh nonce and resumes after
the last batch the device acknowledged; the device ignores points it already has, so no
point is executed twice or skipped.  A different boot epoch is recorded in
:attr:`rebooted` (the device lost its state).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from protocol import messages as m
from protocol.errors import CreditError, SessionError
from protocol.events import Acked, Connected, Delivered, LinkConfig, SessionLost
from protocol.link import Link, LinkState, Role


class SerialLike(Protocol):
    """The part of ``serial.Serial`` the scripted host uses."""

    @property
    def in_waiting(self) -> int: ...
    def read(self, size: int = 1) -> bytes: ...
    def write(self, data: bytes) -> int | None: ...


def to_us(t: float) -> int:
    return round(t * 1_000_000)


@dataclass
class HostLog:
    """What the scripted host saw."""

    events: list[m.Event] = field(default_factory=list)
    statuses: list[m.Status] = field(default_factory=list)
    naks: list[m.Nak] = field(default_factory=list)
    reports: list[m.SimReport] = field(default_factory=list)
    replies: list[m.HelloReply] = field(default_factory=list)


class ScriptedHost:
    """Streams ``points`` to a device (see the module docstring)."""

    def __init__(
        self,
        points: Sequence[m.Point],
        *,
        config: LinkConfig | None = None,
        batch: int = m.MAX_BATCH_POINTS,
        configure: m.Configure | None = None,
        nonce: int = 0x5EED0001,
        ask_report: bool = True,
        version: tuple[int, int] = (m.PROTO_MAJOR, m.PROTO_MINOR),
    ) -> None:
        if not 1 <= batch <= m.MAX_BATCH_POINTS:
            raise ValueError(f"batch must be 1..{m.MAX_BATCH_POINTS}")
        self.points = list(points)
        self.batch = batch
        self.configure = configure
        self.ask_report = ask_report
        self.link = Link(Role.HOST, config or LinkConfig(), version=version)
        self.log = HostLog()
        self.epoch: int | None = None
        self.rebooted = False
        self.next_index = 0  # next point to put in a batch
        self.acked_index = 0  # every point below this was acknowledged by the device
        self._nonce = nonce
        self._configured = False
        self._report_asked = False
        self._ended = not self.points

    # ----------------------------------------------------------------- state

    @property
    def done(self) -> bool:
        """The device reported DONE (and, if asked for, its SIM_REPORT arrived)."""
        finished = any(e.kind is m.EventKind.DONE for e in self.log.events)
        return finished and (not self.ask_report or bool(self.log.reports))

    @property
    def faulted(self) -> bool:
        kinds = {m.EventKind.WATCHDOG, m.EventKind.FAULT}
        return any(e.kind in kinds for e in self.log.events)

    @property
    def report(self) -> m.SimReport | None:
        return self.log.reports[-1] if self.log.reports else None

    def describe(self) -> str:
        """One line on where the stream stands (for a test's failure message)."""
        return (
            f"points acked {self.acked_index}/{len(self.points)}, queued {self.next_index}, "
            f"events {[e.kind.name for e in self.log.events]}; {self.link.describe()}; "
            f"{self.link.stats}"
        )

    # ----------------------------------------------------------------- driving

    def start(self, now: float) -> None:
        """Open the first session."""
        self.link.connect(to_us(now), self._nonce)

    def reconnect(self, now: float) -> None:
        """Open a new session (after a lost link) and resume after the acked points."""
        self._nonce = (self._nonce + 1) & 0xFFFF_FFFF
        self.next_index = self.acked_index
        self._ended = self.next_index >= len(self.points)
        self._report_asked = False
        self.link.connect(to_us(now), self._nonce)

    def send_priority(self, message: m.Message, now: float) -> None:
        """Send PAUSE, RESUME, ESTOP or STATUS_REQUEST on the priority lane."""
        self.link.send(message, to_us(now))

    def receive(self, data: bytes, now: float) -> None:
        for ev in self.link.receive(data, to_us(now)):
            self._on_event(ev, now)
        self._pump(now)

    def tick(self, now: float) -> None:
        for ev in self.link.tick(to_us(now)):
            self._on_event(ev, now)
        self._pump(now)

    def output(self) -> bytes:
        return self.link.data_to_send()

    def next_deadline(self) -> float | None:
        """Wall time (s) of the link core's next timer."""
        d = self.link.next_deadline()
        return None if d is None else d / 1_000_000

    def run_over(
        self,
        port: SerialLike,
        *,
        timeout_s: float,
        until: Callable[[ScriptedHost], bool] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> bool:
        """Drive this host over an open pyserial-like ``port`` on the wall clock.

        Runs until ``until(self)`` (default: :attr:`done`) or ``timeout_s``; returns whether
        the condition was met.  The port should have a short read timeout (e.g. 5 ms).
        """
        cond = until or (lambda h: h.done)
        end = clock() + timeout_s
        if self.link.state is LinkState.IDLE:
            self.start(clock())
        while not cond(self):
            now = clock()
            if now > end:
                return False
            out = self.output()
            if out:
                port.write(out)
            data = port.read(max(1, port.in_waiting))
            if data and port.in_waiting:  # the first byte woke us: take the rest with it
                data += port.read(port.in_waiting)
            now = clock()
            if data:
                self.receive(data, now)
            self.tick(now)
        out = self.output()
        if out:
            port.write(out)
        return True

    # ----------------------------------------------------------------- internals

    def _on_event(self, ev: object, now: float) -> None:
        if isinstance(ev, Connected):
            if self.epoch is not None and ev.reply.boot_epoch != self.epoch:
                self.rebooted = True
            self.epoch = ev.reply.boot_epoch
            self.log.replies.append(ev.reply)
            if self.configure is not None and not self._configured:
                self.link.send(self.configure, to_us(now))
                self._configured = True
        elif isinstance(ev, SessionLost):
            self.reconnect(now)
        elif isinstance(ev, Acked):
            msg = ev.message
            if isinstance(msg, m.TrajectoryBatch) and msg.points:
                self.acked_index = max(self.acked_index, msg.first_index + len(msg.points))
        elif isinstance(ev, Delivered):
            msg = ev.message
            if isinstance(msg, m.Event):
                self.log.events.append(msg)
            elif isinstance(msg, m.Status):
                self.log.statuses.append(msg)
            elif isinstance(msg, m.Nak):
                self.log.naks.append(msg)
            elif isinstance(msg, m.SimReport):
                self.log.reports.append(msg)

    def _pump(self, now: float) -> None:
        if self.link.state is not LinkState.OPEN:
            return
        us = to_us(now)
        while not self._ended:
            n = min(self.batch, self.link.credit, len(self.points) - self.next_index)
            if n <= 0:
                break
            last = self.next_index + n >= len(self.points)
            batch = m.TrajectoryBatch(
                self.next_index, tuple(self.points[self.next_index : self.next_index + n]), last
            )
            try:
                self.link.send(batch, us)
            except (CreditError, SessionError):
                break
            self.next_index += n
            self._ended = last
        finished = any(e.kind is m.EventKind.DONE for e in self.log.events)
        if finished and self.ask_report and not self._report_asked:
            self.link.send(m.SimReportRequest(), us)
            self._report_asked = True
