"""What the link core reports to its user, and how it is configured.

:class:`~protocol.link.Link` methods return lists of the event dataclasses defined here.
All times are integers in microseconds (``*_us``) on a monotonic clock chosen by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol import messages as m
from protocol.errors import ConfigError, FrameError, VersionError


@dataclass(frozen=True)
class LinkConfig:
    """Link timing and window settings (integer microseconds).

    ``rto_us`` must exceed ``window`` frames' transmission time plus the peer's turnaround:
    at 115200 baud a 160-byte batch frame takes 13.9 ms, so window 4 needs more than ~70 ms.

    With ``rto_min_us`` left at 0 the retransmission timeout is ``rto_us``, fixed.  With
    ``rto_min_us > 0`` it adapts to the measured round trip as TCP's does (RFC 6298, see
    :class:`~protocol.lanes.RttEstimator`): ``rto_us`` until the first sample, then
    ``SRTT + 4 RTTVAR`` clamped to ``[rto_min_us, rto_max_us]``, doubled (up to
    ``rto_max_us``) at every timeout without progress.  Nothing on the wire changes.
    """

    rto_us: int = 200_000  # retransmit the unacked frames of a lane after this long
    rto_min_us: int = 0  # > 0: adaptive timeout (RFC 6298), never below this floor
    rto_max_us: int = 1_000_000  # adaptive only: ceiling of the timeout and its backoff
    window: int = 4  # most unacked frames per lane (1..127, 8-bit serial arithmetic)
    hello_interval_us: int = 250_000  # host: repeat HELLO this often until answered
    ack_interval_us: int = 100_000  # send a keepalive ACK when idle this long
    credit_step: int = 16  # device: ACK as soon as free slots grew by this many
    stall_retries: int = 8  # consecutive timeouts without progress → LinkStalled

    def __post_init__(self) -> None:
        if not 1 <= self.window <= 127:
            raise ConfigError(f"window must be 1..127, got {self.window}")
        for name in ("rto_us", "hello_interval_us", "ack_interval_us"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name} must be > 0")
        if self.credit_step < 1 or self.stall_retries < 1:
            raise ConfigError("credit_step and stall_retries must be >= 1")
        if self.rto_min_us < 0:
            raise ConfigError("rto_min_us must be >= 0 (0: fixed rto_us)")
        if self.rto_min_us and not self.rto_min_us <= self.rto_us <= self.rto_max_us:
            raise ConfigError(
                "an adaptive timeout needs rto_min_us <= rto_us <= rto_max_us, got "
                f"{self.rto_min_us}, {self.rto_us}, {self.rto_max_us}"
            )


@dataclass(frozen=True)
class Delivered:
    """A BULK or PRIO message from the peer: delivered exactly once, in order within its lane.
    Also CONTROL messages the link does not consume itself (a CONTROL NAK other than
    NO_SESSION)."""

    message: m.Message
    lane: m.Lane
    seq: int


@dataclass(frozen=True)
class Acked:
    """The peer acknowledged one of our BULK/PRIO messages (it was delivered there)."""

    message: m.Message
    lane: m.Lane
    seq: int


@dataclass(frozen=True)
class Connected:
    """Host: the device answered our HELLO; the session is open."""

    reply: m.HelloReply


@dataclass(frozen=True)
class SessionOpened:
    """Device: a HELLO opened a session (``new``) or repeated the current one (not ``new``)."""

    hello: m.Hello
    new: bool


@dataclass(frozen=True)
class SessionLost:
    """Host: the device no longer knows our session (NAK NO_SESSION), e.g. it was reset."""

    nak: m.Nak


@dataclass(frozen=True)
class VersionRejected:
    """The peer sent VERSION_REJECT: it does not speak our major version."""

    reject: m.VersionReject


@dataclass(frozen=True)
class VersionMismatch:
    """We received a frame of another major version and answered VERSION_REJECT."""

    error: VersionError


@dataclass(frozen=True)
class FrameDropped:
    """A frame was rejected (COBS, size, CRC or payload error); the decoder resynced."""

    error: FrameError


@dataclass(frozen=True)
class LinkStalled:
    """``stall_retries`` consecutive retransmission timeouts without progress on a lane
    (with an adaptive timeout each one twice as long as the last, up to ``rto_max_us``).
    The link keeps retrying; the user decides whether to give up or reconnect."""

    lane: m.Lane
    retries: int


LinkEvent = (
    Delivered
    | Acked
    | Connected
    | SessionOpened
    | SessionLost
    | VersionRejected
    | VersionMismatch
    | FrameDropped
    | LinkStalled
)


@dataclass
class LinkStats:
    """Running counters of one link endpoint."""

    frames_sent: int = 0  # every frame handed to data_to_send, retransmissions included
    frames_received: int = 0  # frames that passed CRC
    retransmits: int = 0
    duplicates: int = 0  # sequenced frames received again and suppressed
    out_of_order: int = 0  # sequenced frames ahead of a gap, discarded (go-back-N)
    crc_errors: int = 0
    frame_errors: int = 0  # COBS, size and payload errors
    version_errors: int = 0
    naks_sent: int = 0
    acks_sent: int = 0
