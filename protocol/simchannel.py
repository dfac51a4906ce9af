"""A simulated serial line for tests and tools: one direction, seeded faults, byte-rate timing.

Bytes written with :meth:`LossyChannel.send` come out of :meth:`LossyChannel.receive` once
they have been serialised at ``bytes_per_s`` plus ``latency_us`` (integer µs, virtual time).
Faults, drawn from a ``random.Random`` seeded by the caller:

* ``flip``: a byte is replaced by a different random value (possibly 0x00),
* ``drop``: a byte is removed (possibly the 0x00 delimiter),
* ``dup``: a whole frame is sent twice in a row (per frame).

With ``per="frame"`` (default) ``flip`` and ``drop`` are per-frame probabilities of one such
byte fault at a uniformly chosen position; with ``per="byte"`` they apply to every byte.
Frames are recognised by their 0x00 delimiter; the channel does not decode anything.
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass
from typing import Literal

from protocol.errors import ConfigError


@dataclass(frozen=True)
class Faults:
    """Fault probabilities of one channel direction."""

    flip: float = 0.0
    drop: float = 0.0
    dup: float = 0.0
    per: Literal["frame", "byte"] = "frame"

    def __post_init__(self) -> None:
        for name in ("flip", "drop", "dup"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name} must be a probability, got {getattr(self, name)}")
        if self.per not in ("frame", "byte"):
            raise ConfigError(f"per must be 'frame' or 'byte', got {self.per!r}")


@dataclass
class FaultCounts:
    frames: int = 0
    flips: int = 0
    drops: int = 0
    dups: int = 0

    @property
    def byte_faults(self) -> int:
        return self.flips + self.drops


class LossyChannel:
    """One direction of a faulty serial line."""

    def __init__(
        self,
        faults: Faults,
        rng: random.Random,
        *,
        bytes_per_s: int = 11_520,
        latency_us: int = 1_000,
    ) -> None:
        self.faults = faults
        self.rng = rng
        self.byte_us = 1_000_000 / bytes_per_s
        self.latency_us = latency_us
        self.counts = FaultCounts()
        self._partial = bytearray()
        self._busy_until = 0.0
        self._queue: deque[tuple[int, bytes]] = deque()

    def send(self, data: bytes, now_us: int) -> None:
        """Put bytes on the line at time ``now_us``."""
        self._partial += data
        while (end := self._partial.find(0)) >= 0:
            frame = bytes(self._partial[: end + 1])
            del self._partial[: end + 1]
            self._transmit(frame, now_us)

    def _transmit(self, frame: bytes, now_us: int) -> None:
        self.counts.frames += 1
        copies = 1
        if self.faults.dup and self.rng.random() < self.faults.dup:
            copies = 2
            self.counts.dups += 1
        for _ in range(copies):
            wire = self._corrupt(frame)
            start = max(float(now_us), self._busy_until)
            self._busy_until = start + len(frame) * self.byte_us
            self._queue.append((int(self._busy_until) + self.latency_us, wire))

    def _corrupt(self, frame: bytes) -> bytes:
        f = self.faults
        rng = self.rng
        if f.per == "frame":
            out = bytearray(frame)
            if f.flip and rng.random() < f.flip:
                i = rng.randrange(len(out))
                out[i] ^= rng.randrange(1, 256)
                self.counts.flips += 1
            if f.drop and rng.random() < f.drop:
                del out[rng.randrange(len(out))]
                self.counts.drops += 1
            return bytes(out)
        result = bytearray()
        for byte in frame:
            if f.drop and rng.random() < f.drop:
                self.counts.drops += 1
                continue
            if f.flip and rng.random() < f.flip:
                byte ^= rng.randrange(1, 256)
                self.counts.flips += 1
            result.append(byte)
        return bytes(result)

    def receive(self, now_us: int) -> bytes:
        """Bytes that have arrived by ``now_us``."""
        out = bytearray()
        while self._queue and self._queue[0][0] <= now_us:
            out += self._queue.popleft()[1]
        return bytes(out)

    def next_arrival(self) -> int | None:
        return self._queue[0][0] if self._queue else None
