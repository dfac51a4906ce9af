"""Frames: message → bytes on the wire and back, with a streaming decoder that never raises.

Wire format of one frame (docs/PROTOCOL.md, "Framing")::

    COBS( header(4) | payload(0..246) | CRC-32(4, little-endian) ) | 0x00

The header is version (major << 4 | minor), type, seq, flags.  The CRC is zlib's CRC-32
(IEEE 802.3, reflected polynomial 0xEDB88320, init and final XOR 0xFFFFFFFF) over header and
payload.  A frame body is at most 254 bytes, so COBS adds exactly one byte and a frame is at
most :data:`MAX_WIRE_FRAME` = 256 bytes including the delimiter.

:func:`encode` builds one frame.  :class:`FrameDecoder` takes arbitrary chunks of a byte
stream and returns, per delimiter seen, a :class:`Frame` or a typed error *instance*
(:class:`~protocol.errors.FrameError` subclass or :class:`~protocol.errors.VersionError`);
after any error it resyncs at the next 0x00.  Empty frames (0x00 0x00) are idle fill and
are skipped silently.
"""

from __future__ import annotations

import operator
import struct
import zlib
from dataclasses import dataclass

from cobs import cobs
from construct import Bytes, Checksum, ConstructError, Int32ul, Struct, this

from protocol import messages as m
from protocol.errors import (
    CobsError,
    CrcError,
    EncodeError,
    FrameError,
    FrameSizeError,
    PayloadError,
    VersionError,
)
from protocol.fastcodec import decode_payload, encode_payload
from protocol.schema import BODY, HEADER_SIZE

CRC_SIZE = 4
#: Largest frame body (header + payload + CRC) before COBS.
MAX_BODY = 254
MAX_PAYLOAD = MAX_BODY - HEADER_SIZE - CRC_SIZE
#: Largest COBS-encoded frame, without the delimiter.
MAX_ENCODED = MAX_BODY + 1
#: Largest frame on the wire, delimiter included.
MAX_WIRE_FRAME = MAX_ENCODED + 1
MIN_BODY = HEADER_SIZE + CRC_SIZE
DELIMITER = b"\x00"
#: Bytes a frame adds around its payload: header, CRC, COBS code byte, delimiter.
FRAME_OVERHEAD = HEADER_SIZE + CRC_SIZE + 1 + 1
# Flag arithmetic on plain ints (IntFlag operators cost microseconds each).
_SEQ, _PRIO = int(m.Flag.SEQ), int(m.Flag.PRIO)
_LANE_BITS = _SEQ | _PRIO
_KEEP_BITS = int(~(m.Flag.SEQ | m.Flag.PRIO))  # the other *defined* bits: RETX
_FLAGS = [m.Flag(v) for v in range(256)]  # m.Flag(v), precomputed
_VERSION_REJECT = int(m.MsgType.VERSION_REJECT)
_VERSION = (m.PROTO_MAJOR, m.PROTO_MINOR)  # the default ``version``
_VERSION_BYTE = m.PROTO_MAJOR << 4 | m.PROTO_MINOR
_MAX_UNSEALED = HEADER_SIZE + MAX_PAYLOAD
# Bound C functions, looked up once: encode and decode_frame run once per frame.
_CRC_PACK = struct.Struct("<I").pack
_crc = zlib.crc32
_cobs_encode = cobs.encode
_cobs_decode = cobs.decode
_HEADER_UNPACK = struct.Struct("<4B").unpack_from
#: zlib.crc32(data + CRC-32(data) little-endian) for any data (the CRC's residue).
_CRC_RESIDUE = 0x2144DF1C


def _crc32(data: bytes) -> int:
    return zlib.crc32(data)


#: The CRC trailer, checked before the header is trusted (:func:`encode` and
#: :func:`decode_frame` implement it with zlib directly; the tests check them against it).
SEALED = Struct(
    "body" / Bytes(this._params.body_len),
    "crc" / Checksum(Int32ul, _crc32, this.body),
)


@dataclass(frozen=True)
class Frame:
    """One decoded frame: the message plus the header fields the link core needs."""

    message: m.Message
    seq: int
    flags: m.Flag
    major: int = m.PROTO_MAJOR
    minor: int = m.PROTO_MINOR

    @property
    def lane(self) -> m.Lane:
        return LANE_OF[self.flags]


# Enum members as module constants: ``m.Lane.CONTROL`` costs a quarter of a microsecond
# (EnumType defines __getattr__, which takes every class attribute lookup off C's fast path).
_CONTROL, _BULK, _PRIO_LANE = m.Lane.CONTROL, m.Lane.BULK, m.Lane.PRIO


def lane_of_flags(flags: int) -> m.Lane:
    """The lane named by the SEQ and PRIO bits; SEQ clear means CONTROL."""
    if not flags & _SEQ:
        return _CONTROL
    return _PRIO_LANE if flags & _PRIO else _BULK


def lane_flags(lane: m.Lane) -> m.Flag:
    """The SEQ/PRIO bits for ``lane``."""
    if lane is _CONTROL:
        return m.Flag(0)
    if lane is _BULK:
        return m.Flag.SEQ
    return m.Flag.SEQ | m.Flag.PRIO


_LANE_FLAGS = {lane: int(lane_flags(lane)) for lane in m.Lane}
#: :func:`lane_of_flags` of every flags byte, as a list (indexing it is the fast lookup).
LANE_OF = [lane_of_flags(v) for v in range(256)]
_CLASSES = {int(t): cls for t, cls in m.MESSAGE_CLASSES.items()}
_new = object.__new__


def encode(
    message: m.Message,
    seq: int = 0,
    flags: int = 0,
    *,
    lane: m.Lane | None = None,
    version: tuple[int, int] = _VERSION,
) -> bytes:
    """One wire frame (COBS + delimiter) carrying ``message``.

    The lane is ``lane`` if given, else the one ``flags``' SEQ/PRIO bits name if SEQ is set,
    else the message's default lane; it must be one the message type allows.  ``seq`` must
    be 0 on the CONTROL lane.  Raises :class:`~protocol.errors.EncodeError` for a field out
    of range or a wrong lane.
    """
    if type(flags) is not int:
        flags = operator.index(flags)  # an IntFlag's operators cost microseconds; an int's do not
    if lane is None:
        lane = lane_of_flags(flags) if flags & _SEQ else m.default_lane(message)
    if lane not in type(message).LANES:
        raise EncodeError(f"{type(message).__name__} cannot travel on the {lane.value} lane")
    if flags & _LANE_BITS and lane_of_flags(flags) is not lane:
        raise EncodeError(f"flags 0x{flags:02x} contradict the {lane.value} lane")
    if not 0 <= seq <= 255 or (lane is _CONTROL and seq != 0):
        raise EncodeError(f"seq {seq} invalid on the {lane.value} lane")
    if not 0 <= flags <= 255:
        raise EncodeError(f"flags {flags} do not fit a byte")
    flags = (flags & _KEEP_BITS) | _LANE_FLAGS[lane]
    if version == _VERSION:
        version_byte = _VERSION_BYTE
    else:
        major, minor = version
        version_byte = major << 4 | minor if 0 <= major <= 15 and 0 <= minor <= 15 else -1
    payload = encode_payload(message) if version_byte >= 0 else None
    if payload is not None:  # the same bytes as HEADER and BODY build (fastcodec)
        body = bytes((version_byte, int(message.TYPE), seq, flags)) + payload
    else:
        major, minor = version
        header = {
            "version": {"major": major, "minor": minor},
            "type": int(message.TYPE),
            "seq": seq,
            "flags": flags,
        }
        try:
            body = BODY.build({"header": header, "payload": message, "rest": b""})
        except (ConstructError, TypeError, ValueError, OverflowError) as err:
            raise EncodeError(f"cannot encode {message!r}: {err}") from err
    if len(body) > _MAX_UNSEALED:
        raise EncodeError(f"payload of {len(body) - HEADER_SIZE} bytes exceeds {MAX_PAYLOAD}")
    return _cobs_encode(body + _CRC_PACK(_crc(body))) + DELIMITER


def check_encodable(message: m.Message, lane: m.Lane, version: tuple[int, int] = _VERSION) -> None:
    """Raise what ``encode(message, 0, lane=lane, version=version)`` would raise, if anything.

    The link core calls it when a message is queued (the frame itself is built when it goes
    out, with its sequence number); a message with a fast payload of a legal size on a lane
    its type allows needs no frame built."""
    if version == _VERSION and lane in type(message).LANES:
        payload = encode_payload(message)  # kept for the encode that follows (fastcodec)
        if payload is not None and len(payload) <= MAX_PAYLOAD:
            return
    encode(message, 0, lane=lane, version=version)


DecodeResult = Frame | FrameError | VersionError


def decode_frame(chunk: bytes, version: tuple[int, int] = _VERSION) -> DecodeResult:
    """Decode one COBS chunk (the bytes between two delimiters).  Never raises.

    Order of checks: size, COBS, size again, CRC, version, type and lane, payload.  Nothing
    in the header is trusted before the CRC matches.
    """
    if len(chunk) > MAX_ENCODED:
        return FrameSizeError(f"frame of {len(chunk)} encoded bytes exceeds {MAX_ENCODED}")
    try:
        body = _cobs_decode(chunk)
    except cobs.DecodeError as err:
        return CobsError(f"bad COBS stuffing: {err}")
    if len(body) < MIN_BODY:
        return FrameSizeError(f"frame body of {len(body)} bytes is shorter than {MIN_BODY}")
    # SEALED's Checksum, without construct: the CRC-32 of a body *with* its trailer is a
    # constant exactly when the trailer is the CRC-32 of the rest.
    if _crc(body) != _CRC_RESIDUE:
        trailer = int.from_bytes(body[-CRC_SIZE:], "little")
        computed = _crc(body[:-CRC_SIZE])
        return CrcError(f"CRC-32 mismatch: frame says 0x{trailer:08x}, computed 0x{computed:08x}")
    # HEADER's fields, read directly: version nibbles, type, seq, flags.
    v, code, seq, flags = _HEADER_UNPACK(body)
    major, minor = v >> 4, v & 0xF
    if major != version[0] and code != _VERSION_REJECT:
        foreign = VersionError(
            f"frame of protocol {major}.{minor}, this side speaks {version[0]}.x"
        )
        foreign.peer_major, foreign.peer_minor, foreign.msg_type = major, minor, code
        return foreign
    if flags & _LANE_BITS == _PRIO:
        return _payload_error(f"flags 0x{flags:02x}: PRIO without SEQ", code, seq, flags)
    cls = _CLASSES.get(code)
    if cls is None:
        return _payload_error(f"unknown message type 0x{code:02x}", code, seq, flags)
    lane = LANE_OF[flags]
    if lane not in cls.LANES:
        return _payload_error(f"{cls.__name__} on the {lane.value} lane", code, seq, flags)
    fast = decode_payload(code, body[HEADER_SIZE:-CRC_SIZE])
    if fast is not None:  # what BODY.parse gives, when it parses (fastcodec)
        message, rest = fast
    else:
        try:
            parsed = BODY.parse(body[:-CRC_SIZE])
        except (ConstructError, UnicodeDecodeError) as err:
            text = str(err).splitlines()[-1]
            return _payload_error(f"{cls.__name__} payload: {text}", code, seq, flags)
        message, rest = parsed.payload, len(parsed.rest)
    # A newer minor may append fields; the same or an older one must not.
    if rest and (major, minor) <= (version[0], version[1]):
        return _payload_error(f"{cls.__name__} payload has {rest} trailing bytes", code, seq, flags)
    # Frame(message, seq, m.Flag(flags), major, minor), without the frozen dataclass's five
    # object.__setattr__ calls (Frame has no __post_init__).
    frame = _new(Frame)
    d = frame.__dict__
    d["message"], d["seq"], d["flags"], d["major"], d["minor"] = (
        message,
        seq,
        _FLAGS[flags],
        major,
        minor,
    )
    return frame


def _payload_error(text: str, code: int, seq: int, flags: int) -> PayloadError:
    err = PayloadError(text)
    err.msg_type, err.seq, err.flags = code, seq, flags
    return err


def decode(wire: bytes, version: tuple[int, int] = (m.PROTO_MAJOR, m.PROTO_MINOR)) -> Frame:
    """Decode exactly one frame (with or without its trailing 0x00); raise its error."""
    chunk = wire[:-1] if wire.endswith(DELIMITER) else wire
    if DELIMITER in chunk:
        raise FrameSizeError("more than one frame given")
    result = decode_frame(chunk, version)
    if isinstance(result, Frame):
        return result
    raise result


class FrameDecoder:
    """Streaming decoder: ``feed(data)`` returns one result per completed frame.

    Holds at most :data:`MAX_ENCODED` bytes of an incomplete frame; a longer run without a
    delimiter is reported as one :class:`~protocol.errors.FrameSizeError` when the
    delimiter finally arrives.
    """

    def __init__(self, version: tuple[int, int] = (m.PROTO_MAJOR, m.PROTO_MINOR)) -> None:
        self.version = version
        self._buf = bytearray()
        self._overflow = 0

    @property
    def pending(self) -> int:
        """Bytes of an incomplete frame held (or skipped, when oversized)."""
        return len(self._buf) + self._overflow

    def feed(self, data: bytes) -> list[DecodeResult]:
        pieces = bytes(data).split(DELIMITER)
        last = pieces.pop()
        out: list[DecodeResult] = []
        if pieces:
            if self._buf:  # (an overflow implies a full buffer)
                out += self._complete(pieces[0])
                pieces[0] = b""
            version = self.version
            # With nothing held, a piece is the whole chunk: decode_frame reports an
            # oversized one exactly as _complete would.
            out += [decode_frame(piece, version) for piece in pieces if piece]
        if last:  # (holding nothing changes nothing: the buffer never exceeds its room)
            self._hold(last)
        return out

    def _hold(self, piece: bytes) -> None:
        room = MAX_ENCODED + 1 - len(self._buf)
        self._buf += piece[:room]
        self._overflow += max(0, len(piece) - room)

    def _complete(self, piece: bytes) -> list[DecodeResult]:
        self._hold(piece)
        chunk, overflow = bytes(self._buf), self._overflow
        self._buf.clear()
        self._overflow = 0
        if overflow:
            size = len(chunk) + overflow
            return [FrameSizeError(f"frame of {size} encoded bytes exceeds {MAX_ENCODED}")]
        if not chunk:
            return []
        return [decode_frame(chunk, self.version)]
