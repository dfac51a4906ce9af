"""The typed message API: one frozen dataclass per wire message, plus the enums they use.

These classes are what host and device code build and receive; they know nothing about
bytes.  :mod:`protocol.schema` maps each one to its construct layout and
:mod:`protocol.framing` turns them into frames.  Units follow docs/ARCHITECTURE.md: positions
in µm (int32), yaw as a binary angle (uint32, 2^32 = one turn), wheel positions in encoder
counts (int32), gains in unsigned Q16.16, times in the unit each field's name states.

Every class has a ``TYPE`` (its :class:`MsgType` code) and ``LANES``: the lanes it may travel
on (see :class:`Lane` and docs/PROTOCOL.md, "Lanes").
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import ClassVar

#: Protocol version spoken by this code.  Same major + any minor interoperate.
PROTO_MAJOR = 1
PROTO_MINOR = 2  # 1.1: CONFIGURE may append Geometry; 1.2: unsequenced STATUS telemetry

#: The first minor whose receivers accept STATUS on the CONTROL lane (unsolicited telemetry,
#: neither sequenced nor acknowledged); a device sends it there only to a host this new.
TELEMETRY_MINOR = 2

#: Most trajectory points one TRAJECTORY_BATCH may carry.
MAX_BATCH_POINTS = 16

#: ``executing_index`` value meaning "no point is being executed yet".
NO_INDEX = -1


class MsgType(enum.IntEnum):
    """Message type codes (header byte 1).  0x01-0x3F host→device, 0x40-0x6F device→host,
    0x70-0x7F either direction.  VERSION_REJECT = 0x7F is frozen across all majors."""

    HELLO = 0x01
    CONFIGURE = 0x02
    SET_POSE = 0x03
    TRAJECTORY_BATCH = 0x04
    SIM_REPORT_REQUEST = 0x05
    PAUSE = 0x10
    RESUME = 0x11
    ESTOP = 0x12
    STATUS_REQUEST = 0x13
    HELLO_REPLY = 0x41
    STATUS = 0x42
    EVENT = 0x43
    SIM_REPORT = 0x44
    NAK = 0x7D
    ACK = 0x7E
    VERSION_REJECT = 0x7F


class Lane(enum.Enum):
    """How a frame is sequenced, encoded in header flag bits SEQ and PRIO.

    CONTROL frames are unsequenced (never acked, never retransmitted by the link core; HELLO is
    retried by the host's handshake timer).  BULK and PRIO are two independent reliable,
    in-order streams, each with its own 8-bit sequence numbers.  The device executes PRIO
    messages on arrival, never queueing them behind BULK traffic.
    """

    CONTROL = "control"
    BULK = "bulk"
    PRIO = "prio"

    # Members are singletons compared by identity: hash them by identity too, in C, not by
    # Enum.__hash__'s Python-level hash(name) (the link core looks lanes up per frame).
    __hash__ = object.__hash__


class Flag(enum.IntFlag):
    """Header flags byte.  Bits 3-7 are reserved: sent as 0, ignored on receipt."""

    SEQ = 0x01  # the seq byte is meaningful: the frame belongs to a reliable lane
    PRIO = 0x02  # the reliable lane is PRIO (only valid together with SEQ)
    RETX = 0x04  # informational: this frame is a retransmission


class Capability(enum.IntFlag):
    """HELLO_REPLY capability bits.  Unknown bits are kept (a newer minor may add some)."""

    SIM = 0x0000_0001  # emulated device: answers SIM_REPORT_REQUEST


class DeviceState(enum.IntEnum):
    """Device run state reported in STATUS."""

    IDLE = 0  # no job, or waiting for the first point
    RUNNING = 1  # executing one buffered point per Tc tick
    PAUSED = 2  # holding set-points after PAUSE
    UNDERRUN = 3  # running, buffer empty, no end-of-job yet: holding set-points
    DONE = 4  # end-of-job point executed, pen up
    ESTOP = 5  # after ESTOP: pen up, set-points frozen, buffer flushed
    FAULT = 6  # after a fault or watchdog: pen up, stopped


class EventKind(enum.IntEnum):
    """EVENT kinds."""

    DONE = 0
    UNDERRUN = 1
    WATCHDOG = 2
    FAULT = 3


class FaultReason(enum.IntEnum):
    """Known EVENT reason codes.  The field is an open uint16: receivers must accept
    unknown codes (a newer minor may add some) and show them as numbers."""

    NONE = 0
    ESTOP = 1
    WATCHDOG = 2
    WHEEL_STEP_LIMIT = 3  # |ΔΘ| command exceeded ΔΘmax (paper §3.2)
    PEN_STEP_LIMIT = 4  # |Δx| or |Δy| exceeded d_max (paper §3.2)
    BUFFER_OVERFLOW = 5  # a batch arrived with more points than free slots
    MOTOR = 6  # motor driver or encoder fault


class NakReason(enum.IntEnum):
    """NAK reason codes: why a frame that arrived intact was not acted upon."""

    UNKNOWN_TYPE = 1  # message type not known to this minor version
    BAD_PAYLOAD = 2  # type known, payload does not parse
    NO_SESSION = 3  # sequenced frame before a HELLO (e.g. the device was reset)
    BAD_STATE = 4  # not allowed in the current device state
    BAD_VALUE = 5  # a field is out of its allowed range
    BUFFER_FULL = 6  # more points than free slots (host broke flow control)
    UNSUPPORTED = 7  # capability not present (e.g. SIM_REPORT_REQUEST on hardware)


_RELIABLE = frozenset({Lane.BULK})
_PRIORITY = frozenset({Lane.PRIO})
_CONTROL = frozenset({Lane.CONTROL})


@dataclass(frozen=True)
class Hello:
    """Host → device: open (or re-open) a session.  ``host_nonce`` identifies the session:
    a repeated HELLO with the same nonce is a retry; a new nonce resets the session."""

    TYPE: ClassVar[MsgType] = MsgType.HELLO
    LANES: ClassVar[frozenset[Lane]] = _CONTROL
    host_nonce: int  # uint32


@dataclass(frozen=True)
class HelloReply:
    """Device → host: session accepted; describes the device."""

    TYPE: ClassVar[MsgType] = MsgType.HELLO_REPLY
    LANES: ClassVar[frozenset[Lane]] = _CONTROL
    proto_major: int  # uint8, the device's protocol version
    proto_minor: int  # uint8
    host_nonce: int  # uint32, echo of HELLO.host_nonce
    firmware_id: str  # ASCII, at most 32 characters
    boot_epoch: int  # uint32, new random value on every device reset
    capabilities: Capability  # uint32 bit set
    buffer_capacity: int  # uint16, trajectory buffer size in points
    tc_us: int  # uint32, control period Tc in µs
    r_um: int  # uint32, wheel radius r
    l_um: int  # uint32, half the wheel distance L
    d_um: int  # uint32, pen offset D
    counts_per_rev: int  # uint32, encoder counts per wheel revolution


@dataclass(frozen=True)
class VersionReject:
    """Either direction: the sender does not speak the receiver's major version.  Its layout
    (and type code 0x7F) is frozen across all majors so any version can read it."""

    TYPE: ClassVar[MsgType] = MsgType.VERSION_REJECT
    LANES: ClassVar[frozenset[Lane]] = _CONTROL
    major: int  # uint8, the rejecting side's version
    minor: int  # uint8
    peer_major: int  # uint8, the version seen in the rejected frame
    peer_minor: int  # uint8


@dataclass(frozen=True)
class Limits:
    """Motion limits of paper §3.2."""

    d_max_um: int  # uint32, largest pen move per Tc
    wheel_step_max: int  # uint32, ΔΘmax: largest wheel command per Tc, encoder counts


@dataclass(frozen=True)
class Gains:
    """Controller gains, unsigned Q16.16 (value = raw / 65536)."""

    k1_q16: int  # uint32, eq. (8) x gain in 1/s
    k2_q16: int  # uint32, eq. (8) y gain in 1/s
    kp_q16: int  # uint32, wheel position PID gains, device scaling (FIXED_POINT.md)
    ki_q16: int  # uint32
    kd_q16: int  # uint32


@dataclass(frozen=True)
class Geometry:
    """Protocol 1.1: the robot's geometry as the odometry and eq. (13) should use it
    (e.g. after ``omnipen calibrate``).  Wheel 1 is the right wheel (eq. 2)."""

    r1_nm: int  # uint32, wheel 1 (right) radius
    r2_nm: int  # uint32, wheel 2 (left) radius
    l_nm: int  # uint32, half the wheel distance L
    d_nm: int  # uint32, pen offset D


@dataclass(frozen=True)
class Configure:
    """Host → device (bulk): limits, gains and watchdog timeout; since 1.1 optionally the
    geometry (appended; a host sends it only to a device of minor ≥ 1, a 1.0 CONFIGURE
    without it leaves the device's geometry as it is)."""

    TYPE: ClassVar[MsgType] = MsgType.CONFIGURE
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE
    limits: Limits
    gains: Gains
    watchdog_ms: int  # uint16, 0 = watchdog off
    geometry: Geometry | None = None  # 1.1, appended


@dataclass(frozen=True)
class SetPose:
    """Host → device (bulk): set the odometry pose: pen tip (x, y) of eq. (3) and yaw θ."""

    TYPE: ClassVar[MsgType] = MsgType.SET_POSE
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE
    x_um: int  # int32
    y_um: int  # int32
    theta_bam: int  # uint32 binary angle


@dataclass(frozen=True)
class Point:
    """One reference pen point, executed in one Tc tick."""

    x_um: int  # int32
    y_um: int  # int32
    pen_down: bool  # flags bit 0


@dataclass(frozen=True)
class TrajectoryBatch:
    """Host → device (bulk): points ``first_index`` … ``first_index + len(points) - 1``.

    The device appends only the point whose index is the next one it expects, so a repeated
    batch is harmless.  ``end_of_job`` marks the last point of this batch as the job's last
    (with no points it marks ``first_index - 1`` as the last)."""

    TYPE: ClassVar[MsgType] = MsgType.TRAJECTORY_BATCH
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE
    first_index: int  # uint32
    points: tuple[Point, ...] = field(default=())  # 0..16 points
    end_of_job: bool = False


@dataclass(frozen=True)
class Pause:
    """Host → device (prio): hold set-points, pen state unchanged, keep the buffer."""

    TYPE: ClassVar[MsgType] = MsgType.PAUSE
    LANES: ClassVar[frozenset[Lane]] = _PRIORITY


@dataclass(frozen=True)
class Resume:
    """Host → device (prio): continue after PAUSE."""

    TYPE: ClassVar[MsgType] = MsgType.RESUME
    LANES: ClassVar[frozenset[Lane]] = _PRIORITY


@dataclass(frozen=True)
class Estop:
    """Host → device (prio): pen up, freeze set-points, flush the buffer, state ESTOP."""

    TYPE: ClassVar[MsgType] = MsgType.ESTOP
    LANES: ClassVar[frozenset[Lane]] = _PRIORITY


@dataclass(frozen=True)
class StatusRequest:
    """Host → device (prio): answer with one STATUS."""

    TYPE: ClassVar[MsgType] = MsgType.STATUS_REQUEST
    LANES: ClassVar[frozenset[Lane]] = _PRIORITY


@dataclass(frozen=True)
class SimReportRequest:
    """Host → device (bulk): ask an emulated device (capability SIM) for its SIM_REPORT."""

    TYPE: ClassVar[MsgType] = MsgType.SIM_REPORT_REQUEST
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE


@dataclass(frozen=True)
class Ack:
    """Either direction (control): cumulative acknowledgement and flow-control credit.

    ``last_seq``/``last_prio_seq`` are the last in-order sequence numbers received on the BULK
    and PRIO lanes (255 before the first).  ``free_slots`` is measured after processing every
    BULK frame up to ``last_seq`` and nothing later; the host may have at most ``free_slots``
    points in batches sent after ``last_seq``.  The host sends ``executing_index=-1`` and
    ``free_slots=0``."""

    TYPE: ClassVar[MsgType] = MsgType.ACK
    LANES: ClassVar[frozenset[Lane]] = _CONTROL
    last_seq: int  # uint8
    last_prio_seq: int  # uint8
    executing_index: int  # int32, NO_INDEX (-1) if none
    free_slots: int  # uint16


@dataclass(frozen=True)
class Nak:
    """Either direction: a frame arrived intact (and was acked) but was not acted upon.
    Sent on BULK, except NO_SESSION, which is sent on CONTROL (there is no session)."""

    TYPE: ClassVar[MsgType] = MsgType.NAK
    LANES: ClassVar[frozenset[Lane]] = frozenset({Lane.BULK, Lane.CONTROL})
    reason: NakReason  # uint8
    msg_type: int  # uint8, type code of the rejected frame
    seq: int  # uint8, its sequence number (0 if it had none)


@dataclass(frozen=True)
class Status:
    """Device → host: telemetry.  The answer to STATUS_REQUEST travels on BULK; since 1.2 the
    unsolicited, periodic ones travel on CONTROL (a lost one is replaced by the next, so
    they need no sequence number, acknowledgement or send-window slot)."""

    TYPE: ClassVar[MsgType] = MsgType.STATUS
    LANES: ClassVar[frozenset[Lane]] = frozenset({Lane.BULK, Lane.CONTROL})
    tick: int  # uint32, Tc ticks since reset
    state: DeviceState  # uint8
    pen_down: bool  # uint8 bit 0
    x_um: int  # int32, odometry pen tip x
    y_um: int  # int32
    theta_bam: int  # uint32
    wheel1: int  # int32 encoder counts
    wheel2: int  # int32
    buffer_level: int  # uint16, points buffered
    executing_index: int  # int32, NO_INDEX if none
    crc_errors: int  # uint32, frames rejected by CRC since reset
    frame_errors: int  # uint32, other rejected frames (COBS, size, payload, version)
    duplicates: int  # uint32, duplicate sequenced frames suppressed
    retransmits: int  # uint32, frames the device retransmitted


@dataclass(frozen=True)
class Event:
    """Device → host (bulk): something the host must not miss."""

    TYPE: ClassVar[MsgType] = MsgType.EVENT
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE
    kind: EventKind  # uint8
    reason: int  # uint16, a FaultReason code (open set)
    index: int  # int32, point being executed when it happened, NO_INDEX if none
    tick: int  # uint32


@dataclass(frozen=True)
class InkEnds:
    """Protocol 1.1: where the job's true ink begins and ends (what a ruler on the paper
    would measure, e.g. for ``omnipen calibrate --auto``)."""

    first_x_um: int  # int32
    first_y_um: int  # int32
    last_x_um: int  # int32
    last_y_um: int  # int32


@dataclass(frozen=True)
class SimReport:
    """Device → host (bulk), emulators only: the ink trace digest and true tracking error;
    since 1.1 optionally the ends of the ink (sent only to a host of minor ≥ 1)."""

    TYPE: ClassVar[MsgType] = MsgType.SIM_REPORT
    LANES: ClassVar[frozenset[Lane]] = _RELIABLE
    ink_sha256: bytes  # 32 bytes, SHA-256 of the pen-down true path (ARCHITECTURE.md)
    ink_length_um: int  # uint32
    max_error_um: int  # uint32
    rms_error_um: int  # uint32
    samples: int  # uint32
    ink_ends: InkEnds | None = None  # 1.1, appended


Message = (
    Hello
    | HelloReply
    | VersionReject
    | Configure
    | SetPose
    | TrajectoryBatch
    | Pause
    | Resume
    | Estop
    | StatusRequest
    | SimReportRequest
    | Ack
    | Nak
    | Status
    | Event
    | SimReport
)

#: Every message class, by type code.
MESSAGE_CLASSES: dict[MsgType, type[Message]] = {
    cls.TYPE: cls
    for cls in (
        Hello,
        HelloReply,
        VersionReject,
        Configure,
        SetPose,
        TrajectoryBatch,
        Pause,
        Resume,
        Estop,
        StatusRequest,
        SimReportRequest,
        Ack,
        Nak,
        Status,
        Event,
        SimReport,
    )
}

#: Message types of the priority lane (executed on arrival).
PRIORITY_TYPES = frozenset(t for t, c in MESSAGE_CLASSES.items() if Lane.PRIO in c.LANES)

#: Message types a device's application may send unsequenced on the CONTROL lane, to a host
#: of minor >= TELEMETRY_MINOR (the link core writes the other CONTROL frames itself).
UNSEQUENCED_APP_TYPES = frozenset({MsgType.STATUS})


def _first_lane(cls: type[Message]) -> Lane:
    for lane in (Lane.PRIO, Lane.BULK, Lane.CONTROL):
        if lane in cls.LANES:
            return lane
    raise AssertionError(cls.LANES)  # pragma: no cover - every class lists a lane


_DEFAULT_LANES = {cls: _first_lane(cls) for cls in MESSAGE_CLASSES.values()}


def default_lane(message: Message) -> Lane:
    """The lane a message travels on unless the sender chooses another allowed one: PRIO,
    else BULK, else CONTROL, the first its class allows."""
    lane = _DEFAULT_LANES.get(type(message))
    return lane if lane is not None else _first_lane(type(message))
