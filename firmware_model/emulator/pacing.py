"""Pacing virtual time (50 MHz cycles) against the wall clock for ``--speed 1``, ``N`` or ``max``.

A :class:`Pacer` is anchored at a pair (cycle, wall time) and maps wall time to a target
cycle ``c0 + (w - w0) * clock_hz * speed``.  The target is computed from the anchor each
time, never by adding increments, so sleeping too long or too short in one step is paid
back in the next one: this is the drift compensation.  If the emulator falls more than
``max_lag_s`` of wall time behind (the process was stopped, the machine is overloaded), it
re-anchors instead of racing to catch up, and counts a *slip*.

``speed=None`` means ``max``: there is no target, virtual time runs as fast as the device
can be computed (subject to the hold rule of :mod:`firmware_model.emulator.hold`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable


class Pacer:
    """Wall-clock target for virtual time at a fixed speed factor."""

    def __init__(
        self,
        speed: float | None,
        clock_hz: int,
        *,
        wall: Callable[[], float] = time.monotonic,
        max_lag_s: float = 1.0,
    ) -> None:
        if speed is not None and not (speed > 0 and math.isfinite(speed)):
            raise ValueError("speed must be a positive finite number or None (max)")
        self.speed = speed
        self.clock_hz = clock_hz
        self.max_lag_s = max_lag_s
        self._wall = wall
        self._c0 = 0
        self._w0 = wall()
        self.slips = 0

    @property
    def unbounded(self) -> bool:
        """True for ``--speed max``."""
        return self.speed is None

    def anchor(self, cycle: int, wall: float | None = None) -> None:
        """Make ``cycle`` due at wall time ``wall`` (default: now)."""
        self._c0 = cycle
        self._w0 = self._wall() if wall is None else wall

    def target(self, cycle_now: int, wall: float | None = None) -> int | None:
        """The cycle virtual time should have reached at ``wall``; None if unbounded.

        ``cycle_now`` is where virtual time actually is; if that is more than ``max_lag_s``
        behind the target, the pacer re-anchors at ``cycle_now`` (a slip).
        """
        if self.speed is None:
            return None
        w = self._wall() if wall is None else wall
        rate = self.clock_hz * self.speed
        goal = self._c0 + round((w - self._w0) * rate)
        if goal - cycle_now > self.max_lag_s * rate:
            self.slips += 1
            self.anchor(cycle_now, w)
            return cycle_now
        return goal

    def wall_at(self, cycle: int) -> float:
        """The wall time at which ``cycle`` is due (``-inf`` if unbounded)."""
        if self.speed is None:
            return -math.inf
        return self._w0 + (cycle - self._c0) / (self.clock_hz * self.speed)
