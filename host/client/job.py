"""Draw one plan on a connected robot: prepare, stream, survive link loss, finish or stop.

:class:`DrawJob` runs the whole job on a :class:`~host.client.session.Session`:

1. handshake (version checked by the session), check the device's Tc against the plan's;
2. CONFIGURE (only if :class:`~host.client.robot.RobotSettings` are given), SET_POSE
   to the plan's start point, STATUS_REQUEST for the device's tick;
3. stream the points under credit (:class:`~host.client.stream.Streamer`) until EVENT done,
   updating the progress bar from the device's executing index.  A STATUS_REQUEST sent right
   behind the first batch dates the job's start: the robot time (:attr:`JobResult.duration_s`)
   runs from the tick that takes point 0 to EVENT done, the interval the planner's estimate
   counts (one Tc per point plus the servo holds), not the idle ticks while the first batch
   was being built and sent;
4. on a port hang-up (or a link stalled for ``stall_timeout_s``, or a device that forgot the
   session) reconnect with backoff.  Same boot epoch: ask STATUS, then stream on from the
   first unacknowledged point.  New epoch: the device lost the drawing; raise
   DeviceRebootedError, or with ``restart_on_reboot`` start the drawing over;
5. on an emulator, ask SIM_REPORT (ink digest, true tracking error).

Ctrl-C (KeyboardInterrupt) while drawing sends ESTOP on the priority lane and waits until a
STATUS shows the pen up, then returns a result with ``stopped_by="ctrl-c"``.  With
``JobOptions.read_keys`` (a terminal, :mod:`host.client.keyboard`), space or p sends PAUSE on the
priority lane (the device holds its set-points and leaves the pen as it is), the same key
RESUME; the progress bar shows the state the device reports; q stops as Ctrl-C does.

With ``JobOptions.journal`` the job's progress is kept in a job journal
(:mod:`host.client.journal`); ``JobOptions.resume`` continues a job a previous client process
left (it crashed or was killed): same boot epoch, no SET_POSE, STATUS for where the device is,
then the stream restarts at the journal's acknowledged index.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from host.client.journal import Journal, JournalWriter, plan_digest
from host.client.linkio import PortHangup
from host.client.progress import Progress, cumulative_ink_mm
from host.client.robot import RobotSettings
from host.client.session import DeviceInfo, Session
from host.client.stream import Streamer, to_wire_points
from host.client.telemetry import Telemetry
from protocol import messages as m
from protocol.errors import (
    ConfigError,
    DeviceFaultError,
    DeviceRebootedError,
    LinkError,
    NoAnswerError,
    ProtocolError,
)
from protocol.events import Acked, Delivered, LinkEvent, LinkStalled, LinkStats, SessionLost

_BAM_PER_RAD = 2**32 / (2 * np.pi)


@dataclass(frozen=True)
class JobOptions:
    """How a drawing is run (all times are host wall-clock seconds)."""

    theta0_rad: float = 0.0  # robot yaw at the start point (SET_POSE)
    robot: RobotSettings | None = None  # None: no CONFIGURE (the device keeps its own)
    restart_on_reboot: bool = False
    progress: bool = True
    progress_file: IO[str] | None = None
    stall_timeout_s: float = 5.0  # no byte from the device this long → reconnect
    #: CONFIGURE/SET_POSE/STATUS/SIM_REPORT answers: a healthy device takes milliseconds, a
    #: noisy link (a lost 80-byte SIM_REPORT costs the device's 200 ms RTO) some seconds.
    command_timeout_s: float = 15.0
    estop_timeout_s: float = 3.0
    #: Called with the executed point count after every I/O round (GUIs, tests).
    on_progress: Callable[[int], None] | None = None
    #: Keys typed since the last call (``Keyboard.keys``); None: no key handling.
    read_keys: Callable[[], str] | None = None
    journal: Path | None = None  # keep the job journal here
    resume: Journal | None = None  # continue this journal's job instead of starting one
    journal_interval_s: float = 0.1  # rewrite the journal at most this often while streaming


@dataclass
class JobResult:
    """What happened (the figures of report.json come from here)."""

    device: DeviceInfo
    points: int
    completed: bool = False
    stopped_by: str | None = None
    points_executed: int = 0
    #: the first plan point this client process saw drawn (0, or where a resumed job stood)
    observed_from_point: int = 0
    start_tick: int | None = None
    done_tick: int | None = None
    wall_s: float = 0.0
    telemetry: Telemetry = field(default_factory=Telemetry)
    sim_report: m.SimReport | None = None
    naks: list[m.Nak] = field(default_factory=list)
    reconnects: int = 0
    reboots: int = 0
    link: LinkStats = field(default_factory=LinkStats)

    @property
    def duration_s(self) -> float:
        """Robot time from the tick that takes the job's first point to EVENT done (or the
        last STATUS)."""
        end = self.done_tick
        if end is None and self.telemetry.last is not None:
            end = self.telemetry.last.tick
        if end is None or self.start_tick is None:
            return 0.0
        return (end - self.start_tick) * self.device.tc_s

    @property
    def underruns(self) -> int:
        return self.telemetry.count(m.EventKind.UNDERRUN)


class DrawJob:
    """One drawing (see the module docstring)."""

    def __init__(
        self,
        session: Session,
        points_mm: NDArray[np.float64],
        pen_down: NDArray[np.bool_],
        tc_s: float,
        options: JobOptions | None = None,
        *,
        say: Callable[[str], None] = print,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.session = session
        self.xy = np.asarray(points_mm, np.float64)
        self.pen = np.asarray(pen_down, bool)
        self.tc_s = tc_s
        self.options = options or JobOptions()
        self.say = say
        self.clock = clock
        self.streamer = Streamer(to_wire_points(self.xy, self.pen))
        self.telemetry = Telemetry()
        self.naks: list[m.Nak] = []
        self.report: m.SimReport | None = None
        self.done_tick: int | None = None
        self.fault: m.Event | None = None
        self.executed = 0
        self.reboots = 0
        self.digest = plan_digest(self.streamer.points, tc_s)
        self._journal: Journal | None = None
        self._journal_at = -1.0
        path = self.options.journal
        self._journal_writer = JournalWriter(path) if path is not None else None
        self._paused = False  # PAUSE sent (by a key) and not yet resumed
        self._shown_state: m.DeviceState | None = None
        self._stop_key = "ctrl-c"
        self._acked: set[m.MsgType] = set()
        self._session_lost = False
        self._stalled = False
        self._bar: Progress | None = None
        #: dating the job's first tick: "send" a STATUS_REQUEST behind the first batch,
        #: "wait" for a STATUS of the running job, "" when dated (or resumed)
        self._start_probe = ""
        self._start_tick: int | None = None
        self._observed_from = 0  # a resumed job's odometry starts where the device stood
        session.on_event = self._on_event

    # ----------------------------------------------------------------- events

    def _on_event(self, ev: LinkEvent) -> None:
        if isinstance(ev, Acked):
            self.streamer.on_acked(ev.message)
            self._acked.add(ev.message.TYPE)
            self._stalled = False
        elif isinstance(ev, Delivered):
            self._on_message(ev.message)
        elif isinstance(ev, SessionLost):
            self._session_lost = True
        elif isinstance(ev, LinkStalled):
            self._stalled = True

    def _on_message(self, msg: m.Message) -> None:
        if isinstance(msg, m.Status):
            self.telemetry.add_status(msg)
            if self._start_probe == "wait" and msg.state is not m.DeviceState.IDLE:
                self._date_start(msg)
            if msg.executing_index >= 0:
                self._advance(msg.executing_index)
        elif isinstance(msg, m.Event):
            self.telemetry.add_event(msg)
            if msg.kind is m.EventKind.DONE and self.started:
                self.done_tick = msg.tick
                self._advance(self.streamer.total)
            elif msg.kind in (m.EventKind.FAULT, m.EventKind.WATCHDOG):
                self.fault = msg
        elif isinstance(msg, m.Nak):
            self.naks.append(msg)
        elif isinstance(msg, m.SimReport):
            self.report = msg

    def _date_start(self, st: m.Status) -> None:
        """The job's first tick from the first STATUS after the device took the first batch.

        Before the first trajectory tick (no point executing) the device takes point 0 on the
        next tick; if a tick came between, point ``k`` executing means the job began ``k``
        ticks ago (a plan starts with the pen up, so no servo hold precedes its first points).
        """
        k = st.executing_index
        self._start_tick = st.tick + 1 if k < 0 else st.tick - k
        self._start_probe = ""

    def _advance(self, executed: int) -> None:
        self.executed = min(max(self.executed, executed), self.streamer.total)

    @property
    def started(self) -> bool:
        return self.streamer.batches_sent > 0 or self.options.resume is not None

    # ----------------------------------------------------------------- running

    def run(self) -> JobResult:
        info = self.session.open()
        try:
            return self._run(info)
        finally:
            if self._bar is not None:
                self._bar.close()
            self.session.close()
            if self._journal_writer is not None:
                self._journal_writer.close()

    def _run(self, info: DeviceInfo) -> JobResult:
        self.say(f"connected to {self.session.url}: {info.describe()}")
        if abs(info.tc_s - self.tc_s) > 1e-9:
            raise ConfigError(
                f"the plan is sampled at Tc = {self.tc_s * 1000:g} ms but the device runs "
                f"Tc = {info.tc_s * 1000:g} ms: plan again with --tc-ms {info.tc_s * 1000:g}"
            )
        result = JobResult(device=info, points=self.streamer.total)
        t0 = self.clock()
        self._bar = Progress(
            cumulative_ink_mm(self.xy, self.pen),
            enabled=self.options.progress,
            file=self.options.progress_file,
        )
        try:  # Ctrl-C from the job set-up on stops the robot
            if self.options.resume is not None:
                self._reattach(info, self.options.resume)
            else:
                self._prepare()
            self._write_journal(force=True)
            t0 = self.clock()
            self._stream()
            result.completed = True
            self._bar.update(self.executed, self.session.link.stats.retransmits)
            result.wall_s = self.clock() - t0
            self._bar.close()
            self._write_journal(force=True, completed=True)
            self._finish(info)
        except KeyboardInterrupt:
            result.wall_s = self.clock() - t0
            self._bar.close()
            result.stopped_by = self._estop(self._stop_key)
        result.points_executed = self.executed
        result.start_tick = self._start_tick
        result.observed_from_point = self._observed_from
        result.done_tick = self.done_tick
        result.telemetry = self.telemetry
        result.sim_report = self.report
        result.naks = self.naks
        result.reconnects = self.session.reconnects
        result.reboots = self.reboots
        result.link = self.session.link.stats
        result.device = self.session.device or info
        return result

    def _prepare(self) -> None:
        """CONFIGURE, SET_POSE at the plan's start, and a STATUS for the start tick."""
        s = self.session
        self._acked.clear()
        wanted = {m.MsgType.SET_POSE, m.MsgType.STATUS_REQUEST}
        if self.options.robot is not None and s.device is not None:
            d = s.device
            s.send(
                self.options.robot.configure(
                    d.counts_per_rev, peer_minor=d.proto_minor, device_mm=(d.r_mm, d.l_mm, d.d_mm)
                )
            )
            wanted.add(m.MsgType.CONFIGURE)
        x, y = self.streamer.points[0].x_um, self.streamer.points[0].y_um
        theta = round(self.options.theta0_rad * _BAM_PER_RAD) & 0xFFFF_FFFF
        s.send(m.SetPose(x, y, theta))
        n = len(self.telemetry.statuses)
        s.send(m.StatusRequest())
        s.wait_until(
            lambda: wanted <= self._acked and len(self.telemetry.statuses) > n,
            self.options.command_timeout_s,
            "accept the job set-up (CONFIGURE, SET_POSE, STATUS)",
        )
        refused = [k for k in self.naks if k.msg_type in {int(t) for t in wanted}]
        if refused:
            nak = refused[-1]
            raise DeviceFaultError(
                f"the device refused {m.MsgType(nak.msg_type).name} ({nak.reason.name}); "
                "is it still drawing, or stopped? power-cycle or reset it and try again"
            )
        last = self.telemetry.last
        assert last is not None  # the wait above saw one arrive
        self._start_tick = last.tick  # until the STATUS behind the first batch dates the job
        self._start_probe = "send"

    def _reattach(self, info: DeviceInfo, journal: Journal) -> None:
        """Resume: check the device still holds the journal's job and stream on from it."""
        if info.boot_epoch != journal.boot_epoch:
            raise DeviceRebootedError(
                f"the device rebooted since the job began (boot epoch {journal.boot_epoch:08x} "
                f"-> {info.boot_epoch:08x}): the drawing is lost; draw again without --resume"
            )
        if journal.plan_sha256 != self.digest:
            raise ConfigError("the job journal is of another plan: cannot resume this one")
        st = self._ask_status("report its status")
        if st.state is m.DeviceState.DONE:
            self.done_tick = st.tick
            self._advance(self.streamer.total)
        elif st.state not in (
            m.DeviceState.RUNNING,
            m.DeviceState.UNDERRUN,
            m.DeviceState.PAUSED,
        ):
            raise DeviceFaultError(
                f"the device no longer runs the job (state {st.state.name.lower()}, at point "
                f"{max(st.executing_index, 0)}/{self.streamer.total}; its watchdog stops a "
                "job whose host stays away): draw again without --resume"
            )
        self._paused = st.state is m.DeviceState.PAUSED
        # the pen is between points k-1 and k while point k executes
        self._observed_from = max(st.executing_index - 1, 0)
        self._start_tick = journal.start_tick
        self.streamer.acked_index = journal.acked_index
        self.streamer.rewind(journal.acked_index)
        self._write(
            f"resuming the job (boot epoch {info.boot_epoch:08x} unchanged): device at point "
            f"{max(st.executing_index, 0)}, {st.state.name.lower()}; streaming from point "
            f"{self.streamer.next_index}"
        )

    def _ask_status(self, what: str) -> m.Status:
        """STATUS_REQUEST and wait for the STATUS it brings."""
        n = len(self.telemetry.statuses)
        self.session.send(m.StatusRequest())
        self.session.wait_until(
            lambda: len(self.telemetry.statuses) > n, self.options.command_timeout_s, what
        )
        last = self.telemetry.last
        assert last is not None  # the wait above saw one arrive
        return last

    def _write_journal(self, *, force: bool = False, completed: bool = False) -> None:
        """Rewrite the job journal if the acknowledged index moved (at most every interval);
        ``force``: at once, and return when it is on disk (else it is written on the
        :class:`JournalWriter`'s thread)."""
        writer = self._journal_writer
        device = self.session.device
        if writer is None or device is None or self._start_tick is None:
            return
        now = self.clock()
        if not force and now - self._journal_at < self.options.journal_interval_s:
            return
        journal = Journal(
            plan_sha256=self.digest,
            points=self.streamer.total,
            port=self.session.url,
            boot_epoch=device.boot_epoch,
            start_tick=self._start_tick,
            acked_index=self.streamer.acked_index,
            completed=completed,
        )
        if journal != self._journal:
            writer.submit(journal)
            self._journal = journal
        if force:
            writer.flush()
        self._journal_at = now

    def _on_key(self, key: str) -> None:
        """Space/p: PAUSE or RESUME on the priority lane; q: stop (ESTOP) as Ctrl-C does."""
        s = self.session
        if key in (" ", "p", "P"):
            self._paused = not self._paused
            s.send(m.Pause() if self._paused else m.Resume())
            s.send(m.StatusRequest())
        elif key in ("q", "Q"):
            self._stop_key = "q"
            raise KeyboardInterrupt

    def _show_state(self) -> str:
        """The progress bar's note: the device's PAUSED state, or the pause/resume asked."""
        last = self.telemetry.last
        state = last.state if last is not None else None
        if state is not self._shown_state and m.DeviceState.PAUSED in (state, self._shown_state):
            at = f"point {self.executed}/{self.streamer.total}"
            if state is m.DeviceState.PAUSED:
                self._write(f"device PAUSED at {at}: space or p resumes, q stops")
            else:
                self._write(f"device resumed at {at}")
        self._shown_state = state
        if state is m.DeviceState.PAUSED:
            return "PAUSED (space: resume)" if self._paused else "PAUSED, resuming"
        return "pausing" if self._paused else ""

    def _stream(self) -> None:
        s = self.session
        last_heard = self.clock()
        rx = s.link.stats.frames_received
        rtx = s.link.stats.retransmits
        while self.done_tick is None:
            try:
                s.pump(flush=False)  # the ACK goes out with the batches below, in one write
                if s.link.stats.retransmits != rtx:
                    rtx = s.link.stats.retransmits
                    self.streamer.on_timeout()
                self.streamer.fill(s.link, s.now_us())
                if self._start_probe == "send" and self.streamer.next_index > 0:
                    s.send(m.StatusRequest())  # queued behind the batch with point 0
                    self._start_probe = "wait"
                s.flush()
            except PortHangup as err:
                self._recover(f"port hung up: {err}")
                last_heard = self.clock()
                continue
            if s.link.stats.frames_received != rx:
                rx = s.link.stats.frames_received
                last_heard = self.clock()
            if self._session_lost:
                self._session_lost = False
                self._recover("the device forgot the session", reopen=False)
                last_heard = self.clock()
            elif self.clock() - last_heard > self.options.stall_timeout_s:
                self._recover(f"nothing heard for {self.options.stall_timeout_s:g} s")
                last_heard = self.clock()
            self._check_fault()
            self._check_naks()
            if self.options.read_keys is not None:
                for key in self.options.read_keys():
                    self._on_key(key)
            self._write_journal()
            assert self._bar is not None
            self._bar.update(self.executed, s.link.stats.retransmits, note=self._show_state())
            if self.options.on_progress is not None:
                self.options.on_progress(self.executed)

    def _check_fault(self) -> None:
        if self.fault is None:
            return
        ev = self.fault
        try:
            reason = m.FaultReason(ev.reason).name
        except ValueError:
            reason = f"reason {ev.reason}"
        kind = "watchdog" if ev.kind is m.EventKind.WATCHDOG else "fault"
        raise DeviceFaultError(
            f"the device stopped with a {kind} ({reason}) at point {max(ev.index, 0)}"
            f"/{self.streamer.total}; the pen is up"
        )

    def _check_naks(self) -> None:
        for nak in self.naks:
            if nak.msg_type == m.MsgType.TRAJECTORY_BATCH:
                raise DeviceFaultError(
                    f"the device refused a trajectory batch ({nak.reason.name}) at point "
                    f"{self.executed}/{self.streamer.total}"
                )

    def _recover(self, why: str, *, reopen: bool = True) -> None:
        """Reconnect after a lost link, then resume or (new boot epoch) restart or stop."""
        s = self.session
        self._write(f"link lost ({why}); reconnecting to {s.url} ...")
        old = s.first_epoch
        if reopen:
            info, rebooted = s.reconnect()
        else:
            info = s.handshake()
            rebooted = info.boot_epoch != old
        if rebooted:
            self.reboots += 1
            lost_at = f"{self.executed}/{self.streamer.total}"
            if not self.options.restart_on_reboot:
                raise DeviceRebootedError(
                    f"the device rebooted (boot epoch {old:08x} -> {info.boot_epoch:08x}) and "
                    f"lost the drawing at point {lost_at}; run again with --restart to start "
                    "the drawing over"
                )
            self._write(f"the device rebooted (was at point {lost_at}): restarting the drawing")
            s.first_epoch = info.boot_epoch
            self.telemetry.rebooted()
            self.executed = 0
            self.done_tick = None
            self.fault = None
            self._prepare()
            self.streamer.rewind(0)
            return
        # Same epoch: the device kept its buffer and pose.  Ask where it is before resuming,
        # since events raised while the link was down were not delivered.
        st = self._ask_status("report its status after reconnecting")
        if st.state is m.DeviceState.DONE and self.streamer.all_queued:
            self.done_tick = st.tick
            self._advance(self.streamer.total)
        elif st.state in (m.DeviceState.FAULT, m.DeviceState.ESTOP, m.DeviceState.IDLE):
            # A new session clears ESTOP/FAULT to IDLE, so IDLE here means the same thing: the
            # device stopped the job (typically its watchdog) while we could not reach it.
            raise DeviceFaultError(
                f"the device stopped the drawing while the link was down (its watchdog lifts "
                f"the pen when no frame arrives in time), at point "
                f"{max(self.executed, 0)}/{self.streamer.total}; state now "
                f"{st.state.name.lower()}"
            )
        self.streamer.rewind()
        self._write(
            f"reconnected (same boot epoch {info.boot_epoch:08x}): device at point "
            f"{max(st.executing_index, 0)}, resuming the stream at point {self.streamer.next_index}"
        )

    def _finish(self, info: DeviceInfo) -> None:
        """After DONE: the emulator's SIM_REPORT and a last STATUS (final counters)."""
        s = self.session
        n = len(self.telemetry.statuses)
        s.send(m.StatusRequest())
        if info.simulated:
            s.send(m.SimReportRequest())
        try:
            s.wait_until(
                lambda: (
                    len(self.telemetry.statuses) > n
                    and (self.report is not None or not info.simulated)
                ),
                self.options.command_timeout_s,
                "send its final report",
            )
        except (NoAnswerError, PortHangup) as err:  # the drawing is done; report without it
            self._write(f"warning: no final report from the device ({err})")

    def _estop(self, key: str = "ctrl-c") -> str:
        """Ctrl-C (or q): ESTOP, wait for the pen to be up; returns the stop description."""
        s = self.session
        at = f"{key} at point {self.executed}/{self.streamer.total}"
        try:
            n = len(self.telemetry.statuses)
            s.send(m.Estop())
            s.send(m.StatusRequest())

            def stopped() -> bool:
                new = self.telemetry.statuses[n:]
                return any(x.state is m.DeviceState.ESTOP and not x.pen_down for x in new)

            s.wait_until(stopped, self.options.estop_timeout_s, "confirm the ESTOP")
        except (PortHangup, LinkError, ProtocolError) as err:
            return f"{at}: ESTOP not confirmed ({err})"
        except KeyboardInterrupt:
            return f"{at}: ESTOP sent, not confirmed (interrupted again)"
        return f"{at}: ESTOP sent, pen up"

    def _write(self, text: str) -> None:
        if self._bar is not None and self.options.progress:
            self._bar.write(text)
        else:
            self.say(text)
