"""Streaming a plan's points to the device in TRAJECTORY_BATCHes under its credit.

:class:`Streamer` is sans-I/O: :meth:`Streamer.fill` queues batches on the
:class:`~protocol.link.Link` while the device's credit allows (free slots from its last ACK
minus the points not yet acknowledged), so the device's buffer is kept as full as it lets it
be and never overflows.  The link core retransmits; :meth:`Streamer.on_acked` records how
far the device has acknowledged.  After a reconnect :meth:`Streamer.rewind` restarts the
stream at the first point the device has not acknowledged: the device appends only the next
index it expects, so a point it already has is ignored, never executed twice, and no point is
skipped.

Batch size adapts to the link (AIMD): it starts at 4 points, grows by one per batch
acknowledged, up to 16, and halves at every retransmission timeout.  On a clean link batches
are 16 points (10 bytes per point) until the buffer is full, then as large as the credit the
device frees; on a noisy one they shrink until frames get through (with
the emulator's flip=0.01, drop=0.005, dup=0.001 per byte, a 160-byte 16-point frame arrives
intact 8 % of the time, a 25-byte 1-point frame 67 %).  At most ``window`` batches are handed
to the link at a time, so a new size takes effect at once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from protocol import messages as m
from protocol.errors import CreditError, SessionError
from protocol.link import Link, LinkState


def to_wire_points(xy_mm: NDArray[np.float64], pen_down: NDArray[np.bool_]) -> list[m.Point]:
    """Plan points (mm) as wire points (1 µm LSB, rounded to nearest)."""
    um = np.rint(np.asarray(xy_mm, np.float64) * 1000.0).astype(np.int64)
    if len(um) and np.abs(um).max() >= 2**31:
        raise ValueError("plan coordinates exceed the wire's int32 µm range")
    pen = np.asarray(pen_down, bool)
    return [m.Point(int(x), int(y), bool(p)) for (x, y), p in zip(um, pen, strict=True)]


class Streamer:
    """Which points have been queued and acknowledged, and the batching rule."""

    def __init__(
        self, points: list[m.Point], *, batch: int = m.MAX_BATCH_POINTS, initial: int = 4
    ) -> None:
        if not points:
            raise ValueError("nothing to stream")
        if not 1 <= batch <= m.MAX_BATCH_POINTS:
            raise ValueError(f"batch must be 1..{m.MAX_BATCH_POINTS}")
        self.points = points
        self.batch = batch
        self.size = min(initial, batch)  # current (adaptive) batch size
        self.next_index = 0  # first point not yet queued on the link
        self.acked_index = 0  # every point below this was acknowledged by the device
        self.batches_sent = 0

    @property
    def total(self) -> int:
        return len(self.points)

    @property
    def all_queued(self) -> bool:
        return self.next_index >= self.total

    def fill(self, link: Link, now_us: int) -> int:
        """Queue batches while the device has credit; returns the points queued."""
        queued = 0
        if link.state is not LinkState.OPEN:
            return 0
        while not self.all_queued and link.unacked() < link.config.window:
            n = min(self.size, link.credit, self.total - self.next_index)
            if n <= 0:
                break
            end = self.next_index + n
            batch = m.TrajectoryBatch(
                self.next_index, tuple(self.points[self.next_index : end]), end == self.total
            )
            try:
                link.send(batch, now_us)
            except (CreditError, SessionError):  # pragma: no cover - guarded by credit above
                break
            self.next_index = end
            self.batches_sent += 1
            queued += n
        return queued

    def on_acked(self, message: m.Message) -> None:
        """The device acknowledged ``message``; advance the acknowledged point index."""
        if isinstance(message, m.TrajectoryBatch) and message.points:
            self.acked_index = max(self.acked_index, message.first_index + len(message.points))
            self.size = min(self.batch, self.size + 1)

    def on_timeout(self) -> None:
        """The link had to retransmit: frames are being lost, make batches smaller."""
        self.size = max(1, self.size // 2)

    def rewind(self, index: int | None = None) -> None:
        """Queue again from ``index`` (default: the first unacknowledged point)."""
        start = self.acked_index if index is None else index
        self.next_index = min(max(start, 0), self.total)
        if index is not None:
            self.acked_index = min(self.acked_index, self.next_index)
