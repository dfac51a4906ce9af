"""The `omnipen draw` and `omnipen ports` command lines as a user runs them (subprocesses).

User errors must be one line on stderr and a non-zero exit, never a traceback (a bad option
value is argparse's usage plus one line, exit 2): a missing port, a device of another protocol
major (a fake device on a pty answers HELLO with VERSION_REJECT, or with a HELLO_REPLY of
protocol 2.0), bad options.  Ctrl-C (SIGINT) during a drawing stops the robot with ESTOP and
exits 130 with a message.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from firmware_model.profile import DEFAULT_PROFILE
from protocol import framing
from protocol import messages as m
from tests.e2e.conftest import port_args

REPO = Path(__file__).resolve().parents[2]


def omnipen(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "host", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
    )


def _reply(kind: str) -> bytes:
    if kind == "reject":
        return framing.encode(m.VersionReject(2, 0, 1, 0), version=(2, 0))
    reply = m.HelloReply(
        proto_major=2, proto_minor=0, host_nonce=0, firmware_id="future", boot_epoch=1,
        capabilities=m.Capability(0), buffer_capacity=256, tc_us=20_000, r_um=56_250,
        l_um=12_250, d_um=50_000, counts_per_rev=450_000,
    )  # fmt: skip
    return framing.encode(reply, version=(2, 0))


class FakeDevice:
    """A pty whose far end answers every frame it receives with one fixed frame."""

    def __init__(self, answer: bytes | None) -> None:
        self.master, self.slave = os.openpty()
        self.path = os.ttyname(self.slave)
        self.answer = answer
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import select

        pending = b""
        while not self._stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.05)
            if not ready:
                continue
            try:
                pending += os.read(self.master, 4096)
            except OSError:
                return
            *frames, pending = pending.split(b"\x00")
            if self.answer is not None and any(frames):
                os.write(self.master, self.answer)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        os.close(self.master)
        os.close(self.slave)


@pytest.fixture
def fake_device(request: pytest.FixtureRequest) -> Iterator[FakeDevice]:
    dev = FakeDevice(request.param)
    yield dev
    dev.close()


def one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    return lines[0]


@pytest.mark.parametrize(
    ("fake_device", "expected"),
    [
        (_reply("reject"), "speaks protocol 2.0, this omnipen speaks 1."),
        (_reply("hello-reply"), "speaks protocol 2.0, this omnipen speaks 1."),
    ],
    indirect=["fake_device"],
    ids=["version-reject", "hello-reply-of-2.0"],
)
def test_version_mismatch_is_a_one_line_error(
    fake_device: FakeDevice, expected: str, plan_file: Path, tmp_path: Path
) -> None:
    proc = omnipen("draw", str(plan_file), "--port", fake_device.path, "--out", str(tmp_path))
    assert proc.returncode == 1
    line = one_line_error(proc)
    assert line.startswith("omnipen draw: error: ") and expected in line


@pytest.mark.parametrize(
    ("args", "code", "expected"),
    [
        (["--port", "/dev/omnipen-missing-port"], 1,
         "cannot open port /dev/omnipen-missing-port: no such device"),
        (["--port", "socket://127.0.0.1:1"], 1, "cannot open port socket://127.0.0.1:1: "),
        (["--port", "/dev/omnipen-missing-port", "--faults", "flip=0.1"], 1,
         "apply to the emulator only"),
        (["--width-mm", "90"], 1, "--width-mm: planning options apply to a picture"),
        (["--speed", "fast"], 2, "argument --speed: must be a positive number or max: 'fast'"),
        (["--speed", "0"], 2, "argument --speed: must be a positive number or max: '0'"),
        (["--speed", "1e308"], 2, "argument --speed: must be at most 1e+06 (or max): '1e308'"),
        (["--plant", "rubber"], 2,
         "argument --plant: --plant must be ideal or realistic or a FILE.toml, got 'rubber'"),
        (["--plant", "{tmp}/bad-plant.toml"], 2,
         "bad-plant.toml: plant backlash_deg = 9 deg is outside its range [0, 5]"),
        (["--port", "/dev/omnipen-missing-port", "--plant", "ideal"], 1,
         "--plant and --plant-seed apply to the emulator only"),
        (["--out", "{tmp}/bad-plant.toml/out"], 1,
         "bad-plant.toml/out: cannot create the output folder (Not a directory)"),
    ],
    ids=[
        "missing-port", "refused-socket", "faults-on-a-real-port", "plan-option-on-a-plan",
        "bad-speed", "zero-speed", "huge-speed", "unknown-plant", "plant-value-out-of-range",
        "plant-on-a-real-port", "out-folder-under-a-file",
    ],
)  # fmt: skip
def test_draw_user_errors(
    args: list[str], code: int, expected: str, plan_file: Path, tmp_path: Path
) -> None:
    (tmp_path / "bad-plant.toml").write_text("[plant]\nbacklash_deg = 9.0\n")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = omnipen("draw", str(plan_file), "--out", str(tmp_path), *args)
    assert proc.returncode == code
    if code == 2:  # argparse: the usage, then one error line
        assert "Traceback" not in proc.stderr
        assert expected in proc.stderr.strip().splitlines()[-1]
    else:
        assert expected in one_line_error(proc)


def test_missing_input_is_a_one_line_error(tmp_path: Path) -> None:
    proc = omnipen("draw", str(tmp_path / "nothing.png"))
    assert proc.returncode == 1
    assert "nothing.png: no such file" in one_line_error(proc)


@pytest.mark.parametrize("fake_device", [None], indirect=True, ids=["silent-pty"])
def test_ports_probes_each_port(fake_device: FakeDevice, device_port: str) -> None:
    proc = omnipen("ports", "--timeout", "0.3", device_port, fake_device.path, "/dev/omnipen-no")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    rows = {line.split()[0]: line for line in lines}
    info = re.search(
        r"omnipen: (emulator|robot) \S+, protocol (\d+)\.(\d+), boot epoch [0-9a-f]{8}, "
        r"buffer (\d+) points, Tc ([\d.]+) ms, r ([\d.]+) mm, L ([\d.]+) mm, D ([\d.]+) mm",
        rows[device_port],
    )
    assert info is not None, rows[device_port]
    assert int(info.group(2)) == m.PROTO_MAJOR
    if info.group(1) == "emulator":  # the emulator announces the default profile's geometry
        p = DEFAULT_PROFILE
        assert int(info.group(4)) == p.buffer_capacity and float(info.group(5)) == p.tc_ms
        assert [float(info.group(k)) for k in (6, 7, 8)] == [p.r_mm, p.l_mm, p.d_mm]
    assert rows[fake_device.path].endswith("no omnipen device: no answer to HELLO within 0.3 s")
    missing = rows["/dev/omnipen-no"]
    assert "no omnipen device:" in missing and "no such device" in missing
    total = re.fullmatch(r"1 of (\d+) port\(s\) answered", lines[-1])  # + the host's own ports
    assert total is not None and int(total.group(1)) == len(lines) - 1 >= 3


def test_sigint_stops_the_robot_and_exits_130(
    plan_file: Path, tmp_path: Path, port_option: str
) -> None:
    args = port_args(port_option)
    if port_option == "emu":
        # a quarter of real time: the 6.6 s drawing lasts 26 s, so the interrupt lands mid-drawing
        # even when a loaded machine delays the host or lets the emulator catch up a second
        args = ["--port", "emu", "--speed", "0.25"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "host", "draw", str(plan_file), "--out", str(tmp_path),
         "--no-progress", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
    )  # fmt: skip
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("connected to"):
            break
    threading.Timer(1.0, proc.send_signal, (signal.SIGINT,)).start()
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, f"{err}\n{out}"
    assert "ESTOP sent, pen up" in err and "Traceback" not in err
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["completed"] is False and 0 < report["points_executed"] < report["points"]
    assert report["underruns"] == 0  # a second of real-time streaming on a healthy link


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A picture and the broken or useless SVG and video files of the plan error table."""
    import cv2
    import numpy as np

    d = tmp_path_factory.mktemp("inputs")
    img = np.full((60, 80), 255, np.uint8)
    cv2.line(img, (10, 30), (70, 30), 0, 2)
    cv2.imwrite(str(d / "line.png"), img)
    ns = 'xmlns="http://www.w3.org/2000/svg"'
    (d / "text.svg").write_text(f'<svg {ns} width="10mm" height="10mm"><text>hi</text></svg>')
    (d / "broken.svg").write_text(f'<svg {ns}><path d="M 0 0 L 1 1"')
    (d / "huge.svg").write_text(
        f'<svg {ns} width="1e9mm" height="1e9mm" viewBox="0 0 1 1">'
        '<rect width="1" height="1"/></svg>'
    )
    (d / "layers.svg").write_text(f'<svg {ns}><g id="a"><line x2="5" y2="5"/></g></svg>')
    (d / "clip.mp4").write_bytes(b"not a video at all" * 64)
    return d


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["line.png", "--width-mm", "1e9"], "width_mm must be at most 10000 mm (10 m)"),
        (["line.png", "--width-mm", "3e6", "--height-mm", "3e6"], "width_mm must be at most"),
        (["line.png", "--start", "0", "2e4"], "start_y_mm must be at most 10000 mm"),
        (["text.svg"], "text.svg: no drawable path (text and images are not drawn)"),
        (["broken.svg"], "broken.svg: not a readable SVG file"),
        (["huge.svg"], "huge.svg: coordinates reach 1e+09 mm, beyond the 10000 mm (10 m) limit"),
        (["layers.svg", "--layer", "b"], "no layer (group id or inkscape:label) named b"),
        (["clip.mp4"], "clip.mp4: cannot open the video"),
        (["line.png", "--sharpest"], "--sharpest: applies to a video input only"),
        (["line.png", "--fit"], "--fit: applies to an SVG input only"),
        (["camera:x"], "camera:x: a camera is camera:N"),
        (["line.png", "--tc-ms", "0.5"], "tc_s must be 0.001 .. 1 s"),
        # Each of these allocated gigabytes to terabytes, or was killed for memory:
        (["line.png", "--sampling", "arclength", "--accel", "1e-9"],
         "the plan would need 4.74e+07 points (263 h of robot time at Tc 20 ms), more than"),
        (["line.png", "--d-max", "1e-9"], "6.25e+10 points (3.47e+05 h of robot time at Tc 20 ms)"),
        (["layers.svg", "--speed", "1e-9"], "more than 4,000,000: raise the speed"),
    ],
    ids=[
        "width-1e9", "size-3e6", "start-beyond-10m", "svg-no-path", "svg-broken",
        "svg-beyond-range", "svg-missing-layer", "video-unreadable", "sharpest-on-picture",
        "fit-on-picture", "camera-name", "tc-below-1ms", "plan-too-long-accel",
        "plan-too-long-d-max", "svg-plan-too-long",
    ],
)  # fmt: skip
def test_plan_user_errors(
    args: list[str], expected: str, bad_inputs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Refused before any planning work, in one line (in-process: no interpreter start-up)."""
    from host.cli import main

    path = bad_inputs / args[0]
    code = main(["plan", str(path) if path.exists() else args[0], *args[1:]])
    err = capsys.readouterr().err
    assert code == 1, err
    line = one_line_error(subprocess.CompletedProcess([], code, "", err))
    assert line.startswith("omnipen plan: error: ") and expected in line


def test_huge_drawing_size_exits_at_once(bad_inputs: Path) -> None:
    """The issue's case: it planned for minutes; now the config check runs before the planner
    is even imported (measured about 1 s wall per process, mostly interpreter start-up)."""
    for size in (["--width-mm", "1e9"], ["--width-mm", "3e6", "--height-mm", "3e6"]):
        proc = omnipen("plan", str(bad_inputs / "line.png"), *size, timeout=60)
        assert proc.returncode == 1
        assert "must be at most 10000 mm (10 m)" in one_line_error(proc)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["huge.plan.json", "--port", "/dev/omnipen-none"],
         "huge.plan.json: coordinates reach 3e+06 mm, beyond the wire's int32 µm range"),
        (["small.plan.json", "--resume"], "--resume needs the port of the device that was drawing"),
        (["small.plan.json", "--resume", "--port", "/dev/omnipen-none"],
         "job.json: no job journal: nothing to resume"),
        (["small.plan.json", "--frame", "2"], "--frame: planning options apply to a picture"),
    ],
    ids=["plan-beyond-wire-range", "resume-on-new-emulator", "resume-without-journal",
         "frame-on-plan-file"],
)  # fmt: skip
def test_draw_input_errors(
    args: list[str],
    expected: str,
    plan_file: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Refused before a port is opened or an emulator started, in one line (in-process)."""
    import numpy as np

    from host.cli import main
    from host.planner import plan_from_points, save_plan

    huge = tmp_path / "huge.plan.json"
    save_plan(plan_from_points(np.array([[0.0, 0.0], [3e6, 0.0]]), np.zeros(2, bool)), huge)
    files = {"huge.plan.json": huge, "small.plan.json": plan_file}
    code = main(["draw", str(files[args[0]]), "--out", str(tmp_path / "out"), *args[1:]])
    err = capsys.readouterr().err
    assert code == 1, err
    line = one_line_error(subprocess.CompletedProcess([], code, "", err))
    assert line.startswith("omnipen draw: error: ") and expected in line
    if "--resume" in args:  # a refused resume leaves no empty output folder behind
        assert not (tmp_path / "out").exists()


def test_a_plan_error_after_the_emulator_started_leaves_no_emulator(
    bad_inputs: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The emulator child starts before planning (so it starts while the host plans); a
    picture that fails to plan is still a one-line error, and the child is gone: it has
    exited and its private directory was removed."""
    import importlib

    from host.cli import main

    spawn_module = importlib.import_module("firmware_model.emulator.spawn")  # not the function

    started: list[Any] = []

    def start(**options: Any) -> Any:
        started.append(real_start(**options))
        return started[-1]

    real_start = spawn_module.start
    monkeypatch.setattr(spawn_module, "start", start)
    code = main(["draw", str(bad_inputs / "broken.svg"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1, err
    line = one_line_error(subprocess.CompletedProcess([], code, "", err))
    assert line.startswith(f"omnipen draw: error: {bad_inputs / 'broken.svg'}: not a readable SVG")
    assert len(started) == 1
    assert started[0]._proc.poll() is not None and not started[0].workdir.exists()
