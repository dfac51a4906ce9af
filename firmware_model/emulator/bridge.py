"""The adapter between protocol messages and the firmware model's :class:`DeviceCore`.

:class:`CoreLike` is the whole surface :class:`~firmware_model.emulator.device.EmulatedDevice`
needs from a device model; :class:`CoreBridge` implements it on
:class:`firmware_model.device.DeviceCore`:

============================ ==========================================================
message                      DeviceCore call (NAK reason if refused)
============================ ==========================================================
TRAJECTORY_BATCH             ``push_points`` (BAD_STATE in ESTOP/FAULT; BUFFER_FULL if
                             the in-order part did not fit)
PAUSE / RESUME / ESTOP       ``pause`` / ``resume`` / ``estop`` (BAD_STATE)
CONFIGURE                    ``configure_wire`` (d_max, ΔΘmax, PID gains, watchdog_ms,
                             since 1.1 the geometry r1, r2, L, D;
                             BAD_STATE while running, BAD_VALUE); ``k1``/``k2`` are
                             not used by the discrete law (eqs. 10-13)
SET_POSE                     ``set_pose`` (BAD_STATE while running or paused)
a new session (HELLO)        ``clear_fault`` if the device is in ESTOP or FAULT
every CRC-valid frame        ``kick_watchdog``
============================ ==========================================================

Units: µm and binary angles pass straight through; Q16.16 gains become floats at
configuration time only (the core turns them into its own fixed-point constants).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from firmware_model.device import TICK_FIELDS, DeviceCore
from firmware_model.plant_profile import IDEAL_PLANT, PlantProfile
from firmware_model.profile import RobotProfile
from protocol import messages as m
from protocol.errors import ConfigError, DeviceStateError

S = m.DeviceState


class CoreLike(Protocol):
    """What the emulated device needs from a device model (all times in cycles)."""

    @property
    def state(self) -> m.DeviceState: ...
    @property
    def executing_index(self) -> int: ...
    @property
    def free_slots(self) -> int: ...
    @property
    def points_executed(self) -> int: ...

    def run_until(self, cycle: int) -> None: ...
    def push(self, batch: m.TrajectoryBatch) -> m.NakReason | None: ...
    def pause(self) -> m.NakReason | None: ...
    def resume(self) -> m.NakReason | None: ...
    def estop(self) -> m.NakReason | None: ...
    def configure(self, msg: m.Configure) -> m.NakReason | None: ...
    def set_pose(self, msg: m.SetPose) -> m.NakReason | None: ...
    def new_session(self) -> None: ...
    def feed_watchdog(self, cycle: int) -> None: ...
    def pop_events(self) -> list[tuple[m.Event, int]]: ...
    def status(
        self, *, crc_errors: int, frame_errors: int, duplicates: int, retransmits: int
    ) -> m.Status: ...
    def sim_report(self, *, ink_ends: bool = False) -> m.SimReport: ...
    def ink_digest(self) -> bytes: ...
    def host_deadlines(self, now: int) -> tuple[int | None, int | None]: ...
    def quiet_until(self, now: int) -> int | None: ...
    def busy(self) -> bool: ...
    def ink_strokes(self) -> list[NDArray[np.float64]]: ...
    def trace(self) -> dict[str, NDArray[np.float64]]: ...


class CoreBridge:
    """:class:`CoreLike` on the fixed-point DeviceCore (see the module docstring)."""

    def __init__(
        self,
        profile: RobotProfile,
        *,
        seed: int = 0,
        record: bool = False,
        plant: PlantProfile = IDEAL_PLANT,
    ) -> None:
        self.core = DeviceCore(profile, seed=seed, record=record, plant=plant)
        self._tc = profile.tc_cycles  # fixed at power-up (DeviceCore.configure)
        self._last_kick = 0
        #: Every point appended to the buffer in this job, in index order (x_um, y_um, pen):
        #: what the device was given to execute, for checking that nothing corrupt got in.
        self.job_points: list[tuple[int, int, bool]] = []

    # ----------------------------------------------------------------- read-outs

    @property
    def state(self) -> m.DeviceState:
        return self.core.status_state()

    @property
    def executing_index(self) -> int:
        return self.core.executing_index

    @property
    def free_slots(self) -> int:
        return self.core.free_slots

    @property
    def points_executed(self) -> int:
        """Points of this job taken up for execution (indices run 0, 1, 2, ...)."""
        return self.core.executing_index + 1

    # ----------------------------------------------------------------- time

    def run_until(self, cycle: int) -> None:
        self.core.run_until(cycle)

    # ----------------------------------------------------------------- commands

    def push(self, batch: m.TrajectoryBatch) -> m.NakReason | None:
        before = self.core.state
        pts = [(p.x_um, p.y_um, p.pen_down) for p in batch.points]
        try:
            taken = self.core.push_points(batch.first_index, pts, batch.end_of_job)
        except DeviceStateError:
            return m.NakReason.BAD_STATE
        if before is not S.RUNNING and self.core.state is S.RUNNING:
            self._last_kick = self.core.cycle  # a new job restarts the watchdog
            self.job_points = []
        after = self.core.next_index
        if taken:
            first = after - taken - batch.first_index
            self.job_points.extend(pts[first : first + taken])
        if batch.first_index <= after < batch.first_index + len(pts):
            return m.NakReason.BUFFER_FULL  # in-order points were left out: no free slots
        return None

    def pause(self) -> m.NakReason | None:
        return self._call(self.core.pause)

    def resume(self) -> m.NakReason | None:
        reason = self._call(self.core.resume)
        if reason is None:
            self._last_kick = self.core.cycle
        return reason

    def estop(self) -> m.NakReason | None:
        return self._call(self.core.estop)

    def configure(self, msg: m.Configure) -> m.NakReason | None:
        try:
            self.core.configure_wire(
                d_max_um=msg.limits.d_max_um,
                wheel_step_max=msg.limits.wheel_step_max,
                kp_q16=msg.gains.kp_q16,
                ki_q16=msg.gains.ki_q16,
                kd_q16=msg.gains.kd_q16,
                watchdog_ms=msg.watchdog_ms,
                geometry_nm=None
                if (g := msg.geometry) is None
                else (g.r1_nm, g.r2_nm, g.l_nm, g.d_nm),
            )
        except DeviceStateError:
            return m.NakReason.BAD_STATE
        except ConfigError:
            return m.NakReason.BAD_VALUE
        return None

    def set_pose(self, msg: m.SetPose) -> m.NakReason | None:
        return self._call(lambda: self.core.set_pose(msg.x_um, msg.y_um, msg.theta_bam))

    def new_session(self) -> None:
        if self.core.state in (S.ESTOP, S.FAULT):
            self.core.clear_fault()

    def feed_watchdog(self, cycle: int) -> None:
        self.core.kick_watchdog()
        self._last_kick = cycle

    @staticmethod
    def _call(fn: object) -> m.NakReason | None:
        try:
            fn()  # type: ignore[operator]
        except DeviceStateError:
            return m.NakReason.BAD_STATE
        return None

    # ----------------------------------------------------------------- messages

    def pop_events(self) -> list[tuple[m.Event, int]]:
        """Events since the last call, each with the cycle it happened at."""
        events = self.core.pop_events()
        if not events:  # nearly every call: skip building a list
            return []
        return [
            (m.Event(ev.kind, int(ev.reason), ev.index, ev.tick & 0xFFFF_FFFF), ev.cycle)
            for ev in events
        ]

    def status(
        self, *, crc_errors: int, frame_errors: int, duplicates: int, retransmits: int
    ) -> m.Status:
        tick, state, pen, x_um, y_um, theta, w1, w2, level, executing = self.core.telemetry()
        return m.Status(
            tick=tick & 0xFFFF_FFFF,
            state=state,
            pen_down=pen,
            x_um=x_um,
            y_um=y_um,
            theta_bam=theta,
            wheel1=_s32(w1),
            wheel2=_s32(w2),
            buffer_level=level,
            executing_index=executing,
            crc_errors=crc_errors & 0xFFFF_FFFF,
            frame_errors=frame_errors & 0xFFFF_FFFF,
            duplicates=duplicates & 0xFFFF_FFFF,
            retransmits=retransmits & 0xFFFF_FFFF,
        )

    def sim_report(self, *, ink_ends: bool = False) -> m.SimReport:
        err = self.core.tracking_error()
        ends = None
        strokes = [s for s in self.core.ink_strokes() if len(s)]
        if ink_ends and strokes:
            first, last = strokes[0][0], strokes[-1][-1]
            ends = m.InkEnds(*(math.floor(v * 1000.0 + 0.5) for v in (*first, *last)))
        return m.SimReport(
            ink_sha256=self.core.ink_digest(),
            ink_length_um=min(self.core.ink_length_um(), 0xFFFF_FFFF),
            max_error_um=min(err.max_um, 0xFFFF_FFFF),
            rms_error_um=min(err.rms_um, 0xFFFF_FFFF),
            samples=err.samples,
            ink_ends=ends,
        )

    def ink_digest(self) -> bytes:
        return self.core.ink_digest()

    # ----------------------------------------------------------------- hold support

    def host_deadlines(self, now: int) -> tuple[int | None, int | None]:
        """(earliest underrun tick, watchdog expiry) while running; None where not pending.

        The underrun bound assumes one point per Tc, the fastest the core consumes them."""
        core = self.core
        if core.state is not S.RUNNING:
            return None, None
        underrun = None if core.end_of_job_buffered else self._buffer_runs_dry(now)
        wd = core.watchdog_cycles
        return underrun, (self._last_kick + wd if wd else None)

    def _buffer_runs_dry(self, now: int) -> int:
        """The first Tc tick that could find the buffer empty: the core takes at most one
        point per tick, so not before the next tick plus the buffer level."""
        tc = self._tc
        return (now // tc + 1 + self.core.buffer_level) * tc

    def quiet_until(self, now: int) -> int | None:
        """While running: up to that tick the core raises no event (DONE and UNDERRUN need an
        empty buffer; the watchdog is the device's own step boundary) and frees at most one
        slot per Tc tick.  None when no tick can do either (not running)."""
        if self.core.state is not S.RUNNING:
            return None
        return self._buffer_runs_dry(now)

    def busy(self) -> bool:
        return self.core.state is S.RUNNING

    # ----------------------------------------------------------------- outputs

    def ink_strokes(self) -> list[NDArray[np.float64]]:
        return self.core.ink_strokes()

    def trace(self) -> dict[str, NDArray[np.float64]]:
        """Per-tick columns ``tick_<field>`` (TICK_FIELDS) and the 1 ms path ``path_*``
        (empty unless the bridge was built with ``record=True``)."""
        rows = self.core.tick_records()
        out = {f"tick_{name}": rows[:, i] for i, name in enumerate(TICK_FIELDS)}
        cycles, path = self.core.true_path()
        clock = self.core.profile.clock_hz
        out["tick_t_s"] = rows[:, 0] / clock
        out["path_t_s"] = cycles / clock
        out["path_x_mm"] = path[:, 0]
        out["path_y_mm"] = path[:, 1]
        out["path_contact"] = path[:, 2]
        return out


def _s32(v: int) -> int:
    v &= 0xFFFF_FFFF
    return v - (1 << 32) if v & 0x8000_0000 else v
