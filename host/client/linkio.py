"""Move bytes and time between a pyserial port and the protocol's sans-I/O link core.

:class:`LinkIO` is the only place where the client touches the port: :meth:`LinkIO.pump`
reads what has arrived (blocking at most the port's read timeout), feeds it to the
:class:`~protocol.link.Link` with the current time, runs the link's timers and writes what the
link wants to send.  A port error while reading or writing (EIO from a hung-up pty or
Bluetooth link, a vanished USB device, a closed socket) raises :class:`PortHangup`, which the
session turns into a reconnect.

On a POSIX serial port or pty (pyserial's ``Serial``) the round goes to the file descriptor
directly: one ``select`` for the port's read timeout and one ``read`` of all that has
arrived, one ``write``.  pyserial's ``read(n)`` costs an ``ioctl`` for ``in_waiting`` and a
``select`` per call (the client made two, the first for one byte) and its ``write`` a
``select`` after every write; the bytes are the same.  Other ports (``socket://``, ``spy://``,
test doubles) go through pyserial's ``read``/``write``.
"""

from __future__ import annotations

import contextlib
import os
import select
import time
from collections.abc import Callable

import serial

from protocol.events import LinkEvent
from protocol.link import Link


class PortHangup(Exception):
    """The port failed mid-session (internal to the client; never reaches the user)."""


#: Most bytes one read takes from a file descriptor (a pty holds a few kB).
READ_CHUNK = 65536


def _posix_fd(port: serial.SerialBase) -> int | None:
    """The descriptor to read and write directly: a plain POSIX ``Serial`` that is open,
    with a finite read timeout; else None (use pyserial's methods)."""
    if type(port) is not serial.Serial or port.timeout is None:
        return None
    fd = getattr(port, "fd", None)
    return fd if isinstance(fd, int) and port.is_open else None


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
        data = self._read()
        t = self.now()
        events: list[LinkEvent] = []
        if data:
            self.bytes_in += len(data)
            events += self.link.receive(data, t)
        events += self.link.tick(t)
        if flush:
            self.flush()
        return events

    def _read(self) -> bytes:
        """What has arrived, waiting at most the port's read timeout for the first byte."""
        port = self.port
        try:
            fd = _posix_fd(port)
            if fd is None:
                data = port.read(max(1, port.in_waiting))
                if data and port.in_waiting:
                    data += port.read(port.in_waiting)
                return data
            if not select.select([fd], [], [], port.timeout)[0]:
                return b""
            try:
                data = os.read(fd, READ_CHUNK)
            except (BlockingIOError, InterruptedError):
                return b""  # (pyserial ignores these too)
        except (serial.SerialException, OSError) as err:
            raise PortHangup(str(err)) from err
        if not data:  # pyserial's words for it
            raise PortHangup("device reports readiness to read but returned no data")
        return data

    def flush(self) -> None:
        """Write whatever the link has queued."""
        out = self.link.data_to_send()
        if not out:
            return
        try:
            fd = _posix_fd(self.port)
            written = 0
            if fd is not None:
                with contextlib.suppress(BlockingIOError, InterruptedError):
                    written = os.write(fd, out)
            if written < len(out):  # the rest (or all) with pyserial's write timeout
                self.port.write(out[written:])
        except (serial.SerialException, OSError) as err:
            raise PortHangup(str(err)) from err
        self.bytes_out += len(out)

    def close(self) -> None:
        with contextlib.suppress(serial.SerialException, OSError):
            self.port.close()
