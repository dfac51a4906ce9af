"""Start an emulator as a child process and learn its port: the API for host-side code.

::

    from firmware_model.emulator import spawn

    with spawn(speed="max", faults="flip=0.01", seed=3, paper=["out/ink.png"]) as emu:
        port = serial.serial_for_url(emu.port)      # a symlink to the child's /dev/pts/N
        ...
        emu.drop_link()                             # hang up; reopen emu.port to resume
    emu.summary["ink_sha256"]                       # written by the child at exit

The child is ``python -m firmware_model.emulator`` with the same options as
``omnipen emulator``.  It writes a JSON *ready file* once its pty is open (``port``,
``pty``, ``pid``, ``boot_epoch``) and a JSON *summary* when it exits (see
:func:`firmware_model.emulator.frontend.Frontend.summary`); its stdout and stderr go to
``log``.  :meth:`EmulatorProcess.stop` sends SIGTERM, which makes the child finish its
outputs (paper, trace, record) and exit 0; it then reads the summary and log and removes the
child's private directory.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Self

from protocol.errors import PortError


class _Stoppable:
    """``with`` calls :meth:`stop` at the end."""

    def stop(self) -> Any:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()


class EmulatorProcess(_Stoppable):
    """A running emulator child process."""

    def __init__(self, proc: subprocess.Popen[bytes], workdir: Path, ready: dict[str, Any]) -> None:
        self._proc = proc
        self.workdir = workdir
        self.port: str = ready["port"]
        self.pty: str = ready["pty"]
        self.pid: int = proc.pid
        self.boot_epoch: int = int(ready.get("boot_epoch", 0))
        self.summary: dict[str, Any] = {}
        self.log_text = ""
        self.returncode: int | None = None

    @property
    def log(self) -> Path:
        """The child's combined stdout/stderr (``log_text`` keeps it after :meth:`stop`)."""
        return self.workdir / "emulator.log"

    def running(self) -> bool:
        return self._proc.poll() is None

    def drop_link(self) -> None:
        """Make the emulator hang up on the host and open a fresh pty behind ``port``."""
        if self.running():
            self._proc.send_signal(signal.SIGUSR1)

    def stop(self, timeout: float = 30.0) -> dict[str, Any]:
        """Stop the child (SIGTERM, then SIGKILL after ``timeout``); returns its summary."""
        if self.running():
            self._proc.send_signal(signal.SIGTERM)
            try:
                self._proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        if self.returncode is None:
            self.returncode = self._proc.returncode
            path = self.workdir / "summary.json"
            if path.exists():
                self.summary = json.loads(path.read_text(encoding="utf-8"))
            if self.log.exists():
                self.log_text = self.log.read_text(errors="replace")
            shutil.rmtree(self.workdir, ignore_errors=True)
        return self.summary


def emulator_args(
    *,
    speed: float | str = "max",
    faults: str = "",
    seed: int = 0,
    paper: Sequence[str | Path] = (),
    trace: str | Path | None = None,
    record: str | Path | None = None,
    link: str | Path | None = None,
    status_hz: float | None = None,
    hold_grace: float | None = None,
    profile: str | Path | None = None,
    boot_epoch: int | None = None,
    plant: str | Path | None = None,
    plant_seed: int | None = None,
) -> list[str]:
    """The command-line options for these settings (shared by spawn and tests)."""
    args = ["--speed", str(speed), "--seed", str(seed)]
    if faults:
        args += ["--faults", str(faults)]
    for p in paper:
        args += ["--paper", str(p)]
    optional = {
        "--trace": trace,
        "--record": record,
        "--link": link,
        "--status-hz": status_hz,
        "--hold-grace": hold_grace,
        "--profile": profile,
        "--boot-epoch": boot_epoch,
        "--plant": plant,
        "--plant-seed": plant_seed,
    }
    for flag, value in optional.items():
        if value is not None:
            args += [flag, str(value)]
    return args


#: How long :meth:`StartingEmulator.ready` waits for a live child's pty.  A first run after an
#: install compiles the firmware model's numba kernels: on a loaded 2-core machine a fresh
#: checkout's first ``omnipen draw`` failed with "emulator did not start" after the former
#: 60 s.  A child that dies is noticed at once whatever this is.
STARTUP_TIMEOUT_S = 300.0


class StartingEmulator(_Stoppable):
    """An emulator child that was started and may not have opened its pty yet.

    Made by :func:`start`; :meth:`ready` waits for its ready file.  A caller starts the child
    first and does other work (planning a picture) while the child imports and compiles,
    then asks for the port.  :meth:`stop` (or ``with``) kills a child nobody waited for.
    """

    def __init__(
        self, proc: subprocess.Popen[bytes], workdir: Path, startup_timeout: float
    ) -> None:
        self._proc = proc
        self.workdir = workdir
        self._timeout = startup_timeout
        self._started: EmulatorProcess | None = None

    @property
    def ready_file(self) -> Path:
        """The file the child writes once its pty is open."""
        return self.workdir / "ready.json"

    def ready(self) -> EmulatorProcess:
        """Wait until the child's pty is open; :class:`PortError` if it failed to start."""
        if self._started is not None:
            return self._started
        proc, workdir = self._proc, self.workdir
        ready_file = self.ready_file
        deadline = time.monotonic() + self._timeout
        while not ready_file.exists():
            if proc.poll() is not None or time.monotonic() > deadline:
                self._discard()
                text = (workdir / "emulator.log").read_text(errors="replace").strip()
                last = text.splitlines()[-1] if text else "no output"
                shutil.rmtree(workdir, ignore_errors=True)
                raise PortError(f"emulator did not start: {last}")
            time.sleep(0.01)
        ready = json.loads(ready_file.read_text(encoding="utf-8"))
        self._started = EmulatorProcess(proc, workdir, ready)
        return self._started

    def _discard(self) -> None:
        with contextlib.suppress(ProcessLookupError):
            self._proc.kill()
        self._proc.wait()

    def stop(self) -> None:
        """Stop the child: as :meth:`EmulatorProcess.stop` once ready, else kill it."""
        if self._started is not None:
            self._started.stop()
        elif self._proc.poll() is None or self.workdir.exists():
            self._discard()
            shutil.rmtree(self.workdir, ignore_errors=True)


def start(
    *,
    speed: float | str = "max",
    faults: str = "",
    seed: int = 0,
    paper: Sequence[str | Path] = (),
    trace: str | Path | None = None,
    record: str | Path | None = None,
    link: str | Path | None = None,
    status_hz: float | None = None,
    hold_grace: float | None = None,
    profile: str | Path | None = None,
    boot_epoch: int | None = None,
    plant: str | Path | None = None,
    plant_seed: int | None = None,
    extra_args: Sequence[str] = (),
    startup_timeout: float = STARTUP_TIMEOUT_S,
) -> StartingEmulator:
    """Start ``python -m firmware_model.emulator`` without waiting for it (see :func:`spawn`).

    ``startup_timeout`` counts from the call of :meth:`StartingEmulator.ready`.
    """
    workdir = Path(tempfile.mkdtemp(prefix="omnipen-emu-"))
    link = link if link is not None else workdir / "omnipen0"
    args = emulator_args(
        speed=speed,
        faults=faults,
        seed=seed,
        paper=paper,
        trace=trace,
        record=record,
        link=link,
        status_hz=status_hz,
        hold_grace=hold_grace,
        profile=profile,
        boot_epoch=boot_epoch,
        plant=plant,
        plant_seed=plant_seed,
    )
    args += [
        "--ready-file",
        str(workdir / "ready.json"),
        "--summary",
        str(workdir / "summary.json"),
    ]
    args += list(extra_args)
    log = (workdir / "emulator.log").open("wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "firmware_model.emulator", *args],
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    log.close()
    return StartingEmulator(proc, workdir, startup_timeout)


def spawn(**options: Any) -> EmulatorProcess:
    """Start ``python -m firmware_model.emulator`` and wait until its pty is open.

    Takes :func:`start`'s keyword arguments.  ``link`` defaults to a symlink in a private
    temporary directory, so ``.port`` is stable across :meth:`EmulatorProcess.drop_link`.
    Raises :class:`PortError` if the child fails to start (with the last line it printed).
    """
    return start(**options).ready()
