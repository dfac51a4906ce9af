"""Open a robot's serial port by name or pyserial URL, with one-line errors.

The same function opens a Bluetooth RFCOMM device (``/dev/rfcomm0``), a USB serial adapter, an
emulator's pty (``/dev/pts/N`` or a symlink to it) and pyserial URLs such as
``socket://host:port`` or ``spy:///dev/pts/3`` (hexdump of the traffic), because it is
:func:`serial.serial_for_url`.  Every failure becomes a :class:`~protocol.errors.PortError`.

Ports are opened exclusively (``flock``), so a second omnipen (or ``omnipen ports`` probing)
cannot open a session over a drawing in progress: it gets "in use by another program".
"""

from __future__ import annotations

import contextlib
import errno
import os

import serial

from protocol.errors import PortError

#: The robot's Bluetooth serial link (the paper's Section 6): 115200 baud, 8N1.
BAUDRATE = 115_200

#: Blocking read timeout of an opened port, in seconds: the client's I/O loop period.
READ_TIMEOUT_S = 0.005


def open_port(
    url: str, *, baudrate: int = BAUDRATE, timeout: float = READ_TIMEOUT_S
) -> serial.SerialBase:
    """Open ``url`` (a device path or a pyserial URL) for raw 8N1 I/O at ``baudrate``."""
    try:
        port = serial.serial_for_url(
            url, baudrate=baudrate, timeout=timeout, write_timeout=2.0, exclusive=True
        )
    except ValueError as err:  # unknown URL scheme or bad parameter
        raise PortError(f"cannot open port {url}: {err}") from err
    except serial.SerialException as err:
        raise PortError(f"cannot open port {url}: {_reason(url, err)}") from err
    except OSError as err:
        raise PortError(f"cannot open port {url}: {err.strerror or err}") from err
    with contextlib.suppress(serial.SerialException, OSError, NotImplementedError):
        port.reset_input_buffer()
    return port


def port_exists(url: str) -> bool:
    """True if ``url`` is a URL (its host decides) or a path that exists right now."""
    return "://" in url or os.path.exists(url)


def _reason(url: str, err: serial.SerialException) -> str:
    code = getattr(err, "errno", None)
    if code == errno.ENOENT or (("://" not in url) and not os.path.exists(url)):
        return "no such device (is the robot paired / the emulator running?)"
    if code in (errno.EACCES, errno.EPERM):
        return "permission denied (are you in the dialout group?)"
    if code in (errno.EBUSY, errno.EAGAIN):
        return "in use by another program"
    text = str(err)
    # pyserial repeats the URL in its message; keep only the underlying reason.
    if "]" in text:
        text = text.rsplit("]", 1)[-1].strip(" :'")
    return text or type(err).__name__
