"""Keyboard input (only on a terminal), the keys' messages, and the job journal file."""

from __future__ import annotations

import io
import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from host.client.job import DrawJob
from host.client.journal import (
    Journal,
    JournalWriter,
    plan_digest,
    read_journal,
    write_journal,
)
from host.client.keyboard import Keyboard
from host.client.stream import to_wire_points
from protocol import messages as m
from protocol.errors import PlanError


def test_keys_are_read_from_a_terminal_only() -> None:
    master, slave = os.openpty()
    try:
        with os.fdopen(os.dup(slave), "r") as tty_in, Keyboard(tty_in) as kb:
            assert kb.active and kb.keys() == ""
            os.write(master, b" p")
            assert kb.keys() == " p"
        with Keyboard(io.StringIO("p q")) as kb:  # not a terminal: no key handling
            assert not kb.active and kb.keys() == ""
    finally:
        os.close(master)
        os.close(slave)


class _Sent:
    """A stand-in session that records what the job sends."""

    def __init__(self) -> None:
        self.on_event: Any = None
        self.sent: list[m.Message] = []

    def send(self, message: m.Message) -> int:
        self.sent.append(message)
        return len(self.sent)


def test_space_and_p_toggle_pause_and_q_stops() -> None:
    session = _Sent()
    job = DrawJob(session, np.zeros((3, 2)), np.zeros(3, bool), 0.02)  # type: ignore[arg-type]
    job._on_key(" ")
    job._on_key("p")
    assert [type(x) for x in session.sent] == [m.Pause, m.StatusRequest, m.Resume, m.StatusRequest]
    job._on_key("x")  # other keys do nothing
    assert len(session.sent) == 4
    with pytest.raises(KeyboardInterrupt):
        job._on_key("q")
    assert job._stop_key == "q"


def test_journal_round_trip_and_errors(tmp_path: Path) -> None:
    pts = to_wire_points(np.array([[0.0, 0.0], [1.0, 2.0]]), np.array([False, True]))
    digest = plan_digest(pts, 0.02)
    assert digest != plan_digest(pts, 0.01)
    assert digest != plan_digest(to_wire_points(np.array([[0, 0], [1, 2.001]]), [0, 1]), 0.02)
    journal = Journal(digest, 2, "/dev/pts/9", 0xDEADBEEF, 77, acked_index=1)
    path = tmp_path / "job.json"
    write_journal(path, journal)
    assert read_journal(path) == journal
    assert not (tmp_path / "job.json.tmp").exists()
    path.write_text('{"format": "omnipen-job", "version": 1}')
    with pytest.raises(PlanError, match="job journal lacks 'plan_sha256'"):
        read_journal(path)
    with pytest.raises(PlanError, match="no job journal: nothing to resume"):
        read_journal(tmp_path / "none.json")


def test_the_journal_writer_leaves_the_newest_journal_and_reports_a_failed_write(
    tmp_path: Path,
) -> None:
    path = tmp_path / "job.json"
    writer = JournalWriter(path)
    journals = [Journal("ab" * 32, 100, "/dev/pts/9", 7, 77, acked_index=k) for k in range(20)]
    for journal in journals:
        writer.submit(journal)
    writer.flush()
    assert read_journal(path) == journals[-1]
    writer.submit(journals[0])
    writer.close()  # writes what is pending, then ends the thread
    assert read_journal(path) == journals[0]
    assert "omnipen-journal" not in {t.name for t in threading.enumerate()}
    lost = JournalWriter(tmp_path / "gone" / "job.json")
    lost.submit(journals[0])
    with pytest.raises(FileNotFoundError):
        lost.flush()
    lost.close()  # reported once
