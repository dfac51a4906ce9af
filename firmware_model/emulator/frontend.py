"""``omnipen emulator``: the device behind a raw pty, on the wall clock, with output files.

:class:`Frontend` wires an :class:`~firmware_model.emulator.device.EmulatedDevice` to a
:class:`~firmware_model.emulator.ptyport.PtyPort` through the
:class:`~firmware_model.emulator.runner.Runner`, and owns everything process-level:

* signals: SIGTERM, SIGINT and SIGHUP end the run cleanly (outputs are written, exit 0);
  SIGUSR1 drops the link (the host's port hangs up; reopen the ``--link`` path to resume);
* back-pressure: the pty is not even polled for host bytes while the runner's
  :data:`~firmware_model.emulator.runner.RX_BACKLOG` bytes wait on the virtual line, so a
  host that writes faster than 115200 baud blocks in ``write`` as on a real serial port;
* outputs: ``--paper`` files on every DONE and at exit, ``--trace`` and ``--record`` and the
  JSON ``--summary`` at exit, the JSON ``--ready-file`` once the pty is open.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

from firmware_model.device import warm_up
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.paper import PaperStyle, write_paper
from firmware_model.emulator.ptyport import PtyPort
from firmware_model.emulator.record import Recorder
from firmware_model.emulator.runner import RX_BACKLOG, Runner
from firmware_model.emulator.trace import write_trace


@dataclass(frozen=True)
class FrontendOptions:
    """Process-level options of ``omnipen emulator`` (device options are in DeviceConfig)."""

    speed: float | None = 1.0  # None = max
    link: Path | None = None
    faults: FaultSpec = field(default_factory=FaultSpec)
    seed: int = 0
    hold: HoldPolicy = field(default_factory=HoldPolicy)
    record: Path | None = None
    paper: tuple[Path, ...] = ()
    paper_style: PaperStyle = field(default_factory=PaperStyle)
    trace: Path | None = None
    summary: Path | None = None
    ready_file: Path | None = None
    exit_on_done: bool = False
    duration_s: float | None = None  # stop after this much virtual time
    quiet: bool = False
    extra_meta: dict[str, Any] = field(default_factory=dict)


class PtyEndpoint:
    """The Runner's view of the pty: non-blocking reads, select-based waits."""

    def __init__(self, port: PtyPort, device: EmulatedDevice, wakeup_fd: int) -> None:
        self.port = port
        self.device = device
        self.wakeup_fd = wakeup_fd
        self.lost = 0

    def now(self) -> float:
        return time.monotonic()

    def _may_read(self) -> bool:
        return self.device.rx.pending() < RX_BACKLOG

    def read(self) -> bytes:
        return self.port.read() if self._may_read() else b""

    def write(self, data: bytes) -> None:
        self.lost += self.port.write(data)

    def wait(self, timeout: float) -> None:
        fds = [self.wakeup_fd]
        if self._may_read():
            fds.append(self.port.fileno())
        with contextlib.suppress(InterruptedError):
            ready, _, _ = select.select(fds, [], [], timeout)
            if self.wakeup_fd in ready:
                with contextlib.suppress(BlockingIOError):
                    os.read(self.wakeup_fd, 512)


class Frontend:
    """One emulator process (see the module docstring)."""

    def __init__(self, config: DeviceConfig, options: FrontendOptions) -> None:
        self.config = config
        self.options = options
        warm_up(config.profile)  # before the port exists, so no HELLO waits on a compile
        self.recorder = Recorder() if options.record else None
        self.device = EmulatedDevice(
            config,
            faults=options.faults,
            seed=options.seed,
            recorder=self.recorder,
            trace=options.trace is not None,
        )
        self.port = PtyPort(options.link)
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)
        self.endpoint = PtyEndpoint(self.port, self.device, self._wake_r)
        self.runner = Runner(self.device, self.endpoint, speed=options.speed, hold=options.hold)
        self._stop = False
        self._drop = 0
        self._dones = 0
        self.wall_start = time.monotonic()
        self.wall_s = 0.0
        self.cpu_start = time.process_time()
        self.cpu_s = 0.0

    # ----------------------------------------------------------------- signals

    def _on_stop(self, signum: int, frame: FrameType | None) -> None:
        self._stop = True

    def _on_drop(self, signum: int, frame: FrameType | None) -> None:
        self._drop += 1

    def _install_signals(self) -> None:
        signal.set_wakeup_fd(self._wake_w, warn_on_full_buffer=False)
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, self._on_stop)
        signal.signal(signal.SIGUSR1, self._on_drop)

    # ----------------------------------------------------------------- run

    def announce(self) -> None:
        o = self.options
        speed = "max" if o.speed is None else f"{o.speed:g}"
        link = f" (link {o.link})" if o.link else ""
        if not o.quiet:
            print(f"omnipen emulator: {self.port.path}{link}", flush=True)
            hold = "on" if o.hold.enabled else "off"
            print(
                f"  speed {speed}, hold {hold}, faults {o.faults if o.faults.active else 'none'}"
                f", seed {o.seed}, boot epoch {self.config.boot_epoch:#010x}; Ctrl-C to stop",
                flush=True,
            )
        if o.ready_file is not None:
            info = {
                "port": str(o.link) if o.link else self.port.path,
                "pty": self.port.path,
                "pid": os.getpid(),
                "boot_epoch": self.config.boot_epoch,
            }
            tmp = o.ready_file.with_name(o.ready_file.name + ".tmp")
            tmp.write_text(json.dumps(info), encoding="utf-8")
            os.replace(tmp, o.ready_file)

    def run(self) -> dict[str, Any]:
        """Run until stopped; returns the summary (also written to ``--summary``)."""
        self._install_signals()
        self.announce()
        o = self.options
        end_cycle = (
            None if o.duration_s is None else round(o.duration_s * self.device.timing.clock_hz)
        )
        self.wall_start = time.monotonic()
        self.cpu_start = time.process_time()
        try:
            while not self._stop:
                if self._drop:
                    self._drop = 0
                    self.port.drop_link()
                    self.device.drop_link()
                    if o.link is None and not o.quiet:
                        print(f"omnipen emulator: link dropped, now {self.port.path}", flush=True)
                self.runner.step(until=end_cycle)
                self._check_done()
                if end_cycle is not None and self.device.now >= end_cycle:
                    break
                if o.exit_on_done and self._dones:
                    break
        finally:
            self.wall_s = time.monotonic() - self.wall_start
            self.cpu_s = time.process_time() - self.cpu_start
            summary = self.finish()
        return summary

    def _check_done(self) -> None:
        dones = sum(1 for e in self.device.event_log if e["kind"] == "done")
        if dones != self._dones:
            self._dones = dones
            self._write_paper()

    def _write_paper(self) -> None:
        strokes = self.device.core.ink_strokes()
        for path in self.options.paper:
            write_paper(path, strokes, self.options.paper_style)

    # ----------------------------------------------------------------- outputs

    def summary(self) -> dict[str, Any]:
        """The device summary plus wall-clock and front-end figures."""
        dev = self.device
        virtual_s = dev.now / dev.timing.clock_hz
        out = dev.summary()
        out.update(
            {
                "wall_s": self.wall_s,
                "cpu_s": self.cpu_s,  # this process's CPU time over the run
                "realtime_factor": virtual_s / self.wall_s if self.wall_s > 0 else None,
                "speed": "max" if self.options.speed is None else self.options.speed,
                "port": self.port.path,
                "boot_epoch": self.config.boot_epoch,
                "hold": {
                    "holds": self.runner.gate.holds,
                    "hold_wall_s": self.runner.gate.hold_wall_s,
                    "grace_expired": self.runner.gate.expired,
                },
                "pacer_slips": self.runner.pacer.slips + self.runner.idle_pacer.slips,
                # loop iterations (each a poll of the pty) and device steps (each a stretch
                # the firmware model runs on its own), for tools/emulator_realtime.py
                "runner_steps": self.runner.stats.steps,
                "device_steps": dev.steps,
                # waits at --speed max for the host's answer (ACK) before the device would
                # retransmit or (to a 1.1 host) skip a STATUS, and those that ended without one
                "answer_waits": self.runner.stats.answer_waits,
                "answer_timeouts": self.runner.stats.answer_timeouts,
                "host_overruns": self.port.host_overruns,
                "host_bytes_lost": self.endpoint.lost,
                "links_dropped": self.port.links_dropped,
            }
        )
        return out

    def finish(self) -> dict[str, Any]:
        """Write every output file, close the pty; returns the summary."""
        o = self.options
        self._write_paper()
        summary = self.summary()
        if o.trace is not None:
            write_trace(o.trace, self.device)
        if self.recorder is not None and o.record is not None:
            meta = {"device": self.config.to_json(), "faults": str(o.faults), "seed": o.seed}
            meta.update(o.extra_meta)
            result = {
                "end_cycle": self.device.now,
                "run_digest": summary["run_digest"],
                "ink_sha256": summary["ink_sha256"],
            }
            self.recorder.save(o.record, meta, result)
        if o.summary is not None:
            tmp = o.summary.with_name(o.summary.name + ".tmp")
            tmp.write_text(json.dumps(summary, indent=1), encoding="utf-8")
            os.replace(tmp, o.summary)
        self.port.close()
        signal.set_wakeup_fd(-1)
        for fd in (self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                os.close(fd)
        if not o.quiet:
            vs = summary["virtual_s"]
            rtf = summary["realtime_factor"]
            factor = f"{rtf:.1f}x" if rtf else "-"
            print(
                f"omnipen emulator: stopped after {vs:.3f} s virtual in {self.wall_s:.3f} s wall"
                f" ({factor}), {summary['points_executed']} points, state {summary['state']},"
                f" ink {summary['ink_sha256'][:16]}",
                file=sys.stdout,
                flush=True,
            )
        return summary
