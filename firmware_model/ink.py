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
        self._job_first = 0  # index in _done of the current job's first stroke

    def start_job(self) -> None:
        """Strokes from now on belong to a new job."""
        self._close()
        self._job_first = len(self._done)

    def add(self, xy: NDArray[np.float64], contact: bool, *, copy: bool = True) -> None:
        """Append consecutive samples ``xy`` (n x 2, mm) that share one contact state
        (``copy=False``: the caller hands over ``xy`` and never writes to it again)."""
        if contact:
            if len(xy):
                self._open.append(np.array(xy, dtype=np.float64, copy=copy or None))
        else:
            self._close()

    def _close(self) -> None:
        if self._open:
            self._done.append(_join(self._open))
            self._open = []

    def strokes(self, *, all_jobs: bool = False) -> list[NDArray[np.float64]]:
        """The strokes (each n x 2, mm) of the current job, or of every job since boot."""
        done = self._done if all_jobs else self._done[self._job_first :]
        return [*done, _join(self._open)] if self._open else list(done)

    def digest(self) -> bytes:
        """SHA-256 of the current job's strokes quantised to 1 µm (format in module doc)."""
        return strokes_digest(self.strokes())

    def length_mm(self) -> float:
        """Total drawn length of the current job's strokes."""
        return float(sum(np.hypot(*np.diff(s, axis=0).T).sum() for s in self.strokes()))


def _join(chunks: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """The chunks one after the other: a view when each continues the previous one in
    the same array (a recording device's log, firmware_model.rowlog), else a copy."""
    first = chunks[0]
    step = first.strides[0]
    end = first.__array_interface__["data"][0] + len(first) * step
    for c in chunks[1:]:
        same = first.base is not None and c.base is first.base and c.strides == first.strides
        if not same or c.__array_interface__["data"][0] != end:
            return np.concatenate(chunks)
        end += len(c) * step
    n = sum(len(c) for c in chunks)
    joined = np.lib.stride_tricks.as_strided(first, (n, first.shape[1]), first.strides)
    joined.flags.writeable = False
    return joined


def strokes_digest(strokes: Iterable[NDArray[np.float64]]) -> bytes:
    """The ink digest (format in the module docstring) of ``strokes`` (each n x 2, mm)."""
    h = hashlib.sha256()
    for stroke in strokes:
        q = np.floor(stroke * 1000.0 + 0.5).astype("<i4")
        h.update(b"S")
        h.update(np.uint32(len(q)).astype("<u4").tobytes())
        h.update(q.tobytes())
    return h.digest()
