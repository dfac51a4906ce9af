"""The paper's picture-curve search (section 5): edge pixels -> ordered pixel curves.

Neighbours of a pixel are named on the paper's 3×3 window::

    P8 P1 P5
    P4  p P2
    P7 P3 P6

4-connect = number of edge pixels among P1..P4, 8-connect = among P1..P8, always counted on
the pixels still present (not yet removed or assigned to a curve).

* Phase 1 (classified on the Canny map, removed together): salt points (8-connect = 0) and
  branch points (4-connect > 2).
* Phase 2: raster scan for start points (4-connect = 1, or 4-connect = 0 and 8-connect = 1);
  from each, walk to the first present neighbour in the order P1, P2, ..., P8 (mid-points),
  removing each pixel as it is taken, until a pixel has 8-connect = 0 (end point).  Scans repeat
  until one finds no start point.
* Phase 3: one raster scan over what is left: salt points (8-connect = 0) are removed, a point
  with 8-connect >= 2 starts a loop walk (same P1..P8 rule).  A loop walk can leave new start
  points behind; every earlier pixel has been consumed, so they are met later in the same scan
  and walked by the phase-2 rule.

A curve of >= 4 pixels whose last pixel is 8-adjacent to its first went round a loop and is
marked closed (from either phase: a loop's corner pixel often meets the start-point rule).

Every pixel is taken at most once, so no pixel belongs to two curves, and
``edge_pixels = salt1 + branch1 + salt3 + sum(curve lengths)``.  Every curve has >= 2 pixels.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
from numba import njit
from numpy.typing import NDArray

_K4 = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.float32)
_K8 = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], np.float32)


@dataclasses.dataclass(frozen=True)
class CurveSearch:
    """Result of the three phases: pixel curves in traced order plus per-rule counts."""

    shape: tuple[int, int]  # (rows, cols) of the edge map
    rows: NDArray[np.int32]  # pixel rows of all curves, concatenated in traced order
    cols: NDArray[np.int32]
    offsets: NDArray[np.int64]  # curve i is pixels offsets[i]:offsets[i+1]
    closed: NDArray[np.bool_]  # the walk ended next to its first pixel (>= 4 pixels)
    phase: NDArray[np.int8]  # 2 = walked from a start point, 3 = from a loop point
    edge_pixels: int
    salt_phase1: int
    branch_phase1: int
    salt_phase3: int

    @property
    def count(self) -> int:
        """Number of curves."""
        return len(self.offsets) - 1

    def curve(self, i: int) -> NDArray[np.int32]:
        """Curve ``i`` as an (N, 2) array of (row, col), in traced order."""
        a, b = self.offsets[i], self.offsets[i + 1]
        return np.stack([self.rows[a:b], self.cols[a:b]], axis=1)

    def label_image(self) -> NDArray[np.int32]:
        """(rows, cols) image: 0 = no curve, i + 1 = pixel of curve i."""
        out = np.zeros(self.shape, np.int32)
        ids = np.repeat(np.arange(1, self.count + 1, dtype=np.int32), np.diff(self.offsets))
        out[self.rows, self.cols] = ids
        return out


def phase1_masks(edges: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Salt (8-connect = 0) and branch (4-connect > 2) pixels of an edge map."""
    e = edges.astype(np.uint8)
    c4 = cv2.filter2D(e, -1, _K4, borderType=cv2.BORDER_CONSTANT)
    c8 = cv2.filter2D(e, -1, _K8, borderType=cv2.BORDER_CONSTANT)
    return edges & (c8 == 0), edges & (c4 > 2)


def search_curves(edges: NDArray[np.bool_]) -> CurveSearch:
    """Run phases 1-3 on a boolean edge map."""
    if edges.ndim != 2:
        raise ValueError(f"edge map must be 2-D, got shape {edges.shape}")
    h, w = edges.shape
    salt, branch = phase1_masks(edges)
    kept = edges & ~salt & ~branch
    img = np.zeros((h + 2, w + 2), np.uint8)
    img[1:-1, 1:-1] = kept
    order, starts, closed, phase, salt3 = _phases23(img.ravel(), w + 2)
    rows = (order // (w + 2) - 1).astype(np.int32)
    cols = (order % (w + 2) - 1).astype(np.int32)
    return CurveSearch(
        shape=(h, w),
        rows=rows,
        cols=cols,
        offsets=starts,
        closed=closed,
        phase=phase,
        edge_pixels=int(edges.sum()),
        salt_phase1=int(salt.sum()),
        branch_phase1=int(branch.sum()),
        salt_phase3=int(salt3),
    )


@njit(cache=True)
def _neighbours(stride: int) -> NDArray[np.int64]:
    # flat offsets of P1..P8 (see the module docstring)
    return np.array(
        [-stride, 1, stride, -1, -stride + 1, stride + 1, stride - 1, -stride - 1], np.int64
    )


@njit(cache=True)
def _counts(img: NDArray[np.uint8], p: int, nb: NDArray[np.int64]) -> tuple[int, int]:
    c4 = 0
    for k in range(4):
        c4 += img[p + nb[k]]
    c8 = c4
    for k in range(4, 8):
        c8 += img[p + nb[k]]
    return c4, c8


@njit(cache=True)
def _walk(
    img: NDArray[np.uint8], p: int, nb: NDArray[np.int64], out: NDArray[np.int64], n: int
) -> int:
    """Take pixels from ``p`` by the P1..P8 rule until an end point; returns the new fill."""
    img[p] = 0
    out[n] = p
    n += 1
    while True:
        nxt = -1
        for k in range(8):
            q = p + nb[k]
            if img[q]:
                nxt = q
                break
        if nxt < 0:  # end point: 8-connect = 0
            return n
        img[nxt] = 0
        out[n] = nxt
        n += 1
        p = nxt


@njit(cache=True)
def _phases23(
    img: NDArray[np.uint8], stride: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_], NDArray[np.int8], int]:
    nb = _neighbours(stride)
    pixels = np.flatnonzero(img)
    out = np.empty(len(pixels), np.int64)
    starts = np.empty(len(pixels) + 1, np.int64)
    closed = np.zeros(len(pixels), np.bool_)
    phase = np.zeros(len(pixels), np.int8)
    n = 0
    c = 0
    starts[0] = 0
    # phase 2: repeat raster scans while start points are found
    found = True
    while found:
        found = False
        for i in range(len(pixels)):
            p = int(pixels[i])
            if img[p]:
                c4, c8 = _counts(img, p, nb)
                if c4 == 1 or (c4 == 0 and c8 == 1):
                    n = _walk(img, p, nb, out, n)
                    phase[c] = 2
                    c += 1
                    starts[c] = n
                    found = True
    # phase 3: salt points and loops; start points uncovered by a loop walk lie ahead
    salt3 = 0
    for i in range(len(pixels)):
        p = int(pixels[i])
        if img[p]:
            c4, c8 = _counts(img, p, nb)
            if c8 == 0:
                img[p] = 0
                salt3 += 1
                continue
            is_start = c4 == 1 or (c4 == 0 and c8 == 1)
            n = _walk(img, p, nb, out, n)
            phase[c] = 2 if is_start else 3
            c += 1
            starts[c] = n
    for i in range(c):  # closed: the walk came back next to where it began
        if starts[i + 1] - starts[i] >= 4:
            d = out[starts[i + 1] - 1] - out[starts[i]]
            for k in range(8):
                if d == nb[k]:
                    closed[i] = True
    return out[:n], starts[: c + 1].copy(), closed[:c].copy(), phase[:c].copy(), salt3
