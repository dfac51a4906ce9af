"""The emulator's pseudo-terminal: raw mode, a stable symlink, and host close/reopen.

The slave side is put in raw mode (``tty.setraw`` plus explicit clearing of ECHO, ISIG,
IXON/IXOFF, ICRNL and OPOST), so every byte value, including 0x03, 0x11 and 0x13, passes
untouched in both directions.  The emulator keeps its own file descriptor on the slave
open for the pty's whole life.  That has two effects: the master never reports EIO while
no host has the port open (a host may close and reopen ``/dev/pts/N`` at will, the device
state lives on), and the termios settings persist between host sessions.

Output the host is not there to read piles up in the slave's input queue; when it is full
(the master write would block), the queue is flushed and the loss counted as a host
overrun, so a reconnecting host starts on fresh bytes (pyserial also flushes on open).

:meth:`PtyPort.drop_link` simulates a lost Bluetooth link: it closes the pty (the host's
next read fails, as on a real hang-up) and opens a new one behind the same symlink.
"""

from __future__ import annotations

import contextlib
import errno
import os
import termios
import tty
from pathlib import Path

from protocol.errors import PortError


def _make_raw(fd: int) -> None:
    tty.setraw(fd, termios.TCSANOW)
    attrs = termios.tcgetattr(fd)
    attrs[0] &= ~(
        termios.ICRNL
        | termios.INLCR
        | termios.IGNCR
        | termios.IXON
        | termios.IXOFF
        | termios.IXANY
        | termios.ISTRIP
        | termios.BRKINT
        | termios.PARMRK
    )
    attrs[1] &= ~termios.OPOST
    attrs[3] &= ~(termios.ECHO | termios.ECHONL | termios.ICANON | termios.ISIG | termios.IEXTEN)
    attrs[2] |= termios.CLOCAL | termios.CREAD
    attrs[4] = attrs[5] = termios.B115200
    termios.tcsetattr(fd, termios.TCSANOW, attrs)


class PtyPort:
    """A raw pty whose slave path (and optional symlink) a host opens like a serial port."""

    def __init__(self, link: str | Path | None = None) -> None:
        self.link = Path(link) if link is not None else None
        self.master = -1
        self._slave = -1
        self.path = ""
        self.host_overruns = 0
        self.links_dropped = 0
        self._open()

    def _open(self) -> None:
        master, slave = os.openpty()
        _make_raw(slave)
        os.set_blocking(master, False)
        self.master, self._slave = master, slave
        self.path = os.ttyname(slave)
        if self.link is not None:
            self._point_link()

    def _point_link(self) -> None:
        assert self.link is not None
        tmp = self.link.with_name(f".{self.link.name}.{os.getpid()}.tmp")
        try:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            os.symlink(self.path, tmp)
            os.replace(tmp, self.link)
        except OSError as err:
            raise PortError(f"cannot create link {self.link}: {err.strerror}") from err

    def fileno(self) -> int:
        """The master fd, for select/poll."""
        return self.master

    def read(self, limit: int = 65536) -> bytes:
        """Bytes the host has written (empty if none)."""
        try:
            return os.read(self.master, limit)
        except BlockingIOError:
            return b""
        except OSError as err:
            if err.errno == errno.EIO:  # no slave open; cannot happen while we hold one
                return b""
            raise

    def write(self, data: bytes) -> int:
        """Send device bytes to the host; returns how many were lost to a full queue."""
        lost = 0
        view = memoryview(data)
        flushed = False
        while view:
            try:
                n = os.write(self.master, view)
                view = view[n:]
            except BlockingIOError:
                if flushed:
                    lost += len(view)
                    break
                # Nobody is draining the slave queue: drop what is stale, keep the fresh bytes.
                termios.tcflush(self._slave, termios.TCIFLUSH)
                self.host_overruns += 1
                flushed = True
            except OSError as err:
                if err.errno == errno.EIO:
                    lost += len(view)
                    break
                raise
        return lost

    def drop_link(self) -> None:
        """Hang up on the host and open a fresh pty behind the same symlink.

        The new pty is opened and the symlink moved *before* the old one is closed, so a host
        that reopens the link as soon as its read fails finds the new pty."""
        old = (self._slave, self.master)
        self._open()
        for fd in old:
            with contextlib.suppress(OSError):
                os.close(fd)
        self.links_dropped += 1

    def _close_fds(self) -> None:
        for fd in (self._slave, self.master):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self.master = self._slave = -1

    def close(self) -> None:
        """Close the pty and remove the symlink if it still points at it."""
        path = self.path
        self._close_fds()
        if self.link is not None:
            with contextlib.suppress(OSError):
                if os.readlink(self.link) == path:
                    self.link.unlink()
