"""The hold rule: how far virtual time may run ahead of a host that lives in wall-clock time.

A sped-up device would starve for points, or trip its watchdog, merely because the host
(which paces itself on the wall clock) cannot answer within the compressed virtual time.
The device therefore exposes its *host deadlines*: the first trajectory tick that could
find the buffer empty before end-of-job (underrun), and the watchdog expiry; each None when
not pending (idle, paused, done, end-of-job buffered, watchdog off).  ``D`` is the earlier
of the two; the hold starts ``margin`` before the underrun (default 1 s) or ``watchdog_margin``
before the watchdog expiry (default 200 ms: a keepalive frame is all it takes, and never
earlier than half-way from the frame that last fed the watchdog, so a margin as long as the
watchdog period cannot hold virtual time for good), whichever comes first.  The underrun's
hold never starts before the host can know of a free slot (``credit_at``, from
:meth:`~firmware_model.emulator.device.EmulatedDevice.host_credit_at`): with no credit it
cannot send a point, and a hold would wait for it while only ticks can free a slot (a buffer
shorter than the margin never finished).  With the hold enabled (default for any speed other
than 1):

1. Virtual time runs freely (at the speed factor) up to the hold start.
2. From the hold start on (the *hold window*) it advances only to deliver host bytes, and
   never to ``D`` itself.  Bytes on the line in either direction are handed over at once:
   device bytes reach the host rather than when virtual time reaches them, and host bytes in
   flight arrive at the next cycle however much line time they would take
   (:meth:`~firmware_model.emulator.line.SerialLine.hurry`).  So the host hears the device's
   ACKs and credit, and its refills and retransmissions reach the device, while virtual time
   stands still; points they bring move ``D`` later and free running resumes.  (When host
   bytes kept their line time, a go-back-N retransmission at the start of a job, with ``D``
   a few ticks away, could not arrive before ``D``: the device waited out the grace for
   bytes already on the line while the host's wall-clock retransmissions queued behind them.)
3. With no host byte in flight, the emulator waits on the wall clock for the host, up to
   ``grace_s`` from the start of the hold or from the delivery of the host's last frame
   (:meth:`HoldGate.host_wrote`; bytes that end no frame, such as noise or the start of a
   frame, are delivered but are no answer and do not restart it).  When that expires the
   host is declared *silent*: virtual time runs on past ``D`` (so underrun and watchdog
   fire as on hardware) and no further hold is made until the host ends a frame again.

Nothing here changes what the device computes: a hold only decides *when*, in wall time,
virtual time advances, and which cycle host bytes are stamped with.  Record/replay sees
only the resulting arrival cycles.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class HoldPolicy:
    """Parameters of the hold rule (see the module docstring)."""

    enabled: bool = True
    margin_cycles: int = 50_000_000  # before an underrun: 1 s
    watchdog_margin_cycles: int = 10_000_000  # before a watchdog expiry: 200 ms
    grace_s: float = 5.0

    def __post_init__(self) -> None:
        if self.margin_cycles < 1 or self.watchdog_margin_cycles < 1 or self.grace_s < 0:
            raise ValueError("hold margins must be >= 1 cycle and the grace >= 0 s")


@dataclass(frozen=True)
class Gate:
    """What the front-end may do now: run up to ``limit`` (None = no hold limit).

    ``held`` is True inside the hold window (from ``D - margin`` on): device bytes are then
    handed to the host at once instead of when virtual time reaches them.  ``waiting`` is
    True when virtual time must stand still until the host writes.
    """

    limit: int | None
    waiting: bool
    held: bool = False
    #: Host bytes are on the line: make them all arrive by ``limit`` (the next cycle).
    hurry: bool = False


class HoldGate:
    """Applies :class:`HoldPolicy` given the device's deadline and the host bytes in flight."""

    def __init__(self, policy: HoldPolicy, wall: Callable[[], float] = time.monotonic) -> None:
        self.policy = policy
        self._wall = wall
        self._wait_since: float | None = None  # for hold_wall_s: this wait's start
        self._wait_cycle = -1
        self._grace_since: float | None = None  # the grace's start (wall)
        self._held_at = -1  # the cycle of the last call inside the hold window
        self._framed = False  # the host ended a frame since the grace started
        self.silent = False
        self._watchdog: int | None = None  # the watchdog expiry seen at the last call
        self._fed_at = 0  # the cycle at which it was last seen to move (a valid frame fed it)
        self.holds = 0
        self.hold_wall_s = 0.0
        self.expired = 0

    def host_wrote(self) -> None:
        """The host ended a frame: it is not silent, and once virtual time has moved to
        deliver it, the grace starts again."""
        self.silent = False
        self._framed = True

    def _end_wait(self) -> None:
        if self._wait_since is not None:
            self.hold_wall_s += self._wall() - self._wait_since
            self._wait_since = None

    def gate(
        self,
        now: int,
        deadlines: tuple[int | None, int | None],
        rx_busy_until: int | None,
        credit_at: int | None = None,
    ) -> Gate:
        """The limit for the next run step, from the device's (underrun, watchdog) deadlines,
        the cycle at which the last host byte now in flight arrives and the first cycle at
        which the host can know of a free slot (None: now)."""
        p = self.policy
        underrun, watchdog = deadlines
        starts = []
        if underrun is not None:
            # Not before the host can send a point: until then a hold waits for nothing.
            start = underrun - p.margin_cycles
            if credit_at is not None:
                start = max(start, credit_at)
            starts.append((start, underrun))
        if watchdog is not None:
            if watchdog != self._watchdog:
                self._watchdog, self._fed_at = watchdog, now
            # Never earlier than half-way from the feed: a margin as long as the watchdog
            # period would otherwise hold virtual time for good.
            half = min(watchdog - 1, (self._fed_at + watchdog) // 2)
            starts.append((max(watchdog - p.watchdog_margin_cycles, half), watchdog))
        if not p.enabled or not starts or self.silent:
            self._end_wait()
            self._grace_since = None
            return Gate(None, False)
        hold_at = min(h for h, _ in starts)
        deadline = min(d for _, d in starts)
        if now < hold_at:
            self._end_wait()
            self._grace_since = None
            return Gate(hold_at, False)
        w = self._wall()
        if self._grace_since is None or (self._framed and now != self._held_at):
            # The grace runs from the hold's start or from the delivery of the host's last
            # frame (virtual time moved for it).  Bytes that end no frame as the host wrote
            # them (noise, the start of a frame) are delivered too, a cycle each, but are no
            # answer: counted, a host writing a stray byte a second held virtual time for
            # good.  (A frame the emulated line damages still counts: the host answered.)
            self._grace_since, self._framed = w, False
        self._held_at = now
        if rx_busy_until is not None and rx_busy_until > now and now < deadline - 1:
            # The host has answered: its bytes arrive at the next cycle, however much line
            # time they would take.  Waiting for bytes that virtual time may not reach
            # before the deadline stalled the link (the host retransmits on its wall clock
            # meanwhile, and every retransmission queued behind the ones in flight).
            self._end_wait()
            return Gate(now + 1, False, True, hurry=True)
        if self._wait_since is None or self._wait_cycle != now:
            self._end_wait()
            self._wait_since = w
            self._wait_cycle = now
            self.holds += 1
        if w - self._grace_since >= p.grace_s - 1e-9:
            self._end_wait()
            self._grace_since = None
            self.silent = True
            self.expired += 1
            return Gate(None, False)
        return Gate(now, True, True)

    def remaining(self) -> float:
        """Wall seconds left of the current grace period (the grace if not holding)."""
        if self._grace_since is None:
            return self.policy.grace_s
        return max(0.0, self.policy.grace_s - (self._wall() - self._grace_since))
