"""Single key presses from the terminal while drawing (space/p pause and resume, q stops).

:class:`Keyboard` puts a terminal stdin into cbreak mode (keys arrive one by one, unechoed;
Ctrl-C still raises SIGINT) for the duration of a ``with`` block and restores it after;
:meth:`Keyboard.keys` returns what was typed since the last call without blocking.  When stdin
is not a terminal (a pipe, a file, a test harness) it does nothing and ``active`` is False.
"""

from __future__ import annotations

import os
import select
import sys
from types import TracebackType
from typing import IO, Any


class Keyboard:
    """Non-blocking key presses from ``stream`` if it is a terminal (see the module doc)."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        self._stream = stream if stream is not None else sys.stdin
        self._fd: int | None = None
        self._saved: list[Any] | None = None

    @property
    def active(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> Keyboard:
        try:
            fd = self._stream.fileno()
        except (AttributeError, OSError, ValueError):
            return self
        if not os.isatty(fd):
            return self
        import termios
        import tty

        try:
            self._saved = termios.tcgetattr(fd)
            tty.setcbreak(fd)
        except termios.error:
            return self
        self._fd = fd
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._fd is not None and self._saved is not None:
            import termios

            termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
        self._fd = None

    def keys(self) -> str:
        """The keys typed since the last call ('' if none, or if not a terminal)."""
        if self._fd is None:
            return ""
        out = b""
        while select.select([self._fd], [], [], 0)[0]:
            chunk = os.read(self._fd, 64)
            if not chunk:
                break
            out += chunk
        return out.decode("utf-8", "replace")
