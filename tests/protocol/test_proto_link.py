"""The sans-I/O link core: sessions, versions, reliability, priority lane and credit; the
adaptive retransmission timeout at the link level, and that the default fixed timeout puts
on the wire exactly what it did before the option existed."""

from __future__ import annotations

import dataclasses
import hashlib
import zlib
from collections.abc import Callable

import pytest
from cobs import cobs

from protocol import framing, schema, soak
from protocol import messages as m
from protocol.errors import ConfigError, CreditError, EncodeError, PayloadError, SessionError
from protocol.events import (
    Acked,
    Connected,
    Delivered,
    FrameDropped,
    LinkConfig,
    LinkEvent,
    LinkStalled,
    SessionLost,
    SessionOpened,
    VersionMismatch,
    VersionRejected,
)
from protocol.link import Link, LinkState, Role
from protocol.simchannel import LossyChannel
from protocol.spec import SAMPLES

IDENTITY = dataclasses.replace(SAMPLES[m.MsgType.HELLO_REPLY], host_nonce=0)
CFG = LinkConfig(rto_us=50_000, window=4, hello_interval_us=80_000, ack_interval_us=30_000)
Filter = Callable[[framing.Frame], bool]


def frames_of(data: bytes) -> list[framing.Frame]:
    out = framing.FrameDecoder((1, 15)).feed(data)
    assert all(isinstance(f, framing.Frame) for f in out), out
    return [f for f in out if isinstance(f, framing.Frame)]


def _filtered(data: bytes, drop: Filter | None) -> bytes:
    if drop is None:
        return data
    kept = bytearray()
    for chunk in data.split(b"\x00")[:-1]:
        result = framing.decode_frame(chunk, (1, 15)) if chunk else None
        if isinstance(result, framing.Frame) and drop(result):
            continue
        kept += chunk + b"\x00"
    return bytes(kept)


class Pair:
    """Host and device links joined by a lossless wire with optional frame filters."""

    def __init__(
        self,
        host_version: tuple[int, int] = (1, 0),
        device_version: tuple[int, int] = (1, 0),
    ) -> None:
        self.host = Link(Role.HOST, CFG, version=host_version)
        self.device = Link(Role.DEVICE, CFG, identity=IDENTITY, version=device_version)
        self.now = 0
        self.host_events: list[LinkEvent] = []
        self.device_events: list[LinkEvent] = []

    def step(self, *, drop_h2d: Filter | None = None, drop_d2h: Filter | None = None) -> None:
        self.host_events += self.host.tick(self.now)
        self.device_events += self.device.tick(self.now)
        h2d = _filtered(self.host.data_to_send(), drop_h2d)
        self.device_events += self.device.receive(h2d, self.now)
        d2h = _filtered(self.device.data_to_send(), drop_d2h)
        self.host_events += self.host.receive(d2h, self.now)

    def settle(self, **kw: Filter | None) -> None:
        for _ in range(4):
            self.step(**kw)

    def advance(self, us: int, **kw: Filter | None) -> None:
        self.now += us
        self.settle(**kw)

    def connect(self) -> None:
        self.host.connect(self.now, nonce=0xC0FFEE)
        self.settle()
        assert self.host.state is LinkState.OPEN

    def delivered(self, side: str = "device") -> list[m.Message]:
        events = self.device_events if side == "device" else self.host_events
        return [e.message for e in events if isinstance(e, Delivered)]


def is_type(cls: type) -> Filter:
    seen: list[int] = []

    def once(frame: framing.Frame) -> bool:
        if isinstance(frame.message, cls) and not seen:
            seen.append(1)
            return True
        return False

    return once


def test_handshake_opens_session_and_advertises_credit() -> None:
    pair = Pair()
    pair.connect()
    [connected] = [e for e in pair.host_events if isinstance(e, Connected)]
    assert connected.reply == dataclasses.replace(IDENTITY, host_nonce=0xC0FFEE)
    assert [type(e) for e in pair.device_events] == [SessionOpened]
    assert pair.host.peer == connected.reply
    assert pair.host.credit == IDENTITY.buffer_capacity


def test_hello_is_retried_until_answered() -> None:
    pair = Pair()
    pair.host.connect(0, nonce=7)
    pair.settle(drop_h2d=is_type(m.Hello))
    assert pair.host.state is LinkState.CONNECTING
    assert pair.host.next_deadline() == CFG.hello_interval_us
    pair.advance(CFG.hello_interval_us - 1)
    assert pair.host.state is LinkState.CONNECTING  # not yet retried
    pair.advance(1)
    assert pair.host.state is LinkState.OPEN


def test_reply_to_an_older_hello_is_ignored() -> None:
    host = Link(Role.HOST, CFG)
    host.connect(0, nonce=1)
    stale = dataclasses.replace(IDENTITY, host_nonce=99)
    assert host.receive(framing.encode(stale), 0) == []
    assert host.state is LinkState.CONNECTING


def test_repeated_hello_does_not_reset_the_session() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    pair.settle()
    again = pair.device.receive(framing.encode(m.Hello(0xC0FFEE)), pair.now)
    assert again == [SessionOpened(m.Hello(0xC0FFEE), new=False)]
    pair.host.send(m.SetPose(4, 5, 6), pair.now)
    pair.settle()
    assert pair.delivered() == [m.SetPose(1, 2, 3), m.SetPose(4, 5, 6)]


def test_a_hello_with_a_new_nonce_on_an_open_session_starts_a_new_one() -> None:
    # A new host process (another nonce) while the device's session is open: both lanes
    # restart, so the new host's first frame (seq 0 again) is delivered, not a duplicate.
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    pair.settle()
    pair.host = Link(Role.HOST, CFG)
    pair.host.connect(pair.now, nonce=0xBEEF)
    pair.settle()
    assert pair.host.state is LinkState.OPEN
    assert pair.device_events[-1] == SessionOpened(m.Hello(0xBEEF), new=True)
    pair.host.send(m.SetPose(4, 5, 6), pair.now)
    pair.settle()
    assert pair.delivered() == [m.SetPose(1, 2, 3), m.SetPose(4, 5, 6)]


@pytest.mark.parametrize(("host_v", "device_v"), [((1, 0), (1, 7)), ((1, 7), (1, 0))])
def test_same_major_any_minor_interoperates(
    host_v: tuple[int, int], device_v: tuple[int, int]
) -> None:
    pair = Pair(host_v, device_v)
    pair.connect()
    assert pair.host.peer is not None
    assert (pair.host.peer.proto_major, pair.host.peer.proto_minor) == device_v
    pair.host.send(SAMPLES[m.MsgType.TRAJECTORY_BATCH], pair.now)
    pair.device.send(SAMPLES[m.MsgType.STATUS], pair.now)
    pair.settle()
    assert pair.delivered() == [SAMPLES[m.MsgType.TRAJECTORY_BATCH]]
    assert pair.delivered("host") == [SAMPLES[m.MsgType.STATUS]]


@pytest.mark.parametrize(("host_v", "device_v"), [((2, 0), (1, 0)), ((1, 0), (2, 3))])
def test_other_major_gets_an_explicit_version_reject(
    host_v: tuple[int, int], device_v: tuple[int, int]
) -> None:
    pair = Pair(host_v, device_v)
    pair.host.connect(0, nonce=5)
    pair.step()
    [mismatch] = [e for e in pair.device_events if isinstance(e, VersionMismatch)]
    assert (mismatch.error.peer_major, mismatch.error.msg_type) == (host_v[0], m.MsgType.HELLO)
    [rejected] = [e for e in pair.host_events if isinstance(e, VersionRejected)]
    assert rejected.reject == m.VersionReject(device_v[0], device_v[1], host_v[0], host_v[1])
    assert pair.host.state is LinkState.REJECTED
    assert pair.device.state is LinkState.IDLE
    pair.advance(10 * CFG.hello_interval_us)
    assert pair.host.next_deadline() is None  # gave up: no more HELLOs


def test_duplicate_frames_are_delivered_once() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    wire = pair.host.data_to_send()
    events = pair.device.receive(wire + wire + wire, pair.now)
    assert [e.message for e in events if isinstance(e, Delivered)] == [m.SetPose(1, 2, 3)]
    assert pair.device.stats.duplicates == 2


def test_lost_frame_is_retransmitted_after_rto_and_delivered_once() -> None:
    pair = Pair()
    pair.connect()
    batch = SAMPLES[m.MsgType.TRAJECTORY_BATCH]
    sent_at = pair.now
    pair.host.send(batch, pair.now)
    pair.settle(drop_h2d=is_type(m.TrajectoryBatch))
    assert pair.delivered() == []
    pair.host.tick(sent_at + CFG.rto_us - 1)
    assert [f for f in frames_of(pair.host.data_to_send()) if f.lane is m.Lane.BULK] == []
    pair.now = sent_at + CFG.rto_us
    pair.host_events += pair.host.tick(pair.now)
    [retx] = [f for f in frames_of(pair.host.data_to_send()) if f.lane is m.Lane.BULK]
    assert retx.message == batch and retx.flags & m.Flag.RETX
    pair.device_events += pair.device.receive(framing.encode(batch, retx.seq, retx.flags), pair.now)
    pair.settle()
    assert pair.delivered() == [batch]
    assert pair.host.stats.retransmits == 1
    assert [e.message for e in pair.host_events if isinstance(e, Acked)] == [batch]


def test_describe_names_the_lane_state_of_a_stalled_frame() -> None:
    pair = Pair()
    pair.connect()
    batch = SAMPLES[m.MsgType.TRAJECTORY_BATCH]
    credit = pair.host.credit - len(batch.points)
    pair.host.send(batch, pair.now)
    pair.host.send(m.StatusRequest(), pair.now)
    pair.settle(drop_h2d=is_type(m.TrajectoryBatch))
    pair.advance(CFG.rto_us, drop_h2d=is_type(m.TrajectoryBatch))
    assert pair.host.describe() == (
        f"host link open, credit {credit}; bulk: 1 in flight of 1 queued, last acked 255, "
        "1 timeouts; prio: 0 in flight of 0 queued, last acked 0, 0 timeouts"
    )


def test_lost_ack_retransmission_is_idempotent() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(SAMPLES[m.MsgType.CONFIGURE], pair.now)
    pair.settle(drop_d2h=lambda f: isinstance(f.message, m.Ack))
    assert pair.host.unacked() == 1
    pair.advance(CFG.rto_us)
    assert pair.host.unacked() == 0
    assert pair.delivered() == [SAMPLES[m.MsgType.CONFIGURE]]
    assert pair.device.stats.duplicates >= 1


def test_priority_lane_is_not_held_behind_a_bulk_gap() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 1, 1), pair.now)
    pair.host.send(m.SetPose(2, 2, 2), pair.now)
    pair.host.send(m.Estop(), pair.now)
    pair.settle(drop_h2d=is_type(m.SetPose))
    assert pair.delivered() == [m.Estop()]  # SET_POSE 1 lost, 2 discarded as ahead of a gap
    pair.advance(CFG.rto_us)
    assert pair.delivered() == [m.Estop(), m.SetPose(1, 1, 1), m.SetPose(2, 2, 2)]


def test_priority_lane_is_in_order_within_itself() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.Pause(), pair.now)
    pair.host.send(m.Resume(), pair.now)
    pair.settle(drop_h2d=is_type(m.Pause))
    assert pair.delivered() == []
    pair.advance(CFG.rto_us)
    assert pair.delivered() == [m.Pause(), m.Resume()]
    assert {e.lane for e in pair.device_events if isinstance(e, Delivered)} == {m.Lane.PRIO}


def test_credit_bounds_points_in_flight() -> None:
    pair = Pair()
    pair.connect()
    pair.device.set_credit(m.NO_INDEX, 20)
    pair.advance(CFG.ack_interval_us)  # keepalive ACK carries the new credit
    assert pair.host.credit == 20
    full = m.TrajectoryBatch(0, tuple(m.Point(i, i, True) for i in range(16)))
    pair.host.send(full, pair.now)
    assert pair.host.credit == 4  # not yet acked: counted against the credit
    with pytest.raises(CreditError, match="batch of 16 points, credit is 4"):
        pair.host.send(m.TrajectoryBatch(16, full.points), pair.now)
    # The device link counts delivered points against its credit until the app reports.
    pair.device.receive(pair.host.data_to_send(), pair.now)
    pair.host.receive(pair.device.data_to_send(), pair.now)
    assert pair.host.credit == 4 and pair.host.unacked() == 0
    pair.device.set_credit(m.NO_INDEX, 4)  # the app buffered the 16 points
    pair.settle()
    assert pair.host.credit == 4
    pair.device.set_credit(3, 4 + CFG.credit_step)  # execution freed slots: ACK at once
    pair.step()
    assert pair.host.credit == 4 + CFG.credit_step
    assert pair.host.last_ack is not None and pair.host.last_ack.executing_index == 3


def test_device_reset_is_reported_as_session_lost() -> None:
    pair = Pair()
    pair.connect()
    pair.device = Link(Role.DEVICE, CFG, identity=IDENTITY)  # the device rebooted
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    pair.settle()
    [lost] = [e for e in pair.host_events if isinstance(e, SessionLost)]
    assert lost.nak == m.Nak(m.NakReason.NO_SESSION, m.MsgType.SET_POSE, 0)
    assert pair.host.state is LinkState.IDLE
    with pytest.raises(SessionError):
        pair.host.send(m.SetPose(1, 2, 3), pair.now)


def _raw_frame(
    code: int, seq: int, flags: int, payload: bytes, minor: int = m.PROTO_MINOR + 1
) -> bytes:
    body = bytes([0x10 | minor, code, seq, flags]) + payload
    return cobs.encode(body + zlib.crc32(body).to_bytes(4, "little")) + b"\x00"


def test_unknown_type_from_newer_minor_is_acked_and_nakked() -> None:
    pair = Pair()
    pair.connect()
    events = pair.device.receive(_raw_frame(0x06, 0, m.Flag.SEQ, b"\x01\x02"), pair.now)
    [dropped] = [e for e in events if isinstance(e, FrameDropped)]
    assert isinstance(dropped.error, PayloadError) and dropped.error.msg_type == 0x06
    out = frames_of(pair.device.data_to_send())
    assert m.Nak(m.NakReason.UNKNOWN_TYPE, 0x06, 0) in [f.message for f in out]
    assert [f.message.last_seq for f in out if isinstance(f.message, m.Ack)] == [0]


def test_newer_minor_may_append_fields_same_minor_may_not() -> None:
    payload = schema.PAYLOADS[m.MsgType.SET_POSE].build(m.SetPose(1, 2, 3)) + b"\xaa\xbb"
    newer = framing.decode(_raw_frame(m.MsgType.SET_POSE, 0, m.Flag.SEQ, payload))
    assert newer.message == m.SetPose(1, 2, 3) and newer.minor == m.PROTO_MINOR + 1
    for minor in range(m.PROTO_MINOR + 1):
        with pytest.raises(PayloadError, match="2 trailing bytes"):
            framing.decode(_raw_frame(m.MsgType.SET_POSE, 0, m.Flag.SEQ, payload, minor=minor))


def test_stall_is_reported_once_after_the_configured_retries() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    for _ in range(CFG.stall_retries + 3):
        pair.advance(CFG.rto_us, drop_h2d=lambda f: True)
    stalls = [e for e in pair.host_events if isinstance(e, LinkStalled)]
    assert stalls == [LinkStalled(m.Lane.BULK, CFG.stall_retries)]
    assert pair.host.stats.retransmits >= CFG.stall_retries


def test_idle_link_sends_keepalive_acks() -> None:
    pair = Pair()
    pair.connect()
    start = pair.host.stats.acks_sent
    assert pair.host.next_deadline() == pair.now + CFG.ack_interval_us
    pair.advance(CFG.ack_interval_us - 1)
    assert pair.host.stats.acks_sent == start
    pair.advance(1)
    assert pair.host.stats.acks_sent == start + 1
    assert pair.device.last_rx_us == pair.now


def test_sequence_numbers_wrap_without_loss() -> None:
    pair = Pair()
    pair.connect()
    sent = [m.SetPose(i, -i, i) for i in range(600)]
    queue = list(sent)
    while queue or not pair.host.idle:
        while queue and pair.host.unacked() < CFG.window:
            pair.host.send(queue.pop(0), pair.now)
        pair.step(drop_h2d=lambda f: f.seq % 97 == 13 and not f.flags & m.Flag.RETX)
        pair.now += CFG.rto_us
    assert pair.delivered() == sent


def test_misuse_is_refused() -> None:
    with pytest.raises(ValueError, match="identity"):
        Link(Role.DEVICE, CFG)
    host = Link(Role.HOST, CFG)
    with pytest.raises(SessionError):
        host.send(m.SetPose(0, 0, 0), 0)
    with pytest.raises(EncodeError):
        host.send(m.Ack(0, 0, 0, 0), 0)
    host.connect(0, nonce=3)
    with pytest.raises(ValueError, match="new nonce"):
        host.connect(1, nonce=3)


@pytest.mark.parametrize("version", [(1, 0), (m.PROTO_MAJOR, m.PROTO_MINOR)])
def test_an_unencodable_message_is_refused_at_send_and_queues_nothing(
    version: tuple[int, int],
) -> None:
    """Link.send checks a message by its payload alone where it can (the frame is built
    when it goes out); an int32 field out of range is still refused there."""
    pair = Pair(version, version)
    pair.host.connect(pair.now, nonce=1)
    pair.settle()
    assert pair.host.state is LinkState.OPEN
    with pytest.raises(EncodeError):
        pair.host.send(m.SetPose(2**31, 0, 0), pair.now)
    assert pair.host.unacked() == 0
    assert not [f for f in frames_of(pair.host.data_to_send()) if f.lane is not m.Lane.CONTROL]
    assert pair.host.send(m.SetPose(2**31 - 1, 0, 0), pair.now) == 0  # the edge goes


def test_stale_ack_is_ignored() -> None:
    pair = Pair()
    pair.connect()
    before = pair.host.last_ack
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    bogus = m.Ack(last_seq=100, last_prio_seq=255, executing_index=0, free_slots=9999)
    assert pair.host.receive(framing.encode(bogus), pair.now) == []
    assert pair.host.last_ack == before and pair.host.unacked() == 1


def test_a_retransmission_restarts_the_keepalive_interval() -> None:
    # tick() stamps what it writes with its own time: after a retransmission the link is not
    # idle, so no keepalive ACK goes with it and the next is due a full ack interval later.
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 2, 3), pair.now)
    pair.settle(drop_h2d=lambda f: True)
    t = pair.now + CFG.rto_us  # more than ack_interval_us after the last frame
    pair.host.tick(t)
    [retx] = frames_of(pair.host.data_to_send())
    assert retx.message == m.SetPose(1, 2, 3) and retx.flags & m.Flag.RETX
    assert pair.host.next_deadline() == t + CFG.ack_interval_us  # < t + rto_us


def test_only_a_hello_sets_the_device_s_peer_minor() -> None:
    pair = Pair(host_version=(1, 0))
    pair.connect()
    assert pair.device.peer_minor == 0
    ack = m.Ack(last_seq=255, last_prio_seq=255, executing_index=m.NO_INDEX, free_slots=0)
    pair.device.receive(framing.encode(ack, version=(1, 3)), pair.now)  # CONTROL, not HELLO
    assert pair.device.peer_minor == 0
    pair.host.receive(framing.encode(m.Hello(7), version=(1, 3)), pair.now)  # a host ignores it
    assert pair.host.peer_minor is None


def test_each_bad_frame_counts_once_in_its_own_statistic() -> None:
    body = cobs.decode(framing.encode(m.Hello(5))[:-1])
    bad_crc = cobs.encode(body[:-1] + bytes([body[-1] ^ 0x01])) + b"\x00"  # the CRC's last byte
    too_short = cobs.encode(b"\x01") + b"\x00"  # a 1-byte body: a frame size error
    foreign = framing.encode(m.Hello(5), version=(2, 0))  # another major
    link = Link(Role.DEVICE, CFG, identity=IDENTITY)
    events = link.receive(bad_crc * 3 + too_short * 2 + foreign * 4, 0)
    assert [type(e) for e in events] == [FrameDropped] * 5 + [VersionMismatch] * 4
    stats = link.stats
    assert (stats.crc_errors, stats.frame_errors, stats.version_errors) == (3, 2, 4)
    rejects = frames_of(link.data_to_send())
    assert [f.message for f in rejects] == [m.VersionReject(m.PROTO_MAJOR, m.PROTO_MINOR, 2, 0)] * 4


def test_a_credit_ack_is_due_once_free_slots_grew_by_the_credit_step() -> None:
    device = Link(Role.DEVICE, CFG, identity=IDENTITY)
    device.receive(framing.encode(m.Hello(9)), 0)
    device.set_credit(m.NO_INDEX, 100)
    device.data_to_send()  # HELLO_REPLY and the ACK advertising 100 free slots
    assert device.credit_due_at() == 100 + CFG.credit_step
    device.set_credit(m.NO_INDEX, 100 + CFG.credit_step - 1)
    assert frames_of(device.data_to_send()) == []
    device.set_credit(m.NO_INDEX, 100 + CFG.credit_step)
    [ack] = [f.message for f in frames_of(device.data_to_send())]
    assert isinstance(ack, m.Ack) and ack.free_slots == 100 + CFG.credit_step
    assert device.credit_due_at() == 100 + 2 * CFG.credit_step


def test_the_host_writes_its_ack_ahead_of_its_frames_and_the_device_behind() -> None:
    pair = Pair()
    pair.connect()
    pair.device.send(m.Event(m.EventKind.DONE, 0, 3, 40), pair.now)
    pair.host.receive(pair.device.data_to_send(), pair.now)  # the host owes an ACK now
    pair.host.send(m.StatusRequest(), pair.now)
    pair.host.send(m.TrajectoryBatch(0, (m.Point(1, 2, True),), True), pair.now)
    frames = frames_of(pair.host.data_to_send())
    assert [type(f.message) for f in frames] == [m.Ack, m.StatusRequest, m.TrajectoryBatch]
    assert not any(f.flags & m.Flag.RETX for f in frames)  # first transmissions
    pair.device.receive(framing.encode(m.StatusRequest(), 0, lane=m.Lane.PRIO), pair.now)
    pair.device.send(m.Event(m.EventKind.DONE, 0, 3, 41), pair.now)
    sent = [f.message for f in frames_of(pair.device.data_to_send())]
    assert [type(x) for x in sent] == [m.Event, m.Ack]


def test_next_deadline_is_a_retransmission_due_before_the_keepalive() -> None:
    # A frame lost at t0 (no ACK), then another frame sent later restarts the keepalive
    # interval but not the first frame's retransmission timer: tick has work at t0 + rto.
    pair = Pair()
    pair.connect()
    t0 = pair.now
    pair.host.send(m.SetPose(1, 2, 3), t0)
    pair.host.data_to_send()  # lost
    later = t0 + CFG.rto_us - CFG.ack_interval_us + 1
    pair.host.send(m.SetPose(4, 5, 6), later)
    pair.host.data_to_send()  # lost too
    assert later + CFG.ack_interval_us > t0 + CFG.rto_us
    assert pair.host.next_deadline() == pair.host.retransmit_deadline() == t0 + CFG.rto_us


def test_the_retransmit_deadline_is_the_oldest_unacked_frame_s_timeout() -> None:
    pair = Pair()
    assert pair.host.retransmit_deadline() is None  # no session
    pair.connect()
    assert pair.host.retransmit_deadline() is None  # nothing in flight
    t0 = pair.now
    pair.host.send(m.StatusRequest(), t0)  # PRIO
    pair.host.send(m.SetPose(0, 0, 0), t0 + 7)  # BULK, later
    assert pair.host.retransmit_deadline() == t0 + CFG.rto_us
    # the keepalive is not a retransmission: next_deadline is earlier
    assert pair.host.next_deadline() == t0 + 7 + CFG.ack_interval_us < t0 + CFG.rto_us
    pair.device.receive(pair.host.data_to_send(), t0 + 10)
    pair.host.receive(pair.device.data_to_send(), t0 + 10)  # both acknowledged
    assert pair.host.retransmit_deadline() is None


STATUS = SAMPLES[m.MsgType.STATUS]


def test_telemetry_on_the_control_lane_is_delivered_unsequenced_and_owes_no_answer() -> None:
    pair = Pair(host_version=(1, 2), device_version=(1, 2))
    pair.connect()
    pair.device_events.clear()
    t0 = pair.now
    assert pair.device.send(STATUS, t0, lane=m.Lane.CONTROL) == 0
    assert pair.device.unacked() == 0 and pair.device.retransmit_deadline() is None
    wire = pair.device.data_to_send()
    [frame] = frames_of(wire)
    assert (frame.lane, frame.seq, frame.flags, frame.message) == (m.Lane.CONTROL, 0, 0, STATUS)
    events = pair.host.receive(wire, t0 + 1)
    assert [(type(e), e.lane, e.seq) for e in events if isinstance(e, Delivered)] == [
        (Delivered, m.Lane.CONTROL, 0)
    ]
    # the host answers with its cumulative ACK (it has sent nothing else), but the device
    # owes it nothing and keeps no timer for it
    [answer] = frames_of(pair.host.data_to_send())
    assert isinstance(answer.message, m.Ack) and answer.lane is m.Lane.CONTROL
    # the same STATUS sent reliably is sequenced and waits for its ACK
    assert pair.device.send(STATUS, t0 + 2) == 0
    assert pair.device.unacked() == 1
    assert pair.device.retransmit_deadline() == t0 + 2 + CFG.rto_us


def test_telemetry_outside_an_open_session_is_ignored_and_only_status_is_unsequenced() -> None:
    pair = Pair()
    pair.connect()
    wire = pair.device.data_to_send() + framing.encode(STATUS, lane=m.Lane.CONTROL)
    pair.host.connect(pair.now, nonce=0xBEEF)  # a new session, not open yet
    assert pair.host.receive(wire, pair.now) == []
    with pytest.raises(EncodeError, match="control lane"):
        pair.device.send(m.Ack(0, 0, 0, 0), pair.now, lane=m.Lane.CONTROL)
    with pytest.raises(EncodeError, match="control lane"):
        pair.device.send(m.Event(m.EventKind.DONE, 0, 0, 0), pair.now, lane=m.Lane.CONTROL)
    with pytest.raises(EncodeError, match="control lane"):  # telemetry flows device to host
        pair.host.send(STATUS, pair.now, lane=m.Lane.CONTROL)
    idle = Link(Role.DEVICE, CFG, identity=IDENTITY)
    with pytest.raises(SessionError):
        idle.send(STATUS, 0, lane=m.Lane.CONTROL)


def test_a_host_answers_every_telemetry_status_with_one_ack() -> None:
    pair = Pair(host_version=(1, 2), device_version=(1, 2))
    pair.connect()
    pair.device.data_to_send()
    answers = []
    for k in range(4):
        if k == 2:  # a batch between the second and the third STATUS changes nothing
            pair.host.send(m.TrajectoryBatch(0, (m.Point(0, 0, False),), False), pair.now)
            pair.host.data_to_send()
        for _ in range(1 + (k == 3)):  # two in one read at k = 3: one ACK answers both
            pair.device.send(STATUS, pair.now, lane=m.Lane.CONTROL)
        wire = pair.device.data_to_send()
        pair.host.receive(wire, pair.now)
        answers.append([type(f.message).__name__ for f in frames_of(pair.host.data_to_send())])
    assert answers == [["Ack"]] * 4
    # telemetry on BULK (to a 1.1 host) is acknowledged as any sequenced frame is
    pair.device.send(STATUS, pair.now)
    pair.host.receive(pair.device.data_to_send(), pair.now)
    assert [type(f.message) for f in frames_of(pair.host.data_to_send())] == [m.Ack]


def test_a_device_ignores_telemetry_sent_to_it() -> None:
    pair = Pair(host_version=(1, 2), device_version=(1, 2))
    pair.connect()
    pair.device.data_to_send()
    wire = framing.encode(STATUS, lane=m.Lane.CONTROL, version=(1, 2))
    assert pair.device.receive(wire, pair.now) == []
    assert pair.device.data_to_send() == b""  # no ACK, no NAK on a made-up seq 0


def test_a_frame_ahead_of_a_lost_one_counts_once_as_out_of_order() -> None:
    pair = Pair()
    pair.connect()
    pair.host.send(m.SetPose(1, 0, 0), pair.now)
    pair.host.send(m.SetPose(2, 0, 0), pair.now)
    pair.step(drop_h2d=is_type(m.SetPose))  # the first is lost, the second is ahead of it
    assert pair.device.stats.out_of_order == 1
    assert pair.delivered() == []


def test_a_new_session_has_no_credit_until_the_device_reports_it_again() -> None:
    pair = Pair()
    pair.connect()
    assert pair.host.credit == IDENTITY.buffer_capacity
    pair.host.connect(pair.now, nonce=0xD00D)
    pair.settle(drop_d2h=lambda f: isinstance(f.message, m.Ack))  # HELLO_REPLY, not its ACK
    assert pair.host.state is LinkState.OPEN
    assert pair.host.credit == 0  # the old session's ACK says nothing of this one


def test_a_device_without_a_session_naks_an_unparsable_sequenced_frame() -> None:
    device = Link(Role.DEVICE, CFG, identity=IDENTITY)
    device.receive(_raw_frame(0x06, 3, m.Flag.SEQ, b"\x01"), 0)
    out = [f.message for f in frames_of(device.data_to_send())]
    assert out == [m.Nak(m.NakReason.NO_SESSION, 0x06, 3)]


# ----------------------------------------------------------------- adaptive timeout

ADAPTIVE = LinkConfig(rto_us=50_000, rto_min_us=10_000, rto_max_us=120_000)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rto_min_us": -1}, "rto_min_us"),
        ({"rto_us": 5_000, "rto_min_us": 10_000}, "rto_min_us <= rto_us"),
        ({"rto_us": 50_000, "rto_min_us": 1_000, "rto_max_us": 40_000}, "rto_us <= rto_max_us"),
    ],
)
def test_inconsistent_adaptive_bounds_are_refused(kwargs: dict[str, int], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        LinkConfig(**kwargs)


def test_the_default_config_is_the_fixed_timeout() -> None:
    link = Link(Role.HOST, LinkConfig())
    assert all(tx.rtt is None for tx in link._tx.values())
    assert all(tx.rtt is not None for tx in Link(Role.HOST, ADAPTIVE)._tx.values())


def test_link_backs_off_reports_the_stall_once_and_recovers() -> None:
    """A lane whose frames all vanish: timeouts at 50, 100, 120, 120 ... ms (ceiling)."""
    host = Link(Role.HOST, ADAPTIVE)
    device = Link(Role.DEVICE, ADAPTIVE, identity=soak.DEVICE_IDENTITY)
    host.connect(0, nonce=9)
    device.receive(host.data_to_send(), 0)
    host.receive(device.data_to_send(), 0)
    host.send(m.SetPose(1, -1, 1), 0)
    host.data_to_send()  # lost
    now, gaps, events = 0, [], []
    for _ in range(ADAPTIVE.stall_retries + 2):
        deadline = host.retransmit_deadline()
        assert deadline is not None
        gaps.append(deadline - now)
        now = deadline
        events += host.tick(now)
        host.data_to_send()  # lost too
    assert gaps == [50_000, 100_000] + [120_000] * (ADAPTIVE.stall_retries)
    assert [e for e in events if isinstance(e, LinkStalled)] == [
        LinkStalled(m.Lane.BULK, ADAPTIVE.stall_retries)
    ]
    # The next copy gets through: progress, and the timeout is the estimate again (no
    # sample: every copy was a retransmission).
    now = host.retransmit_deadline() or 0
    host.tick(now)
    device.receive(host.data_to_send(), now)
    host.receive(device.data_to_send(), now + 2000)
    host.send(m.SetPose(2, -2, 2), now + 2000)
    assert host.retransmit_deadline() == now + 2000 + 50_000


def _wire_digest(monkeypatch: pytest.MonkeyPatch, config: LinkConfig | None) -> tuple[str, bool]:
    h = hashlib.sha256()

    class Recording(LossyChannel):
        def send(self, data: bytes, now_us: int) -> None:
            h.update(now_us.to_bytes(8, "little") + data)
            super().send(data, now_us)

    monkeypatch.setattr(soak, "LossyChannel", Recording)
    r = soak.run_soak(400, 400, faults=soak.ISSUE_FAULTS, seed=5, config=config)
    return h.hexdigest(), r.ok


def test_default_config_puts_the_same_bytes_on_the_wire_as_before(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Oracle: this digest of every byte both links wrote, with its time, through the soak's
    # lossy channels, was computed on main 0a1e4bb, before the adaptive timeout existed.
    digest, ok = _wire_digest(monkeypatch, None)
    assert ok
    assert digest == PRE_ADAPTIVE_WIRE_SHA256


def test_adaptive_link_delivers_exactly_once_through_the_soak_channel(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    digest, ok = _wire_digest(monkeypatch, LinkConfig(rto_min_us=20_000))
    assert ok and digest != PRE_ADAPTIVE_WIRE_SHA256  # it really took other decisions


PRE_ADAPTIVE_WIRE_SHA256 = "3145c01f847c1f958b6267d178ccaf05a7ea2f16f6036ffefa29bbbbb45f2f1d"
