"""Framing at its edges, with frames built by the reference CRC-32 and COBS of proto_reference:
the size limits of docs/PROTOCOL.md, trailing bytes by version, oversize runs in the stream
decoder, the bound on what it holds, versions across majors and minors, the flags byte, and
the wording of a payload error (mutants that survived the other tests)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from construct import ChecksumError
from proto_reference import ref_cobs, ref_cobs_decode, ref_crc32

from protocol import framing
from protocol import messages as m
from protocol.errors import CrcError, EncodeError, FrameSizeError, PayloadError, VersionError

DOC = (Path(__file__).resolve().parents[2] / "docs" / "PROTOCOL.md").read_text()
HELLO = bytes([m.MsgType.HELLO])
NONCE = b"\x01\x02\x03\x04"  # Hello.host_nonce = 0x04030201


def chunk(version: int, body: bytes) -> bytes:
    """A COBS chunk (no delimiter) of header byte ``version`` + ``body`` + its CRC."""
    inner = bytes([version]) + body
    return ref_cobs(inner + ref_crc32(inner).to_bytes(4, "little"))


def limits_table() -> dict[str, int]:
    """The framing limits table of docs/PROTOCOL.md: quantity -> first number in its row."""
    section = DOC.split("| quantity | bytes |", 1)[1].split("\n\n", 1)[0]
    rows = (line.split("|")[1:3] for line in section.splitlines()[2:])
    return {name.strip(): int(re.findall(r"\d+", value)[0]) for name, value in rows}


def test_size_constants_are_the_documented_ones() -> None:
    table = limits_table()
    assert table["largest payload"] == framing.MAX_PAYLOAD
    assert table["largest body (header + payload + CRC)"] == framing.MAX_BODY
    assert table["largest COBS frame, without delimiter"] == framing.MAX_ENCODED
    wire = "largest frame on the wire, delimiter included (`MAX_WIRE_FRAME`)"
    assert table[wire] == framing.MAX_WIRE_FRAME
    assert table["smallest body"] == framing.MIN_BODY
    overhead = "framing overhead per frame (header + CRC + COBS code byte + delimiter)"
    assert table[overhead] == framing.FRAME_OVERHEAD


def test_the_documented_limits_add_up_under_the_reference_cobs() -> None:
    table = limits_table()
    largest_body = bytes(range(1, 255))  # no zero byte: COBS's worst case
    assert len(largest_body) == table["largest body (header + payload + CRC)"]
    assert len(ref_cobs(largest_body)) == table["largest COBS frame, without delimiter"]
    assert len(ref_cobs(largest_body)) + 1 == framing.MAX_WIRE_FRAME


def test_trailing_bytes_are_refused_from_the_same_minor_and_accepted_from_a_newer_one() -> None:
    own = m.PROTO_MAJOR << 4 | m.PROTO_MINOR
    extra = HELLO + b"\x00\x00" + NONCE + b"\x05"
    same = framing.decode_frame(chunk(own, extra))
    assert isinstance(same, PayloadError) and "1 trailing bytes" in str(same)
    newer = framing.decode_frame(chunk(own + 1, extra))  # minor + 1 may append fields
    assert isinstance(newer, framing.Frame) and newer.message == m.Hello(0x04030201)
    assert (newer.major, newer.minor) == (m.PROTO_MAJOR, m.PROTO_MINOR + 1)
    exact = framing.decode_frame(chunk(own, HELLO + b"\x00\x00" + NONCE))
    assert isinstance(exact, framing.Frame) and exact.message == m.Hello(0x04030201)


def test_a_short_payload_error_is_one_line_that_names_the_shortfall() -> None:
    err = framing.decode_frame(chunk(m.PROTO_MAJOR << 4, HELLO + b"\x00\x00" + NONCE[:2]))
    assert isinstance(err, PayloadError)
    text = str(err)
    assert "\n" not in text and text.startswith("Hello payload: ")
    assert text.endswith("expected 4, found 2")  # construct's last line: what was missing


def test_an_oversized_run_is_reported_once_and_the_next_frame_decodes() -> None:
    good = framing.encode(m.Hello(7))
    decoder = framing.FrameDecoder()
    assert decoder.feed(b"\x01" * 300) == []
    assert decoder.pending == 300  # held or skipped, all counted
    [too_long] = decoder.feed(b"\x00")
    assert isinstance(too_long, FrameSizeError) and "300 encoded bytes" in str(too_long)
    assert decoder.pending == 0
    [frame] = decoder.feed(good)
    assert isinstance(frame, framing.Frame) and frame.message == m.Hello(7)


def test_a_run_of_exactly_the_largest_frame_is_decoded_not_refused_for_size() -> None:
    decoder = framing.FrameDecoder()
    longest = b"\x01" * framing.MAX_ENCODED
    [result] = decoder.feed(longest + b"\x00")
    assert not isinstance(result, FrameSizeError)  # COBS-invalid, but not too long
    [result] = decoder.feed(longest + b"\x01\x00")
    assert isinstance(result, FrameSizeError)


@pytest.mark.parametrize("version", [(16, 0), (1, 16), (-1, 0), (1, -1), (16, 16)])
def test_a_version_beyond_a_nibble_is_an_encode_error(version: tuple[int, int]) -> None:
    with pytest.raises(EncodeError):
        framing.encode(m.Hello(1), version=version)


def test_the_nibble_edges_encode_into_the_header_byte() -> None:
    for major, minor in [(0, 0), (0, 15), (15, 0), (15, 15)]:
        wire = framing.encode(m.Hello(1), version=(major, minor))
        assert ref_cobs_decode(wire[:-1])[0] == major * 16 + minor


def test_any_minor_of_the_same_major_decodes_whatever_this_side_s_minor() -> None:
    frame = chunk(0x13, HELLO + b"\x00\x00" + NONCE)  # header byte 0x13: protocol 1.3
    for version in ((1, 0), (1, 1), (1, 15)):
        got = framing.decode_frame(frame, version)
        assert isinstance(got, framing.Frame), (version, got)
        assert got.message == m.Hello(0x04030201) and (got.major, got.minor) == (1, 3)


def test_another_major_is_a_version_error_except_its_version_reject() -> None:
    other = framing.decode_frame(chunk(0x20, HELLO + b"\x00\x00" + NONCE), (1, 1))
    assert isinstance(other, VersionError)
    assert (other.peer_major, other.peer_minor, other.msg_type) == (2, 0, m.MsgType.HELLO)
    reject = bytes([m.MsgType.VERSION_REJECT, 0, 0, 2, 0, 1, 1])  # major, minor, peer's
    got = framing.decode_frame(chunk(0x20, reject), (1, 1))
    assert isinstance(got, framing.Frame) and got.message == m.VersionReject(2, 0, 1, 1)


def test_flags_up_to_0xff_encode_and_0x100_is_refused() -> None:
    frame = framing.decode(framing.encode(m.Estop(), 0, 0xFF, lane=m.Lane.PRIO))
    assert frame.flags == m.Flag.SEQ | m.Flag.PRIO | m.Flag.RETX  # undefined bits dropped
    with pytest.raises(EncodeError, match="do not fit a byte"):
        framing.encode(m.Estop(), 0, 0x100, lane=m.Lane.PRIO)


def test_an_unfinished_frame_holds_at_most_one_wire_frame_of_bytes() -> None:
    decoder = framing.FrameDecoder()
    decoder.feed(b"\x01" * (2 * framing.MAX_WIRE_FRAME))
    assert decoder.pending == 2 * framing.MAX_WIRE_FRAME
    assert len(decoder._buf) == framing.MAX_WIRE_FRAME  # the rest is only counted


def test_an_unfinished_frame_fed_in_pieces_is_held_to_the_same_bound() -> None:
    decoder = framing.FrameDecoder()
    for _ in range(3):
        decoder.feed(b"\x01" * 200)  # the held bytes' room shrinks with what is held
        assert len(decoder._buf) == min(decoder.pending, framing.MAX_WIRE_FRAME)
    assert decoder.pending == 600
    [too_long] = decoder.feed(b"\x01\x00")
    assert isinstance(too_long, FrameSizeError) and "601 encoded bytes" in str(too_long)


def test_prio_without_seq_is_dropped_on_encode_and_refused_on_decode() -> None:
    # Encoding: PRIO alone names no lane (SEQ clear: CONTROL) and is not sent.
    frame = framing.decode(framing.encode(m.Hello(1), 0, int(m.Flag.PRIO)))
    assert frame.flags == m.Flag(0) and frame.lane is m.Lane.CONTROL
    # Decoding: an intact frame that says so is a payload error, whatever its type allows.
    for flags in (0x02, 0x06, 0xFA):
        got = framing.decode_frame(chunk(m.PROTO_MAJOR << 4, HELLO + bytes([0, flags]) + NONCE))
        assert isinstance(got, PayloadError) and "PRIO without SEQ" in str(got), flags
        assert (got.msg_type, got.seq, got.flags) == (m.MsgType.HELLO, 0, flags)


def test_the_sealed_layout_is_what_encode_seals() -> None:
    # framing.SEALED is the construct statement of the CRC trailer: it builds the same
    # bytes as encode, parses them back, and refuses a flipped bit.
    wire = framing.encode(m.Ack(3, 255, -1, 9))
    body = ref_cobs_decode(wire[:-1])
    inner = body[: -framing.CRC_SIZE]
    assert framing.SEALED.build({"body": inner, "crc": None}, body_len=len(inner)) == body
    sealed = framing.SEALED.parse(body, body_len=len(inner))
    assert (sealed.body, sealed.crc) == (inner, ref_crc32(inner))
    with pytest.raises(ChecksumError):
        framing.SEALED.parse(body[:-1] + bytes([body[-1] ^ 1]), body_len=len(inner))


def test_errors_name_this_side_s_major_and_trailing_bytes_count_against_its_minor() -> None:
    # This side at 1.0 (not the default 1.1, whose two numbers are equal).
    other = framing.decode_frame(chunk(0x20, HELLO + b"\x00\x00" + NONCE), (1, 0))
    assert isinstance(other, VersionError) and str(other).endswith("this side speaks 1.x")
    other = framing.decode_frame(chunk(0x00, HELLO + b"\x00\x00" + NONCE), (1, 0))
    assert isinstance(other, VersionError) and str(other).endswith("this side speaks 1.x")
    longer = chunk(0x10, HELLO + b"\x00\x00" + NONCE + b"\x09")  # a 1.0 frame, one more byte
    same = framing.decode_frame(longer, (1, 0))
    assert isinstance(same, PayloadError) and "1 trailing bytes" in str(same)


def test_a_non_ascii_firmware_id_is_a_one_line_payload_error() -> None:
    reply = m.HelloReply(1, 1, 5, "emu", 7, m.Capability.SIM, 256, 20000, 1, 2, 3, 4)
    body = ref_cobs_decode(framing.encode(reply)[:-1])[: -framing.CRC_SIZE]
    name = body.rindex(b"emu")
    bad = body[:name] + b"\xffmu" + body[name + 3 :]  # not ASCII
    got = framing.decode_frame(ref_cobs(bad + ref_crc32(bad).to_bytes(4, "little")))
    assert isinstance(got, PayloadError), got
    assert str(got) == "HelloReply payload: cannot use encoding 'ascii' to decode b'\\xffmu'"


@pytest.mark.parametrize(
    ("body", "text"),
    [  # header (version, type, seq, flags) + payload
        (
            bytes([0x11, m.MsgType.STATUS, 0, 1, 0, 0, 0, 0, 9]) + bytes(47),
            "Status payload: 9 is not a DeviceState",
        ),
        (
            bytes([0x11, m.MsgType.TRAJECTORY_BATCH, 0, 1]) + bytes(5) + b"\x11" + bytes(153),
            "TrajectoryBatch payload: count 17 > 16",
        ),
    ],
    ids=["unknown enum code", "count over its bound"],
)
def test_a_construct_refusal_is_named_by_its_last_line(body: bytes, text: str) -> None:
    got = framing.decode_frame(ref_cobs(body + ref_crc32(body).to_bytes(4, "little")))
    assert isinstance(got, PayloadError) and str(got) == text


@pytest.mark.parametrize("flip", [0, 7, 31])
def test_a_wrong_crc_trailer_is_named_with_the_crc_of_the_body(flip: int) -> None:
    """decode_frame checks the CRC by its residue over body and trailer; the error still
    gives the trailer and the CRC of the body (the reference CRC-32 here)."""
    inner = bytes([0x12]) + HELLO + b"\x00\x00" + NONCE
    crc = ref_crc32(inner)
    wrong = crc ^ (1 << flip)
    result = framing.decode_frame(ref_cobs(inner + wrong.to_bytes(4, "little")))
    assert isinstance(result, CrcError)
    assert str(result) == f"CRC-32 mismatch: frame says 0x{wrong:08x}, computed 0x{crc:08x}"
