"""The virtual paper: the true pen-tip path while the pen touches it, and its digest.

Samples arrive once per Ts (at each PID tick) from the plant, each with the pen's contact
state.  Consecutive contact samples form a stroke.  :meth:`Ink.digest` is the SHA-256 that
emulated devices report (ARCHITECTURE.md, SIM_REPORT): for each stroke of the current job, in
order, the byte ``b"S"``, the sample count as uint32 little-endian, then each sample as two
int32 little-endian µm values (``floor(mm * 1000 + 0.5)``).  Only positions enter it, never
cycle counts, so the same points executed from rest give the same digest whenever the job
starts.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray


class Ink:
    """Strokes of pen-down samples, grouped by job."""

    def __init__(self) -> None:
        self._done: list[NDArray[np.float64]] = []  # finished strokes, all jobs
        self._open: list[NDArray[np.float64]] = []  # chunks of the stroke being drawn
        # The open stroke's last chunk as rows start..end of a log (add_rows), not yet a view.
        self._run: tuple[NDArray[np.float64], int, int] | None = None
        self._job_first = 0  # index in _done of the current job's first stroke

    def start_job(self) -> None:
        """Strokes from now on belong to a new job."""
        self._close()
        self._job_first = len(self._done)

    def add(self, xy: NDArray[np.float64], contact: bool) -> None:
        """Append consecutive samples ``xy`` (n x 2, mm) that share one contact state."""
        if contact:
            if len(xy):
                self._flush_run()
                self._open.append(np.array(xy, dtype=np.float64))
        else:
            self._close()

    def add_rows(self, log: NDArray[np.float64], start: int, end: int, contact: bool) -> None:
        """Append samples ``log[start:end, :2]`` that share one contact state, without a
        copy: the caller never writes those rows again.  Runs that continue each other in
        one log join into one view."""
        if not contact:
            self._close()
        elif end > start:
            run = self._run
            if run is not None and run[0] is log and run[2] == start:
                self._run = (log, run[1], end)
            else:
                self._flush_run()
                self._run = (log, start, end)

    def _flush_run(self) -> None:
        if self._run is not None:
            log, start, end = self._run
            view = log[start:end, :2]
            view.flags.writeable = False  # a view of the device's path record: read only
            self._open.append(view)
            self._run = None

    def _close(self) -> None:
        self._flush_run()
        if self._open:
            self._done.append(_join(self._open))
            self._open = []

    def strokes(self, *, all_jobs: bool = False) -> list[NDArray[np.float64]]:
        """The strokes (each n x 2, mm) of the current job, or of every job since boot."""
        self._flush_run()
        done = self._done if all_jobs else self._done[self._job_first :]
        return [*done, _join(self._open)] if self._open else list(done)

    def digest(self) -> bytes:
        """SHA-256 of the current job's strokes quantised to 1 µm (format in module doc)."""
        return strokes_digest(self.strokes())

    def length_mm(self) -> float:
        """Total drawn length of the current job's strokes."""
        return float(sum(np.hypot(*np.diff(s, axis=0).T).sum() for s in self.strokes()))


def _join(chunks: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    return chunks[0] if len(chunks) == 1 else np.concatenate(chunks)


def strokes_digest(strokes: Iterable[NDArray[np.float64]]) -> bytes:
    """The ink digest (format in the module docstring) of ``strokes`` (each n x 2, mm)."""
    h = hashlib.sha256()
    for stroke in strokes:
        q = np.floor(stroke * 1000.0 + 0.5).astype("<i4")
        h.update(b"S")
        h.update(np.uint32(len(q)).astype("<u4").tobytes())
        h.update(q.tobytes())
    return h.digest()
