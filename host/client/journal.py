"""The job journal: enough of a drawing's progress, next to its outputs, to resume it.

``job.json`` in the output folder holds the plan's digest (SHA-256 over its wire points and
Tc), the device's boot epoch and start tick, and the last point index the device has
acknowledged.  The client rewrites it (atomically: a temporary file, then a rename) as the
acknowledged index advances.  ``omnipen draw PLAN --port P --resume`` in a new process reads
it back: same plan digest and same boot epoch mean the device still holds the job; the stream
then restarts at the journal's index, and the device, which appends only the index it expects
next, skips what it already has, so no point is executed twice or skipped.

While streaming, :class:`JournalWriter` does the rewriting on a worker thread: the rename of
a file over another waits for its data on ext4 (2-4 ms on the machine these figures come
from), time the streaming loop would otherwise not spend answering the device.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import threading
from collections.abc import Sequence
from pathlib import Path

from protocol import messages as m
from protocol.errors import PlanError

FORMAT = "omnipen-job"
VERSION = 1
FILENAME = "job.json"


@dataclasses.dataclass(frozen=True)
class Journal:
    """One job's progress (see the module docstring)."""

    plan_sha256: str
    points: int
    port: str
    boot_epoch: int
    start_tick: int
    acked_index: int = 0  # every point below this index has been acknowledged by the device
    completed: bool = False


def plan_digest(points: Sequence[m.Point], tc_s: float) -> str:
    """SHA-256 (hex) of the points as they go on the wire, and the plan's Tc."""
    h = hashlib.sha256(f"tc_us={round(tc_s * 1e6)};".encode())
    for p in points:
        h.update(p.x_um.to_bytes(4, "little", signed=True))
        h.update(p.y_um.to_bytes(4, "little", signed=True))
        h.update(b"\x01" if p.pen_down else b"\x00")
    return h.hexdigest()


def write_journal(path: str | Path, journal: Journal) -> None:
    """Replace the journal at ``path`` in one rename (a crash leaves the old or the new one)."""
    _replace(Path(path), _text(journal))


def _text(journal: Journal) -> str:
    doc = {"format": FORMAT, "version": VERSION, **dataclasses.asdict(journal)}
    return json.dumps(doc, indent=1) + "\n"


def _replace(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class JournalWriter:
    """Rewrites the journal at ``path`` on a worker thread (see the module docstring).

    :meth:`submit` hands a journal over and returns at once; while a write is under way only
    the newest journal submitted is written next.  :meth:`flush` waits until the newest one
    is on disk, :meth:`close` also ends the thread (started by the first submit, so that
    starting it, which waits for the new thread to run, does not fall inside the stream).
    All three raise the OSError a write met since the last call.  The JSON text is made by
    the caller: the worker holds the GIL for little more than its system calls."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._cond = threading.Condition()
        self._pending: str | None = None  # the newest journal's text, not yet written
        self._busy = False  # the worker is writing
        self._error: OSError | None = None
        self._thread: threading.Thread | None = None
        self._closing = False

    def submit(self, journal: Journal) -> None:
        text = _text(journal)
        with self._cond:
            self._raise()
            self._pending = text
            if self._thread is None:
                self._closing = False
                self._thread = threading.Thread(
                    target=self._run, name="omnipen-journal", daemon=True
                )
                self._thread.start()
            self._cond.notify_all()

    def flush(self) -> None:
        with self._cond:
            while self._pending is not None or self._busy:
                self._cond.wait()
            self._raise()

    def close(self) -> None:
        with self._cond:
            thread, self._thread = self._thread, None
            self._closing = True
            self._cond.notify_all()
        if thread is not None:
            thread.join()  # after writing what was pending
        with self._cond:
            self._raise()

    def _raise(self) -> None:
        error, self._error = self._error, None
        if error is not None:
            raise error

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closing:
                    self._cond.wait()
                text, self._pending = self._pending, None
                if text is None:
                    return
                self._busy = True
            try:
                _replace(self.path, text)
            except OSError as err:
                with self._cond:
                    self._error = err
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()


def read_journal(path: str | Path) -> Journal:
    """The journal at ``path``; PlanError (one line) if it is missing or malformed."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise PlanError(f"{p}: no job journal: nothing to resume (draw without --resume)") from None
    except (OSError, json.JSONDecodeError) as err:
        raise PlanError(f"{p}: unreadable job journal ({err})") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise PlanError(f"{p}: not an omnipen job journal of version {VERSION}")
    fields = {f.name: f.type for f in dataclasses.fields(Journal)}
    try:
        values = {k: doc[k] for k in fields}
    except KeyError as err:
        raise PlanError(f"{p}: job journal lacks {err.args[0]!r}") from None
    return Journal(**values)
