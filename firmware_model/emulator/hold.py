"""The hold rule: how far virtual time may run ahead of a host that lives in wall-clock time.

A sped-up device would starve for points, or trip its watchdog, merely because the host
(which paces itself on the wall clock) cannot answer within the compressed virtual time.
The device therefore exposes its *host deadline* ``D``: the first cycle at which its
behaviour would depend on the host having sent something — the trajectory tick that would
find the buffer empty (underrun) or the watchdog expiry, whichever is first; None when
nothing is pending (idle, paused, done, or the end-of-job point already buffered and the
watchdog off).  With the hold enabled (default for any speed other than 1):

1. Virtual time runs freely (at the speed factor) up to ``D - margin``.
2. From ``D - margin`` on (the *hold window*) it advances only to deliver host bytes
   already on the line, and never to ``D`` itself.  Bytes the device sends meanwhile are
   handed to the host at once rather than when virtual time reaches them, so the host
   hears the device's ACKs and credit without virtual time moving.  Host bytes written
   in the window are stamped with the cycle virtual time stands at, so a batch the host
   writes while the device holds still arrives before ``D`` (the margin, 200 ms by
   default, is the line time of about 2300 bytes).  Points it brings move ``D`` later and
   free running resumes.
3. With no host byte in flight, the emulator waits on the wall clock for the host, up to
   ``grace_s`` from the moment virtual time last moved.  When that expires the host is
   declared *silent*: virtual time runs on past ``D`` (so underrun and watchdog fire as
   on hardware) and no further hold is made until the host writes again.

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
    margin_cycles: int = 10_000_000
    grace_s: float = 5.0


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


class HoldGate:
    """Applies :class:`HoldPolicy` given the device's deadline and the host bytes in flight."""

    def __init__(self, policy: HoldPolicy, wall: Callable[[], float] = time.monotonic) -> None:
        self.policy = policy
        self._wall = wall
        self._wait_since: float | None = None
        self._wait_cycle = -1
        self.silent = False
        self.holds = 0
        self.hold_wall_s = 0.0
        self.expired = 0

    def host_wrote(self) -> None:
        """The host wrote bytes: it is not silent (any wait ends when time moves on)."""
        self.silent = False

    def _end_wait(self) -> None:
        if self._wait_since is not None:
            self.hold_wall_s += self._wall() - self._wait_since
            self._wait_since = None

    def gate(self, now: int, deadline: int | None, rx_busy_until: int | None) -> Gate:
        """The limit for the next run step, from the deadline and the last host byte in flight."""
        p = self.policy
        if not p.enabled or deadline is None or self.silent:
            self._end_wait()
            return Gate(None, False)
        hold_at = deadline - p.margin_cycles
        if now < hold_at:
            self._end_wait()
            return Gate(hold_at, False)
        if rx_busy_until is not None and rx_busy_until > now and now < deadline - 1:
            self._end_wait()
            return Gate(min(rx_busy_until, deadline - 1), False, True)
        w = self._wall()
        if self._wait_since is None or self._wait_cycle != now:
            # The grace period runs from the last time virtual time moved, so host bytes that
            # cannot arrive before the deadline do not keep the device waiting for ever.
            self._end_wait()
            self._wait_since = w
            self._wait_cycle = now
            self.holds += 1
        if w - self._wait_since >= p.grace_s:
            self._end_wait()
            self.silent = True
            self.expired += 1
            return Gate(None, False)
        return Gate(now, True, True)

    def remaining(self) -> float:
        """Wall seconds left of the current wait's grace period (the grace if not waiting)."""
        if self._wait_since is None:
            return self.policy.grace_s
        return max(0.0, self.policy.grace_s - (self._wall() - self._wait_since))
