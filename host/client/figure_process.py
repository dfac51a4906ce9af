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

:meth:`FigureProcess.render` falls back to rendering in the calling process for any figure
the child did not write (it died, or raised), so a figure is never silently missing.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import subprocess
import sys
import traceback
from collections.abc import Sequence
from typing import IO, Any

Job = tuple[str, dict[str, Any]]  # (function of host.client.figures, its keyword arguments)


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

    def __init__(self) -> None:
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [sys.executable, "-m", "host.client.figure_process"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )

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


def main(stdin: IO[bytes], stdout: IO[bytes]) -> int:
    """The child: import the figures' libraries, then render the jobs read from ``stdin``."""
    import host.client.figures  # noqa: F401  (matplotlib, while the host is busy)

    data = stdin.read()
    if not data:  # the host ended us without figures
        return 0
    stdout.write(pickle.dumps(_serve(pickle.loads(data))))
    stdout.flush()
    return 0


if __name__ == "__main__":
    code = main(sys.stdin.buffer, sys.stdout.buffer)
    os._exit(code)  # answered and flushed: the host need not wait for matplotlib's teardown
