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


class IndexBuffer:
    """The buffer's bookkeeping without the points: which indices it holds.

    The buffer always holds a run of consecutive indices, ``head .. next_index - 1``, so two
    counters describe it; :class:`TrajectoryBuffer` keeps the points beside it, and the
    device core keeps them in arrays indexed by point index.
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError("capacity must be >= 1")
        self.capacity = capacity
        self.head = 0  # index of the oldest buffered point
        self.next_index = 0
        self.end_index: int | None = None  # index of the job's last point, once known

    def clear(self) -> None:
        """Start a new job: empty, expecting index 0, no end-of-job mark."""
        self.head = self.next_index = 0
        self.end_index = None

    def flush(self) -> None:
        """Drop the buffered points (ESTOP); indices are not reset."""
        self.head = self.next_index

    @property
    def level(self) -> int:
        """Points buffered."""
        return self.next_index - self.head

    @property
    def free_slots(self) -> int:
        """Points that may still be appended."""
        return self.capacity - self.next_index + self.head

    def take(self, first_index: int, count: int, end_of_job: bool) -> int:
        """Append the in-order part of a batch of ``count`` points numbered from
        ``first_index``; returns how many were newly appended (from ``next_index`` on)."""
        skip = self.next_index - first_index
        if skip < 0:
            return 0
        taken = max(0, min(count - skip, self.free_slots))
        self.next_index += taken
        if end_of_job and first_index + count == self.next_index:
            self.end_index = self.next_index - 1
        return taken

    def pop(self) -> int | None:
        """The oldest buffered index, or None if empty."""
        if self.head == self.next_index:
            return None
        self.head += 1
        return self.head - 1

    def drop(self, n: int) -> None:
        """Take the ``n`` oldest points out (``n <= level``)."""
        self.head += n

    @property
    def job_complete(self) -> bool:
        """End-of-job is known and every point up to it has been taken out."""
        return (
            self.end_index is not None
            and self.head == self.next_index
            and self.next_index > self.end_index
        )


class TrajectoryBuffer(Generic[P]):
    """FIFO of ``(index, point)`` pairs with capacity ``capacity``."""

    def __init__(self, capacity: int) -> None:
        self._index = IndexBuffer(capacity)
        self.capacity = capacity
        self._fifo: deque[P] = deque()

    @property
    def next_index(self) -> int:
        return self._index.next_index

    @property
    def end_index(self) -> int | None:
        return self._index.end_index

    def clear(self) -> None:
        """Start a new job: empty, expecting index 0, no end-of-job mark."""
        self._index.clear()
        self._fifo.clear()

    def flush(self) -> None:
        """Drop the buffered points (ESTOP); indices are not reset."""
        self._index.flush()
        self._fifo.clear()

    @property
    def level(self) -> int:
        """Points buffered."""
        return self._index.level

    @property
    def free_slots(self) -> int:
        """Points that may still be appended."""
        return self._index.free_slots

    def push(self, first_index: int, points: Sequence[P], end_of_job: bool) -> int:
        """Append the in-order part of a batch; returns how many points were newly appended."""
        skip = self._index.next_index - first_index
        taken = self._index.take(first_index, len(points), end_of_job)
        self._fifo.extend(points[skip : skip + taken])
        return taken

    def pop(self) -> tuple[int, P] | None:
        """The oldest buffered point and its index, or None if empty."""
        index = self._index.pop()
        return None if index is None else (index, self._fifo.popleft())

    @property
    def job_complete(self) -> bool:
        """End-of-job is known and every point up to it has been taken out."""
        return self._index.job_complete
