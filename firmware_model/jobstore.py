"""Jitted bookkeeping of TRAJECTORY_BATCH points on their way into the device's job store.

:meth:`firmware_model.device.DeviceCore.push_points` takes a batch as an int64 array
``raw[i] = (x_um, y_um, pen)``; these kernels do in one pass each what a chain of numpy
operations did (bounds, conversion to POS, clipping, the mm copy), with the same arithmetic:
the values stored are bit-identical.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def xy_bounds(raw: NDArray[np.int64]) -> tuple[int, int]:
    """The smallest and largest coordinate (x or y) of the batch (``len(raw) > 0``)."""
    lo = hi = raw[0, 0]
    for i in range(raw.shape[0]):
        for j in range(2):
            lo = min(lo, raw[i, j])
            hi = max(hi, raw[i, j])
    return lo, hi


@njit(cache=True)
def store_points(
    raw: NDArray[np.int64],
    job: NDArray[np.int64],
    job_mm: NDArray[np.float64],
    dst: int,
    src: int,
    taken: int,
    frac: int,
    pos_min: int,
    pos_max: int,
    fixed: bool,
    clip: bool,
) -> None:
    """Points ``raw[src : src + taken]`` into ``job[dst:]`` (POS for the fixed model, µm for
    the reference; pen 0/1; clipped to ``[pos_min, pos_max]`` if ``clip``) and into
    ``job_mm[dst:]`` (mm).  Coordinates must be small enough for the shift by ``frac``."""
    for i in range(taken):
        for j in range(2):
            v = raw[src + i, j]
            job_mm[dst + i, j] = v / 1e3
            if fixed:
                p = v << frac
                job[dst + i, j] = min(pos_max, max(pos_min, p)) if clip else p
            else:
                job[dst + i, j] = v
        job[dst + i, 2] = 1 if raw[src + i, 2] != 0 else 0
