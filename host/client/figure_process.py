"""Render drawn.png and error.png in a child process that imported matplotlib meanwhile.

matplotlib's import and the two figures cost seconds of CPU at the end of a drawing, when the
emulator has stopped and one core is idle.  ``omnipen draw`` therefore starts
``python -m host.client.figure_process`` at its beginning: the child imports matplotlib while
the host plans and draws, then waits for the figures' arguments on stdin (one pickle: a list
of ``(name, kwargs)`` for :func:`~host.client.figures.render_drawn` and
:func:`~host.client.figures.render_error`).  It renders the first in a forked copy of itself
and the rest itself, so the two figures are drawn side by side, and answers with a pickle of
``{name: None or the error text}``.  The pixels are those of rendering in the host process:
the same functions on the same arguments.

With ``--after FILE`` (``omnipen draw`` gives the emulator child's ready file) the child waits
for FILE, or for the host's :meth:`FigureProcess.begin` (it has planned the picture), before
it imports.  The host, the emulator child and this child start at once, and the drawing
waits for the first two (the host's planning, the emulator's start-up): the import takes a
core only once one of them is done (``python tools/profile_draw.py``).  The child also stops
waiting if the host closes stdin, or after :data:`AFTER_TIMEOUT_S`.

:meth:`FigureProcess.render` falls back to rendering in the calling process for any figure
the child did not write (it died, or raised), so a figure is never silently missing.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import subprocess
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

Job = tuple[str, dict[str, Any]]  # (function of host.client.figures, its keyword arguments)

#: Longest wait for ``--after``'s file (the import then starts anyway).
AFTER_TIMEOUT_S = 60.0
#: What :meth:`FigureProcess.begin` writes ahead of the jobs' pickle.
BEGIN = b"b"


def render_here(jobs: Sequence[Job]) -> None:
    """Render ``jobs`` one after the other in this process."""
    from host.client import figures

    for name, kwargs in jobs:
        getattr(figures, name)(**kwargs)


def _render_one(job: Job) -> str | None:
    try:
        render_here([job])
    except Exception:  # reported to the host, which renders it again itself
        return traceback.format_exc()
    return None


def _serve(jobs: Sequence[Job]) -> dict[str, str | None]:
    """Render ``jobs``, the first in a forked child when there is more than one."""
    errors: dict[str, str | None] = {}
    child = os.fork() if len(jobs) > 1 and hasattr(os, "fork") else -1
    if child == 0:
        os._exit(0 if _render_one(jobs[0]) is None else 1)
    rest = jobs if child < 0 else jobs[1:]
    for job in rest:
        errors[job[0]] = _render_one(job)
    if child > 0:
        _, status = os.waitpid(child, 0)
        errors[jobs[0][0]] = None if status == 0 else f"forked renderer exit status {status}"
    return errors


class FigureProcess:
    """The child process (see the module docstring); ``with`` ends it if unused."""

    def __init__(self, after: Path | None = None) -> None:
        """``after``: a file the child waits for before it imports (see the module docstring)."""
        wait = ["--after", str(after)] if after is not None else []
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [sys.executable, "-m", "host.client.figure_process", *wait],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )

    def begin(self) -> None:
        """Let a child started with ``after`` import now (this process's own start-up work,
        which the import would slow down, is done)."""
        if self._proc is not None and self._proc.stdin is not None:
            with contextlib.suppress(OSError):  # a dead child: render() renders here
                self._proc.stdin.write(BEGIN)
                self._proc.stdin.flush()

    def render(self, jobs: Sequence[Job]) -> None:
        """Render ``jobs`` in the child; whatever it did not write is rendered here."""
        proc, self._proc = self._proc, None
        errors: dict[str, str | None] = {}
        if proc is not None:
            try:
                out, _ = proc.communicate(pickle.dumps(list(jobs)))
                if proc.returncode == 0:
                    errors = pickle.loads(out)
            except (OSError, pickle.UnpicklingError, EOFError):
                errors = {}
        missing = [job for job in jobs if job[0] not in errors or errors[job[0]] is not None]
        if missing:
            render_here(missing)

    def close(self) -> None:
        """End the child without rendering (stdin closed: it exits)."""
        proc, self._proc = self._proc, None
        if proc is not None:
            with contextlib.suppress(OSError, subprocess.TimeoutExpired):
                proc.communicate(b"", timeout=10)
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def wait_for(path: Path, stdin: IO[bytes], timeout_s: float = AFTER_TIMEOUT_S) -> None:
    """Return once ``path`` exists, ``stdin`` has data (:data:`BEGIN`) or is closed, or after
    ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not path.exists() and time.monotonic() < end:
        if select.select([stdin], [], [], 0.01)[0]:
            return


def main(stdin: IO[bytes], stdout: IO[bytes], after: Path | None = None) -> int:
    """The child: import the figures' libraries (once ``after`` exists, if given), then
    render the jobs read from ``stdin``."""
    if after is not None:
        wait_for(after, stdin)
    import host.client.figures  # noqa: F401  (matplotlib, while the host is busy)

    data = stdin.read().removeprefix(BEGIN)
    if not data:  # the host ended us without figures
        return 0
    stdout.write(pickle.dumps(_serve(pickle.loads(data))))
    stdout.flush()
    return 0


if __name__ == "__main__":
    after = Path(sys.argv[2]) if sys.argv[1:2] == ["--after"] else None
    code = main(sys.stdin.buffer, sys.stdout.buffer, after)
    os._exit(code)  # answered and flushed: the host need not wait for matplotlib's teardown
