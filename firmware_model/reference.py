"""Reference trajectories for the headless simulator: one pen point per Tc tick.

:class:`Reference` is what :func:`firmware_model.sim.simulate` consumes: arrays of pen x, y (mm)
and pen state, one entry per Tc.  :func:`circle` and :func:`square` build the paper's two test
paths (section 6: a circle of radius 50 mm, a square of side 100 mm) at a given pen speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from protocol.errors import ConfigError


@dataclass(frozen=True)
class Reference:
    """Pen points, one per Tc: ``x_mm``, ``y_mm`` (float64) and ``pen_down`` (bool)."""

    x_mm: NDArray[np.float64]
    y_mm: NDArray[np.float64]
    pen_down: NDArray[np.bool_]

    def __post_init__(self) -> None:
        n = len(self.x_mm)
        if n == 0 or len(self.y_mm) != n or len(self.pen_down) != n:
            raise ConfigError("reference: x, y and pen arrays must be non-empty, equal length")
        if not (np.all(np.isfinite(self.x_mm)) and np.all(np.isfinite(self.y_mm))):
            raise ConfigError("reference: coordinates must be finite")

    @classmethod
    def from_xy(cls, xy: ArrayLike, pen_down: ArrayLike | bool = True) -> Reference:
        """From an (n, 2) array of mm; ``pen_down`` per point or one value for all."""
        a = np.asarray(xy, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 2:
            raise ConfigError("reference: xy must have shape (n, 2)")
        pen = np.broadcast_to(np.asarray(pen_down, dtype=bool), (len(a),)).copy()
        return cls(a[:, 0].copy(), a[:, 1].copy(), pen)

    def __len__(self) -> int:
        return len(self.x_mm)

    @property
    def xy(self) -> NDArray[np.float64]:
        """(n, 2) array of points, mm."""
        return np.column_stack([self.x_mm, self.y_mm])


def circle(
    radius_mm: float = 50.0,
    speed_mm_s: float = 50.0,
    tc_s: float = 0.02,
    center: tuple[float, float] = (0.0, 0.0),
) -> Reference:
    """Section 6's circle ``(R cos ωt, R sin ωt)``, one full turn, pen down, closed."""
    if radius_mm <= 0 or speed_mm_s <= 0 or tc_s <= 0:
        raise ConfigError("circle: radius, speed and Tc must be > 0")
    n = max(3, round(2.0 * math.pi * radius_mm / (speed_mm_s * tc_s)))
    a = 2.0 * math.pi * np.arange(n + 1) / n
    return Reference.from_xy(
        np.column_stack([center[0] + radius_mm * np.cos(a), center[1] + radius_mm * np.sin(a)])
    )


def square(
    side_mm: float = 100.0,
    speed_mm_s: float = 50.0,
    tc_s: float = 0.02,
    corner: tuple[float, float] = (0.0, 0.0),
) -> Reference:
    """Section 6's square, counter-clockwise from ``corner``, pen down, closed; every corner
    is a point."""
    if side_mm <= 0 or speed_mm_s <= 0 or tc_s <= 0:
        raise ConfigError("square: side, speed and Tc must be > 0")
    per_side = max(1, round(side_mm / (speed_mm_s * tc_s)))
    unit = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)])
    pts = [
        unit[k] + (unit[k + 1] - unit[k]) * i / per_side for k in range(4) for i in range(per_side)
    ]
    pts.append(unit[4])
    return Reference.from_xy(np.asarray(corner) + side_mm * np.asarray(pts))
