"""Sans-I/O link core shared by the host client and the device (emulator or firmware model).

A :class:`Link` owns no port, thread or clock.  Its user moves bytes and time through it::

    events = link.receive(data, now_us)      # bytes from the port → events
    events += link.tick(now_us)              # timers: retransmission, HELLO retry, keepalive
    link.send(message, now_us)               # queue a message (BULK/PRIO: reliable)
    port.write(link.data_to_send())          # frames (and ACKs) to put on the wire

Time is an ``int`` in microseconds on any monotonic clock (the emulator passes
``cycles // 50``).  The same inputs give the same outputs: the host chooses the session nonce.

Reliability: two independent go-back-N lanes, BULK and PRIO (:mod:`protocol.lanes`), with
8-bit sequence numbers, a cumulative ACK carrying both lanes' last in-order seq, duplicate
suppression and retransmission of every unacked frame of a lane ``rto_us`` after the last
progress (or, with ``LinkConfig.rto_min_us`` set, after a timeout that follows the measured
round trip, RFC 6298).  CONTROL frames (HELLO, HELLO_REPLY, ACK, VERSION_REJECT, NAK
NO_SESSION and, since 1.2, periodic STATUS telemetry) are unsequenced.  Frames of a lane
are delivered exactly once, in the order sent; the two lanes are not ordered against each
other, which is the point of the priority lane.

Sessions: the host's :meth:`Link.connect` sends HELLO(nonce) every ``hello_interval_us``
until a HELLO_REPLY echoing the nonce arrives (state ``OPEN``, event :class:`Connected`), or
a VERSION_REJECT (state ``REJECTED``).  The device answers every HELLO; a new nonce resets
both lanes.  A device without a session answers sequenced frames with NAK NO_SESSION, which
the host reports as :class:`SessionLost`.  Any frame of another major version is answered
with VERSION_REJECT, never silence.

Flow control (host): :attr:`Link.credit` is the device's last reported ``free_slots`` minus
the points in every batch not yet acknowledged; :meth:`Link.send` refuses a batch that
exceeds it.  The device reports its buffer through :meth:`Link.set_credit` before each
:meth:`Link.data_to_send`; ACKs carry it.  See docs/PROTOCOL.md, "Link state machine".
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Any

from protocol import framing
from protocol import messages as m
from protocol.errors import (
    CrcError,
    CreditError,
    EncodeError,
    FrameError,
    PayloadError,
    SessionError,
    VersionError,
)
from protocol.events import (
    Acked,
    Connected,
    Delivered,
    FrameDropped,
    LinkConfig,
    LinkEvent,
    LinkStalled,
    LinkStats,
    SessionLost,
    SessionOpened,
    VersionMismatch,
    VersionRejected,
)
from protocol.lanes import Arrival, Outgoing, RttEstimator, RxLane, TxLane

_SEQUENCED = (m.Lane.BULK, m.Lane.PRIO)


class Role(enum.Enum):
    HOST = "host"
    DEVICE = "device"


class LinkState(enum.Enum):
    IDLE = "idle"  # host: not connected; device: no session
    CONNECTING = "connecting"  # host: HELLO sent, waiting for HELLO_REPLY
    OPEN = "open"  # session established
    REJECTED = "rejected"  # the peer speaks another major version


# Enum members as module constants: reading ``LinkState.OPEN`` goes through EnumType's
# attribute lookup (about 0.1 µs), and the link core tests its state several times a frame.
_HOST, _DEVICE = Role.HOST, Role.DEVICE
_IDLE, _CONNECTING, _OPEN, _REJECTED = (
    LinkState.IDLE,
    LinkState.CONNECTING,
    LinkState.OPEN,
    LinkState.REJECTED,
)
_CONTROL, _BULK, _PRIO = m.Lane.CONTROL, m.Lane.BULK, m.Lane.PRIO
_NEW, _DUPLICATE = Arrival.NEW, Arrival.DUPLICATE
_NO_SESSION = m.NakReason.NO_SESSION
_RETX = int(m.Flag.RETX)
_LANE_OF = framing.LANE_OF
_Frame = framing.Frame
_new = object.__new__


def _event(cls: type[Delivered | Acked], message: m.Message, lane: m.Lane, seq: int) -> Any:
    """``cls(message, lane, seq)`` for the two per-frame events, filling the frozen
    dataclass's ``__dict__`` in field order instead of three ``object.__setattr__`` calls."""
    ev = _new(cls)
    d = ev.__dict__
    d["message"], d["lane"], d["seq"] = message, lane, seq
    return ev


class Link:
    """One endpoint of the link.  ``identity`` (device only) is the HELLO_REPLY to answer
    with; the link fills in ``host_nonce``, ``proto_major`` and ``proto_minor``."""

    def __init__(
        self,
        role: Role,
        config: LinkConfig | None = None,
        *,
        identity: m.HelloReply | None = None,
        version: tuple[int, int] = (m.PROTO_MAJOR, m.PROTO_MINOR),
    ) -> None:
        if (role is Role.DEVICE) != (identity is not None):
            raise ValueError("a device link needs an identity, a host link must not have one")
        self.role = role
        self.config = config or LinkConfig()
        self.version = version
        self.identity = identity
        self.state = LinkState.IDLE
        self.stats = LinkStats()
        self.peer: m.HelloReply | None = None  # host: the device's HELLO_REPLY
        self.peer_minor: int | None = None  # device: the minor of the session's HELLO
        self.last_ack: m.Ack | None = None  # the last ACK that was applied
        self.last_rx_us: int | None = None  # when the last CRC-valid frame arrived
        self._decoder = framing.FrameDecoder(version)
        self._tx = {lane: self._tx_lane() for lane in _SEQUENCED}
        self._rx = {lane: RxLane() for lane in _SEQUENCED}
        self._tx_bulk, self._tx_prio = self._tx[_BULK], self._tx[_PRIO]
        self._rx_bulk, self._rx_prio = self._rx[_BULK], self._rx[_PRIO]
        self._ack_interval_us = self.config.ack_interval_us
        self._out = bytearray()
        self._now = 0
        self._last_tx_us = 0
        self._ack_due = False
        self._nonce: int | None = None
        self._hello_at: int | None = None
        self._executing_index = m.NO_INDEX
        self._free_slots = identity.buffer_capacity if identity else 0
        self._advertised_free = self._free_slots

    def _tx_lane(self) -> TxLane:
        cfg = self.config
        rtt = None
        if cfg.rto_min_us:  # adaptive: each lane measures its own round trips
            rtt = RttEstimator(cfg.rto_us, cfg.rto_min_us, cfg.rto_max_us)
        return TxLane(cfg.window, cfg.rto_us, rtt)

    # ----------------------------------------------------------------- user operations

    def connect(self, now_us: int, nonce: int) -> None:
        """Host: (re)open a session with a fresh ``nonce`` (uint32, differ from the last)."""
        if self.role is not Role.HOST:
            raise SessionError("only the host opens sessions")
        if nonce == self._nonce:
            raise ValueError("a new session needs a new nonce")
        self._now = now_us
        self._reset_session()
        self.peer = None
        self._nonce = nonce
        self.state = LinkState.CONNECTING
        self._out += framing.DELIMITER  # ends any garbage the peer's decoder holds
        self._send_hello(now_us)

    def send(self, message: m.Message, now_us: int, *, lane: m.Lane | None = None) -> int:
        """Queue a BULK or PRIO message; returns its sequence number on that lane.  On the
        CONTROL lane (a device's :data:`~protocol.messages.UNSEQUENCED_APP_TYPES`, i.e.
        periodic STATUS telemetry to a 1.2 host) the frame is written at once, with no
        sequence number, acknowledgement or retransmission, and 0 is returned.

        Raises SessionError without an open session, CreditError (host) for a batch with
        more points than :attr:`credit` and EncodeError for an unencodable message."""
        self._now = now_us
        lane = lane or m.default_lane(message)
        unsequenced = (
            lane is _CONTROL and message.TYPE in m.UNSEQUENCED_APP_TYPES and self.role is _DEVICE
        )
        if not (lane in _SEQUENCED or unsequenced) or lane not in type(message).LANES:
            raise EncodeError(f"{type(message).__name__} is not sent on the {lane.value} lane")
        if self.state is not _OPEN:
            raise SessionError(f"no open session ({self.state.value})")
        if unsequenced:
            self._write(message)
            return 0
        if self.role is _HOST and isinstance(message, m.TrajectoryBatch):
            points = len(message.points)
            if points > self.credit:
                raise CreditError(f"batch of {points} points, credit is {self.credit}")
        framing.check_encodable(message, lane, self.version)  # fail early if invalid
        item = self._tx[lane].push(message)
        self._pump(now_us)
        return item.seq

    def set_credit(self, executing_index: int, free_slots: int) -> None:
        """Device: the trajectory buffer state to report in ACKs.  Call after handling the
        delivered messages and before :meth:`data_to_send`.  Until it is called, the link
        subtracts every delivered batch's points from the last reported ``free_slots``, so
        the credit it advertises is never too high."""
        if free_slots >= self._advertised_free + self.config.credit_step:
            self._ack_due = True
        self._executing_index = executing_index
        self._free_slots = free_slots

    def credit_due_at(self) -> int:
        """Device: the ``free_slots`` at which :meth:`set_credit` makes a credit ACK due."""
        return self._advertised_free + self.config.credit_step

    def receive(self, data: bytes, now_us: int) -> list[LinkEvent]:
        """Feed bytes read from the port."""
        self._now = now_us
        events: list[LinkEvent] = []
        for result in self._decoder.feed(data):
            if isinstance(result, _Frame):
                self.stats.frames_received += 1
                self.last_rx_us = now_us
                events += self._on_frame(result, now_us)
            elif isinstance(result, FrameError):
                events.extend(self._on_frame_error(result, now_us))
            else:
                events.extend(self._on_foreign_version(result))
        self._pump(now_us)
        return events

    def tick(self, now_us: int) -> list[LinkEvent]:
        """Run the timers: retransmission, HELLO retry, keepalive ACK."""
        self._now = now_us
        events: list[LinkEvent] = []
        state = self.state
        if state is _CONNECTING:
            hello_due = self.next_hello_us()
            if hello_due is not None and now_us >= hello_due:
                self._send_hello(now_us)
        elif state is _OPEN:
            for lane, tx in self._tx.items():
                items = tx.expire(now_us)
                if not items:
                    continue
                for item in items:
                    self._emit(item, lane, retransmit=True)
                self.stats.retransmits += len(items)
                if tx.retries == self.config.stall_retries:
                    events.append(LinkStalled(lane, tx.retries))
            if now_us >= self._last_tx_us + self._ack_interval_us:
                self._ack_due = True
        return events

    def data_to_send(self) -> bytes:
        """Drain the bytes to write to the port: frames and any pending ACK.  The host puts
        its ACK first (it frees the device's send window, so behind a burst of batches it
        would arrive that burst's line time late); the device puts it last, behind a
        HELLO_REPLY (the host applies ACKs only in an open session)."""
        if not self._ack_due:
            if not self._out:
                return b""
        elif self.state is _OPEN:
            frames = b""
            if self.role is _HOST:
                frames = bytes(self._out)
                self._out.clear()
            # m.Ack(last_seq, last_prio_seq, executing_index, free_slots), its __dict__
            # filled directly (fastcodec's unpack does the same), once per ACK frame.
            ack = _new(m.Ack)
            d = ack.__dict__
            d["last_seq"] = self._rx_bulk.last_seq
            d["last_prio_seq"] = self._rx_prio.last_seq
            d["executing_index"] = self._executing_index
            d["free_slots"] = self._free_slots
            self._write(ack)
            self._out += frames
            self.stats.acks_sent += 1
            self._advertised_free = self._free_slots
        self._ack_due = False
        out = bytes(self._out)
        self._out.clear()
        return out

    def next_deadline(self) -> int | None:
        """The earliest time (µs) at which :meth:`tick` has work, or None."""
        state = self.state
        if state is _CONNECTING:
            return self.next_hello_us()
        if state is not _OPEN:
            return None
        keepalive = self._last_tx_us + self._ack_interval_us
        retransmit = self.retransmit_deadline()
        return keepalive if retransmit is None else min(keepalive, retransmit)

    def retransmit_deadline(self) -> int | None:
        """The earliest time (µs) at which a lane retransmits for want of an ACK, or None
        (nothing in flight, or no session)."""
        if self.state is not _OPEN:
            return None
        bulk, prio = self._tx_bulk.deadline(), self._tx_prio.deadline()
        if bulk is None or prio is None:
            return prio if bulk is None else bulk
        return min(bulk, prio)

    # ----------------------------------------------------------------- queries

    def next_hello_us(self) -> int | None:
        """Host while connecting: when HELLO is repeated."""
        if self.state is not LinkState.CONNECTING or self._hello_at is None:
            return None
        return self._hello_at + self.config.hello_interval_us

    @property
    def credit(self) -> int:
        """Host: trajectory points that may still be sent without overrunning the device."""
        if self.last_ack is None or self.state is not _OPEN:
            return 0
        return max(0, self.last_ack.free_slots - self._tx_bulk.queued_points)

    def unacked(self, lane: m.Lane = m.Lane.BULK) -> int:
        """Messages queued on ``lane`` and not yet acknowledged (sent or waiting)."""
        return len(self._tx[lane].queue)

    def describe(self) -> str:
        """One line on the session and both sender lanes (for diagnostics when a run stalls)."""
        lanes = "; ".join(
            f"{lane.value}: {tx.in_flight} in flight of {len(tx.queue)} queued, last acked "
            f"{tx.last_acked}, {tx.retries} timeouts"
            for lane, tx in self._tx.items()
        )
        return f"{self.role.value} link {self.state.value}, credit {self.credit}; {lanes}"

    @property
    def idle(self) -> bool:
        """Nothing queued or unacknowledged on either lane."""
        return not any(tx.queue for tx in self._tx.values())

    # ----------------------------------------------------------------- internals

    def _reset_session(self) -> None:
        for tx in self._tx.values():
            tx.reset()
        for rx in self._rx.values():
            rx.reset()
        self.last_ack = None
        self._ack_due = False

    def _write(
        self, message: m.Message, seq: int = 0, *, lane: m.Lane = m.Lane.CONTROL, flags: int = 0
    ) -> None:
        self._out += framing.encode(message, seq, flags, lane=lane, version=self.version)
        self.stats.frames_sent += 1
        self._last_tx_us = self._now

    def _emit(self, item: Outgoing, lane: m.Lane, *, retransmit: bool) -> None:
        flags = _RETX if retransmit else 0
        self._write(item.message, item.seq, lane=lane, flags=flags)

    def _pump(self, now_us: int) -> None:
        if self.state is not _OPEN:
            return
        for lane, tx in self._tx.items():
            if tx.in_flight < len(tx.queue) and tx.in_flight < tx.window:  # else due() is []
                for item in tx.due(now_us):
                    self._emit(item, lane, retransmit=False)

    def _send_hello(self, now_us: int) -> None:
        assert self._nonce is not None
        self._hello_at = now_us
        self._write(m.Hello(self._nonce))

    def _session_open(self) -> bool:
        return self.state is _OPEN

    def _on_frame(self, frame: framing.Frame, now_us: int) -> list[LinkEvent]:
        lane = _LANE_OF[frame.flags]  # frame.lane
        message = frame.message
        if lane is _CONTROL:
            if self.role is _DEVICE and isinstance(message, m.Hello):
                self.peer_minor = frame.minor  # additions go only to a new-enough host
            return self._on_control(message, now_us)
        if self.state is not _OPEN:
            if self.role is _DEVICE:
                self._nak_no_session(int(message.TYPE), frame.seq)
            return []
        arrival = self._rx[lane].accept(frame.seq)
        self._ack_due = True
        if arrival is _NEW:
            if self.role is _DEVICE and isinstance(message, m.TrajectoryBatch):
                # Conservative until the app calls set_credit: these points may occupy slots.
                self._free_slots = max(0, self._free_slots - len(message.points))
            return [_event(Delivered, message, lane, frame.seq)]
        if arrival is _DUPLICATE:
            self.stats.duplicates += 1
        else:
            self.stats.out_of_order += 1
        return []

    def _on_control(self, message: m.Message, now_us: int) -> list[LinkEvent]:
        if isinstance(message, m.Ack):
            return self._on_ack(message, now_us)
        if isinstance(message, m.Hello):
            return self._on_hello(message)
        if isinstance(message, m.HelloReply):
            return self._on_hello_reply(message)
        if isinstance(message, m.VersionReject):
            if self.role is _HOST:
                self.state = _REJECTED
            return [VersionRejected(message)]
        if isinstance(message, m.Nak) and message.reason is _NO_SESSION:
            if self.role is _HOST and self.state is _OPEN:
                self.state = _IDLE
                self._reset_session()
                return [SessionLost(message)]
            return []
        if message.TYPE in m.UNSEQUENCED_APP_TYPES:
            if self.state is not _OPEN:
                return []  # telemetry of a session that is not (or no longer) open
            if self.role is _DEVICE:
                return []  # device-to-host telemetry has no meaning on a device
            # The host answers telemetry with its ACK: the device waits for none, but it
            # keeps the device's watchdog fed, in device time, by a host that has nothing
            # else to send (e.g. at --speed max, where the host's wall-clock keepalive comes
            # far apart in device time).
            self._ack_due = True
        return [_event(Delivered, message, _CONTROL, 0)]

    def _on_ack(self, ack: m.Ack, now_us: int) -> list[LinkEvent]:
        if self.state is not _OPEN:
            return []
        bulk = self._tx_bulk.ack(ack.last_seq, now_us)
        prio = self._tx_prio.ack(ack.last_prio_seq, now_us)
        if bulk is not None:  # free_slots is only meaningful against a known ack point
            self.last_ack = ack
        if not bulk and not prio:  # the keepalive ACK: nothing newly acknowledged
            return []
        events: list[LinkEvent] = [
            _event(Acked, item.message, _BULK, item.seq) for item in bulk or ()
        ]
        events += [_event(Acked, item.message, _PRIO, item.seq) for item in prio or ()]
        return events

    def _on_hello(self, hello: m.Hello) -> list[LinkEvent]:
        if self.role is not Role.DEVICE:
            return []
        assert self.identity is not None
        new = self.state is not LinkState.OPEN or hello.host_nonce != self._nonce
        if new:
            self._reset_session()
            self._nonce = hello.host_nonce
            self.state = LinkState.OPEN
        reply = dataclasses.replace(
            self.identity,
            host_nonce=hello.host_nonce,
            proto_major=self.version[0],
            proto_minor=self.version[1],
        )
        self._write(reply)
        self._ack_due = True  # advertise the credit right away
        return [SessionOpened(hello, new)]

    def _on_hello_reply(self, reply: m.HelloReply) -> list[LinkEvent]:
        if self.role is not Role.HOST or self.state is not LinkState.CONNECTING:
            return []
        if reply.host_nonce != self._nonce:
            return []  # an answer to an earlier HELLO
        self.state = LinkState.OPEN
        self.peer = reply
        self._hello_at = None
        return [Connected(reply)]

    def _on_frame_error(self, error: FrameError, now_us: int) -> list[LinkEvent]:
        if isinstance(error, CrcError):
            self.stats.crc_errors += 1
        else:
            self.stats.frame_errors += 1
        events: list[LinkEvent] = [FrameDropped(error)]
        if isinstance(error, PayloadError):
            self.last_rx_us = now_us  # the CRC matched: the peer is alive
            self._on_bad_payload(error)
        return events

    def _on_bad_payload(self, error: PayloadError) -> None:
        """An intact frame we cannot parse (e.g. a type from a newer minor): if it was
        sequenced, consume its seq so the sender stops retransmitting, and NAK it."""
        lane = framing.lane_of_flags(error.flags)
        if lane is m.Lane.CONTROL:
            return
        if not self._session_open():
            if self.role is Role.DEVICE:
                self._nak_no_session(error.msg_type, error.seq)
            return
        self._ack_due = True
        if self._rx[lane].accept(error.seq) is not Arrival.NEW:
            return
        known = error.msg_type in m.MsgType._value2member_map_
        reason = m.NakReason.BAD_PAYLOAD if known else m.NakReason.UNKNOWN_TYPE
        self._tx[m.Lane.BULK].push(m.Nak(reason, error.msg_type, error.seq))
        self.stats.naks_sent += 1

    def _nak_no_session(self, msg_type: int, seq: int) -> None:
        self._write(m.Nak(m.NakReason.NO_SESSION, msg_type, seq))
        self.stats.naks_sent += 1

    def _on_foreign_version(self, error: VersionError) -> list[LinkEvent]:
        self.stats.version_errors += 1
        self.last_rx_us = self._now
        self._write(
            m.VersionReject(self.version[0], self.version[1], error.peer_major, error.peer_minor)
        )
        if self.role is Role.HOST and self.state is LinkState.CONNECTING:
            self.state = LinkState.REJECTED
        return [VersionMismatch(error)]
