"""The construct layouts of the frame header and of every message payload.

All integers are little-endian.  Each payload ``Struct`` is wrapped in :class:`DataclassAdapter`
so that parsing yields the dataclass of :mod:`protocol.messages` directly and building takes
one.  :data:`PAYLOADS` maps type codes to layouts; :data:`HEADER` is the 4-byte frame header
and :data:`BODY` the header plus the payload selected (``Switch``) by its type code.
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
    Error,
    GreedyBytes,
    Int8ul,
    Int16ul,
    Int32sl,
    Int32ul,
    Nibble,
    Optional,
    PascalString,
    PrefixedArray,
    Struct,
    Switch,
    ValidationError,
    this,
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
    Struct(
        "x_um" / Int32sl * "pen x, µm",
        "y_um" / Int32sl * "pen y, µm",
        "pen_down" / Bit0Adapter(Int8ul) * "bit 0: 1 = pen down; bits 1-7 reserved",
    ),
)
POINT_SIZE = POINT.sizeof()

LIMITS = _shape(
    m.Limits,
    Struct(
        "d_max_um" / Int32ul * "d_max: largest pen move per Tc, µm (paper §3.2)",
        "wheel_step_max" / Int32ul * "ΔΘmax: largest wheel step per Tc, encoder counts",
    ),
)
GAINS = _shape(
    m.Gains,
    Struct(
        "k1_q16" / Int32ul * "k1 of eq. (8), 1/s, unsigned Q16.16",
        "k2_q16" / Int32ul * "k2 of eq. (8), 1/s, unsigned Q16.16",
        "kp_q16" / Int32ul * "wheel PID Kp, Q16.16, device scaling (FIXED_POINT.md)",
        "ki_q16" / Int32ul * "wheel PID Ki, Q16.16",
        "kd_q16" / Int32ul * "wheel PID Kd, Q16.16",
    ),
)

GEOMETRY = _shape(
    m.Geometry,
    Struct(
        "r1_nm" / Int32ul * "wheel 1 (right) radius, nm",
        "r2_nm" / Int32ul * "wheel 2 (left) radius, nm",
        "l_nm" / Int32ul * "half wheel distance L, nm",
        "d_nm" / Int32ul * "pen offset D, nm",
    ),
)

INK_ENDS = _shape(
    m.InkEnds,
    Struct(
        "first_x_um" / Int32sl * "first ink sample of the job, x, µm",
        "first_y_um" / Int32sl * "first ink sample, y, µm",
        "last_x_um" / Int32sl * "last ink sample of the job, x, µm",
        "last_y_um" / Int32sl * "last ink sample, y, µm",
    ),
)

_INDEX_DOC = "point index being executed, -1 = none"

#: Payload layout of every message type.
PAYLOADS: dict[m.MsgType, Construct] = {
    m.MsgType.HELLO: _shape(
        m.Hello, Struct("host_nonce" / Int32ul * "session nonce chosen by the host")
    ),
    m.MsgType.HELLO_REPLY: _shape(
        m.HelloReply,
        Struct(
            "proto_major" / Int8ul * "device protocol major version",
            "proto_minor" / Int8ul * "device protocol minor version",
            "host_nonce" / Int32ul * "echo of HELLO.host_nonce",
            "boot_epoch" / Int32ul * "random nonce, new on every device reset",
            "capabilities" / IntFlagAdapter(Int32ul, m.Capability) * "bit 0 SIM (emulator)",
            "buffer_capacity" / Int16ul * "trajectory buffer size, points",
            "tc_us" / Int32ul * "control period Tc, µs",
            "r_um" / Int32ul * "wheel radius r, µm",
            "l_um" / Int32ul * "half wheel distance L, µm",
            "d_um" / Int32ul * "pen offset D, µm",
            "counts_per_rev" / Int32ul * "encoder counts per wheel revolution",
            # Last, so that every other field has a fixed offset.
            "firmware_id"
            / PascalString(BoundedCount(Int8ul, MAX_FIRMWARE_ID), "ascii")
            * f"uint8 length (≤ {MAX_FIRMWARE_ID}) + ASCII firmware name",
        ),
    ),
    m.MsgType.VERSION_REJECT: _shape(
        m.VersionReject,
        Struct(
            "major" / Int8ul * "rejecting side's major version",
            "minor" / Int8ul * "rejecting side's minor version",
            "peer_major" / Int8ul * "major version of the rejected frame",
            "peer_minor" / Int8ul * "minor version of the rejected frame",
        ),
    ),
    m.MsgType.CONFIGURE: _shape(
        m.Configure,
        Struct(
            "limits" / LIMITS * "Limits (8 bytes)",
            "gains" / GAINS * "Gains (20 bytes)",
            "watchdog_ms" / Int16ul * "watchdog timeout, ms, 0 = off",
            # Protocol 1.1, appended: absent in a 1.0 frame (parsed as None).
            "geometry" / Optional(GEOMETRY) * "1.1: Geometry (16 bytes), optional",
        ),
    ),
    m.MsgType.SET_POSE: _shape(
        m.SetPose,
        Struct(
            "x_um" / Int32sl * "pen tip x of eq. (3), µm",
            "y_um" / Int32sl * "pen tip y, µm",
            "theta_bam" / Int32ul * "yaw θ, binary angle (2^32 = one turn)",
        ),
    ),
    m.MsgType.TRAJECTORY_BATCH: _shape(
        m.TrajectoryBatch,
        Struct(
            "first_index" / Int32ul * "index of the first point in the job",
            "end_of_job" / Bit0Adapter(Int8ul) * "bit 0: the last point ends the job",
            "points"
            / TupleAdapter(PrefixedArray(BoundedCount(Int8ul, m.MAX_BATCH_POINTS), POINT))
            * f"uint8 count (≤ {m.MAX_BATCH_POINTS}) + count × Point (9 bytes)",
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
            "last_seq" / Int8ul * "last in-order BULK seq received (255 = none yet)",
            "last_prio_seq" / Int8ul * "last in-order PRIO seq received (255 = none yet)",
            "executing_index" / Int32sl * f"{_INDEX_DOC} (host sends -1)",
            "free_slots" / Int16ul * "free trajectory slots after last_seq (host sends 0)",
        ),
    ),
    m.MsgType.NAK: _shape(
        m.Nak,
        Struct(
            "reason" / _u8_enum(m.NakReason) * "NakReason",
            "msg_type" / Int8ul * "type code of the rejected frame",
            "seq" / Int8ul * "its seq (0 if unsequenced)",
        ),
    ),
    m.MsgType.STATUS: _shape(
        m.Status,
        Struct(
            "tick" / Int32ul * "Tc ticks since reset",
            "state" / _u8_enum(m.DeviceState) * "DeviceState",
            "pen_down" / Bit0Adapter(Int8ul) * "bit 0: pen is down",
            "x_um" / Int32sl * "odometry pen tip x, µm",
            "y_um" / Int32sl * "odometry pen tip y, µm",
            "theta_bam" / Int32ul * "odometry yaw, binary angle",
            "wheel1" / Int32sl * "wheel 1 position, encoder counts",
            "wheel2" / Int32sl * "wheel 2 position, encoder counts",
            "buffer_level" / Int16ul * "points buffered",
            "executing_index" / Int32sl * _INDEX_DOC,
            "crc_errors" / Int32ul * "frames rejected by CRC since reset",
            "frame_errors" / Int32ul * "frames rejected otherwise (COBS, size, payload, version)",
            "duplicates" / Int32ul * "duplicate sequenced frames suppressed",
            "retransmits" / Int32ul * "frames the device retransmitted",
        ),
    ),
    m.MsgType.EVENT: _shape(
        m.Event,
        Struct(
            "kind" / _u8_enum(m.EventKind) * "EventKind",
            "reason" / Int16ul * "FaultReason code (open set: accept unknown codes)",
            "index" / Int32sl * _INDEX_DOC,
            "tick" / Int32ul * "Tc tick when it happened",
        ),
    ),
    m.MsgType.SIM_REPORT: _shape(
        m.SimReport,
        Struct(
            "ink_sha256" / Bytes(32) * "SHA-256 of the pen-down true path (ARCHITECTURE.md)",
            "ink_length_um" / Int32ul * "pen-down true path length, µm",
            "max_error_um" / Int32ul * "largest true tracking error, µm",
            "rms_error_um" / Int32ul * "RMS true tracking error, µm",
            "samples" / Int32ul * "samples behind the error figures",
            "ink_ends" / Optional(INK_ENDS) * "1.1: InkEnds (16 bytes), optional",
        ),
    ),
}
assert set(PAYLOADS) == set(m.MsgType)

#: A frame body without its CRC: the header, then the payload its type code selects, then
#: any fields a newer minor version appended (``rest``; must be empty at the same minor).
BODY = Struct(
    "header" / HEADER,
    "payload" / Switch(this.header.type, {int(t): c for t, c in PAYLOADS.items()}, default=Error),
    "rest" / GreedyBytes,
)
