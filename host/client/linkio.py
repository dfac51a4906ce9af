"""Move bytes and time between a pyserial port and the protocol's sans-I/O link core.

:class:`LinkIO` is the only place where the client touches the port: :meth:`LinkIO.pump`
reads what has arrived (blocking at most the port's read timeout), feeds it to the
:class:`~protocol.link.Link` with the current time, runs the link's timers and writes what the
link wants to send.  A port error while reading or writing (EIO from a hung-up pty or
Bluetooth link, a vanished USB device, a closed socket) raises :class:`PortHangup`, which the
session turns into a reconnect.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable

import serial

from protocol.events import LinkEvent
from protocol.link import Link


class PortHangup(Exception):
    """The port failed mid-session (internal to the client; never reaches the user)."""


def now_us(clock: Callable[[], float] = time.monotonic) -> int:
    """The clock in integer microseconds, the link core's time unit."""
    return int(clock() * 1_000_000)


class LinkIO:
    """One open port plus the link core driving it."""

    def __init__(
        self,
        port: serial.SerialBase,
        link: Link,
        *,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.port = port
        self.link = link
        self.clock = clock
        self.bytes_in = 0
        self.bytes_out = 0

    def now(self) -> int:
        return now_us(self.clock)

    def pump(self, *, flush: bool = True) -> list[LinkEvent]:
        """One I/O round: read (≤ the port timeout), receive, tick, write; returns events.

        With ``flush=False`` nothing is written yet: a caller that answers with more frames
        (the next batches) writes them in one go with the ACK, so the device has the
        whole answer at once."""
        try:
            data = self.port.read(max(1, self.port.in_waiting))
            if data and self.port.in_waiting:
                data += self.port.read(self.port.in_waiting)
        except (serial.SerialException, OSError) as err:
            raise PortHangup(str(err)) from err
        t = self.now()
        events: list[LinkEvent] = []
        if data:
            self.bytes_in += len(data)
            events += self.link.receive(data, t)
        events += self.link.tick(t)
        if flush:
            self.flush()
        return events

    def flush(self) -> None:
        """Write whatever the link has queued."""
        out = self.link.data_to_send()
        if not out:
            return
        try:
            self.port.write(out)
        except (serial.SerialException, OSError) as err:
            raise PortHangup(str(err)) from err
        self.bytes_out += len(out)

    def close(self) -> None:
        with contextlib.suppress(serial.SerialException, OSError):
            self.port.close()
