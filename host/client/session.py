"""A session with one robot: open the port, HELLO handshake and version check, reconnect.

:class:`Session` owns the :class:`~protocol.link.Link` (one per client, so its counters add up
over reconnects) and the current :class:`~host.client.linkio.LinkIO`.  Every link event it
pumps is handed to ``on_event``; callers wait for the state they need with
:meth:`Session.wait_until`.  A port hang-up surfaces as
:class:`~host.client.linkio.PortHangup`; :meth:`Session.reconnect` then reopens the port with
backoff, redoes the handshake and reports whether the device's boot epoch changed.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass

import serial

from host.client.backoff import Backoff
from host.client.linkio import LinkIO, PortHangup
from host.client.port import open_port
from protocol import messages as m
from protocol.errors import LinkLostError, NoAnswerError, PortError, VersionError
from protocol.events import (
    Connected,
    LinkConfig,
    LinkEvent,
    VersionMismatch,
    VersionRejected,
)
from protocol.link import Link, LinkState, Role

#: How long the device has to answer HELLO (it is repeated every ``hello_interval_us``).
#: Generous because a noisy link loses HELLO or its reply several times in a row.
HELLO_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class DeviceInfo:
    """What a device said about itself in HELLO_REPLY, in host units."""

    firmware_id: str
    proto_major: int
    proto_minor: int
    boot_epoch: int
    capabilities: m.Capability
    buffer_capacity: int
    tc_s: float
    r_mm: float
    l_mm: float
    d_mm: float
    counts_per_rev: int

    @classmethod
    def from_reply(cls, reply: m.HelloReply) -> DeviceInfo:
        return cls(
            firmware_id=reply.firmware_id,
            proto_major=reply.proto_major,
            proto_minor=reply.proto_minor,
            boot_epoch=reply.boot_epoch,
            capabilities=m.Capability(reply.capabilities),
            buffer_capacity=reply.buffer_capacity,
            tc_s=reply.tc_us / 1e6,
            r_mm=reply.r_um / 1000,
            l_mm=reply.l_um / 1000,
            d_mm=reply.d_um / 1000,
            counts_per_rev=reply.counts_per_rev,
        )

    @property
    def simulated(self) -> bool:
        """True for an emulator (capability SIM: it can report the true ink trace)."""
        return bool(self.capabilities & m.Capability.SIM)

    def describe(self) -> str:
        kind = "emulator" if self.simulated else "robot"
        return (
            f"{kind} {self.firmware_id}, protocol {self.proto_major}.{self.proto_minor}, "
            f"boot epoch {self.boot_epoch:08x}, buffer {self.buffer_capacity} points, "
            f"Tc {self.tc_s * 1000:g} ms, r {self.r_mm:g} mm, L {self.l_mm:g} mm, "
            f"D {self.d_mm:g} mm"
        )


def _version_error(url: str, major: int, minor: int) -> VersionError:
    return VersionError(
        f"the device on {url} speaks protocol {major}.{minor}, this omnipen speaks "
        f"{m.PROTO_MAJOR}.{m.PROTO_MINOR}: update omnipen or the robot's firmware "
        f"so the major versions match"
    )


class Session:
    """The client's connection to one port (see the module docstring)."""

    def __init__(
        self,
        url: str,
        *,
        link_config: LinkConfig | None = None,
        hello_timeout_s: float = HELLO_TIMEOUT_S,
        backoff: Backoff | None = None,
        opener: Callable[[str], serial.SerialBase] = open_port,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        nonce: Callable[[], int] = lambda: secrets.randbits(32),
        on_event: Callable[[LinkEvent], None] | None = None,
    ) -> None:
        self.url = url
        self.link = Link(Role.HOST, link_config or LinkConfig())
        self.hello_timeout_s = hello_timeout_s
        self.backoff = backoff or Backoff()
        self.on_event = on_event
        self.device: DeviceInfo | None = None
        self.first_epoch: int | None = None
        self.reconnects = 0
        self._opener = opener
        self._clock = clock
        self._sleep = sleep
        self._nonce = nonce
        self._last_nonce: int | None = None
        self.io: LinkIO | None = None

    # ----------------------------------------------------------------- connection

    def open(self) -> DeviceInfo:
        """Open the port and handshake.  PortError, NoAnswerError or VersionError on failure."""
        self.close()
        self.io = LinkIO(self._opener(self.url), self.link, clock=self._clock)
        try:
            return self.handshake()
        except BaseException:
            self.close()
            raise

    def handshake(self) -> DeviceInfo:
        """Open a new session on the already open port (a fresh HELLO nonce)."""
        io = self._require_io()
        nonce = self._nonce() & 0xFFFF_FFFF
        while nonce == self._last_nonce:
            nonce = self._nonce() & 0xFFFF_FFFF
        self._last_nonce = nonce
        self.link.connect(io.now(), nonce)
        io.flush()
        deadline = self._clock() + self.hello_timeout_s
        reply: m.HelloReply | None = None
        while reply is None:
            if self._clock() > deadline:
                raise NoAnswerError(
                    f"no omnipen device answered on {self.url} within "
                    f"{self.hello_timeout_s:g} s (wrong port, or the robot is off?)"
                )
            for ev in io.pump():
                if isinstance(ev, Connected):
                    reply = ev.reply
                elif isinstance(ev, VersionRejected):
                    raise _version_error(self.url, ev.reject.major, ev.reject.minor)
                elif isinstance(ev, VersionMismatch):
                    err = ev.error
                    major = getattr(err, "peer_major", -1)
                    raise _version_error(self.url, major, getattr(err, "peer_minor", 0))
                else:
                    self._dispatch(ev)
        info = DeviceInfo.from_reply(reply)
        self.device = info
        if self.first_epoch is None:
            self.first_epoch = info.boot_epoch
        return info

    def reconnect(self) -> tuple[DeviceInfo, bool]:
        """Reopen the port with backoff and handshake again.

        Returns the device info and whether its boot epoch differs from the first session's
        (the device was reset and lost its state).  Raises LinkLostError when the backoff's
        deadline passes, VersionError if a different firmware answers.
        """
        self.close()
        last = "no attempt"
        for wait in self.backoff.delays():
            self._sleep(wait)
            try:
                info = self.open()
            except (PortError, NoAnswerError) as err:
                last = str(err)
                continue
            except PortHangup as err:
                last = f"port hung up again ({err})"
                continue
            self.reconnects += 1
            return info, info.boot_epoch != self.first_epoch
        raise LinkLostError(
            f"lost the link on {self.url} and could not reconnect within "
            f"{self.backoff.total_s:g} s: {last}"
        )

    def close(self) -> None:
        if self.io is not None:
            self.io.close()
            self.io = None

    # ----------------------------------------------------------------- traffic

    @property
    def is_open(self) -> bool:
        return self.io is not None and self.link.state is LinkState.OPEN

    def now_us(self) -> int:
        return self._require_io().now()

    def send(self, message: m.Message) -> int:
        """Queue a BULK/PRIO message and write it out; returns its sequence number."""
        io = self._require_io()
        seq = self.link.send(message, io.now())
        io.flush()
        return seq

    def flush(self) -> None:
        """Write what the link has queued (after :meth:`Link.send` calls made directly)."""
        self._require_io().flush()

    def pump(self, *, flush: bool = True) -> None:
        """One I/O round; every event goes to ``on_event``.  May raise PortHangup.  With
        ``flush=False`` the caller writes (:meth:`flush`) after queueing its answer."""
        for ev in self._require_io().pump(flush=flush):
            self._dispatch(ev)

    def wait_until(self, done: Callable[[], bool], timeout_s: float, what: str) -> None:
        """Pump until ``done()``; NoAnswerError naming ``what`` after ``timeout_s``."""
        deadline = self._clock() + timeout_s
        while not done():
            if self._clock() > deadline:
                raise NoAnswerError(
                    f"the device on {self.url} did not {what} within {timeout_s:g} s"
                )
            self.pump()

    def _dispatch(self, ev: LinkEvent) -> None:
        if self.on_event is not None:
            self.on_event(ev)

    def _require_io(self) -> LinkIO:
        if self.io is None:
            raise PortHangup("port is not open")
        return self.io
