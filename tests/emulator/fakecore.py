"""A kinematic stand-in for the firmware core, to unit-test the emulator's plumbing.

The pen jumps to each point at its tick; no plant, no fixed point.  It implements
:class:`firmware_model.emulator.bridge.CoreLike` with the device semantics of
docs/ARCHITECTURE.md (one point per Tc, underrun, done, watchdog, ESTOP), so the adapter,
hold rule and runner can be tested independently of the real model.  Tests of the
"Must show" items use the real core.
"""

from __future__ import annotations

import hashlib
import struct
from collections import deque

import numpy as np
from numpy.typing import NDArray

from protocol import messages as m

S = m.DeviceState


class FakeCore:
    def __init__(self, capacity: int = 64, tc_cycles: int = 1_000_000, watchdog_ms: int = 1000):
        self.capacity = capacity
        self.tc = tc_cycles
        self.watchdog_cycles = watchdog_ms * 50_000
        self.cycle = 0
        self._state = S.IDLE
        self.buf: deque[tuple[int, m.Point]] = deque()
        self.expected = 0
        self.eoj_index: int | None = None
        self._executing = m.NO_INDEX
        self._executed = 0
        self.pos = (0, 0)
        self.pen = False
        self.ink: list[tuple[int, int]] = []
        self.events: list[tuple[m.Event, int]] = []
        self.last_feed = 0

    @property
    def state(self) -> m.DeviceState:
        return self._state

    @property
    def executing_index(self) -> int:
        return self._executing

    @property
    def free_slots(self) -> int:
        return self.capacity - len(self.buf)

    @property
    def points_executed(self) -> int:
        return self._executed

    def run_until(self, cycle: int) -> None:
        k = self.cycle // self.tc + 1
        while k * self.tc <= cycle:
            self._tick(k)
            k += 1
        self.cycle = cycle

    def _event(self, kind: m.EventKind, reason: int, tick: int) -> None:
        self.events.append((m.Event(kind, reason, self._executing, tick), tick * self.tc))

    def _tick(self, k: int) -> None:
        c = k * self.tc
        running = self._state in (S.RUNNING, S.UNDERRUN)
        if running and self.watchdog_cycles and c - self.last_feed >= self.watchdog_cycles:
            self._state = S.FAULT
            self.pen = False
            self._event(m.EventKind.WATCHDOG, m.FaultReason.WATCHDOG, k)
            return
        if self._state is S.IDLE and self.buf:
            self._state = S.RUNNING
        if self._state not in (S.RUNNING, S.UNDERRUN):
            return
        if self.buf:
            idx, p = self.buf.popleft()
            self._state = S.RUNNING
            self._executing = idx
            self._executed += 1
            self.pos = (p.x_um, p.y_um)
            self.pen = p.pen_down
            if self.pen:
                self.ink.append(self.pos)
            if idx == self.eoj_index:
                self._state = S.DONE
                self.pen = False
                self._event(m.EventKind.DONE, 0, k)
        elif self.eoj_index is None and self._state is S.RUNNING:
            self._state = S.UNDERRUN
            self._event(m.EventKind.UNDERRUN, 0, k)

    def push(self, batch: m.TrajectoryBatch) -> m.NakReason | None:
        if self._state in (S.ESTOP, S.FAULT):
            return m.NakReason.BAD_STATE
        if self._state is S.DONE:
            self._state = S.IDLE
            self.expected = 0
            self.eoj_index = None
        for i, p in enumerate(batch.points):
            idx = batch.first_index + i
            if idx != self.expected:
                continue
            if len(self.buf) >= self.capacity:
                return m.NakReason.BUFFER_FULL
            self.buf.append((idx, p))
            self.expected += 1
        if batch.end_of_job and batch.first_index + len(batch.points) == self.expected:
            self.eoj_index = self.expected - 1
        return None

    def pause(self) -> m.NakReason | None:
        if self._state not in (S.RUNNING, S.UNDERRUN):
            return m.NakReason.BAD_STATE
        self._state = S.PAUSED
        return None

    def resume(self) -> m.NakReason | None:
        if self._state is not S.PAUSED:
            return m.NakReason.BAD_STATE
        self._state = S.RUNNING
        return None

    def estop(self) -> m.NakReason | None:
        self._state = S.ESTOP
        self.pen = False
        self.buf.clear()
        self._event(m.EventKind.FAULT, m.FaultReason.ESTOP, self.cycle // self.tc)
        return None

    def configure(self, msg: m.Configure) -> m.NakReason | None:
        self.watchdog_cycles = msg.watchdog_ms * 50_000
        return None

    def set_pose(self, msg: m.SetPose) -> m.NakReason | None:
        self.pos = (msg.x_um, msg.y_um)
        return None

    def new_session(self) -> None:
        if self._state in (S.ESTOP, S.FAULT):
            self._state = S.IDLE

    def feed_watchdog(self, cycle: int) -> None:
        self.last_feed = cycle

    def pop_events(self) -> list[tuple[m.Event, int]]:
        out, self.events = self.events, []
        return out

    def status(
        self, *, crc_errors: int, frame_errors: int, duplicates: int, retransmits: int
    ) -> m.Status:
        return m.Status(
            self.cycle // self.tc,
            self._state,
            self.pen,
            self.pos[0],
            self.pos[1],
            0,
            0,
            0,
            len(self.buf),
            self._executing,
            crc_errors,
            frame_errors,
            duplicates,
            retransmits,
        )

    def ink_digest(self) -> bytes:
        h = hashlib.sha256()
        for x, y in self.ink:
            h.update(struct.pack("<ii", x, y))
        return h.digest()

    def sim_report(self, *, ink_ends: bool = False) -> m.SimReport:
        return m.SimReport(self.ink_digest(), 0, 0, 0, len(self.ink))

    def host_deadlines(self, now: int) -> tuple[int | None, int | None]:
        running = self._state in (S.RUNNING, S.UNDERRUN) or (self._state is S.IDLE and self.buf)
        if not running:
            return None, None
        next_tick = (now // self.tc + 1) * self.tc
        underrun = None if self.eoj_index is not None else next_tick + len(self.buf) * self.tc
        wd = self.last_feed + self.watchdog_cycles if self.watchdog_cycles else None
        return underrun, wd

    def quiet_until(self, now: int) -> int | None:
        """No promise beyond the next tick (its watchdog and DONE fall on any tick)."""
        return (now // self.tc + 1) * self.tc if self.busy() else None

    def busy(self) -> bool:
        return self._state in (S.RUNNING, S.UNDERRUN) or (self._state is S.IDLE and bool(self.buf))

    def ink_strokes(self) -> list[NDArray[np.float64]]:
        return [np.array(self.ink, dtype=float).reshape(-1, 2) / 1000]

    def trace(self) -> dict[str, NDArray[np.float64]]:
        return {"ink": np.array(self.ink, dtype=float).reshape(-1, 2) / 1000}
