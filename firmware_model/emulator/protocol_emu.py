"""pyserial URL handler ``emu://``: open a freshly spawned emulator like any serial port.

::

    import serial
    serial.protocol_handler_packages.append("firmware_model.emulator")
    port = serial.serial_for_url("emu://?speed=max&faults=flip=0.01&seed=3&paper=ink.png")

``open()`` starts an emulator child process (:func:`firmware_model.emulator.spawn.spawn`)
and opens its pty; ``close()`` stops it and keeps its exit summary in ``port.summary``.
Query parameters are spawn's keyword arguments: ``speed``, ``faults``, ``seed``,
``status_hz``, ``hold_grace``, ``boot_epoch``, ``trace``, ``record``, ``profile``,
``plant`` (ideal, realistic or a FILE.toml; default realistic), ``plant_seed`` and
``paper`` (repeatable).  ``port.emulator`` is the :class:`EmulatorProcess` while open.
"""

from __future__ import annotations

from typing import Any
from urllib.parse import parse_qs, urlsplit

import serial
from serial.serialposix import Serial as PosixSerial

from firmware_model.emulator.spawn import EmulatorProcess, spawn

_SCALARS = {
    "speed": str,
    "faults": str,
    "seed": int,
    "status_hz": float,
    "hold_grace": float,
    "boot_epoch": int,
    "trace": str,
    "record": str,
    "profile": str,
    "plant": str,
    "plant_seed": int,
}


def spawn_options(url: str) -> dict[str, Any]:
    """spawn() keyword arguments from an ``emu://`` URL (SerialException if malformed)."""
    parts = urlsplit(url)
    if parts.scheme.lower() != "emu":
        raise serial.SerialException(f"not an emu:// URL: {url!r}")
    opts: dict[str, Any] = {}
    for key, values in parse_qs(parts.query, keep_blank_values=True).items():
        if key == "paper":
            opts["paper"] = list(values)
        elif key in _SCALARS:
            try:
                opts[key] = _SCALARS[key](values[-1])
            except ValueError as err:
                raise serial.SerialException(f"emu:// option {key}={values[-1]!r}: {err}") from err
        else:
            raise serial.SerialException(f"unknown emu:// option {key!r}")
    return opts


class Serial(PosixSerial):
    """A posix serial port on the pty of an emulator it starts on open."""

    emulator: EmulatorProcess | None = None
    summary: dict[str, Any] = {}  # noqa: RUF012 - replaced per instance on close

    def open(self) -> None:
        url = self._port
        if url is None:
            raise serial.SerialException("Port must be configured before it can be used.")
        opts = spawn_options(str(url))
        try:
            self.emulator = spawn(**opts)
        except Exception as err:
            raise serial.SerialException(str(err)) from err
        self.portstr = self.emulator.port  # what PosixSerial.open() opens
        try:
            super().open()
        except Exception:
            self.emulator.stop()
            self.emulator = None
            raise
        finally:
            self.portstr = url

    def close(self) -> None:
        super().close()
        if self.emulator is not None:
            self.summary = self.emulator.stop()
            self.emulator = None
