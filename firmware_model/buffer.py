"""The device's trajectory point buffer: a FIFO of declared capacity with idempotent appends.

Points are numbered from 0 within a job.  :meth:`TrajectoryBuffer.push` appends only points
whose index is the next one expected, so a repeated or overlapping batch is harmless and a batch
beyond a gap is ignored; it never takes more points than there are free slots.  The end-of-job
mark is kept only once the batch's last point has been appended (ARCHITECTURE.md,
"Device semantics").
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Generic, TypeVar

P = TypeVar("P")


class TrajectoryBuffer(Generic[P]):
    """FIFO of ``(index, point)`` pairs with capacity ``capacity``."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        self.capacity = capacity
        self._fifo: deque[tuple[int, P]] = deque()
        self.next_index = 0
        self.end_index: int | None = None  # index of the job's last point, once known

    def clear(self) -> None:
        """Start a new job: empty, expecting index 0, no end-of-job mark."""
        self._fifo.clear()
        self.next_index = 0
        self.end_index = None

    def flush(self) -> None:
        """Drop the buffered points (ESTOP); indices are not reset."""
        self._fifo.clear()

    @property
    def level(self) -> int:
        """Points buffered."""
        return len(self._fifo)

    @property
    def free_slots(self) -> int:
        """Points that may still be appended."""
        return self.capacity - len(self._fifo)

    def push(self, first_index: int, points: Sequence[P], end_of_job: bool) -> int:
        """Append the in-order part of a batch; returns how many points were newly appended."""
        skip = self.next_index - first_index
        if skip < 0:
            return 0
        fresh = points[skip:]
        take = fresh[: self.free_slots]
        for offset, point in enumerate(take):
            self._fifo.append((self.next_index + offset, point))
        self.next_index += len(take)
        if end_of_job and first_index + len(points) == self.next_index:
            self.end_index = self.next_index - 1
        return len(take)

    def pop(self) -> tuple[int, P] | None:
        """The oldest buffered point and its index, or None if empty."""
        return self._fifo.popleft() if self._fifo else None

    @property
    def job_complete(self) -> bool:
        """End-of-job is known and every point up to it has been taken out."""
        return self.end_index is not None and not self._fifo and self.next_index > self.end_index
