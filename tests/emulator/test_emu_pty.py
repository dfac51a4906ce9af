"""The emulator as a child process behind a real pty, driven over pyserial (wall clock).

Each test starts ``python -m firmware_model.emulator`` through :func:`spawn`; the host side
is the scripted link-core host.  Ink is compared with the same drawing co-simulated
in-process (the ink digest depends only on the points executed, not on timing).
"""

from __future__ import annotations

import contextlib
import os
import select
import termios
import threading
import time
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import serial
from PIL import Image

from firmware_model.emulator import spawn
from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.ptyport import PtyPort
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.plant_profile import DEFAULT_PLANT, load_plant
from host.cli import main as omnipen
from protocol import framing
from protocol import messages as m
from protocol.errors import PortError
from protocol.events import Connected, LinkConfig
from protocol.link import Link, Role
from protocol.provenance import PROTOCOL_VERSION, omnipen_version

from .helpers import distance_to_polyline, square, zigzag

SIDE = 20.0
CORNERS = [(0, 0), (SIDE, 0), (SIDE, SIDE), (0, SIDE), (0, 0)]


@cache
def reference_digest(kind: str, plant: str = "ideal") -> str:
    """Ink digest of the drawing co-simulated in-process (clean link), on ``plant``."""
    pts = square(SIDE) if kind == "square" else zigzag(6)
    config = DeviceConfig(plant=load_plant(plant))
    res = cosimulate(EmulatedDevice(config), ScriptedHost(pts), speed=None)
    assert res.finished
    return str(res.device.summary()["ink_sha256"])


def _open(path: str | Path) -> serial.Serial:
    return serial.Serial(str(path), timeout=0.005)


def test_pyserial_hello_square_done_ink_within_half_a_millimetre(tmp_path: Path) -> None:
    png, svg, trace = tmp_path / "ink.png", tmp_path / "ink.svg", tmp_path / "trace.npz"
    with spawn(plant="ideal", speed="max", paper=[png, svg], trace=trace) as emu:
        port = serial.Serial(emu.port, timeout=0.005)  # plain pyserial on the pty
        host = ScriptedHost(square(SIDE))
        assert host.run_over(port, timeout_s=60)
        port.close()
        summary = emu.stop()
    assert emu.returncode == 0
    reply = host.log.replies[0]
    assert reply.capabilities & m.Capability.SIM and reply.boot_epoch == emu.boot_epoch
    assert [e.kind for e in host.log.events] == [m.EventKind.DONE]
    assert host.report is not None
    assert host.report.ink_sha256.hex() == summary["ink_sha256"] == reference_digest("square")
    # The true pen-down path from the trace export matches the square within 0.5 mm.
    with np.load(trace) as z:
        ink = z["ink_xy_mm"]
        assert len(z["tick_t_s"]) > 100 and len(z["path_x_mm"]) > 1000
    assert len(ink) > 1000 and distance_to_polyline(ink, CORNERS).max() < 0.5
    # So does the virtual paper: every inked pixel is within 0.5 mm (+ half the pen) of it.
    with Image.open(png) as im:
        k = float(im.info["omnipen:px_per_mm"])
        x0, y0 = (float(v) for v in im.info["omnipen:origin_mm"].split(","))
        img = np.asarray(im)
    rows, cols = np.nonzero(img < 128)
    y1 = y0 + img.shape[0] / k
    pix_mm = np.column_stack([x0 + (cols + 0.5) / k, y1 - (rows + 0.5) / k])
    assert len(pix_mm) > 500
    assert distance_to_polyline(pix_mm, CORNERS).max() < 0.5 + 0.25 + 1 / k
    assert svg.read_text().count("<polyline") == 1


def _relay(a: int, b: int, stop: threading.Event) -> None:
    """socat-style byte pump between two fds until ``stop``."""
    while not stop.is_set():
        ready, _, _ = select.select([a, b], [], [], 0.02)
        for src in ready:
            dst = b if src == a else a
            with contextlib.suppress(BlockingIOError, OSError):
                data = os.read(src, 65536)
                if data:
                    os.write(dst, data)


@contextlib.contextmanager
def stand_in_pty(target: str, link: Path) -> Iterator[Path]:
    """An os.openpty pair relayed to ``target``, its slave symlinked as ``link``."""
    master, slave = os.openpty()
    import tty

    tty.setraw(slave)
    dev = os.open(target, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(dev)
    link.symlink_to(os.ttyname(slave))
    stop = threading.Event()
    t = threading.Thread(target=_relay, args=(master, dev, stop), daemon=True)
    t.start()
    try:
        yield link
    finally:
        stop.set()
        t.join(2)
        for fd in (dev, master, slave):
            os.close(fd)


def test_openpty_stand_in_for_rfcomm_works_the_same(tmp_path: Path) -> None:
    with (
        spawn(plant="ideal", speed="max") as emu,
        stand_in_pty(emu.port, tmp_path / "rfcomm0") as port_path,
    ):
        port = _open(port_path)
        host = ScriptedHost(square(SIDE))
        assert host.run_over(port, timeout_s=60)
        port.close()
        summary = emu.stop()
    assert summary["ink_sha256"] == reference_digest("square")


def test_pty_is_raw_and_passes_every_byte_value() -> None:
    pty = PtyPort()
    try:
        fd = os.open(pty.path, os.O_RDWR | os.O_NOCTTY)
        iflag, oflag, _, lflag, *_ = termios.tcgetattr(fd)
        assert not iflag & (termios.ICRNL | termios.IXON | termios.IXOFF)
        assert not lflag & (termios.ECHO | termios.ISIG | termios.ICANON)
        assert not oflag & termios.OPOST
        data = bytes([0x03, 0x11, 0x13, 0x0D, 0x0A, 0x04, 0x1A, 0x7F]) + bytes(range(256))
        os.write(fd, data)
        got = b""
        for _ in range(100):
            got += pty.read()
            if len(got) >= len(data):
                break
            time.sleep(0.005)
        assert got == data
        pty.write(data)
        back = b""
        for _ in range(100):
            r, _, _ = select.select([fd], [], [], 0.05)
            if r:
                back += os.read(fd, 4096)
            if len(back) >= len(data):
                break
        assert back == data
        os.close(fd)
    finally:
        pty.close()


def test_host_close_reopen_and_dropped_link_resume_to_identical_ink() -> None:
    pts = zigzag(6)
    with spawn(plant="ideal", speed="max") as emu:
        host = ScriptedHost(pts)
        port = _open(emu.port)
        assert host.run_over(port, timeout_s=60, until=lambda h: h.acked_index >= 100)
        port.close()  # the host closes the port mid-drawing ...
        port = _open(emu.port)  # ... and opens it again: same device, same state
        host.reconnect(time.monotonic())
        assert host.run_over(port, timeout_s=60, until=lambda h: h.acked_index >= 300)
        emu.drop_link()  # the emulator hangs up (a lost Bluetooth link)
        with pytest.raises((serial.SerialException, OSError)):  # EIO from in_waiting
            host.run_over(port, timeout_s=10, until=lambda h: False)
        port.close()
        port = _open(emu.port)  # the symlink now points at the new pty
        host.reconnect(time.monotonic())
        assert host.run_over(port, timeout_s=60)
        port.close()
        summary = emu.stop()
    assert len(host.log.replies) == 3 and not host.rebooted
    assert summary["links_dropped"] == 1
    assert [e["kind"] for e in summary["events"]] == ["done"]
    assert summary["ink_sha256"] == reference_digest("zigzag")


def test_watchdog_fires_over_the_pty_when_the_host_goes_silent() -> None:
    with spawn(plant="ideal", speed="max", hold_grace=0.5) as emu:
        port = _open(emu.port)
        host = ScriptedHost(zigzag(30))
        assert host.run_over(port, timeout_s=60, until=lambda h: h.acked_index >= 200)
        # From now on the host writes nothing at all; it only listens.
        decoder = framing.FrameDecoder()
        events: list[m.Event] = []
        end = time.monotonic() + 20
        while time.monotonic() < end and not events:
            for res in decoder.feed(port.read(4096)):
                msg = res.message if isinstance(res, framing.Frame) else None
                if isinstance(msg, m.Event) and msg.kind is m.EventKind.WATCHDOG:
                    events.append(msg)
        port.close()
        summary = emu.stop()
    assert events and events[0].reason == m.FaultReason.WATCHDOG
    assert summary["state"] == "fault" and summary["hold"]["grace_expired"] >= 1
    assert "watchdog" in [e["kind"] for e in summary["events"]]


def test_record_then_omnipen_replay_is_bit_identical(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # On the realistic plant (the emulator's default): a faulty link still draws the clean
    # link's ink, bit for bit, and the replay reproduces the run.
    rec = tmp_path / "run.npz"
    with spawn(speed="max", faults="flip=0.01,drop=0.005,dup=0.001", seed=3, record=rec) as emu:
        port = _open(emu.port)
        # A 50 ms retransmission timeout: the held emulator answers within milliseconds of
        # wall time, and the host's 200 ms default made this test wait ~15 s on its timers.
        host = ScriptedHost(square(SIDE), batch=2, config=LinkConfig(rto_us=50_000))
        assert host.run_over(port, timeout_s=120), host.describe()
        port.close()
        summary = emu.stop()
    assert summary["ink_sha256"] == reference_digest("square", DEFAULT_PLANT)
    assert summary["ink_sha256"] != reference_digest("square")  # the plants do differ
    assert summary["link"]["crc_errors"] > 0 and host.link.stats.retransmits > 0
    capsys.readouterr()
    assert omnipen(["replay", str(rec)]) == 0
    out = capsys.readouterr().out
    assert f"run digest  {summary['run_digest']}" in out and "identical" in out
    assert f"(recorded by omnipen {omnipen_version()}, protocol {PROTOCOL_VERSION})" in out


def _status(link: Link, port: serial.Serial) -> tuple[m.Status, float]:
    link.send(m.StatusRequest(), round(time.monotonic() * 1e6))
    port.write(link.data_to_send())
    decoder_end = time.monotonic() + 2
    while time.monotonic() < decoder_end:
        data = port.read(max(1, port.in_waiting))
        now = time.monotonic()
        for ev in link.receive(data, round(now * 1e6)):
            msg = getattr(ev, "message", None)
            if isinstance(msg, m.Status):
                port.write(link.data_to_send())
                return msg, now
        port.write(link.data_to_send())
    raise AssertionError("no STATUS")


def test_speed_1_ticks_follow_the_wall_clock_within_one_percent() -> None:
    with spawn(plant="ideal", speed=1, status_hz=0) as emu:
        port = _open(emu.port)
        link = Link(Role.HOST)
        link.connect(round(time.monotonic() * 1e6), 77)
        port.write(link.data_to_send())
        opened = False
        end = time.monotonic() + 5
        while not opened and time.monotonic() < end:
            evs = link.receive(port.read(64), round(time.monotonic() * 1e6))
            opened = any(isinstance(e, Connected) for e in evs)
        assert opened
        first, t0 = _status(link, port)
        time.sleep(10.0)
        last, t1 = _status(link, port)
        port.close()
        emu.stop()
    ticks_s = (last.tick - first.tick) * 0.020
    wall_s = t1 - t0
    assert abs(ticks_s - wall_s) / wall_s < 0.01


def test_cli_rejects_bad_options_and_spawn_reports_startup_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "missing"
    for bad, message in (
        (["--speed", "0"], "speed must be > 0 and at most 1e+06 (or max), got '0'"),
        (["--speed", "fast"], "speed must be a number or 'max', got 'fast'"),
        # The pacing's cycle arithmetic overflowed (a traceback once the host connected):
        (["--speed", "1e308"], "speed must be > 0 and at most 1e+06 (or max), got '1e308'"),
        (["--paper", "x.jpg"], "paper output must end in .png or .svg, got 'x.jpg'"),
        (["--faults", "drop=2"], "must be a probability in [0, 1]"),
        (["--paper-res", "0"], "expected a number > 0 and <= 100 px/mm, got '0'"),
        (["--pen-width", "nan"], "expected a number >= 0, got 'nan'"),
        # Each was a traceback at exit, after the whole session had run:
        (["--record", f"{missing}/run.npz"], f"run.npz: no such folder '{missing}'"),
        (["--paper", f"{missing}/ink.png"], f"ink.png: no such folder '{missing}'"),
        (["--trace", str(tmp_path)], f"{tmp_path}: is a folder, not a file name"),
    ):
        with pytest.raises(SystemExit) as exc:
            omnipen(["emulator", *bad])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err.strip().splitlines()[-1], bad
    with pytest.raises(PortError) as err:
        spawn(profile=tmp_path / "missing.toml", startup_timeout=60)
    assert "no such file" in str(err.value) and "\n" not in str(err.value)


def test_emu_url_handler_spawns_opens_and_stops(tmp_path: Path) -> None:
    serial.protocol_handler_packages.append("firmware_model.emulator")
    try:
        png = tmp_path / "ink.png"
        port = serial.serial_for_url(
            f"emu://?plant=ideal&speed=max&seed=0&paper={png}", timeout=0.005
        )
        host = ScriptedHost(square(SIDE))
        assert host.run_over(port, timeout_s=60)
        port.close()
        assert port.summary["ink_sha256"] == reference_digest("square") and png.exists()
        with pytest.raises(serial.SerialException, match="unknown emu:// option"):
            serial.serial_for_url("emu://?colour=red")
    finally:
        serial.protocol_handler_packages.remove("firmware_model.emulator")
