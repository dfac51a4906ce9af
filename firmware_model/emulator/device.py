"""The emulated device, sans I/O: host bytes in at virtual cycles, device bytes out at cycles.

:class:`EmulatedDevice` is everything behind the pty except the pty: the two directions of
the serial line (:mod:`~firmware_model.emulator.line`, with seeded faults), the protocol's
device-side link core (:class:`protocol.link.Link`), the message adapter
(:mod:`~firmware_model.emulator.bridge`) and the firmware model it drives.  Tests run it
directly::

    dev = EmulatedDevice(DeviceConfig())
    dev.host_write(frame_bytes)          # the host writes at dev.now
    dev.run_until(dev.now + 50_000_000)  # one virtual second
    reply = dev.host_read()              # what has reached the host by dev.now

Scheduling.  :meth:`run_until` advances in steps that end at the earliest of: the target,
the first trajectory tick (every ``Tc`` cycles) at which the firmware could emit an event
or free enough slots for a credit ACK, the PID tick at which the watchdog would trip, the
arrival of the next frame delimiter (a frame completes, so the link core decodes it and
the adapter acts on it at that exact cycle), the link core's next timer (retransmission,
keepalive ACK) and the next telemetry STATUS.  A trajectory tick frees at most one slot
and an event needs an empty buffer, so a running device with a full buffer is stepped
several ticks at a time (one kernel run), and an idle one up to the next timer; with
``per_tick=True`` every Tc tick ends a step, as a reference.  Bytes that are not
delimiters have no effect before their frame completes, so they are handed to the decoder
in runs.  Everything the device sends is put on the device-to-host line at the cycle it
was produced; its bytes reach the host at the cycles the line computes.

Determinism.  Nothing here reads a clock: the same host bytes at the same cycles, with the
same configuration and fault seed, give the same output bytes at the same cycles and the
same ink.  :meth:`digest` hashes every byte the device transmitted (before the line's
faults) with its cycle, plus the ink digest, so two runs can be compared bit for bit.
"""

from __future__ import annotations

import dataclasses
import hashlib
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from firmware_model.emulator.bridge import CoreBridge, CoreLike
from firmware_model.emulator.faults import FaultInjector, FaultSpec
from firmware_model.emulator.line import SerialLine
from firmware_model.emulator.record import Recorder
from firmware_model.emulator.timing import Timing
from firmware_model.plant_profile import IDEAL_PLANT, PlantProfile
from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from protocol import messages as m
from protocol.errors import SessionError
from protocol.events import (
    Delivered,
    FrameDropped,
    LinkConfig,
    SessionOpened,
    VersionMismatch,
)
from protocol.link import Link, LinkState, Role

FIRMWARE_ID = "omnipen-emulator/0.1"
_FOREVER = 1 << 62


#: The device's periodic traffic at ``--speed max`` (:meth:`DeviceConfig.free_run`).  The
#: defaults (STATUS at 10 Hz, a keepalive ACK after 100 ms without traffic, a credit ACK per
#: 16 freed slots) are chosen for a person and a 115200 baud link in real time; at a few
#: hundred times real time they would be thousands of frames per wall second that nobody
#: reads, and each ends a step of the emulator.  STATUS at 2 Hz (every 25 Tc ticks, so it
#: still falls on a tick's last strobe) still feeds the default 1 s watchdog through the
#: host's answers, and comes hundreds of times per wall second; with it, a 1 s keepalive
#: never falls due while the session is open; a credit ACK per 64 slots is a quarter of the
#: paper robot's buffer.  None of them changes what the robot draws.
FREE_RUN_STATUS_HZ = 2.0
FREE_RUN_ACK_INTERVAL_US = 1_000_000
FREE_RUN_CREDIT_STEP = 64


@dataclass(frozen=True)
class DeviceConfig:
    """Everything that determines the emulated device's behaviour (recorded for replay)."""

    profile: RobotProfile = DEFAULT_PROFILE
    status_hz: float = 10.0  # unsolicited STATUS rate; 0 = only on STATUS_REQUEST
    boot_epoch: int = 1  # uint32, HELLO_REPLY nonce of this "power-on"
    plant_seed: int = 0  # the plant unit: encoder phases and manufacturing spread
    plant: PlantProfile = IDEAL_PLANT  # the physical robot's imperfections
    firmware_id: str = FIRMWARE_ID
    link: LinkConfig = field(default_factory=LinkConfig)

    def __post_init__(self) -> None:
        if not 0 <= self.status_hz <= 1000:
            raise ValueError("status_hz must be in [0, 1000]")
        if not 0 <= self.boot_epoch <= 0xFFFF_FFFF:
            raise ValueError("boot_epoch must fit uint32")

    def to_json(self) -> dict[str, Any]:
        return {
            "profile": dataclasses.asdict(self.profile),
            "status_hz": self.status_hz,
            "boot_epoch": self.boot_epoch,
            "plant_seed": self.plant_seed,
            "plant": dataclasses.asdict(self.plant),
            "firmware_id": self.firmware_id,
            "link": dataclasses.asdict(self.link),
        }

    def free_run(self, *, status_hz: float | None = None) -> DeviceConfig:
        """This configuration for ``--speed max``: the periodic traffic of
        :data:`FREE_RUN_STATUS_HZ` (``status_hz`` if given) and friends, the credit step a
        quarter of the buffer when that is less than :data:`FREE_RUN_CREDIT_STEP`, never
        below this configuration's own, and never above the buffer's capacity (a credit ACK
        could never fall due, and STATUS keeps the keepalive ACK from ever being sent, so
        the host would never hear of a free slot)."""
        link = dataclasses.replace(
            self.link,
            ack_interval_us=max(self.link.ack_interval_us, FREE_RUN_ACK_INTERVAL_US),
            credit_step=min(
                max(
                    self.link.credit_step,
                    min(FREE_RUN_CREDIT_STEP, self.profile.buffer_capacity // 4),
                ),
                self.profile.buffer_capacity,
            ),
        )
        hz = FREE_RUN_STATUS_HZ if status_hz is None else status_hz
        return dataclasses.replace(self, status_hz=hz, link=link)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> DeviceConfig:
        return cls(
            profile=RobotProfile(**data["profile"]),
            status_hz=float(data["status_hz"]),
            boot_epoch=int(data["boot_epoch"]),
            plant_seed=int(data["plant_seed"]),
            plant=PlantProfile(**data.get("plant", {"name": "ideal"})),
            firmware_id=str(data["firmware_id"]),
            link=LinkConfig(**data["link"]),
        )


@dataclass
class DeviceCounters:
    """Link-level counters not kept by the link core."""

    bytes_received: int = 0
    bytes_sent: int = 0
    frames_executed: int = 0  # messages delivered to the adapter and acted upon
    naks: int = 0
    status_sent: int = 0
    events_sent: int = 0
    events_lost: int = 0  # events raised with no open session
    lost_in_flight: int = 0  # bytes lost on the line by drop_link


class EmulatedDevice:
    """The device side of the serial link in virtual time (see the module docstring)."""

    def __init__(
        self,
        config: DeviceConfig | None = None,
        *,
        faults: FaultSpec | None = None,
        seed: int = 0,
        recorder: Recorder | None = None,
        trace: bool = False,
        core: CoreLike | None = None,
        per_tick: bool = False,
    ) -> None:
        self.config = config or DeviceConfig()
        #: Step at every Tc tick (the reference schedule) instead of to the next cycle at
        #: which the device can send something; both give the same bytes at the same cycles.
        self.per_tick = per_tick
        p = self.config.profile
        self.timing = Timing.of(p)
        self.core: CoreLike = (
            core
            if core is not None
            else CoreBridge(p, seed=self.config.plant_seed, record=trace, plant=self.config.plant)
        )
        identity = m.HelloReply(
            proto_major=m.PROTO_MAJOR,
            proto_minor=m.PROTO_MINOR,
            host_nonce=0,
            firmware_id=self.config.firmware_id,
            boot_epoch=self.config.boot_epoch,
            capabilities=m.Capability.SIM,
            buffer_capacity=p.buffer_capacity,
            tc_us=p.tc_ms * 1000,
            r_um=round(p.r_mm * 1000),
            l_um=round(p.l_mm * 1000),
            d_um=round(p.d_mm * 1000),
            counts_per_rev=p.counts_per_wheel_rev,
        )
        self.link = Link(Role.DEVICE, self.config.link, identity=identity)
        clock = self.timing.clock_hz
        b, ready = self.timing.byte_cycles, self.timing.ready_cycles
        faults = faults or FaultSpec()
        self.faults = faults
        self.rx = SerialLine(
            b,
            FaultInjector(faults, seed, "host_to_device", clock) if faults.active else None,
            ready_cycles=ready,
        )
        self.tx = SerialLine(
            b,
            FaultInjector(faults, seed, "device_to_host", clock) if faults.active else None,
            ready_cycles=ready,
        )
        self.recorder = recorder
        self.counters = DeviceCounters()
        self.now = 0
        self.steps = 0  # run steps taken (each a stretch the core runs on its own)
        self.event_log: list[dict[str, Any]] = []
        self._digest = hashlib.sha256()
        self._status_period = (
            round(clock / self.config.status_hz) if self.config.status_hz > 0 else 0
        )
        # Periodic STATUS is taken 1 Ts before each period boundary: at 10 Hz that is a Tc
        # tick's last PID strobe, so it reports whole ticks, and a step that ends there
        # leaves the firmware model between two ticks (run as one kernel call), not 1 Ts
        # into one.
        self._next_status = (
            self._status_period - self.timing.ts_cycles if self._status_period else None
        )
        self._last_rx_us: int | None = None
        self._sync_link()

    # ----------------------------------------------------------------- host side

    def host_write(self, data: bytes, cycle: int | None = None) -> None:
        """The host writes ``data`` at ``cycle`` (default: now; must not be in the past)."""
        at = self.now if cycle is None else cycle
        if at < self.now:
            raise ValueError(f"cannot write at cycle {at}, virtual time is at {self.now}")
        self.rx.send(data, at)

    def inject_arrivals(self, cycles: NDArray[np.int64], data: bytes) -> None:
        """Replay: bytes that reach the device's UART at the given cycles (no line, no faults)."""
        self.rx.inject(cycles, data)

    def host_read(self, cycle: int | None = None, *, early: bool = False) -> bytes:
        """Bytes that have reached the host by ``cycle`` (default: now); with ``early``,
        every byte already on the line (the hold rule hands them over ahead of time)."""
        if early:
            return self.tx.pop_until(_FOREVER)[1]
        return self.tx.pop_until(self.now if cycle is None else cycle)[1]

    def next_host_byte(self) -> int | None:
        """Cycle at which the next device byte reaches the host."""
        return self.tx.next_arrival()

    def drop_link(self) -> None:
        """The link broke: bytes in flight in both directions are lost; the device lives on."""
        self.counters.lost_in_flight += self.rx.clear() + self.tx.clear()

    # ----------------------------------------------------------------- time

    def run_until(
        self, target: int, *, until_output: bool = False, until_reply: bool = False
    ) -> None:
        """Advance virtual time to ``target`` (inclusive), handling everything due on the way.

        With ``until_output``, return early at the end of the first step that put bytes on
        the line to the host (a front-end then runs on to their arrival and hands them over);
        with ``until_reply``, the same but not counting the periodic STATUS and keepalive
        ACKs to a 1.2 host taken inside the step (:meth:`_timers_before`), which ask for no
        answer.  One that falls on the step's end still counts: that step may also send an
        EVENT or a credit ACK, and the bytes do not say which.  Returning there is one step
        early but harmless: the only caller (``Runner._run_free``) calls again at once with
        the same target (unsequenced telemetry moves no answer deadline), no host byte is
        read in between, and the steps are computed afresh as they would have been; so it
        costs one pass of that loop, and the bytes and their cycles are the same.  It also
        needs a STATUS or keepalive cycle to equal a step's end before the target (a tick
        where the device may send, a retransmission, a frame's arrival, a watchdog trip).
        """
        t = self.timing
        while self.now < target:
            inline = not self.per_tick and not until_output and self._telemetry_inline()
            bound = target
            delim = self.rx.next_arrival_of(0)
            if delim is not None:
                bound = min(bound, max(delim, self.now + 1))
            deadline = self.link.retransmit_deadline() if inline else self.link.next_deadline()
            if deadline is not None:
                bound = min(bound, max(t.cycle_of_us(deadline), self.now + 1))
            if self._next_status is not None and not inline:
                bound = min(bound, max(self._next_status, self.now + 1))
            watchdog = self.core.host_deadlines(self.now)[1]
            if watchdog is not None:
                # The watchdog trips at the first PID tick at or after its expiry: end the
                # step there so its EVENT leaves at that cycle, not at the next Tc tick.
                trip = -(-watchdog // t.ts_cycles) * t.ts_cycles
                if trip > self.now:
                    bound = min(bound, trip)
            step = self._tick_bound(bound)
            if inline:
                step = self._timers_before(step, bound)
            sent = self.counters.bytes_sent
            self._step(step)
            if (until_output or until_reply) and self.counters.bytes_sent != sent:
                return

    def _tick_bound(self, bound: int) -> int:
        """The step's end: ``bound`` or, earlier, the next Tc tick (with ``per_tick``) or
        the next one at which the device may send something (:meth:`_quiet_until`)."""
        step = (self.now // self.timing.tc_cycles + 1) * self.timing.tc_cycles
        if not self.per_tick:
            step = self._quiet_until(step)
        return min(bound, step)

    def _telemetry_inline(self) -> bool:
        """Periodic STATUS and keepalive ACKs need not be bounds of the step computation:
        to a 1.2 host they are unsequenced, so sending one changes no other bound but the
        credit ACK's (:meth:`_quiet_until`, taken again after it)."""
        return self.link.state is LinkState.OPEN and self._telemetry_unsequenced()

    def _timers_before(self, step: int, bound: int) -> int:
        """Take the steps that a periodic STATUS or the link's keepalive timer ends before
        ``step``, where ``bound`` (no host frame, watchdog or retransmission before it) holds
        throughout; return the step's end after them.  The steps end at the same cycles as
        when each is computed from scratch, so the same bytes leave at the same cycles."""
        t = self.timing
        while True:
            # Both lie ahead: a step advances the STATUS it reaches, and the link's timers
            # fire and rearm in it (the session is open).
            at = step if self._next_status is None else self._next_status
            deadline = self.link.next_deadline()
            if deadline is not None:
                at = min(at, t.cycle_of_us(deadline))
            if at >= step:
                return step
            self._step(at)
            step = self._tick_bound(bound)

    def _quiet_until(self, next_tick: int) -> int:
        """The last Tc tick, from ``next_tick`` on, before which no tick can make the device
        send anything: the core raises no event (:meth:`CoreLike.quiet_until`) and frees at
        most one slot per tick, so the credit ACK is not due before enough ticks have passed.
        Stepping there at once sends the same bytes at the same cycles as stepping tick by
        tick (``per_tick=True``; tests/emulator/test_emu_schedule.py checks it)."""
        quiet = self.core.quiet_until(self.now)
        if quiet is None:
            return _FOREVER
        tc = self.timing.tc_cycles
        need = self.link.credit_due_at() - self.core.free_slots
        return max(next_tick, min(quiet, next_tick + (need - 1) * tc))

    def _step(self, cycle: int) -> None:
        self.steps += 1
        self.core.run_until(cycle)
        self.now = cycle
        now_us = self.timing.us(cycle)
        for ev, at in self.core.pop_events():
            self._raise_event(ev, at, now_us)
        cycles, data = self.rx.pop_until(cycle)
        if data:
            self.counters.bytes_received += len(data)
            if self.recorder is not None:
                self.recorder.add(cycles, data)
            for lev in self.link.receive(data, now_us):
                self._on_link_event(lev, now_us)
            if self.link.last_rx_us != self._last_rx_us:
                self._last_rx_us = self.link.last_rx_us
                self.core.feed_watchdog(cycle)
        # Timers due now fire; the link's clock is brought to now in any case, so a credit
        # ACK written below is stamped with this cycle whatever the steps before were.
        self.link.tick(now_us)
        if self._next_status is not None and cycle >= self._next_status:
            self._next_status += self._status_period
            if self.link.state is LinkState.OPEN:
                if self._telemetry_unsequenced():
                    self._send(self._status(), now_us, lane=m.Lane.CONTROL)
                elif self.link.unacked() < self._status_room():
                    self._send(self._status(), now_us)
        self._sync_link()

    def _telemetry_unsequenced(self) -> bool:
        """Periodic STATUS goes on the CONTROL lane: the session's host speaks 1.2 or later."""
        return (self.link.peer_minor or 0) >= m.TELEMETRY_MINOR

    def _status_room(self) -> int:
        """A sequenced periodic STATUS never takes the last free window slot: an EVENT must
        still get onto the line when the host has stopped acknowledging."""
        return max(1, self.link.config.window - 1)

    def _sync_link(self) -> None:
        self.link.set_credit(self.core.executing_index, self.core.free_slots)
        out = self.link.data_to_send()
        if out:
            self.counters.bytes_sent += len(out)
            self._digest.update(struct.pack("<QI", self.now, len(out)))
            self._digest.update(out)
            self.tx.send(out, self.now)

    # ----------------------------------------------------------------- protocol adapter

    def _on_link_event(self, ev: object, now_us: int) -> None:
        if isinstance(ev, Delivered):
            self._execute(ev.message, ev.seq, now_us)
        elif isinstance(ev, SessionOpened):
            if ev.new:
                self.core.new_session()
        elif isinstance(ev, FrameDropped | VersionMismatch):
            pass  # counted by the link core (stats) and answered by it

    def _execute(self, msg: m.Message, seq: int, now_us: int) -> None:
        """Map one delivered message onto the firmware model (the adapter proper)."""
        reason: m.NakReason | None
        if isinstance(msg, m.StatusRequest):
            reason = None
            self._send(self._status(), now_us)
        elif isinstance(msg, m.SimReportRequest):
            reason = None
            minor = self.link.peer_minor or 0
            self._send(self.core.sim_report(ink_ends=minor >= 1), now_us)
        elif isinstance(msg, m.TrajectoryBatch):
            reason = self.core.push(msg)
        elif isinstance(msg, m.Pause):
            reason = self.core.pause()
        elif isinstance(msg, m.Resume):
            reason = self.core.resume()
        elif isinstance(msg, m.Estop):
            reason = self.core.estop()
        elif isinstance(msg, m.Configure):
            reason = self.core.configure(msg)
        elif isinstance(msg, m.SetPose):
            reason = self.core.set_pose(msg)
        elif isinstance(msg, m.Nak | m.Ack):
            return  # the host's NAK of a device frame: nothing to undo
        else:
            reason = m.NakReason.BAD_STATE  # a device-to-host message sent to the device
        self.counters.frames_executed += 1
        for ev, at in self.core.pop_events():  # e.g. ESTOP raises its event at once
            self._raise_event(ev, at, now_us)
        if reason is not None:
            self.counters.naks += 1
            self._send(m.Nak(reason, int(msg.TYPE), seq), now_us)

    def _raise_event(self, ev: m.Event, cycle: int, now_us: int) -> None:
        self.event_log.append(
            {
                "kind": ev.kind.name.lower(),
                "reason": int(ev.reason),
                "index": ev.index,
                "tick": ev.tick,
                "cycle": cycle,
            }
        )
        if self.link.state is LinkState.OPEN:
            self._send(ev, now_us)
            self.counters.events_sent += 1
        else:
            self.counters.events_lost += 1

    def _send(self, msg: m.Message, now_us: int, *, lane: m.Lane | None = None) -> None:
        try:
            self.link.send(msg, now_us, lane=lane)
        except SessionError:
            return
        if isinstance(msg, m.Status):
            self.counters.status_sent += 1

    def _status(self) -> m.Status:
        s = self.link.stats
        return self.core.status(
            crc_errors=s.crc_errors,
            frame_errors=s.frame_errors + s.version_errors,
            duplicates=s.duplicates,
            retransmits=s.retransmits,
        )

    # ----------------------------------------------------------------- hold support

    def host_deadlines(self) -> tuple[int | None, int | None]:
        """(underrun, watchdog): the first cycles at which the device's behaviour depends on
        the host having sent more, or None.  See :mod:`firmware_model.emulator.hold`."""
        return self.core.host_deadlines(self.now)

    def host_credit_at(self) -> int | None:
        """The first cycle at which the host can know of a free slot (None: it does now, as
        the last ACK the device sent had some).  Without one it cannot send a point, so no
        hold before then can move the underrun later: the next ACK that can tell it is the
        credit ACK, not before the tick that frees the slots it waits for (a tick frees at
        most one), or the link's next timer (a keepalive ACK) if that comes first."""
        link = self.link
        due_at = link.credit_due_at()  # free slots that make a credit ACK due
        if due_at - link.config.credit_step > 0:
            return None
        deadline = link.next_deadline()
        # The keepalive: a session is open (the whole buffer is advertised until one is).
        assert deadline is not None
        at = self.timing.cycle_of_us(deadline)
        if due_at <= self.config.profile.buffer_capacity:
            # A due credit ACK leaves at once, so it needs at least one more tick.
            tc = self.timing.tc_cycles
            at = min(at, (self.now // tc + due_at - self.core.free_slots) * tc)
        return at

    def answer_due(self) -> int | None:
        """The first cycle at which the device acts on an answer from the host not having
        arrived, or None if it owes the host nothing: a lane's retransmission timeout, or
        (for a host older than 1.2, which gets it sequenced) an unsolicited STATUS that a
        full send window would make it skip."""
        due = self.link.retransmit_deadline()
        at = None if due is None else self.timing.cycle_of_us(due)
        nxt = self._next_status
        if (
            nxt is not None
            and self.link.state is LinkState.OPEN
            and not self._telemetry_unsequenced()
            and self.link.unacked() >= self._status_room()
        ):
            at = nxt if at is None else min(at, nxt)
        return at

    def line_busy_until(self) -> int | None:
        """Cycle of the last byte now in flight in either direction, or None if both idle."""
        ends = [c for c in (self.rx.last_arrival(), self.tx.last_arrival()) if c is not None]
        return max(ends) if ends else None

    def busy(self) -> bool:
        """True while a job is running (points to draw without any help from the host)."""
        return self.core.busy()

    # ----------------------------------------------------------------- results

    def digest(self) -> str:
        """SHA-256 (hex) of every transmitted byte with its cycle, and of the ink digest."""
        h = self._digest.copy()
        h.update(self.core.ink_digest())
        return h.hexdigest()

    def summary(self) -> dict[str, Any]:
        """Counters, state and digests, JSON-ready."""
        s = self.link.stats
        rep = self.core.sim_report()
        return {
            "cycle": self.now,
            "ticks": self.now // self.timing.tc_cycles,
            "virtual_s": self.now / self.timing.clock_hz,
            "state": self.core.state.name.lower(),
            "ink_sha256": rep.ink_sha256.hex(),
            "ink_length_mm": rep.ink_length_um / 1000,
            "max_error_mm": rep.max_error_um / 1000,
            "rms_error_mm": rep.rms_error_um / 1000,
            "points_executed": self.core.points_executed,
            "run_digest": self.digest(),
            "events": list(self.event_log),
            "link": dataclasses.asdict(s),
            "device": dataclasses.asdict(self.counters),
            "faults": {
                d: dataclasses.asdict(line.faults.counts) if line.faults else None
                for d, line in (("host_to_device", self.rx), ("device_to_host", self.tx))
            },
        }
