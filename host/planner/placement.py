"""Placing the picture on the paper: pixel (col, row) -> mm (x right, y up).

The picture is scaled uniformly (aspect kept) to the largest size that fits the drawing area
``width_mm`` × ``height_mm`` less ``margin_mm`` on every side, and centred in it.  Pixel
(col, row) covers [col, col + 1] × [row, row + 1] in image units; its centre maps to
``x = x0 + (col + 0.5) s``, ``y = y0 + (rows - row - 0.5) s`` with the origin at the bottom-left
corner of the drawing area.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray


@dataclasses.dataclass(frozen=True)
class Placement:
    """The affine map from image (col, row) to paper (x, y) in mm."""

    scale: float  # mm per pixel
    x0: float
    y0: float
    rows: int

    @classmethod
    def fit(
        cls, shape: tuple[int, int], width_mm: float, height_mm: float, margin_mm: float
    ) -> Placement:
        """Largest centred placement of a (rows, cols) picture inside the margins."""
        rows, cols = shape
        avail_w, avail_h = width_mm - 2 * margin_mm, height_mm - 2 * margin_mm
        s = min(avail_w / cols, avail_h / rows)
        return cls(
            scale=s,
            x0=margin_mm + (avail_w - cols * s) / 2,
            y0=margin_mm + (avail_h - rows * s) / 2,
            rows=rows,
        )

    def to_dict(self) -> dict[str, float | int]:
        """The plan file's ``placement`` object."""
        return {
            "scale_mm_per_px": self.scale,
            "x0_mm": self.x0,
            "y0_mm": self.y0,
            "rows": self.rows,
        }

    def to_mm(self, xy_px: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, 2) image points (x = col, y = row) -> (M, 2) paper points in mm."""
        out = np.empty_like(xy_px, dtype=np.float64)
        out[:, 0] = self.x0 + (xy_px[:, 0] + 0.5) * self.scale
        out[:, 1] = self.y0 + (self.rows - xy_px[:, 1] - 0.5) * self.scale
        return out
