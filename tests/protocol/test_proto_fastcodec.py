"""The struct fast paths (protocol.fastcodec) give exactly what the construct layouts give.

The oracle is construct itself: :data:`protocol.schema.PAYLOADS`, ``BODY``, ``HEADER`` and
``framing.SEALED`` build and parse every message here, and the fast path must produce the
same bytes, the same message, the same trailing-byte count, or step aside (None) wherever
construct refuses.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from cobs import cobs
from construct import Bytes, ConstructError, Int8ul, Int16sl, Int32ul, PrefixedArray, Struct
from hypothesis import given
from hypothesis import strategies as st
from proto_strategies import MESSAGES, framed

from protocol import fastcodec, framing
from protocol import messages as m
from protocol.schema import (
    BODY,
    HEADER,
    PAYLOADS,
    Bit0Adapter,
    BoundedCount,
    DataclassAdapter,
    IntEnumAdapter,
    IntFlagAdapter,
    TupleAdapter,
)

FAST = sorted((t for t in m.MsgType if m.MESSAGE_CLASSES[t] in fastcodec.RECORDS), key=int)


def test_hot_messages_have_a_fast_path() -> None:
    # Nearly every frame of a drawing is one of these.  Once-a-session messages with layouts
    # fastcodec does not compile (HELLO_REPLY's Pascal string, the Optional 1.1 tails of
    # CONFIGURE and SIM_REPORT) keep construct.
    hot = {m.MsgType.TRAJECTORY_BATCH, m.MsgType.ACK, m.MsgType.STATUS, m.MsgType.EVENT}
    assert hot <= set(FAST)
    assert m.MsgType.HELLO_REPLY not in FAST


def _construct_build(message: m.Message) -> bytes | None:
    try:
        return bytes(PAYLOADS[message.TYPE].build(message))
    except (ConstructError, TypeError, ValueError, OverflowError):
        return None


@pytest.mark.parametrize("mtype", FAST, ids=lambda t: t.name)
@given(data=st.data())
def test_encode_matches_construct(mtype: m.MsgType, data: st.DataObject) -> None:
    message = data.draw(MESSAGES[mtype])
    assert fastcodec.encode_payload(message) == _construct_build(message)


def _bad_values() -> st.SearchStrategy[Any]:
    return st.one_of(
        st.integers(-(2**40), 2**40),
        st.sampled_from([-1, 256, 65536, 2**31, 2**32, -(2**31) - 1, True, False, 1.0, None]),
        st.binary(max_size=40),
    )


@given(data=st.data())
def test_encode_steps_aside_where_construct_refuses(data: st.DataObject) -> None:
    message = data.draw(MESSAGES[data.draw(st.sampled_from(FAST))])
    fields = dataclasses.fields(message)
    if not fields:
        return
    name = data.draw(st.sampled_from([f.name for f in fields]))
    bad = dataclasses.replace(message, **{name: data.draw(_bad_values())})
    fast = fastcodec.encode_payload(bad)
    # None defers to construct (which, e.g., builds an int into Bytes(32) as its digits).
    assert fast is None or fast == _construct_build(bad)


def _construct_parse(code: int, payload: bytes) -> tuple[m.Message, int] | None:
    try:
        parsed = BODY.parse(bytes((0x10, code, 0, 0)) + payload)
    except (ConstructError, UnicodeDecodeError):
        return None
    return parsed.payload, len(parsed.rest)


def _same(fast: object, want: object) -> bool:
    """Equal *and* built alike: the same types all the way down (``True == 1``, so plain
    equality would let an int pass for a bool or a code for its enum member) and the same
    ``vars()`` in the same order as the dataclass's own ``__init__`` makes them."""
    if type(fast) is not type(want):
        return False
    if dataclasses.is_dataclass(fast):
        fv, wv = vars(fast), vars(want)
        return list(fv) == list(wv) and all(_same(fv[k], wv[k]) for k in wv)
    if isinstance(fast, tuple):
        assert isinstance(want, tuple)
        return len(fast) == len(want) and all(map(_same, fast, want))
    return fast == want


@pytest.mark.parametrize("mtype", FAST, ids=lambda t: t.name)
@given(data=st.data())
def test_decode_matches_construct(mtype: m.MsgType, data: st.DataObject) -> None:
    payload = bytes(PAYLOADS[mtype].build(data.draw(MESSAGES[mtype])))
    # Valid payloads, with trailing bytes (a newer minor's fields) or cut short.
    cut = data.draw(st.integers(0, len(payload)))
    for raw in (payload, payload + data.draw(st.binary(max_size=20)), payload[:cut]):
        fast = fastcodec.decode_payload(int(mtype), raw)
        want = _construct_parse(int(mtype), raw)
        if raw is payload:
            assert fast is not None
        assert fast is None or _same(fast, want)


@given(mtype=st.sampled_from(FAST), raw=st.binary(max_size=200))
def test_decode_of_random_bytes(mtype: m.MsgType, raw: bytes) -> None:
    fast = fastcodec.decode_payload(int(mtype), raw)
    assert fast is None or _same(fast, _construct_parse(int(mtype), raw))


@given(item=framed(), major=st.integers(0, 15), minor=st.integers(0, 15))
def test_frames_match_the_construct_framing(
    item: tuple[m.Message, int, int, m.Lane], major: int, minor: int
) -> None:
    message, seq, flags, lane = item
    header_flags = flags | int(framing.lane_flags(lane))
    header = {
        "version": {"major": major, "minor": minor},
        "type": int(message.TYPE),
        "seq": seq,
        "flags": header_flags,
    }
    body = BODY.build({"header": header, "payload": message, "rest": b""})
    sealed = framing.SEALED.build({"body": body, "crc": None}, body_len=len(body))
    wire = framing.encode(message, seq, flags, lane=lane, version=(major, minor))
    assert wire == bytes(cobs.encode(sealed)) + framing.DELIMITER
    frame = framing.decode_frame(wire[:-1], (major, minor))
    assert isinstance(frame, framing.Frame)
    assert _same(frame, framing.Frame(message, seq, m.Flag(header_flags), major, minor))
    parsed = HEADER.parse(body)
    assert (frame.major, frame.minor) == (parsed.version.major, parsed.version.minor)


def test_a_batch_whose_points_are_a_list_is_encoded_afresh() -> None:
    # encode_payload remembers the last message it encoded (the link core encodes each
    # queued message twice); a list of points may change in between, a tuple cannot.
    points = [m.Point(1, 2, True)]
    batch = m.TrajectoryBatch(7, points)  # type: ignore[arg-type]
    first = fastcodec.encode_payload(batch)
    points.append(m.Point(3, 4, False))
    again = fastcodec.encode_payload(batch)
    assert first != again and again == _construct_build(batch)
    frozen = m.TrajectoryBatch(7, tuple(points))
    assert fastcodec.encode_payload(frozen) == again
    assert fastcodec.encode_payload(frozen) == again  # the remembered one: the same bytes


# Layout features no hot message uses today (a nested record, an IntFlag, a dataclass with
# __post_init__, which must be built through its __init__), compiled on their own.
@dataclasses.dataclass(frozen=True)
class _Inner:
    a: int
    on: bool

    def __post_init__(self) -> None:
        object.__setattr__(self, "seen", True)


@dataclasses.dataclass(frozen=True)
class _Outer:
    tag: bytes
    inner: _Inner
    state: m.DeviceState
    caps: m.Capability
    rows: tuple[_Inner, ...] = ()


_INNER = DataclassAdapter(Struct("a" / Int16sl, "on" / Bit0Adapter(Int8ul)), _Inner)
_OUTER = DataclassAdapter(
    Struct(
        "tag" / Bytes(3),
        "inner" / _INNER,
        "state" / IntEnumAdapter(Int8ul, m.DeviceState),
        "caps" / IntFlagAdapter(Int32ul, m.Capability),
        "rows" / TupleAdapter(PrefixedArray(BoundedCount(Int8ul, 3), _INNER)),
    ),
    _Outer,
)
_OUTER_CODEC = fastcodec.Codec(_OUTER)
_inners = st.builds(_Inner, a=st.integers(-(2**15), 2**15 - 1), on=st.booleans())


@given(
    st.builds(
        _Outer,
        tag=st.binary(min_size=3, max_size=3),
        inner=_inners,
        state=st.sampled_from(m.DeviceState),
        caps=st.integers(0, 2**32 - 1).map(m.Capability),
        rows=st.lists(_inners, max_size=3).map(tuple),
    ),
    st.binary(max_size=4),
)
def test_compiled_layout_features_match_construct(outer: _Outer, tail: bytes) -> None:
    payload = bytes(_OUTER.build(outer))
    assert _OUTER_CODEC.pack(outer) == payload
    got, rest = _OUTER_CODEC.unpack(payload + tail)
    assert rest == len(tail)
    assert _same(got, _OUTER.parse(payload)) and got.inner.seen  # type: ignore[attr-defined]
