"""The device core: the robot's FPGA controller and its plant, stepped on the 50 MHz cycle count.

:class:`DeviceCore` is what the emulator (firmware_model/emulator) puts a protocol and a pty in
front of, and what :func:`firmware_model.sim.simulate` drives headless.  It takes commands that
the protocol layer has already decoded and range-checked.  Time only moves in
:meth:`DeviceCore.run_until`; commands act at the current cycle.

Scheduling (integer cycles, Ts = ``profile.ts_cycles``, Tc = ``profile.tc_cycles``, latencies
L_PID = 16 and L_TRAJ = 1024 from :mod:`firmware_model.latency`), exactly what the RTL does:

* **Ts strobe** at every positive multiple c of Ts (50 000): both PIDs sample the encoder
  counters at c and read the set-points as committed at c.  Their new PWM duties (and the
  PID registers: integrators, previous counts, speeds) take effect at c + L_PID.  The plant
  is integrated over [c, c + L_PID) with the previous duties and over [c + L_PID, c + Ts) with
  the new ones.
* **Tc strobe** at every positive multiple c of Tc (1 000 000; always a Ts strobe too): the
  trajectory law and odometry sample the *same* encoder snapshot as the PID at c and the
  point at the buffer head; they commit the odometry registers (x_b, y_b, θ, pen estimate,
  previous counts), the set-point accumulators and the step registers at c + L_TRAJ.  So the
  PID at c still uses the old set-points and the PID at c + Ts is the first to use the new
  ones.  (A profile whose Ts is not longer than L_TRAJ, a tiny test clock, sees the commit
  at the next Ts strobe.)
* A read (:meth:`DeviceCore.status`) at a cycle in [c, c + L_TRAJ) sees the trajectory unit's
  registers as before the strobe.  A command that writes them in that window (SET_POSE,
  ESTOP, a watchdog trip, placing the robot) cancels the pending commit first, so the
  odometry integrates that Tc's motion at the next strobe instead (nothing is lost).
* The watchdog is checked at Ts strobes, before the Tc strobe of the same cycle: a trip at c
  freezes the set-points at the snapshot of c and the law does not run at c.

:meth:`DeviceCore.register_trace` (``record_registers=True``) exports every architectural
register (:data:`firmware_model.ctrl_layout.ARCH_REGISTERS`) after every Ts strobe's commits
(row k holds the registers in cycles [c_k + L, c_k + Ts), L the strobe's latency), with the
stimulus the law saw, for the RTL co-simulation (``firmware_model/rtl/cosim.py``).

Device semantics (ARCHITECTURE.md): the job starts when point 0 arrives in IDLE or DONE; each
Tc tick executes the point at the buffer head (a point farther than d_max takes several ticks
of intermediate targets).  When a point's pen flag differs from the servo, the device commands
the servo and holds its set-points for ``pen_settle_ms`` before moving.  An empty buffer without
end-of-job is an underrun (EVENT once, state UNDERRUN, set-points held, pen unchanged).  After
the end-of-job point: pen up, settle, EVENT done, state DONE.  PAUSE holds set-points (pen
unchanged).  ESTOP and the watchdog lift the pen, freeze the set-points at the present encoder
counts, flush the buffer and stop (ESTOP / FAULT); :meth:`DeviceCore.clear_fault` returns to
IDLE.  The servo (PID) always runs, so a stopped robot holds position.

The physical robot (plant geometry, motors) is fixed at construction; :meth:`configure`
changes what the *firmware* believes and uses (limits, gains, timeouts, even r, L, D).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from firmware_model import ctrl_fixed, ctrl_float, fastrun, jobstore
from firmware_model.buffer import IndexBuffer
from firmware_model.ctrl_layout import (
    CS_DT,
    CS_DX,
    CS_DY,
    CS_ENC,
    CS_FLAGS,
    CS_N_CLAMP,
    CS_N_DMAX,
    CS_PX,
    CS_PY,
    CS_SIZE,
    CS_SP,
    CS_TH,
    N_ARCH,
    TRAJ_INDEX,
)
from firmware_model.device_types import DeviceEvent, DeviceStatus, TrackingStats
from firmware_model.ink import Ink
from firmware_model.latency import L_TRAJ
from firmware_model.params import fixed_params, float_params, pos_to_um
from firmware_model.plant import (
    PS_CONTACT,
    PS_YAW,
    encoder,
    new_plant_state,
    pen_position,
    place,
    plant_params,
    wheel_angle,
)
from firmware_model.plant_profile import IDEAL_PLANT, PlantProfile
from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.qformats import POS
from firmware_model.rowlog import RowLog
from protocol.errors import DeviceStateError
from protocol.messages import DeviceState, EventKind, FaultReason

_BAM_PER_RAD = 2.0**32 / (2.0 * math.pi)
_RUNNING = int(DeviceState.RUNNING)
_UNDERRUN = int(DeviceState.UNDERRUN)
_IDLE = int(DeviceState.IDLE)
_POS_PER_MM = 1000.0 * 2**POS.frac
_POS_MIN = POS.min_int
_POS_MAX = POS.max_int

#: What :meth:`DeviceCore.telemetry` returns: tick, state (as STATUS reports it), pen command,
#: x_um, y_um, theta_bam, wheel1, wheel2, buffer level, executing index.
Telemetry = tuple[int, DeviceState, bool, int, int, int, int, int, int, int]

#: Columns of :meth:`DeviceCore.tick_records` (one row per Tc tick while a job is active).
TICK_FIELDS = (
    "cycle",
    "state",
    "index",  # executing point index, -1 if none
    "control",  # 1 if the law ran this tick
    "reached",  # 1 if this step reaches the point (it is done)
    "ref_x",  # the executing point, mm
    "ref_y",
    "true_x",  # plant pen tip at the tick, mm
    "true_y",
    "true_yaw",  # rad
    "est_x",  # odometry pen estimate at the tick (before the step), mm
    "est_y",
    "est_yaw",  # rad, in [0, 2pi) for the fixed model
    "step_x",  # commanded pen step Δx, Δy after the d_max rule, mm
    "step_y",
    "wheel1",  # encoder counters
    "wheel2",
    "setpoint1",  # wheel set-points after the step, counts
    "setpoint2",
    "dtheta1",  # ΔΘ1, ΔΘ2 after the clamp, counts
    "dtheta2",
    "wheel1_rad",  # true wheel angles
    "wheel2_rad",
    "pen_down",  # servo command
    "contact",  # pen on paper
)


class RegisterTrace(NamedTuple):
    """Per Ts strobe k: its cycle, the registers after it (ctrl_layout.ARCH_REGISTERS order),
    whether it was a Tc strobe and the law's (tx, ty, control) there; ``cs0`` the whole
    controller state before strobe 0.  The encoder snapshot of strobe k is the row's
    ``pid_prev1``/``pid_prev2``.  The rows are a pure function of ``cs0`` and the stimulus
    (:func:`firmware_model.datapath.run_counts`) while no command writes the registers
    between strobes (SET_POSE, ESTOP, a watchdog trip)."""

    cycles: NDArray[np.int64]
    regs: NDArray[np.int64]
    traj: NDArray[np.int64]
    target: NDArray[np.int64]
    cs0: NDArray[np.int64]


#: Most Tc ticks per kernel call of :meth:`DeviceCore.run_until`'s fast path (as many ticks'
#: worth of Ts strobes; a call that begins mid-tick touches one tick more).
_FAST_TICKS = 256


class _Point(NamedTuple):
    x: Any  # POS int (fixed) or mm float (reference)
    y: Any
    pen: bool
    x_mm: float
    y_mm: float


class DeviceCore:
    """The cycle-accurate device: controller (fixed point or float reference) plus plant.

    ``seed`` sets the encoders' initial phase within a count and draws the unit's
    manufacturing spread from ``plant`` (the physical world; default: the ideal plant).
    ``fixed=False`` runs the float64 reference controller on the same plant.
    ``record=True`` keeps one row per Tc tick
    (:data:`TICK_FIELDS`) and the whole 1 ms true path, for :mod:`firmware_model.sim`;
    ``record_registers=True`` (fixed model) keeps :meth:`register_trace`.
    ``fast=False`` steps every Tc tick in Python (the reference for :mod:`firmware_model.fastrun`,
    which otherwise runs a RUNNING fixed-point device's strobes, whole ticks or not, in kernel
    calls of up to ``_FAST_TICKS`` ticks, leaving UNDERRUN, DONE and the watchdog to Python).
    """

    def __init__(
        self,
        profile: RobotProfile = DEFAULT_PROFILE,
        *,
        seed: int = 0,
        fixed: bool = True,
        record: bool = False,
        record_registers: bool = False,
        plant: PlantProfile = IDEAL_PLANT,
        fast: bool = True,
    ) -> None:
        self.plant_profile = profile
        self.plant = plant
        self.fixed = fixed
        self.record = record
        self._fp = plant_params(profile, plant, seed)
        self._ps = new_plant_state(seed)
        self._k: ModuleType = ctrl_fixed if fixed else ctrl_float
        self._cs: NDArray[Any] = np.zeros(CS_SIZE, dtype=np.int64 if fixed else np.float64)
        self._apply_profile(profile)
        # The buffer holds point indices; the points themselves are in the job store:
        # _job[i] = (x, y, pen) as the controller takes them (POS for the fixed model, µm for
        # the reference), _job_mm[i] = (x, y) in mm.
        self._buffer = IndexBuffer(profile.buffer_capacity)
        self._job = np.zeros((64, 3), dtype=np.int64)
        self._job_mm = np.zeros((64, 2))
        self._cycle = 0
        self._next_pid = self._ts
        self._state = DeviceState.IDLE
        self._fault = FaultReason.NONE
        self._target = -1  # index of the latched point, -1 if none
        self._executing = -1
        self._underrun = False
        self._underruns = 0
        self._pen_cmd = False
        self._contact = False
        self._contact_at: int | None = None  # pending contact change
        self._contact_since = 0  # cycle the present contact state began
        self._settle_until: int | None = None
        self._last_kick = 0
        self._events: list[DeviceEvent] = []
        self._ink = Ink()
        self._err_ref = -1  # the point reached at the last tick, -1 if none
        # True pen - reached point (mm), rows [0, _err_fill) not folded yet; the kernel and
        # the Python loop both append here, so the samples stay in tick order.
        self._err_new = np.zeros((16 * _FAST_TICKS, 2))
        self._err_fill = 0
        self._err_max = 0.0
        self._err_sq = 0.0
        self._err_n = 0
        self._scratch = np.zeros((self._tc // self._ts, 3))
        self.record_registers = record_registers and fixed
        rows = self._tc // self._ts if self.record_registers else 0
        self._regs: NDArray[Any] = np.zeros((rows, N_ARCH), dtype=self._cs.dtype)
        self._reg_rows: list[NDArray[Any]] = []
        self._reg_stim: list[tuple[int, int, int, int, int]] = []  # tick, traj, tx, ty, control
        self._reg_ticks = 0
        self._reg_cs0: NDArray[Any] | None = None
        self._pre: NDArray[Any] = self._cs.copy()  # trajectory registers before the last Tc
        self._commit_at = 0  # cycle at which the last Tc strobe's results commit
        self._rows = RowLog(len(TICK_FIELDS), 1 << 14 if record else 0)  # one row per Tc tick
        self._fast = fast and fixed and not self.record_registers
        self._n_ts = self._tc // self._ts
        self._fast_max = _FAST_TICKS * self._n_ts  # most strobes per kernel call
        # Not recording, the kernel writes the pen samples into a block that the ink keeps
        # views of (its filled rows never change); a full block is left to those views.
        self._kblock = np.empty((4 * self._fast_max, 3))
        self._kpos = 0  # the block's first free row
        self._ks_in: tuple[int, ...] = ()  # the job-control state last put into _ks
        self._no_rows = np.zeros((0, fastrun.N_FIELDS))
        self._no_regs = np.zeros((0, N_ARCH), dtype=np.int64)
        self._kcuts = np.zeros(_FAST_TICKS + 1, dtype=np.int64)
        self._ks = np.zeros(fastrun.KS_SIZE, dtype=np.int64)
        self.fast_ticks = 0  # Tc ticks run by the kernel (the rest went tick by tick)
        self._path = RowLog(3, 1 << 18 if record else 0)  # the pen tip (x, y, contact) per Ts
        self._path_cycle0 = self._ts  # one sample per PID tick, at the tick
        self.set_pose(0, 0, 0)

    # ---- configuration --------------------------------------------------------------------

    def _apply_profile(self, p: RobotProfile) -> None:
        self.profile = p
        self._params: NDArray[Any] = fixed_params(p) if self.fixed else float_params(p)
        self._ts = p.ts_cycles
        self._tc = p.tc_cycles
        self._wd_cycles = p.cycles(p.watchdog_ms)
        self._settle_cycles = p.cycles(p.pen_settle_ms)

    def configure(self, **changes: Any) -> RobotProfile:
        """Change firmware parameters (RobotProfile field names); not while running/paused.

        ConfigError for a bad value, DeviceStateError in a wrong state.  Returns the new
        firmware profile.  ``buffer_capacity`` may change only with an empty buffer.
        """
        self._require_stopped("configure")
        new = self.profile.replace(**changes)
        if new.tc_cycles != self._tc or new.ts_cycles != self._ts:
            raise DeviceStateError("Tc and Ts are fixed at power-up")
        if new.buffer_capacity != self._buffer.capacity:
            if self._buffer.level:
                raise DeviceStateError("buffer_capacity can change only with an empty buffer")
            self._buffer = IndexBuffer(new.buffer_capacity)
        self._apply_profile(new)
        return new

    def configure_wire(
        self,
        *,
        d_max_um: int,
        wheel_step_max: int,
        kp_q16: int,
        ki_q16: int,
        kd_q16: int,
        watchdog_ms: int,
        geometry_nm: tuple[int, int, int, int] | None = None,
    ) -> RobotProfile:
        """CONFIGURE in wire units (protocol.messages.Configure): d_max in µm, ΔΘmax in counts
        per Tc, PID gains in unsigned Q16.16 (exactly the GAIN registers), watchdog in ms;
        protocol 1.1's geometry ``(r1, r2, L, D)`` in nm if given (None keeps it)."""
        geometry: dict[str, float] = {}
        if geometry_nm is not None:
            r1, r2, ll, d = (v / 1e6 for v in geometry_nm)
            geometry = {"r1_mm": r1, "r2_mm": r2, "l_mm": ll, "d_mm": d}
        return self.configure(
            **geometry,
            d_max_mm=d_max_um / 1000.0,
            wheel_step_max_rad=wheel_step_max * 2.0 * math.pi / self.profile.counts_per_wheel_rev,
            pid_kp=kp_q16 / 65536.0,
            pid_ki=ki_q16 / 65536.0,
            pid_kd=kd_q16 / 65536.0,
            watchdog_ms=watchdog_ms,
        )

    def _require_stopped(self, what: str) -> None:
        if self._state in (DeviceState.RUNNING, DeviceState.PAUSED):
            raise DeviceStateError(f"{what} is not allowed while {self._state.name.lower()}")

    # ---- poses ----------------------------------------------------------------------------

    def place_robot(self, x_mm: float, y_mm: float, yaw_rad: float) -> None:
        """Put the physical robot down (pen tip at (x, y), yaw), motors at rest; not running.

        Only an emulator can do this; the odometry does not change (see :meth:`set_pose`).
        """
        self._require_stopped("place_robot")
        place(self._ps, self._fp, x_mm, y_mm, yaw_rad)
        self._cancel_pending()
        self._k.freeze(self._cs, self._ps, self._fp)

    def set_pose(self, x_um: int, y_um: int, theta_bam: int, *, place_plant: bool = True) -> None:
        """SET_POSE: the odometry's pen tip and yaw.  With ``place_plant`` (default) the
        virtual robot is also put there, as a user placing the robot at the pose would."""
        self._require_stopped("set_pose")
        theta_bam &= 0xFFFF_FFFF
        if place_plant:
            self.place_robot(x_um / 1000.0, y_um / 1000.0, theta_bam / _BAM_PER_RAD)
        self._cancel_pending()
        self._k.freeze(self._cs, self._ps, self._fp)
        if self.fixed:
            self._k.set_pose(
                self._cs,
                self._params,
                self._ps,
                self._fp,
                self._to_pos(x_um),
                self._to_pos(y_um),
                theta_bam,
            )
        else:
            self._k.set_pose(
                self._cs,
                self._params,
                self._ps,
                self._fp,
                x_um / 1000.0,
                y_um / 1000.0,
                theta_bam / _BAM_PER_RAD,
            )

    def _to_pos(self, um: int) -> int:
        pos = um << POS.frac
        if not _POS_MIN <= pos <= _POS_MAX:
            self._cs[CS_FLAGS] |= ctrl_fixed.FLAG_TARGET
            pos = min(_POS_MAX, max(_POS_MIN, pos))
        return pos

    # ---- commands -------------------------------------------------------------------------

    def push_points(
        self, first_index: int, points: Sequence[tuple[int, int, bool]], end_of_job: bool
    ) -> int:
        """TRAJECTORY_BATCH: points ``(x_um, y_um, pen_down)`` numbered from ``first_index``.

        Appends only the in-order part that fits (idempotent); returns how many points were
        newly appended.  Index 0 in IDLE or DONE starts a new job.  DeviceStateError in
        ESTOP or FAULT.
        """
        if self._state in (DeviceState.ESTOP, DeviceState.FAULT):
            raise DeviceStateError(f"no trajectory accepted in state {self._state.name}")
        if self._state in (DeviceState.IDLE, DeviceState.DONE):
            if first_index != 0:
                return 0
            self._start_job()
        n = len(points)
        if not n:
            return self._buffer.take(first_index, 0, end_of_job)
        raw = None
        try:
            if isinstance(points, np.ndarray):
                raw = np.asarray(points, dtype=np.int64).reshape(n, 3)
            else:  # a flat list converts at about half the cost of a list of tuples
                raw = np.array([v for p in points for v in p], dtype=np.int64).reshape(n, 3)
            lo, hi = jobstore.xy_bounds(raw)
            small = lo > -(1 << 40) and hi < 1 << 40  # the shift cannot overflow
        except OverflowError:
            small = False
        clip = False
        if not small:  # Python ints of any size, one by one
            mm = np.array([(x / 1e3, y / 1e3) for x, y, _ in points], dtype=np.float64)
            fx = self.fixed  # the reference controller takes mm (below), not these
            conv = np.array(
                [
                    (self._to_pos(int(x)) if fx else 0, self._to_pos(int(y)) if fx else 0, p)
                    for x, y, p in points
                ],
                dtype=np.int64,
            )
            conv[:, 2] = conv[:, 2] != 0
        elif self.fixed and (lo << POS.frac < _POS_MIN or hi << POS.frac > _POS_MAX):
            self._cs[CS_FLAGS] |= ctrl_fixed.FLAG_TARGET
            clip = True
        first_new = self._buffer.next_index
        taken = self._buffer.take(first_index, n, end_of_job)
        if taken:
            if len(self._job) < first_new + taken:
                size = max(2 * len(self._job), first_new + taken)
                job, job_mm = np.zeros((size, 3), dtype=np.int64), np.zeros((size, 2))
                job[:first_new] = self._job[:first_new]
                job_mm[:first_new] = self._job_mm[:first_new]
                self._job, self._job_mm = job, job_mm
            src = first_new - first_index
            if raw is not None and small:
                jobstore.store_points(
                    raw,
                    self._job,
                    self._job_mm,
                    first_new,
                    src,
                    taken,
                    POS.frac,
                    _POS_MIN,
                    _POS_MAX,
                    self.fixed,
                    clip,
                )
            else:
                self._job[first_new : first_new + taken] = conv[src : src + taken]
                self._job_mm[first_new : first_new + taken] = mm[src : src + taken]
        return taken

    def _point_at(self, i: int) -> _Point:
        """Point ``i`` of the job, as the controller takes it."""
        x, y, pen = self._job[i].tolist()
        x_mm, y_mm = self._job_mm[i].tolist()
        if self.fixed:
            return _Point(x, y, bool(pen), x_mm, y_mm)
        return _Point(x_mm, y_mm, bool(pen), x_mm, y_mm)

    def _start_job(self) -> None:
        self._buffer.clear()
        self._state = DeviceState.RUNNING
        self._fault = FaultReason.NONE
        self._target = -1
        self._executing = -1
        self._underrun = False
        self._underruns = 0
        self._settle_until = None
        self._last_kick = self._cycle
        self._ink.start_job()
        self._err_ref = -1
        self._err_fill = 0
        self._err_max = self._err_sq = 0.0
        self._err_n = 0

    def pause(self) -> None:
        """PAUSE: hold the set-points, keep the pen and the buffer (RUNNING only)."""
        if self._state is not DeviceState.RUNNING:
            raise DeviceStateError(f"PAUSE needs RUNNING, state is {self._state.name}")
        self._state = DeviceState.PAUSED

    def resume(self) -> None:
        """RESUME after PAUSE; the watchdog restarts from now."""
        if self._state is not DeviceState.PAUSED:
            raise DeviceStateError(f"RESUME needs PAUSED, state is {self._state.name}")
        self._state = DeviceState.RUNNING
        self._last_kick = self._cycle

    def estop(self) -> None:
        """ESTOP (any state): pen up, set-points frozen, buffer flushed, state ESTOP."""
        self._trip(self._cycle, EventKind.FAULT, FaultReason.ESTOP)

    def clear_fault(self) -> None:
        """Leave ESTOP or FAULT for IDLE."""
        if self._state not in (DeviceState.ESTOP, DeviceState.FAULT):
            raise DeviceStateError(f"nothing to clear in state {self._state.name}")
        self._state = DeviceState.IDLE
        self._fault = FaultReason.NONE

    def kick_watchdog(self) -> None:
        """A valid frame arrived: restart the watchdog."""
        self._last_kick = self._cycle

    def _trip(self, cycle: int, kind: EventKind, reason: FaultReason) -> None:
        self._command_pen(False, cycle)
        self._cancel_pending()
        self._k.freeze(self._cs, self._ps, self._fp)
        self._buffer.flush()
        self._target = -1
        self._settle_until = None
        self._err_ref = -1
        self._state = DeviceState.ESTOP if reason is FaultReason.ESTOP else DeviceState.FAULT
        self._fault = reason
        self._emit(kind, reason, cycle)

    def _emit(self, kind: EventKind, reason: FaultReason, cycle: int) -> None:
        self._events.append(DeviceEvent(kind, reason, self._executing, cycle // self._tc, cycle))

    def pop_events(self) -> list[DeviceEvent]:
        """Events since the last call, oldest first."""
        out, self._events = self._events, []
        return out

    # ---- time -----------------------------------------------------------------------------

    @property
    def cycle(self) -> int:
        """The present clock cycle."""
        return self._cycle

    def next_tick_cycle(self) -> int:
        """Cycle of the next PID tick (every Ts)."""
        return self._next_pid

    def next_traj_tick_cycle(self) -> int:
        """Cycle of the next trajectory tick (every Tc)."""
        return (self._next_pid + self._tc - 1) // self._tc * self._tc

    def run_until(self, cycle: int) -> None:
        """Advance to ``cycle``, running every tick at or before it."""
        if cycle < self._cycle:
            raise ValueError(f"time runs forward: {cycle} < {self._cycle}")
        ts = self._ts
        tc = self._tc
        fast = self._fast
        while self._next_pid <= cycle:
            c = self._next_pid
            self._cycle = c
            if fast:
                ran, fast = self._run_fast(c, cycle)
                if ran:
                    continue
            traj = c % tc == 0
            point = self._select_point(c) if traj and self._state is DeviceState.RUNNING else None
            n = (min(cycle, (c // tc + 1) * tc - 1) - c) // ts + 1
            if self._state is DeviceState.RUNNING and self._wd_cycles:
                deadline = self._last_kick + self._wd_cycles
                if c >= deadline:
                    self._trip(c, EventKind.WATCHDOG, FaultReason.WATCHDOG)
                    point = None  # the trip precedes the law at this strobe
                else:
                    n = min(n, -(-(deadline - c) // ts))
            if self._contact_at is not None:
                if c >= self._contact_at:
                    self._contact = self._pen_cmd
                    self._contact_since = self._contact_at
                    self._contact_at = None
                else:  # the samples of this call, at c + j Ts, must all precede the change
                    n = min(n, -(-(self._contact_at - c) // ts))
            if traj:
                self._traj_tick(c, n, point)
            else:
                self._servo(n, 0, None)
            self._next_pid = c + n * ts
            if self._state is not DeviceState.RUNNING:
                fast = self._fast  # after DONE or a trip the kernel can take the strobes again
        self._cycle = cycle

    def _run_fast(self, c: int, cycle: int) -> tuple[bool, bool]:
        """The strobes from the strobe ``c`` up to ``cycle`` in one kernel call
        (:mod:`firmware_model.fastrun`).  Returns whether it ran any, and whether the
        kernel may take the next strobe (False: it stopped at one the Python loop must take,
        an UNDERRUN, DONE or the watchdog, and nothing in this call can change that)."""
        ts = self._ts
        n = (cycle - c) // ts + 1
        on = self._state is DeviceState.RUNNING
        if on:
            state = _UNDERRUN if self._underrun else _RUNNING
            if self._wd_cycles:  # every strobe of the stretch precedes the watchdog's expiry
                n = min(n, -(-(self._last_kick + self._wd_cycles - c) // ts))
                if n <= 0:
                    return False, False
        else:
            state = int(self._state)
        ks = self._ks
        ks_in = (
            self._target,
            self._pen_cmd,
            self._contact,
            -1 if self._contact_at is None else self._contact_at,
            self._contact_since,
            -1 if self._settle_until is None else self._settle_until,
            self._err_ref,
            state,
            self._executing,
        )
        if ks_in != self._ks_in:  # else ks[:9] holds it already (the last call's way out)
            ks[:9] = ks_in
            self._ks_in = ks_in
        buf = self._buffer
        n = min(n, self._fast_max)
        if self._err_fill + _FAST_TICKS > len(self._err_new):  # room for a sample per tick
            self._fold_errors()
        # Recording, the kernel writes the path and rows into the logs themselves.
        if self.record:
            kpath = self._path.reserve(n)
            data, row0 = self._path.data, len(self._path)
            krows = self._rows.reserve(n // self._n_ts + 1)
        else:
            if self._kpos + n > len(self._kblock):
                self._kblock = np.empty_like(self._kblock)
                self._kpos = 0
            data, row0 = self._kblock, self._kpos
            kpath = data[row0 : row0 + n]
            krows = self._no_rows
        done = fastrun.run_ticks(
            n,
            c,
            self._tc,
            ts,
            self._settle_cycles,
            _RUNNING,
            on,
            _IDLE,
            ks,
            self._cs,
            self._params,
            self._ps,
            self._fp,
            self._pre,
            self._job,
            self._job_mm,
            buf.head,
            buf.level,
            _POS_PER_MM,
            _BAM_PER_RAD,
            kpath,
            krows,
            self._err_new[self._err_fill :],
            self._kcuts,
            self._no_regs,
        )
        if not done:
            return False, False
        out = ks.tolist()
        self._ks_in = tuple(out[:9])
        target, pen, contact, contact_at, since, settle, err_ref, _, executing = self._ks_in
        popped, n_err, n_cuts, ticks, rows = out[9:]
        self.fast_ticks += ticks
        if popped:
            buf.drop(popped)
            self._underrun = False
        self._target = target
        self._pen_cmd = bool(pen)
        self._contact = bool(contact)
        self._contact_at = None if contact_at < 0 else contact_at
        self._contact_since = since
        self._settle_until = None if settle < 0 else settle
        self._err_ref = err_ref
        self._executing = executing
        self._err_fill += n_err
        runs: list[tuple[int, int]] = [(0, done)]
        if n_cuts:  # the contact changes: one ink run per stretch of one contact
            cuts = self._kcuts[:n_cuts].tolist()
            runs = list(zip([0, *cuts], [*cuts, done], strict=True))
        for a, b in runs:  # the filled rows never change: the ink keeps views
            self._ink.add_rows(data, row0 + a, row0 + b, bool(kpath[a, 2]))
        if self.record:
            self._path.commit(done)
            self._rows.commit(rows)
        else:
            self._kpos = row0 + done
        last = c + (done - 1) * ts
        if ticks:
            self._commit_at = last - last % self._tc + min(L_TRAJ, ts)
        self._cycle = last
        self._next_pid = last + ts
        return True, done == n

    def _servo(self, n: int, traj: int, point: _Point | None) -> int:
        """``n`` Ts periods in one kernel call from the strobe at the present cycle."""
        scratch = self._path.reserve(n) if self.record else self._scratch
        if point is None:
            tx = ty = control = 0
        else:
            tx, ty, control = point.x, point.y, 1
        regs = self._regs
        cs0 = self._cs.copy() if self.record_registers and not self._reg_ticks else None
        self._ps[PS_CONTACT] = 1.0 if self._contact else 0.0
        reached = int(
            self._k.tick_run(
                n,
                self._cs,
                self._params,
                self._ps,
                self._fp,
                scratch,
                1.0 if self._contact else 0.0,
                traj,
                tx,
                ty,
                control,
                regs,
            )
        )
        if self.record:
            self._ink.add_rows(self._path.data, len(self._path), len(self._path) + n, self._contact)
            self._path.commit(n)
        else:
            self._ink.add(scratch[:n, :2], self._contact)
        if self.record_registers:
            if not self._reg_ticks:
                self._reg_cs0 = cs0
            self._reg_rows.append(regs[:n].copy())
            if traj:
                self._reg_stim.append((self._reg_ticks, 1, int(tx), int(ty), control))
            self._reg_ticks += n
        return reached

    def _cancel_pending(self) -> None:
        """A command writes the trajectory unit's registers: drop a commit still pending."""
        if self._cycle < self._commit_at:
            self._cs[TRAJ_INDEX] = self._pre[TRAJ_INDEX]
            self._commit_at = 0

    def _command_pen(self, down: bool, cycle: int) -> None:
        if down == self._pen_cmd:
            return
        self._pen_cmd = down
        self._contact_at = cycle + self._settle_cycles
        self._settle_until = cycle + self._settle_cycles if self._settle_cycles else None

    def _traj_tick(self, c: int, n: int, point: _Point | None) -> None:
        if self._err_ref >= 0:
            x, y = pen_position(self._ps, self._fp)
            rx, ry = self._job_mm[self._err_ref].tolist()
            if self._err_fill == len(self._err_new):
                self._fold_errors()
            self._err_new[self._err_fill] = (x - rx, y - ry)
            self._err_fill += 1
            self._err_ref = -1
        true_x, true_y = pen_position(self._ps, self._fp)
        true_yaw = float(self._ps[PS_YAW])
        wheels = (
            float(wheel_angle(self._ps, self._fp, 0)),
            float(wheel_angle(self._ps, self._fp, 1)),
        )
        self._pre[:] = self._cs
        self._commit_at = c + min(L_TRAJ, self._ts)  # Ts <= L_TRAJ: only tiny test clocks
        reached = self._servo(n, 1, point)
        if point is not None and reached:
            self._err_ref = self._target
            self._target = -1
        if self.record and self._state is not DeviceState.IDLE:
            self._record_row(c, point, reached, true_x, true_y, true_yaw, wheels)

    def _select_point(self, c: int) -> _Point | None:
        if self._settle_until is not None:
            if c < self._settle_until:
                return None
            self._settle_until = None
        if self._target < 0:
            index = self._buffer.pop()
            if index is None:
                if self._buffer.job_complete:
                    self._finish(c)
                elif not self._underrun:
                    self._underrun = True
                    self._underruns += 1
                    self._emit(EventKind.UNDERRUN, FaultReason.NONE, c)
                return None
            self._underrun = False
            self._executing = self._target = index
        point = self._point_at(self._target)
        if point.pen != self._pen_cmd:
            self._command_pen(point.pen, c)
            if self._settle_until is not None:
                return None
        return point

    def _finish(self, c: int) -> None:
        if self._pen_cmd:
            self._command_pen(False, c)
            if self._settle_until is not None:
                return
        self._state = DeviceState.DONE
        self._emit(EventKind.DONE, FaultReason.NONE, c)

    # ---- read-outs ------------------------------------------------------------------------

    def _est(self) -> tuple[float, float, float]:
        """Odometry pen estimate in mm, mm, rad."""
        cs = self._cs
        if self.fixed:
            return (
                int(cs[CS_PX]) / _POS_PER_MM,
                int(cs[CS_PY]) / _POS_PER_MM,
                int(cs[CS_TH]) / _BAM_PER_RAD,
            )
        return float(cs[CS_PX]), float(cs[CS_PY]), float(cs[CS_TH])

    def _record_row(
        self,
        c: int,
        point: _Point | None,
        reached: int,
        tx: float,
        ty: float,
        tyaw: float,
        wheels: tuple[float, float],
    ) -> None:
        cs = self._cs
        ex, ey, eth = self._est()
        scale = _POS_PER_MM if self.fixed else 1.0
        row = np.array(
            (
                c,
                int(self.status_state()),
                self._executing,
                0 if point is None else 1,
                reached,
                math.nan if point is None else point.x_mm,
                math.nan if point is None else point.y_mm,
                tx,
                ty,
                tyaw,
                ex,
                ey,
                eth,
                float(cs[CS_DX]) / scale if point is not None else 0.0,
                float(cs[CS_DY]) / scale if point is not None else 0.0,
                float(cs[CS_ENC]),  # the strobe's snapshot
                float(cs[CS_ENC + 1]),
                float(cs[CS_SP]),
                float(cs[CS_SP + 1]),
                float(cs[CS_DT]) if point is not None else 0.0,
                float(cs[CS_DT + 1]) if point is not None else 0.0,
                wheels[0],
                wheels[1],
                int(self._pen_cmd),
                int(self._contact),
            ),
            dtype=np.float64,
        )
        self._rows.append(row[None, :])

    @property
    def free_slots(self) -> int:
        """Free trajectory buffer slots."""
        b = self._buffer  # IndexBuffer.free_slots, inline: the emulator asks at every step
        return b.capacity - b.next_index + b.head

    @property
    def buffer_level(self) -> int:
        """Points buffered (as STATUS reports it, without building a whole status)."""
        b = self._buffer
        return b.next_index - b.head

    @property
    def watchdog_cycles(self) -> int:
        """The watchdog's timeout in cycles as the firmware is configured, 0 if off."""
        return self._wd_cycles

    @property
    def executing_index(self) -> int:
        """Index of the point being executed, -1 if none (as STATUS reports it)."""
        return self._executing

    @property
    def next_index(self) -> int:
        """The point index the buffer expects next (as STATUS reports it)."""
        return self._buffer.next_index

    @property
    def end_of_job_buffered(self) -> bool:
        """The job's last point has been received."""
        return self._buffer.end_index is not None

    @property
    def state(self) -> DeviceState:
        """The run state (IDLE, RUNNING, PAUSED, DONE, ESTOP, FAULT; see :meth:`status_state`)."""
        return self._state

    def status_state(self) -> DeviceState:
        """The state as STATUS reports it (UNDERRUN while running on an empty buffer)."""
        if self._state is DeviceState.RUNNING and self._underrun:
            return DeviceState.UNDERRUN
        return self._state

    def _contact_now(self) -> bool:
        if self._contact_at is not None and self._cycle >= self._contact_at:
            return self._pen_cmd  # changed since the last PID tick applied it
        return self._contact if self._cycle >= self._contact_since else not self._contact

    def _visible(self) -> NDArray[Any]:
        """The registers as a read at the present cycle sees them (a Tc strobe's results
        only from strobe + L_TRAJ on)."""
        if self._cycle >= self._commit_at:
            return self._cs
        cs = self._cs.copy()
        cs[TRAJ_INDEX] = self._pre[TRAJ_INDEX]
        return cs

    def status(self) -> DeviceStatus:
        """A snapshot of the device registers."""
        if self.fixed:
            px, py, theta, sp1, sp2, flags, n_dmax, n_clamp, w1, w2 = self._status_regs()
            x_um, y_um = pos_to_um(px), pos_to_um(py)
            setpoint1, setpoint2 = math.floor(float(sp1) + 0.5), math.floor(float(sp2) + 0.5)
        else:
            cs = self._visible()
            x_um = math.floor(float(cs[CS_PX]) * 1000.0 + 0.5)
            y_um = math.floor(float(cs[CS_PY]) * 1000.0 + 0.5)
            theta = math.floor(float(cs[CS_TH]) * _BAM_PER_RAD + 0.5) & 0xFFFF_FFFF
            setpoint1 = math.floor(float(cs[CS_SP]) + 0.5)
            setpoint2 = math.floor(float(cs[CS_SP + 1]) + 0.5)
            flags, n_dmax, n_clamp = 0, int(cs[CS_N_DMAX]), int(cs[CS_N_CLAMP])
            w1, w2 = int(encoder(self._ps, self._fp, 0)), int(encoder(self._ps, self._fp, 1))
        return DeviceStatus(
            cycle=self._cycle,
            tick=self._cycle // self._tc,
            state=self.status_state(),
            fault_reason=self._fault,
            pen_down=self._pen_cmd,
            pen_contact=self._contact_now(),
            x_um=x_um,
            y_um=y_um,
            theta_bam=theta,
            wheel1=w1,
            wheel2=w2,
            setpoint1=setpoint1,
            setpoint2=setpoint2,
            buffer_level=self._buffer.level,
            free_slots=self._buffer.free_slots,
            next_index=self._buffer.next_index,
            executing_index=self._executing,
            underruns=self._underruns,
            overflow_flags=flags,
            dmax_steps=n_dmax,
            clamp_steps=n_clamp,
        )

    def _status_regs(self) -> tuple[int, int, int, int, int, int, int, int, int, int]:
        """The fixed model's registers a read sees now (:func:`fastrun.status_regs`)."""
        seen = self._cs if self._cycle >= self._commit_at else self._pre
        return fastrun.status_regs(self._cs, seen, self._ps, self._fp)

    def telemetry(self) -> Telemetry:
        """What a STATUS message carries (:func:`telemetry_of` :meth:`status`), cheaper."""
        if not self.fixed:
            return telemetry_of(self.status())
        px, py, theta, _, _, _, _, _, w1, w2 = self._status_regs()
        state = self._state
        if state is DeviceState.RUNNING and self._underrun:
            state = DeviceState.UNDERRUN
        half = 1 << (POS.frac - 1)  # params.pos_to_um, inline
        return (
            self._cycle // self._tc,
            state,
            self._pen_cmd,
            (px + half) >> POS.frac,
            (py + half) >> POS.frac,
            theta,
            w1,
            w2,
            self._buffer.next_index - self._buffer.head,
            self._executing,
        )

    def true_pen(self) -> tuple[float, float, float]:
        """The plant's pen tip (mm) and yaw (rad): emulator knowledge, not a sensor."""
        x, y = pen_position(self._ps, self._fp)
        return float(x), float(y), float(self._ps[PS_YAW])

    def ink_strokes(self, *, all_jobs: bool = False) -> list[NDArray[np.float64]]:
        """Pen-down true path strokes (n x 2, mm) of this job (or since power-up)."""
        return self._ink.strokes(all_jobs=all_jobs)

    def ink_digest(self) -> bytes:
        """SHA-256 of this job's ink quantised to 1 µm (format: :mod:`firmware_model.ink`)."""
        return self._ink.digest()

    def ink_length_um(self) -> int:
        """Drawn length of this job, µm."""
        return math.floor(self._ink.length_mm() * 1000.0 + 0.5)

    def tracking_error(self) -> TrackingStats:
        """This job's true tracking error: at each tick after a step that reached its point,
        the distance from the true pen tip to that point (paper's e(k) = r(k) - x(k))."""
        self._fold_errors()
        n = self._err_n
        rms = math.sqrt(self._err_sq / n) if n else 0.0
        return TrackingStats(
            math.floor(self._err_max * 1000.0 + 0.5), math.floor(rms * 1000.0 + 0.5), n
        )

    def _fold_errors(self) -> None:
        """Fold the pending error offsets into the running max, sum of squares and count,
        in tick order, as the samples came."""
        for dx, dy in self._err_new[: self._err_fill].tolist():
            e = math.hypot(dx, dy)
            self._err_max = max(self._err_max, e)
            self._err_sq += e * e
            self._err_n += 1
        self._err_fill = 0

    def register_trace(self) -> RegisterTrace:
        """``record_registers=True`` only: the architectural registers after every Ts strobe
        since construction, and the law's stimulus (see the module docstring)."""
        n = self._reg_ticks
        regs = np.concatenate(self._reg_rows) if self._reg_rows else np.zeros((0, N_ARCH))
        traj = np.zeros(n, dtype=np.int64)
        target = np.zeros((n, 3), dtype=np.int64)
        for k, flag, tx, ty, control in self._reg_stim:
            traj[k] = flag
            target[k] = (tx, ty, control)
        cycles = self._ts * np.arange(1, n + 1, dtype=np.int64)
        cs0 = self._reg_cs0 if self._reg_cs0 is not None else self._cs
        return RegisterTrace(cycles, regs.astype(np.int64), traj, target, cs0.astype(np.int64))

    def tick_records(self) -> NDArray[np.float64]:
        """Rows of :data:`TICK_FIELDS` (``record=True`` only), shape (ticks, fields)."""
        return self._rows.rows()

    def true_path(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """``record=True`` only: PID tick cycles and the pen tip (x_mm, y_mm, contact) at each."""
        data = self._path.rows()
        cycles = np.arange(len(data), dtype=np.int64)  # in place: one array of the path's length
        cycles *= self._ts
        cycles += self._path_cycle0
        return cycles, data


def telemetry_of(st: DeviceStatus) -> Telemetry:
    """The fields of ``st`` that a STATUS message carries, in :data:`Telemetry` order."""
    return (
        st.tick,
        st.state,
        st.pen_down,
        st.x_um,
        st.y_um,
        st.theta_bam,
        st.wheel1,
        st.wheel2,
        st.buffer_level,
        st.executing_index,
    )


def warm_up(profile: RobotProfile, *, fixed: bool = True) -> None:
    """Compile the device kernels now, by running a throw-away core through a short job.

    numba compiles on first call (seconds on a fresh install, before its on-disk cache
    exists); a front-end calls this before it announces its port, so a host's first HELLO is
    answered in line time rather than after a compile.
    """
    core = DeviceCore(profile, fixed=fixed)
    core.push_points(0, [(0, 0, False), (500, 0, True), (1000, 0, False)], True)
    core.run_until(core.cycle + 40 * profile.tc_cycles)
    core.telemetry()  # the STATUS read-out (fastrun.status_regs for the fixed model)
