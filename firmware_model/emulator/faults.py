"""Seeded per-byte link faults (drop, flip, dup, delay) for one direction of the serial line.

``--faults drop=P,flip=P,dup=P,delay=MS`` is parsed by :meth:`FaultSpec.parse`.  Each byte
that enters a faulty line draws exactly :data:`DRAWS_PER_BYTE` uniform variates from its own
``numpy`` generator, in order, so the fault pattern depends only on the seed, the direction
and the byte's position in the stream, never on how the stream was chunked by ``os.read``:

1. ``u0 < drop``: the byte is lost (the other draws are still consumed);
2. ``u1 < flip``: one bit, ``floor(u2 * 8)``, is inverted;
3. ``u3 < dup``: the (possibly flipped) byte arrives twice;
4. the byte is delayed by ``u4 * delay`` ms of *virtual* time on top of the line's own
   byte time.  The line stays FIFO: a delayed byte holds back the ones behind it, as a
   Bluetooth link's jitter does; bytes are never reordered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from protocol.errors import ConfigError

#: Uniform variates drawn per byte (see the module docstring for their use).
DRAWS_PER_BYTE = 5
#: Stream ids mixed into the seed so the two directions get independent faults.
DIRECTION_IDS = {"host_to_device": 1, "device_to_host": 2}


@dataclass(frozen=True)
class FaultSpec:
    """Probabilities per byte (``drop``, ``flip``, ``dup``) and the maximum jitter in ms."""

    drop: float = 0.0
    flip: float = 0.0
    dup: float = 0.0
    delay: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop", "flip", "dup"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ConfigError(f"fault {name}={p} must be a probability in [0, 1]")
        if not 0.0 <= self.delay <= 10_000.0:
            raise ConfigError(f"fault delay={self.delay} must be in [0, 10000] ms")

    @property
    def active(self) -> bool:
        """True if any fault can happen."""
        return bool(self.drop or self.flip or self.dup or self.delay)

    @classmethod
    def parse(cls, text: str) -> FaultSpec:
        """Parse ``"drop=0.005,flip=0.01,dup=0.001,delay=5"``; ``""`` or ``"none"`` = no faults."""
        text = text.strip()
        if text in ("", "none"):
            return cls()
        values: dict[str, float] = {}
        for item in text.split(","):
            key, sep, raw = item.partition("=")
            key = key.strip()
            if not sep or key not in ("drop", "flip", "dup", "delay"):
                raise ConfigError(
                    f"bad fault {item.strip()!r}: expected drop=P, flip=P, dup=P or delay=MS"
                )
            if key in values:
                raise ConfigError(f"fault {key} given twice")
            try:
                values[key] = float(raw)
            except ValueError as err:
                raise ConfigError(f"fault {key}={raw.strip()!r} is not a number") from err
        return cls(**values)

    def __str__(self) -> str:
        return f"drop={self.drop:g},flip={self.flip:g},dup={self.dup:g},delay={self.delay:g}"


@dataclass
class FaultCounts:
    """How many bytes each fault has hit so far."""

    bytes_in: int = 0
    dropped: int = 0
    flipped: int = 0
    duplicated: int = 0


class FaultInjector:
    """Applies a :class:`FaultSpec` to one direction's byte stream, reproducibly from ``seed``."""

    def __init__(self, spec: FaultSpec, seed: int, direction: str, clock_hz: int) -> None:
        if direction not in DIRECTION_IDS:
            raise ValueError(f"unknown direction {direction!r}")
        self.spec = spec
        self.counts = FaultCounts()
        self._rng = np.random.default_rng([seed & 0xFFFF_FFFF_FFFF_FFFF, DIRECTION_IDS[direction]])
        self._delay_cycles = spec.delay * 1e-3 * clock_hz

    def apply(self, data: bytes) -> tuple[bytes, NDArray[np.int64], NDArray[np.int64]]:
        """Faulted bytes, each one's source index in ``data`` and its extra delay in cycles.

        A duplicate shares its original's source index and delay.
        """
        n = len(data)
        self.counts.bytes_in += n
        if n == 0 or not self.spec.active:
            return data, np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        u = self._rng.random(n * DRAWS_PER_BYTE).reshape(n, DRAWS_PER_BYTE)
        arr = np.frombuffer(data, dtype=np.uint8).copy()
        flip = u[:, 1] < self.spec.flip
        bits = np.minimum((u[:, 2] * 8).astype(np.uint8), 7)
        arr[flip] ^= np.left_shift(np.uint8(1), bits[flip])
        keep = u[:, 0] >= self.spec.drop
        dup = (u[:, 3] < self.spec.dup) & keep
        delay = np.floor(u[:, 4] * self._delay_cycles).astype(np.int64)
        self.counts.dropped += int(n - keep.sum())
        self.counts.flipped += int((flip & keep).sum())
        self.counts.duplicated += int(dup.sum())
        repeats = keep.astype(np.int64) + dup
        src = np.repeat(np.arange(n, dtype=np.int64), repeats)
        return arr[src].tobytes(), src, delay[src]
