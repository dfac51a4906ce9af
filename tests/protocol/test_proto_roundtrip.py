"""Every message type survives build → frame → decode unchanged, however the bytes arrive."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st
from proto_strategies import MESSAGES, framed

from protocol import framing, schema
from protocol import messages as m
from protocol.errors import EncodeError
from protocol.framing import Frame, FrameDecoder, decode, encode
from protocol.spec import SAMPLES


def test_strategies_cover_every_type() -> None:
    assert set(MESSAGES) == set(m.MsgType) == set(m.MESSAGE_CLASSES)


@pytest.mark.parametrize("mtype", list(m.MsgType), ids=lambda t: t.name)
@given(data=st.data())
def test_round_trip_each_type(mtype: m.MsgType, data: st.DataObject) -> None:
    message = data.draw(MESSAGES[mtype])
    lane = m.default_lane(message)
    seq = 0 if lane is m.Lane.CONTROL else data.draw(st.integers(0, 255))
    wire = encode(message, seq)
    assert wire.endswith(b"\x00") and wire.count(0) == 1
    assert len(wire) <= framing.MAX_WIRE_FRAME
    frame = decode(wire)
    assert frame == Frame(message, seq, framing.lane_flags(lane))
    assert type(frame.message) is type(message)


@given(items=st.lists(framed(), max_size=8), cuts=st.lists(st.integers(1, 40), max_size=30))
def test_stream_round_trip_in_arbitrary_chunks(
    items: list[tuple[m.Message, int, int, m.Lane]], cuts: list[int]
) -> None:
    stream = b"".join(encode(msg, seq, flags, lane=lane) for msg, seq, flags, lane in items)
    decoder = FrameDecoder()
    out = []
    pos = 0
    for cut in cuts:
        out += decoder.feed(stream[pos : pos + cut])
        pos += cut
    out += decoder.feed(stream[pos:])
    assert decoder.pending == 0
    assert [(f.message, f.seq, f.flags & m.Flag.RETX, f.lane) for f in out] == items


@pytest.mark.parametrize("mtype", list(m.MsgType), ids=lambda t: t.name)
def test_framing_overhead_is_ten_bytes(mtype: m.MsgType) -> None:
    message = SAMPLES[mtype]
    payload = schema.PAYLOADS[mtype].build(message)
    assert len(encode(message)) - len(payload) == framing.FRAME_OVERHEAD <= 10


def test_sixteen_points_fit_one_frame() -> None:
    batch = m.TrajectoryBatch(
        7, tuple(m.Point(-(2**31), 2**31 - 1, True) for _ in range(m.MAX_BATCH_POINTS)), True
    )
    wire = encode(batch, 3)
    assert len(wire) <= framing.MAX_WIRE_FRAME
    assert len(wire) == framing.FRAME_OVERHEAD + 6 + 9 * m.MAX_BATCH_POINTS == 160
    assert decode(wire).message == batch


def test_largest_messages_fit_max_body() -> None:
    reply = SAMPLES[m.MsgType.HELLO_REPLY]
    longest = dataclasses.replace(reply, firmware_id="x" * schema.MAX_FIRMWARE_ID)
    assert len(encode(longest)) <= framing.MAX_WIRE_FRAME
    with pytest.raises(EncodeError):
        encode(dataclasses.replace(reply, firmware_id="x" * (schema.MAX_FIRMWARE_ID + 1)))


@pytest.mark.parametrize(
    ("message", "kwargs", "match"),
    [
        (m.SetPose(2**31, 0, 0), {"seq": 1}, "cannot encode"),
        (m.SetPose(0, 0, -1), {"seq": 1}, "cannot encode"),
        (m.TrajectoryBatch(0, (m.Point(0, 0, True),) * 17), {"seq": 1}, "count 17 > 16"),
        (
            m.HelloReply(**{**SAMPLES[m.MsgType.HELLO_REPLY].__dict__, "firmware_id": "é"}),
            {},
            "encode",
        ),
        (m.Ack(0, 0, 0, 0), {"seq": 3}, "seq 3 invalid on the control lane"),
        (m.Pause(), {"lane": m.Lane.BULK}, "cannot travel on the bulk lane"),
        (m.Pause(), {"flags": m.Flag.SEQ, "lane": m.Lane.PRIO}, "contradict"),
        (m.Pause(), {"seq": 256}, "seq 256"),
    ],
)
def test_encode_rejects_out_of_range(
    message: m.Message, kwargs: dict[str, object], match: str
) -> None:
    with pytest.raises(EncodeError, match=match):
        encode(message, **kwargs)  # type: ignore[arg-type]
