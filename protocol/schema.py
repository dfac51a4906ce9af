"""The construct layouts of the frame header and of every message payload.

All integers are little-endian.  Each payload ``Struct`` is wrapped in :class:`DataclassAdapter`
so that parsing yields the dataclass of :mod:`protocol.messages` directly and building takes
one.  :data:`PAYLOADS` maps type codes to layouts; :data:`HEADER` is the 4-byte frame header.
"""

from __future__ import annotations

import dataclasses
import enum
import typing
from typing import Any

from construct import (
    Adapter,
    BitStruct,
    Bytes,
    Construct,
    Enum,
    Int8ul,
    Int16ul,
    Int32sl,
    Int32ul,
    Nibble,
    PascalString,
    PrefixedArray,
    Struct,
    ValidationError,
)

from protocol import messages as m

MAX_FIRMWARE_ID = 32


class DataclassAdapter(Adapter):
    """Parse a Struct into a frozen dataclass and build it from one (fields match by name)."""

    def __init__(self, subcon: Construct, cls: type) -> None:
        super().__init__(subcon)
        self.cls = cls
        self.names = [f.name for f in dataclasses.fields(cls)]

    def _decode(self, obj: Any, context: Any, path: str) -> Any:
        return self.cls(**{name: obj[name] for name in self.names})

    def _encode(self, obj: Any, context: Any, path: str) -> dict[str, Any]:
        if not isinstance(obj, self.cls):
            raise ValidationError(f"expected {self.cls.__name__}, got {type(obj).__name__}", path)
        return {name: getattr(obj, name) for name in self.names}


class IntEnumAdapter(Adapter):
    """A construct ``Enum`` that yields the Python ``IntEnum`` member; unknown codes fail."""

    def __init__(self, subcon: Construct, cls: type[enum.IntEnum]) -> None:
        super().__init__(Enum(subcon, cls))
        self.cls = cls

    def _decode(self, obj: Any, context: Any, path: str) -> enum.IntEnum:
        try:
            return self.cls(int(obj))
        except ValueError as err:
            raise ValidationError(f"{int(obj)} is not a {self.cls.__name__}", path) from err

    def _encode(self, obj: Any, context: Any, path: str) -> int:
        return int(self.cls(obj))


class IntFlagAdapter(Adapter):
    """An integer bit set that yields the Python ``IntFlag`` (unknown bits are kept)."""

    def __init__(self, subcon: Construct, cls: type[enum.IntFlag]) -> None:
        super().__init__(subcon)
        self.cls = cls

    def _decode(self, obj: Any, context: Any, path: str) -> enum.IntFlag:
        return self.cls(int(obj))

    def _encode(self, obj: Any, context: Any, path: str) -> int:
        return int(obj)


def _shape(cls: type, struct: Struct) -> DataclassAdapter:
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}
    assert set(hints) - {"TYPE", "LANES"} == fields, cls
    return DataclassAdapter(struct, cls)


Version = BitStruct("major" / Nibble, "minor" / Nibble)

#: Frame header: version (major nibble high, minor nibble low), type, seq, flags.
HEADER = Struct(
    "version" / Version,
    "type" / Int8ul,
    "seq" / Int8ul,
    "flags" / Int8ul,
)
HEADER_SIZE = HEADER.sizeof()

EMPTY = Struct()


class Bit0Adapter(Adapter):
    """A flags byte whose bit 0 is a bool; bits 1-7 are reserved (built 0, ignored on parse)."""

    def _decode(self, obj: Any, context: Any, path: str) -> bool:
        return bool(obj & 1)

    def _encode(self, obj: Any, context: Any, path: str) -> int:
        if not isinstance(obj, bool):
            raise ValidationError(f"expected bool, got {type(obj).__name__}", path)
        return int(obj)


class TupleAdapter(Adapter):
    """Yield a tuple (hashable, so it fits a frozen dataclass) instead of a ListContainer."""

    def _decode(self, obj: Any, context: Any, path: str) -> tuple[Any, ...]:
        return tuple(obj)

    def _encode(self, obj: Any, context: Any, path: str) -> list[Any]:
        return list(obj)


class BoundedCount(Adapter):
    """An array length prefix that may not exceed ``limit``."""

    def __init__(self, subcon: Construct, limit: int) -> None:
        super().__init__(subcon)
        self.limit = limit

    def _decode(self, obj: int, context: Any, path: str) -> int:
        if obj > self.limit:
            raise ValidationError(f"count {obj} > {self.limit}", path)
        return obj

    def _encode(self, obj: int, context: Any, path: str) -> int:
        return self._decode(obj, context, path)


def _u8_enum(cls: type[enum.IntEnum]) -> IntEnumAdapter:
    return IntEnumAdapter(Int8ul, cls)


POINT = _shape(
    m.Point,
    Struct("x_um" / Int32sl, "y_um" / Int32sl, "pen_down" / Bit0Adapter(Int8ul)),
)
POINT_SIZE = 9

LIMITS = _shape(m.Limits, Struct("d_max_um" / Int32ul, "wheel_step_max" / Int32ul))
GAINS = _shape(
    m.Gains,
    Struct(
        "k1_q16" / Int32ul,
        "k2_q16" / Int32ul,
        "kp_q16" / Int32ul,
        "ki_q16" / Int32ul,
        "kd_q16" / Int32ul,
    ),
)

#: Payload layout of every message type.
PAYLOADS: dict[m.MsgType, Construct] = {
    m.MsgType.HELLO: _shape(m.Hello, Struct("host_nonce" / Int32ul)),
    m.MsgType.HELLO_REPLY: _shape(
        m.HelloReply,
        Struct(
            "proto_major" / Int8ul,
            "proto_minor" / Int8ul,
            "host_nonce" / Int32ul,
            "firmware_id" / PascalString(BoundedCount(Int8ul, MAX_FIRMWARE_ID), "ascii"),
            "boot_epoch" / Int32ul,
            "capabilities" / IntFlagAdapter(Int32ul, m.Capability),
            "buffer_capacity" / Int16ul,
            "tc_us" / Int32ul,
            "r_um" / Int32ul,
            "l_um" / Int32ul,
            "d_um" / Int32ul,
            "counts_per_rev" / Int32ul,
        ),
    ),
    m.MsgType.VERSION_REJECT: _shape(
        m.VersionReject,
        Struct("major" / Int8ul, "minor" / Int8ul, "peer_major" / Int8ul, "peer_minor" / Int8ul),
    ),
    m.MsgType.CONFIGURE: _shape(
        m.Configure, Struct("limits" / LIMITS, "gains" / GAINS, "watchdog_ms" / Int16ul)
    ),
    m.MsgType.SET_POSE: _shape(
        m.SetPose, Struct("x_um" / Int32sl, "y_um" / Int32sl, "theta_bam" / Int32ul)
    ),
    m.MsgType.TRAJECTORY_BATCH: _shape(
        m.TrajectoryBatch,
        Struct(
            "first_index" / Int32ul,
            "end_of_job" / Bit0Adapter(Int8ul),
            "points" / TupleAdapter(PrefixedArray(BoundedCount(Int8ul, m.MAX_BATCH_POINTS), POINT)),
        ),
    ),
    m.MsgType.PAUSE: _shape(m.Pause, EMPTY),
    m.MsgType.RESUME: _shape(m.Resume, EMPTY),
    m.MsgType.ESTOP: _shape(m.Estop, EMPTY),
    m.MsgType.STATUS_REQUEST: _shape(m.StatusRequest, EMPTY),
    m.MsgType.SIM_REPORT_REQUEST: _shape(m.SimReportRequest, EMPTY),
    m.MsgType.ACK: _shape(
        m.Ack,
        Struct(
            "last_seq" / Int8ul,
            "last_prio_seq" / Int8ul,
            "executing_index" / Int32sl,
            "free_slots" / Int16ul,
        ),
    ),
    m.MsgType.NAK: _shape(
        m.Nak, Struct("reason" / _u8_enum(m.NakReason), "msg_type" / Int8ul, "seq" / Int8ul)
    ),
    m.MsgType.STATUS: _shape(
        m.Status,
        Struct(
            "tick" / Int32ul,
            "state" / _u8_enum(m.DeviceState),
            "pen_down" / Bit0Adapter(Int8ul),
            "x_um" / Int32sl,
            "y_um" / Int32sl,
            "theta_bam" / Int32ul,
            "wheel1" / Int32sl,
            "wheel2" / Int32sl,
            "buffer_level" / Int16ul,
            "executing_index" / Int32sl,
            "crc_errors" / Int32ul,
            "frame_errors" / Int32ul,
            "duplicates" / Int32ul,
            "retransmits" / Int32ul,
        ),
    ),
    m.MsgType.EVENT: _shape(
        m.Event,
        Struct(
            "kind" / _u8_enum(m.EventKind),
            "reason" / Int16ul,
            "index" / Int32sl,
            "tick" / Int32ul,
        ),
    ),
    m.MsgType.SIM_REPORT: _shape(
        m.SimReport,
        Struct(
            "ink_sha256" / Bytes(32),
            "ink_length_um" / Int32ul,
            "max_error_um" / Int32ul,
            "rms_error_um" / Int32ul,
            "samples" / Int32ul,
        ),
    ),
}
assert set(PAYLOADS) == set(m.MsgType)
