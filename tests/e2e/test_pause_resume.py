"""Keyboard pause/resume and resume after a host crash, each checked against the ink digest.

The plan: a long pen-up dwell at the start (350 points, 7 s of robot time), then two 20 mm
strokes.  Pausing in the dwell leaves the ink as it is (the pen is up and the robot at rest),
so ``ink_trace_sha256`` must equal an uninterrupted run's; so must a job whose client was
killed with SIGKILL and resumed by a new process with --resume.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from host.cli import main
from host.planner import plan_from_points, save_plan
from tests.e2e.conftest import EMU_PLANT_ARGS

REPO = Path(__file__).resolve().parents[2]
DWELL = 350


def _plan_points() -> tuple[np.ndarray, np.ndarray, range]:
    """Points 0.4 mm apart (pen-down speed 20 mm/s at Tc 20 ms) and the dwell's index range.

    The dwell comes first, at the start point: there the robot has never moved, so its state
    is the same however long it stands (at the end of a later dwell the PID's integrators
    are still settling by a few encoder counts, and a pause there moves the ink by ~2 µm).
    """
    legs = [((0, 0), False), ((10, 10), False), ((30, 10), True), ((30, 30), False),
            ((10, 30), False), ((10, 50), True), ((0, 0), False)]  # fmt: skip
    pts, pen, here = [np.zeros((1, 2))], [np.zeros(1, bool)], np.zeros(2)
    for k, (to, down) in enumerate(legs):
        to = np.array(to, float)
        n = DWELL if k == 0 else max(1, int(np.ceil(np.hypot(*(to - here)) / 0.4)))
        pts.append(here + (to - here) * (np.arange(1, n + 1) / n)[:, None])
        pen.append(np.full(n, down))
        here = to
    return np.vstack(pts), np.concatenate(pen), range(1, 1 + DWELL)


@pytest.fixture(scope="module")
def dwell_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, range, dict]:
    """The plan file, its dwell range and the report of an uninterrupted run."""
    pts, pen, dwell = _plan_points()
    d = tmp_path_factory.mktemp("dwell")
    path = d / "dwell.plan.json"
    save_plan(plan_from_points(pts, pen), path)
    out = d / "clean"
    args = ["draw", str(path), "--speed", "max", "--out", str(out), "--no-progress"]
    assert main([*args, *EMU_PLANT_ARGS]) == 0
    return path, dwell, json.loads((out / "report.json").read_text())


class PtyClient:
    """``omnipen draw`` with a pty as its terminal: type keys, read what it shows."""

    def __init__(self, args: list[str]) -> None:
        self.master, slave = os.openpty()
        # 200 columns: tqdm sizes its bar to the terminal and draws nothing at width 0
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 200, 0, 0))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "host", "draw", *args],
            stdin=slave, stdout=slave, stderr=slave, cwd=REPO, start_new_session=True,
        )  # fmt: skip
        os.close(slave)
        self.text = ""

    def expect(self, pattern: str, timeout_s: float = 90.0) -> re.Match[str]:
        """Read until ``pattern`` matches the output seen since the last match."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s  # a safety net, not a measurement
        while (found := rx.search(self.text)) is None:
            assert time.monotonic() < deadline, f"no {pattern!r} in:\n{self.text[-2000:]}"
            if select.select([self.master], [], [], 0.5)[0]:
                try:
                    self.text += os.read(self.master, 4096).decode(errors="replace")
                except OSError:  # the client exited
                    assert rx.search(self.text), f"no {pattern!r} in:\n{self.text[-2000:]}"
        self.text = self.text[found.end() :]
        return found

    def type(self, key: bytes) -> None:
        os.write(self.master, key)

    def close(self) -> int:
        while True:  # drain, so the client never blocks writing to a full pty
            try:
                if not os.read(self.master, 4096):
                    break
            except OSError:
                break
        code = self.proc.wait(timeout=60)
        os.close(self.master)
        return code


def test_space_pauses_and_resumes_with_the_same_ink(
    dwell_plan: tuple[Path, range, dict], tmp_path: Path
) -> None:
    plan, dwell, clean = dwell_plan
    client = PtyClient(
        [str(plan), "--port", "emu", "--speed", "3", "--out", str(tmp_path), *EMU_PLANT_ARGS]
    )
    client.expect("keys: space or p pauses")
    total = clean["points"]
    while int(client.expect(rf"(\d+)/{total} \[").group(1)) < dwell.start + 20:
        pass
    client.type(b" ")
    at = int(client.expect(r"device PAUSED at point (\d+)/").group(1))
    assert dwell.start <= at < dwell.stop - 50  # the pause fell in the pen-up dwell
    client.expect(r"PAUSED \(space: resume\)")  # and the progress bar shows it
    # Stand paused for a while, as a person would: ~45 ticks (0.3 s of wall time at --speed 3).
    # A resume typed within one Tc of the pause (a quiet machine answers in a few ms) left the
    # duration equal to the clean run's (14.94 s both), failing the last assertion.
    time.sleep(0.3)
    client.type(b" ")
    client.expect(r"device resumed at point")
    assert client.close() == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["completed"] and report["points_executed"] == total, report
    assert report["underruns"] == 0, report
    assert report["ink_trace_sha256"] == clean["ink_trace_sha256"]
    assert report["duration_s"] > clean["duration_s"]  # the robot stood still meanwhile


@pytest.fixture
def emulator(tmp_path: Path) -> Iterator[Path]:
    """A separately started emulator: 6x real time, holding virtual time for up to 60 s of
    wall time (before an underrun or its watchdog) for a slow new client on a loaded machine.
    It used to get ``--hold-watchdog-margin-ms 2000``, longer than the 1 s watchdog: the hold
    then never ended and virtual time crawled with the host's bytes, which hung this test."""
    link = tmp_path / "omnipen0"
    proc = subprocess.Popen(
        [sys.executable, "-m", "host", "emulator", "--link", str(link), "--speed", "6",
         "--hold-grace", "60", "--quiet", *EMU_PLANT_ARGS], cwd=REPO,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not link.exists():
        assert proc.poll() is None and time.monotonic() < deadline, "the emulator did not start"
        time.sleep(0.05)  # waiting for another process to create its pty: no virtual time here
    yield link
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=30)
        pytest.fail("the emulator did not stop within 30 s of SIGTERM")


def test_resume_after_sigkill_draws_the_same_ink(
    dwell_plan: tuple[Path, range, dict], emulator: Path, tmp_path: Path
) -> None:
    plan, _, clean = dwell_plan
    out = tmp_path / "out"
    args = [sys.executable, "-m", "host", "draw", str(plan), "--port", str(emulator),
            "--out", str(out), "--no-progress"]  # fmt: skip
    first = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=REPO)
    journal = out / "job.json"
    # Safety nets for a loaded machine, not measurements (a run takes ~10-20 s of wall time).
    deadline = time.monotonic() + 120
    while True:  # kill once the device has acknowledged some points
        if first.poll() is not None or time.monotonic() > deadline:
            first.kill()
            pytest.fail(f"the client ended or hung before 32 points: {first.communicate()[1]}")
        try:
            acked = json.loads(journal.read_text())["acked_index"]
        except (OSError, ValueError, KeyError):
            acked = 0
        if acked >= 32:
            break
        time.sleep(0.01)  # polling another process's file
    first.send_signal(signal.SIGKILL)
    first.wait(timeout=30)
    assert acked < clean["points"]
    try:
        proc = subprocess.run(
            [*args, "--resume"], capture_output=True, text=True, cwd=REPO, timeout=180
        )
    except subprocess.TimeoutExpired as err:
        pytest.fail(f"the resumed client did not finish within 180 s; it printed:\n{err.stdout!r}")
    assert proc.returncode == 0, proc.stderr
    assert "resuming the job" in proc.stdout
    report = json.loads((out / "report.json").read_text())
    assert report["completed"] and report["points_executed"] == clean["points"]
    assert report["ink_trace_sha256"] == clean["ink_trace_sha256"]
    assert report["underruns"] == 0
    # The new process saw the job from where the device stood (in the pen-up dwell), so all
    # the ink is in its odometry, sampled by the 10 Hz STATUS at 20 mm/s (2 mm apart; 0.4 mm a
    # point).  Five runs measured ink_to_plan 0.0063-0.0071 mm, once 0.399 (a STATUS part-way
    # through the tick before a stroke shows the pen down a point early), and plan_to_ink
    # 1.20-2.40 mm (the ends of a stroke between two STATUS samples), as the kill lands.
    assert 0 < report["error_from_point"] < DWELL
    assert report["ink_to_plan_mm"] <= 0.4 + 0.01
    assert report["plan_to_ink_mm"] <= 2.0 + 0.4 + 0.01
    # a finished job cannot be resumed again (refused before the port is opened)
    assert main([*args[3:], "--resume"]) == 1
