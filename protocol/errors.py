"""The omnipen exception tree: every error omnipen raises derives from :class:`OmnipenError`.

Third-party errors (OSError from a port, cv2.error, construct errors, tomllib errors) are
converted where they enter omnipen with ``raise ... from err``, so callers need to catch only
this tree.  The CLI turns any ``OmnipenError`` into a one-line message and a non-zero exit.

::

    OmnipenError
    ├── ConfigError            bad option value, TOML file or robot profile
    ├── ProtocolError          anything wrong on the wire
    │   ├── FrameError         a frame that cannot be accepted (decoder yields these, never raises)
    │   │   ├── CobsError      COBS stuffing is invalid
    │   │   ├── CrcError       CRC-32 mismatch
    │   │   ├── FrameSizeError frame shorter than a header or longer than MAX_FRAME
    │   │   └── PayloadError   header ok, but the type/payload does not parse
    │   ├── VersionError       the peer speaks another major protocol version
    │   ├── EncodeError        a message field is out of its wire range (a caller bug)
    │   ├── SessionError       a link operation that needs an open session, without one
    │   └── CreditError        a batch with more points than the device has free slots
    ├── LinkError              the serial link as a whole
    │   ├── PortError          a port that does not exist or cannot be opened
    │   ├── NoAnswerError      the port opened, but no omnipen device answered HELLO
    │   ├── LinkLostError      the port hung up and reconnecting failed
    │   └── DeviceRebootedError the device came back with a new boot epoch
    ├── DeviceFaultError       the device reported a FAULT event
    ├── DeviceStateError       a device-model command not allowed in the current state
    ├── ReplayError            a record file is unreadable or replays differently
    └── PlanError              the planner cannot turn this input into a plan
        └── ImageError         unreadable, empty or edge-less image

``protocol`` is the lowest layer that both ``host`` and ``firmware_model`` import, so the tree
lives here.
"""

from __future__ import annotations


class OmnipenError(Exception):
    """Base class of every error omnipen raises on purpose."""


class ConfigError(OmnipenError, ValueError):
    """An option, TOML file or profile value is invalid."""


class ProtocolError(OmnipenError):
    """Something is wrong with bytes or messages on the wire."""


class FrameError(ProtocolError):
    """A received frame cannot be accepted; the decoder resyncs at the next delimiter."""


class CobsError(FrameError):
    """The frame's COBS stuffing is invalid."""


class CrcError(FrameError):
    """The frame's CRC-32 does not match its header and payload."""


class FrameSizeError(FrameError):
    """The frame is shorter than a header or longer than the documented maximum."""


class PayloadError(FrameError):
    """The header is valid but the message type or payload does not parse."""

    #: Header of the rejected frame (its CRC was good), so the link can still ack and NAK it.
    msg_type: int = 0
    seq: int = 0
    flags: int = 0


class VersionError(ProtocolError):
    """The peer speaks a different major protocol version."""

    #: Version and type code seen in the foreign frame (its CRC was good).
    peer_major: int = 0
    peer_minor: int = 0
    msg_type: int = 0


class EncodeError(ProtocolError, ValueError):
    """A message cannot be encoded: a field is out of its wire range or the lane is wrong."""


class SessionError(ProtocolError):
    """A link operation needs an open session and there is none."""


class CreditError(ProtocolError):
    """A trajectory batch would exceed the device's free buffer slots."""


class LinkError(OmnipenError):
    """The serial link as a whole failed."""


class PortError(LinkError):
    """A port does not exist or cannot be opened."""


class NoAnswerError(LinkError):
    """The port opened, but no omnipen device answered HELLO in time."""


class LinkLostError(LinkError):
    """The port hung up and could not be reopened."""


class DeviceRebootedError(LinkError):
    """The device answered with a new boot epoch: its state was lost."""


class DeviceFaultError(OmnipenError):
    """The device reported a FAULT event."""


class DeviceStateError(OmnipenError):
    """A command given to the firmware model is not allowed in its current state."""


class ReplayError(OmnipenError):
    """A record file cannot be read, or replaying it does not reproduce the recorded run."""


class PlanError(OmnipenError):
    """The planner cannot turn this input into a plan."""


class ImageError(PlanError):
    """The image is unreadable, empty, or has no edges."""
