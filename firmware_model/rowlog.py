"""A growable float64 table filled in place: the device's record of ticks and 1 ms samples.

Kernels write straight into :meth:`RowLog.reserve`'s view of the free rows and the caller
then :meth:`~RowLog.commit`\\ s them, so a recording run neither copies each kernel call's
output nor concatenates the chunks at the end.  Capacity is cheap (``np.empty`` pages cost
nothing until written), so a generous one avoids regrowth; the table doubles when it fills,
and arrays handed out before that (:meth:`~RowLog.rows`, a reserved view) keep the old
storage, whose filled rows never change again.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class RowLog:
    """Rows of ``width`` float64 columns, appended in place."""

    def __init__(self, width: int, capacity: int = 1024) -> None:
        self._data = np.empty((max(1, capacity), width))
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def reserve(self, n: int) -> NDArray[np.float64]:
        """A writable view of the next ``n`` rows (growing the table if needed); rows
        written there count once :meth:`commit` says so."""
        need = self._n + n
        if need > len(self._data):
            grown = np.empty((max(need, 2 * len(self._data)), self._data.shape[1]))
            grown[: self._n] = self._data[: self._n]
            self._data = grown
        return self._data[self._n : need]

    def commit(self, n: int) -> None:
        """The first ``n`` rows of the last :meth:`reserve` are filled."""
        self._n += n

    def append(self, rows: NDArray[np.float64]) -> None:
        """Copy ``rows`` (k x width) in."""
        self.reserve(len(rows))[:] = rows
        self.commit(len(rows))

    @property
    def data(self) -> NDArray[np.float64]:
        """The whole present storage: rows ``len(self)`` on are free (a reserved view's
        rows are ``data[len(self):]``)."""
        return self._data

    def rows(self) -> NDArray[np.float64]:
        """The filled rows, a read-only view (no copy)."""
        view = self._data[: self._n]
        view.flags.writeable = False
        return view
