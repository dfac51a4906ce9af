"""The live progress bar of a drawing: points executed, mm of ink drawn, ETA, retransmits.

A thin layer over tqdm that counts executed trajectory points (the device's ACKed index, so the
bar shows what the robot has done, not what was sent) and maps them to ink length with the
plan's cumulative pen-down length.
"""

from __future__ import annotations

from typing import IO

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm


def cumulative_ink_mm(xy: NDArray[np.float64], pen: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``out[i]`` = pen-down length (mm) of the plan up to and including point ``i``."""
    xy = np.asarray(xy, np.float64)
    pen = np.asarray(pen, bool)
    if len(xy) == 0:
        return np.zeros(0)
    step = np.hypot(*np.diff(xy, axis=0).T) * (pen[1:] & pen[:-1])
    return np.concatenate(([0.0], np.cumsum(step)))


class Progress:
    """tqdm bar over ``total`` points; call :meth:`update` with the device's executed count."""

    def __init__(
        self,
        ink_mm: NDArray[np.float64],
        *,
        enabled: bool = True,
        file: IO[str] | None = None,
        initial: int = 0,
    ) -> None:
        self._ink = ink_mm
        self._total_ink = float(ink_mm[-1]) if len(ink_mm) else 0.0
        self._bar = tqdm(
            total=len(ink_mm),
            initial=initial,
            unit="pt",
            desc="drawing",
            disable=not enabled,
            file=file,
            dynamic_ncols=True,
            smoothing=0.1,
            mininterval=0.2,
        )
        self._done = initial
        self._shown: tuple[int, int, str] = (-1, -1, "")

    def update(self, executed: int, retransmits: int, *, note: str = "") -> None:
        """Move the bar to ``executed`` points (monotone) and refresh the postfix.

        A changed ``note`` (e.g. the device's PAUSED state) redraws the bar at once, since a
        paused bar gets no count updates that would redraw it."""
        executed = min(max(executed, self._done), len(self._ink))
        if executed > self._done:
            self._bar.update(executed - self._done)
            self._done = executed
        if (executed, retransmits, note) != self._shown:
            mm = float(self._ink[executed - 1]) if executed else 0.0
            post = f"{mm:.0f}/{self._total_ink:.0f} mm, rtx {retransmits}"
            self._bar.set_postfix_str(f"{post}, {note}" if note else post, refresh=False)
            if note != self._shown[2]:
                self._bar.refresh()
            self._shown = (executed, retransmits, note)

    @property
    def executed(self) -> int:
        """Points the bar has counted so far."""
        return self._done

    def write(self, message: str) -> None:
        """Print a line above the bar (reconnects, warnings)."""
        self._bar.write(message)

    def close(self) -> None:
        self._bar.close()
