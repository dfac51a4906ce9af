"""Telemetry of a drawing run: the device's STATUS samples and EVENTs, in host units.

On real hardware this is all the host knows of what was drawn: the odometry pen position
(eq. 3 from the wheel encoders) and pen state at each STATUS.  :meth:`Telemetry.ink` gives
the pen-down odometry trace; :meth:`Telemetry.tracking_error` the distance from each sample
to the reference segment being executed (from point ``k-1`` to point ``k`` when the device
reports index ``k``: STATUS is taken part-way through a Tc tick, so the set-point the pen is
heading for and the one it left bound where it should be).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from protocol import messages as m

_BAM = 2.0 * np.pi / 2**32


@dataclass
class Telemetry:
    """STATUS samples (deduplicated by tick) and EVENTs as they arrived."""

    statuses: list[m.Status] = field(default_factory=list)
    events: list[m.Event] = field(default_factory=list)
    _newest: m.Status | None = field(default=None, init=False, repr=False)

    def add_status(self, status: m.Status) -> None:
        self.statuses.append(status)
        if self._newest is None or status.tick >= self._newest.tick:
            self._newest = status

    def rebooted(self) -> None:
        """The device rebooted: its tick count starts again, so the next STATUS is newest."""
        self._newest = None

    def add_event(self, event: m.Event) -> None:
        self.events.append(event)

    def count(self, kind: m.EventKind) -> int:
        return sum(1 for e in self.events if e.kind is kind)

    @property
    def last(self) -> m.Status | None:
        """The newest STATUS (highest tick): since protocol 1.2 the periodic ones travel
        unsequenced, so one may overtake an answer to STATUS_REQUEST being retransmitted."""
        return self._newest

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """Columns sorted by tick, one row per tick: tick, x_mm, y_mm, theta_rad, pen, index."""
        by_tick = {s.tick: s for s in self.statuses}
        rows = [by_tick[t] for t in sorted(by_tick)]
        theta = np.array([s.theta_bam for s in rows], np.float64) * _BAM
        return {
            "tick": np.array([s.tick for s in rows], np.float64),
            "x_mm": np.array([s.x_um for s in rows], np.float64) / 1000,
            "y_mm": np.array([s.y_um for s in rows], np.float64) / 1000,
            "theta_rad": np.angle(np.exp(1j * theta)),
            "pen": np.array([s.pen_down for s in rows], bool).astype(np.float64),
            "index": np.array([s.executing_index for s in rows], np.float64),
        }

    def ink(self) -> list[NDArray[np.float64]]:
        """Pen-down runs of the odometry trace, (n, 2) mm each."""
        a = self.arrays()
        xy = np.c_[a["x_mm"], a["y_mm"]]
        pen = a["pen"] > 0
        edges = np.flatnonzero(np.diff(np.concatenate(([0], pen.astype(np.int8), [0]))))
        return [xy[s:e] for s, e in zip(edges[::2], edges[1::2], strict=True)]

    def tracking_error(
        self, plan_xy: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(tick, error mm) for samples with a valid executing index."""
        a = self.arrays()
        idx = a["index"].astype(np.int64)
        ok = (idx >= 0) & (idx < len(plan_xy))
        idx = idx[ok]
        p = np.c_[a["x_mm"], a["y_mm"]][ok]
        b = np.asarray(plan_xy, np.float64)[idx]
        s = np.asarray(plan_xy, np.float64)[np.maximum(idx - 1, 0)]
        return a["tick"][ok], segment_distance(p, s, b)


def segment_distance(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Row-wise distance from points ``p`` to the segments ``a``–``b``."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.where(dd > 0, np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1), 0.0)
    q = a + np.clip(t, 0, 1)[:, None] * d
    return np.hypot(*(p - q).T)
