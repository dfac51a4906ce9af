"""Reconnect policy: how long to wait between attempts to reopen a port that hung up.

Exponential backoff with a cap and a deadline, with no jitter (one client per robot, and
deterministic tests).  The policy is pure: :meth:`Backoff.delays` yields the waits, the caller
sleeps on its own clock.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from protocol.errors import ConfigError


@dataclass(frozen=True)
class Backoff:
    """Waits of ``initial_s``, ×``factor`` each time, at most ``max_s``, for ``total_s`` overall."""

    initial_s: float = 0.05
    factor: float = 2.0
    max_s: float = 2.0
    total_s: float = 30.0

    def __post_init__(self) -> None:
        if not (self.initial_s > 0 and self.factor >= 1 and self.max_s >= self.initial_s):
            raise ConfigError(f"invalid backoff {self}")
        if self.total_s < 0:
            raise ConfigError("backoff total_s must be >= 0")

    def delays(self) -> Iterator[float]:
        """The successive waits; their sum never exceeds ``total_s``."""
        spent = 0.0
        wait = self.initial_s
        while spent < self.total_s:
            step = min(wait, self.max_s, self.total_s - spent)
            yield step
            spent += step
            wait *= self.factor
