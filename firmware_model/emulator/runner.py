"""The emulator's main loop: pace an :class:`EmulatedDevice` against a host on a wall clock.

:class:`Runner` is the only place where virtual time meets wall time.  It talks to the host
through an :class:`Endpoint` (the pty in :mod:`~firmware_model.emulator.frontend`, or a
simulated host with a simulated wall clock in tests), so the loop itself is tested without
a pty.  One :meth:`Runner.step`:

1. reads what the host wrote (only while fewer than :data:`RX_BACKLOG` bytes wait on the
   virtual line) and puts it on the host-to-device line *at the cycle virtual time stands
   at* (``device.now``);
2. decides how far virtual time may go:

   * ``--speed 1`` or ``N``: to the :class:`~firmware_model.emulator.pacing.Pacer` target,
     ``cycle0 + (wall - wall0) * 50 MHz * N``;
   * ``--speed max``: as far as the device can be computed in one slice while it is busy
     (drawing) or host bytes are on their way to it, but not into the *answer margin*: a
     frame the device sends unacknowledged starts a retransmission timer, and (to a 1.1
     host) a STATUS due with a full send window would be skipped
     (:meth:`EmulatedDevice.answer_due`), so
     virtual time stops :data:`ANSWER_MARGIN_BYTES` of line time before that cycle, hands
     every device byte to the host and waits on the wall clock for its answer (at most
     :data:`ANSWER_WAIT_S`); when the device is idle, paused or finished and the host is
     quiet, it is paced at 1x, so telemetry keeps its nominal rate and an idle emulator
     does not spin;
   * in every mode, never past the hold limit of
     :class:`~firmware_model.emulator.hold.HoldGate` (off by default at speed 1);

3. runs the device there and writes to the host every byte that has reached it;
4. waits on the wall clock (for host bytes, the next byte due to the host, or 2 ms).

Whenever virtual time stood still (a hold) or the pacing mode changed, the pacer is
re-anchored at the current cycle, so held time is not "caught up" afterwards.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

from firmware_model.emulator.device import EmulatedDevice
from firmware_model.emulator.hold import HoldGate, HoldPolicy
from firmware_model.emulator.pacing import Pacer
from protocol.framing import DELIMITER

#: Longest wall-clock wait per step while virtual time is paced (bounds output latency).
WAIT_QUANTUM_S = 0.002
#: Longest run at --speed max without looking at the host, in Tc ticks.
MAX_SLICE_TICKS = 50
#: Line time (in bytes) left for the host's answer before the device would act on its
#: absence (retransmit, or skip a STATUS): the host writes its ACK (under 20 bytes) first.
ANSWER_MARGIN_BYTES = 64
#: Longest wall-clock wait for that answer; a host that does not answer in time is not
#: waited for again until it ends a frame.
ANSWER_WAIT_S = 0.05
#: Host bytes read only while fewer than this many wait on the virtual line (back-pressure:
#: a host writing faster than the baud rate blocks, as on a real port, instead of queueing
#: seconds of line time).
RX_BACKLOG = 4096


class Endpoint(Protocol):
    """The host side as the runner sees it."""

    def now(self) -> float:
        """Wall clock, seconds (monotonic)."""
        ...

    def read(self) -> bytes:
        """Host bytes available now (never blocks)."""
        ...

    def write(self, data: bytes) -> None:
        """Deliver device bytes to the host."""
        ...

    def wait(self, timeout: float) -> None:
        """Block up to ``timeout`` s, returning early when the host may have written."""
        ...


class Mode(enum.Enum):
    PACED = "paced"  # finite speed, or max while idle (1x)
    FREE = "free"  # max, busy
    HELD = "held"  # waiting for the host at a hold


@dataclass
class RunnerStats:
    steps: int = 0
    wall_waits: int = 0
    host_bytes: int = 0
    device_bytes: int = 0
    answer_waits: int = 0  # steps spent waiting for the host's answer (ACK) at --speed max
    answer_timeouts: int = 0  # waits that ended without one


class Runner:
    """Drives one device for one host endpoint (see the module docstring)."""

    def __init__(
        self,
        device: EmulatedDevice,
        endpoint: Endpoint,
        *,
        speed: float | None,
        hold: HoldPolicy,
    ) -> None:
        self.device = device
        self.endpoint = endpoint
        self.speed = speed
        clock = device.timing.clock_hz
        self.pacer = Pacer(speed, clock, wall=endpoint.now)
        self.idle_pacer = Pacer(1.0, clock, wall=endpoint.now)
        self.gate = HoldGate(hold, wall=endpoint.now)
        self.stats = RunnerStats()
        self._mode: Mode | None = None
        self._slice = MAX_SLICE_TICKS * device.timing.tc_cycles
        self._answer_margin = ANSWER_MARGIN_BYTES * device.timing.byte_cycles
        self._answer_since: float | None = None
        self._answer_cycle = -1
        self._answer_waived = False
        self._answered = False  # the host ended a frame since device bytes were handed over
        self._due_flushed: int | None = None  # answer_due() when they were
        self._frames_flushed = 0  # valid frames the device had received by then
        self.pacer.anchor(device.now)

    def _set_mode(self, mode: Mode) -> None:
        if mode is not self._mode:
            self._mode = mode
            self.pacer.anchor(self.device.now)
            self.idle_pacer.anchor(self.device.now)

    @property
    def mode(self) -> Mode | None:
        return self._mode

    def step(self, until: int | None = None) -> None:
        """One iteration of the loop (see the module docstring); virtual time does not pass
        cycle ``until`` if given (a front-end's ``--duration``, a test's end)."""
        dev = self.device
        ep = self.endpoint
        self.stats.steps += 1
        data = ep.read() if dev.rx.pending() < RX_BACKLOG else b""
        if data:
            self.stats.host_bytes += len(data)
            if DELIMITER in data:
                # Only a frame's end can be an answer: bytes before it (noise, or the start
                # of an ACK that the next read completes) cannot change what the device
                # does, and counted, made the runner give up waiting for the rest and run
                # on into a retransmission.
                self._answer_waived = False
                self._answered = True
                self.gate.host_wrote()
            dev.host_write(data)
        rx_end = dev.rx.last_arrival()
        gate = self.gate.gate(dev.now, dev.host_deadlines(), rx_end, dev.host_credit_at())
        if gate.hurry and gate.limit is not None:
            dev.rx.hurry(gate.limit)
            rx_end = dev.rx.last_arrival()
        if gate.held:
            self._flush(early=True)
        if gate.waiting:
            self._set_mode(Mode.HELD)
            self.stats.wall_waits += 1
            ep.wait(min(self.gate.remaining(), 0.05))
            return
        host_bytes_in_flight = rx_end is not None and rx_end > dev.now
        busy = dev.busy()
        if self.speed is None and (busy or host_bytes_in_flight):
            self._set_mode(Mode.FREE)
            # Idle, only the host's bytes are waited for: no further than their arrival.
            limit = dev.now + self._slice if busy or rx_end is None else rx_end
            if until is not None:
                limit = min(limit, until)
            if gate.limit is not None:
                limit = min(limit, gate.limit)
            if not gate.held and self._answer_stop(limit) <= dev.now:
                # Everything the device sent is the host's now; virtual time waits on the
                # wall clock for its answer (see ANSWER_WAIT_S).
                self._flush(early=True)
                self._set_mode(Mode.HELD)
                self.stats.wall_waits += 1
                self.stats.answer_waits += 1
                ep.wait(self._answer_left())
                return
            if gate.held:  # bytes to the host are handed over at once: stop at the first
                dev.run_until(limit, until_output=True)
            else:
                self._run_free(limit)
            self._flush(early=True)
            ep.wait(0.0)
            return
        self._set_mode(Mode.PACED)
        pacer = self.pacer if self.speed is not None else self.idle_pacer
        target = pacer.target(dev.now)
        assert target is not None
        limit = target if until is None else min(target, until)
        if gate.limit is not None:
            limit = min(limit, gate.limit)
        if limit > dev.now:
            # With no deadline pending, a batch arriving in this run may start a job: stop at
            # the device's answer, so the next step holds before the job's first underrun
            # (at --speed 10 the run went on to the pacer's target and underran at point 3).
            dev.run_until(limit, until_output=self.gate.policy.enabled and gate.limit is None)
        self._flush(early=gate.held)
        timeout = WAIT_QUANTUM_S
        nxt = dev.next_host_byte()
        if nxt is not None:
            timeout = min(timeout, pacer.wall_at(nxt) - ep.now())
        if gate.limit is not None and gate.limit <= dev.now:
            timeout = min(timeout, 0.0)
        self.stats.wall_waits += 1
        ep.wait(max(0.0, timeout))

    def _answer_stop(self, limit: int) -> int:
        """How far (at most ``limit``) virtual time may run before the host has answered
        what the device sent: to ``ANSWER_MARGIN_BYTES`` of line time before the device
        would act on the answer's absence (:meth:`EmulatedDevice.answer_due`); while host
        bytes are on the line, to their arrival (and not to the deadline itself)."""
        dev = self.device
        due = None if self._answer_waived else dev.answer_due()
        if due is None:
            self._answer_since = None
            return limit
        rx_end = dev.rx.last_arrival()
        if rx_end is not None and rx_end > dev.now:
            return min(limit, rx_end, max(dev.now + 1, due - 1))
        if (
            self._answered
            and due == self._due_flushed
            and dev.link.stats.frames_received == self._frames_flushed
        ):
            # The host answered, and no valid frame came of it (lost or damaged on the
            # line): it will not answer again unprompted, so the device retransmits.  (A
            # valid frame that did not move the deadline was no answer to it: the host's
            # answer to earlier bytes, or its own traffic; the answer may still come.)
            return min(limit, due)
        return min(limit, due - 1 - self._answer_margin)

    def _run_free(self, limit: int) -> None:
        """Run towards ``limit``, not into the answer margin of what the device sends on
        the way (each frame it sends may start a retransmission timer)."""
        dev = self.device
        while dev.now < limit:
            stop = self._answer_stop(limit)
            if stop <= dev.now:
                return
            dev.run_until(stop, until_reply=True)

    def _answer_left(self) -> float:
        """Wall seconds left to wait for the host's answer; starts the wait if needed."""
        w = self.endpoint.now()
        if self._answer_since is None or self._answer_cycle != self.device.now:
            self._answer_since, self._answer_cycle = w, self.device.now
        left = ANSWER_WAIT_S - (w - self._answer_since)
        if left <= 0:
            self._answer_waived = True  # until the host writes again
            self.stats.answer_timeouts += 1
            return 0.0
        return left

    def _flush(self, *, early: bool = False) -> None:
        out = self.device.host_read(early=early)
        if out:
            self._due_flushed = self.device.answer_due()
            self._frames_flushed = self.device.link.stats.frames_received
            self._answered = False
            self.stats.device_bytes += len(out)
            self.endpoint.write(out)
