"""Accuracy measures of a simulated drawing against its reference.

* :func:`drawn_polyline`: the segments the reference asks to draw (point i-1 to point i when
  point i is pen-down), densified.
* :func:`path_deviation`: the largest distance from any pen-down sample of the true 1 ms path
  to those segments (how far the ink strays from where it should be, whatever the timing).
* :func:`two_sided`: that distance (ink → plan) and the reverse one (plan → ink: how far a
  part of the plan is from any ink, so skipped or shortened strokes count); the larger of the
  two is the Hausdorff distance between ink and plan, what ``max_error_mm`` reports.

These are geometric measures, unlike the paper's e(k) (the true pen at tick k against the
point commanded at tick k - 1), which :mod:`firmware_model.sim` keeps beside them.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

#: Spacing the ink is densified to for plan → ink distances (bias at most half of it).
INK_SPACING_MM = 0.005


def drawn_polyline(
    xy: NDArray[np.float64], pen_down: NDArray[np.bool_], spacing_mm: float = 0.002
) -> NDArray[np.float64]:
    """Points every ``spacing_mm`` along the reference's pen-down segments (and lone points):
    n + 1 points from point i - 1 to each pen-down point i, n = max(1, ceil(length / spacing)),
    after point 0 alone if it is pen-down."""
    down = np.flatnonzero(pen_down)
    lone = xy[:1] if len(down) and down[0] == 0 else xy[:0]
    ends = down[down > 0]
    if not len(ends):
        return lone.copy() if len(lone) else np.zeros((0, 2))
    a = xy[ends - 1]
    ab = xy[ends] - a
    n = _divisions(ab, spacing_mm)
    return np.concatenate([lone, _along(a, ab, n + 1, n)])


def _divisions(seg: NDArray[np.float64], spacing_mm: float) -> NDArray[np.int64]:
    """max(1, ceil(length / spacing_mm)) per segment vector of ``seg`` ((m, 2))."""
    return np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / spacing_mm).astype(np.int64))


def _along(
    start: NDArray[np.float64],
    seg: NDArray[np.float64],
    counts: NDArray[np.int64],
    n: NDArray[np.int64],
) -> NDArray[np.float64]:
    """``start[k] + seg[k] * (j / n[k])`` for j = 0 .. counts[k] - 1, item after item."""
    j = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    out = np.repeat(seg, counts, axis=0) * (j / np.repeat(n, counts))[:, None]
    out += np.repeat(start, counts, axis=0)
    return out


def path_deviation(
    path_xy: NDArray[np.float64],
    contact: NDArray[np.bool_],
    ref_xy: NDArray[np.float64],
    ref_pen: NDArray[np.bool_],
) -> float:
    """Max distance (mm) from the pen-down path samples to the reference's drawn segments."""
    ink = path_xy[contact]
    target = drawn_polyline(ref_xy, ref_pen)
    if len(ink) == 0 or len(target) == 0:
        return 0.0
    dist, _ = cKDTree(target).query(ink)
    return float(dist.max())


def densify(strokes: list[NDArray[np.float64]], spacing_mm: float) -> NDArray[np.float64]:
    """Points every ``spacing_mm`` (or closer) along each polyline of ``strokes``."""
    parts: list[NDArray[np.float64]] = []
    for s in strokes:
        if len(s) < 2:
            parts.append(np.asarray(s, np.float64).reshape(-1, 2))
            continue
        seg = np.diff(s, axis=0)
        n = _divisions(seg, spacing_mm)
        parts.append(np.vstack([_along(s[:-1], seg, n, n), s[-1:]]))
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def contact_strokes(
    path_xy: NDArray[np.float64], contact: NDArray[np.bool_]
) -> list[NDArray[np.float64]]:
    """The runs of consecutive pen-down samples of a sampled path, as strokes."""
    idx = np.flatnonzero(contact)
    if not len(idx):
        return []
    cuts = np.flatnonzero(np.diff(idx) > 1) + 1
    return [path_xy[run] for run in np.split(idx, cuts)]


def two_sided(
    ink: list[NDArray[np.float64]], ref_xy: NDArray[np.float64], ref_pen: NDArray[np.bool_]
) -> tuple[float, float]:
    """``(ink_to_plan_mm, plan_to_ink_mm)``: the two directed distances between the ink
    strokes and the reference's drawn segments (0, 0 if either is empty)."""
    target = drawn_polyline(ref_xy, ref_pen)
    dense = densify(ink, INK_SPACING_MM)
    if len(dense) == 0 or len(target) == 0:
        return 0.0, 0.0
    # The k-d tree queries let go of the GIL: the two directions run side by side.
    with ThreadPoolExecutor(1) as pool:
        back = pool.submit(directed_max, target, dense)
        return directed_max(dense, target), back.result()


def _runs(pts: NDArray[np.float64], step: int) -> tuple[NDArray[np.bool_], NDArray[np.intp]]:
    """Cut ``pts`` into runs of at most ``step`` consecutive, closely spaced points:
    (is the first point of a run, index of its run's first point) per point."""
    n = len(pts)
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    near = 10.0 * float(np.median(gaps)) if len(gaps) else 0.0
    starts = np.arange(n) % step == 0
    starts[1:] |= gaps > near
    first = np.maximum.accumulate(np.where(starts, np.arange(n), 0))
    return starts, first


def directed_max(
    src: NDArray[np.float64], dst: NDArray[np.float64], step: int = 64, src_step: int = 16
) -> float:
    """``max over src of the distance to the nearest point of dst`` (both non-empty), exactly
    ``cKDTree(dst).query(src)[0].max()``, without querying every point against all of ``dst``.

    Densely sampled curves far apart make each full query slow (every sample within the
    nearest distance is a candidate).  So both are cut into runs of closely spaced points
    (:func:`_runs`).  A query against ``dst``'s runs' first points gives an upper bound ``U``
    per point (``U - slack`` a lower bound, ``slack``: the farthest any point of ``dst`` lies
    from its run's first point).  The full query of the few ``src`` run heads with the
    largest ``U`` gives a lower bound ``low`` of the maximum; a ``src`` run whose head has
    ``U + radius < low`` (``radius``: the run's farthest point from its head) cannot hold
    it, nor can a point of the other runs with ``U < low``.  The rest get the full query,
    against a tree of the runs of ``dst`` near them (:func:`_nearest`).
    """
    starts, first = _runs(dst, step)
    slack = float(np.hypot(*(dst - dst[first]).T).max())
    coarse = cKDTree(dst[starts])
    heads, head_of = _runs(src, src_step)
    run = np.cumsum(heads) - 1  # run number of each point of src
    radius = np.zeros(int(heads.sum()))
    np.maximum.at(radius, run, np.hypot(*(src - src[head_of]).T))
    upper_head, _ = coarse.query(src[heads])
    likely = src[heads][np.argsort(upper_head)[-4:]]
    low = max(_nearest(likely, dst, starts, coarse, slack).max(), upper_head.max() - slack)
    margin = 1e-9 * (1.0 + low)  # for the distances' rounding
    cand = src[(upper_head + radius >= low - margin)[run]]
    upper, _ = coarse.query(cand)
    cand = cand[upper >= low - margin]
    return float(_nearest(cand, dst, starts, coarse, slack).max())


def _nearest(
    pts: NDArray[np.float64],
    dst: NDArray[np.float64],
    starts: NDArray[np.bool_],
    coarse: cKDTree,
    slack: float,
) -> NDArray[np.float64]:
    """``cKDTree(dst).query(pts)[0]``, from a tree of only the runs of ``dst`` (see
    :func:`directed_max`) that can hold a nearest point: those whose first point lies within
    ``U + slack`` of a point of ``pts`` (``U``: its distance to the nearest first point)."""
    upper, _ = coarse.query(pts)
    reach = upper * (1 + 1e-9) + slack + 1e-9
    near = np.unique(np.concatenate(coarse.query_ball_point(pts, reach)).astype(np.intp))
    dist, _ = cKDTree(dst[np.isin(np.cumsum(starts) - 1, near)]).query(pts)
    return np.asarray(dist)
