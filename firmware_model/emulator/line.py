"""One direction of the 8N1 serial line in virtual time: a FIFO of bytes with arrival cycles.

The sender shifts bytes out back to back: the start edge of byte ``k`` of a write made at
cycle ``c`` is at ``e_k = max(c, e_{k-1} + B)``, where ``B`` is the byte time in cycles (10 bit
times of the integer baud divisor, see :mod:`firmware_model.emulator.timing`), and the
receiver has the byte ``R`` cycles after its start edge (its stop-bit sample).  The optional
:class:`FaultInjector` then drops, flips, duplicates or delays bytes; the receiver completes
byte ``j`` at::

    a_j = max(e_src(j) + R + delay_j, a_{j-1} + B)

so the receiving UART never sees two bytes closer than one byte time (a duplicate arrives
one byte time after its original) and the line stays FIFO.  Without faults this is simply
``a_k = e_k + R``.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from firmware_model.emulator.faults import FaultInjector

Cycles = NDArray[np.int64]
_NO_CYCLES: Cycles = np.zeros(0, dtype=np.int64)
_NO_CYCLES.flags.writeable = False


class SerialLine:
    """Bytes in flight on one direction of the line, each with the cycle it completes at."""

    def __init__(
        self,
        byte_cycles: int,
        faults: FaultInjector | None = None,
        *,
        ready_cycles: int | None = None,
    ) -> None:
        if byte_cycles <= 0:
            raise ValueError("byte_cycles must be positive")
        self.byte_cycles = byte_cycles
        self.ready_cycles = byte_cycles if ready_cycles is None else ready_cycles
        self.faults = faults
        self._sender_free = 0
        self._last_arrival = -(1 << 62)
        self._queue: deque[tuple[Cycles, bytes]] = deque()
        self._head = 0  # bytes of the queue's first chunk already popped
        self._pending = 0
        self.bytes_sent = 0

    @property
    def sender_free(self) -> int:
        """The cycle at which the sender may start the next byte (all written so far sent)."""
        return self._sender_free

    def pending(self) -> int:
        """Bytes on the line that have not arrived yet (popped)."""
        return self._pending

    def next_arrival(self) -> int | None:
        """Cycle of the next byte to arrive, or None if the line is empty."""
        if not self._queue:
            return None
        return int(self._queue[0][0][self._head])

    def last_arrival(self) -> int | None:
        """Cycle at which the last byte now on the line arrives, or None if empty."""
        if not self._queue:
            return None
        return int(self._queue[-1][0][-1])

    def next_arrival_of(self, value: int) -> int | None:
        """Cycle at which the next byte equal to ``value`` arrives (e.g. a frame delimiter)."""
        head = self._head
        for arrival, data in self._queue:
            i = data.find(value, head)
            if i >= 0:
                return int(arrival[i])
            head = 0
        return None

    def send(self, data: bytes, cycle: int) -> None:
        """Write ``data`` into the sender at ``cycle``."""
        n = len(data)
        if n == 0:
            return
        b = self.byte_cycles
        start = max(cycle, self._sender_free)
        self._sender_free = start + n * b
        self.bytes_sent += n
        if self.faults is None:
            # Byte k is ready at start + R + k B, so the floor is one value for all of them.
            first = max(self._last_arrival + b, start + self.ready_cycles)
            arrival = first + b * np.arange(n, dtype=np.int64)
            out = data
        else:
            sent = start + self.ready_cycles + b * np.arange(n, dtype=np.int64)
            out, src, delay = self.faults.apply(data)
            m = len(out)
            if m == 0:
                return
            steps = b * np.arange(m, dtype=np.int64)
            floor = np.maximum.accumulate(
                np.concatenate(([self._last_arrival + b], sent[src] + delay - steps)).astype(
                    np.int64
                )
            )[1:]
            arrival = floor + steps
        self._last_arrival = int(arrival[-1])
        self._queue.append((arrival, bytes(out)))
        self._pending += len(out)

    def inject(self, arrivals: Cycles, data: bytes) -> None:
        """Queue bytes with given, non-decreasing arrival cycles (replay: no sender, no faults)."""
        if len(arrivals) != len(data):
            raise ValueError("one arrival cycle per byte")
        if not len(data):
            return
        arr = np.asarray(arrivals, dtype=np.int64)
        if arr[0] < self._last_arrival or np.any(np.diff(arr) < 0):
            raise ValueError("arrival cycles must not decrease")
        self._last_arrival = int(arr[-1])
        self._queue.append((arr, bytes(data)))
        self._pending += len(data)

    def pop_until(self, cycle: int) -> tuple[Cycles, bytes]:
        """Remove and return the bytes that have arrived by ``cycle`` (inclusive)."""
        if not self._queue or self._queue[0][0][self._head] > cycle:
            return _NO_CYCLES, b""  # the common case: nothing due (every device step)
        cycles: list[Cycles] = []
        chunks: list[bytes] = []
        while self._queue:
            arrival, data = self._queue[0]
            end = int(np.searchsorted(arrival, cycle, side="right"))
            if end <= self._head:
                break
            cycles.append(arrival[self._head : end])
            chunks.append(data[self._head : end])
            self._pending -= end - self._head
            if end == len(data):
                self._queue.popleft()
                self._head = 0
            else:
                self._head = end
                break
        if len(chunks) == 1:
            return cycles[0], chunks[0]
        return np.concatenate(cycles), b"".join(chunks)

    def hurry(self, cycle: int) -> None:
        """Make every byte now on the line arrive by ``cycle`` at the latest (order kept).

        The hold rule's window (:mod:`~firmware_model.emulator.hold`): while virtual time
        stands still the line, like the host, runs on the wall clock, so what the host has
        written reaches the device at the next cycle instead of queueing line time that
        virtual time may never be allowed to reach.  Bytes written later start from
        ``cycle``."""
        self._queue = deque((np.minimum(arrival, cycle), data) for arrival, data in self._queue)
        self._last_arrival = min(self._last_arrival, cycle)
        self._sender_free = min(self._sender_free, cycle)

    def clear(self) -> int:
        """Lose every byte in flight (a dropped link); returns how many were lost."""
        lost = self._pending
        self._queue.clear()
        self._head = 0
        self._pending = 0
        return lost
