"""Curve ordering: which curve to draw next, and from which end, to shorten pen-up travel.

An order is a sequence of curve indices with a reversed flag each; the pen starts at
``origin``, travels (pen up, straight) to the entry end of the first curve, draws it, travels
from its exit end to the next curve's entry end, and so on.  The pen-up travel is
``|origin - a_0| + sum |b_k - a_(k+1)|`` (a = entry point, b = exit point).

* :func:`greedy_order` is the paper's nearest-neighbour rule: the next curve is the one with an
  end point closest to where the pen is, entered at that end (KD-tree queries).
* :func:`improve_order` starts from an order and applies improving 2-opt moves (reverse a run
  of curves, flipping each) and Or-opt moves (move a run of 1-3 curves elsewhere, either way
  round), with candidates from each end point's nearest end points, until none improves.  A
  closed curve may be drawn from any of its pixels: after each local search every closed
  curve's seam (first pixel) moves to the pixel nearest to its neighbours in the order, and the
  local search runs again, until nothing improves.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.spatial import cKDTree

_NEIGHBOURS = 10
_GREEDY_NEIGHBOURS = 16
_MAX_ROUNDS = 200
_SEAM_ROUNDS = 4  # local search + seam passes; later passes gain < 0.1 % on test pictures


@dataclasses.dataclass(frozen=True)
class Order:
    """Curves in drawing order; ``reversed[k]`` means curve ``curves[k]`` is drawn end->start."""

    curves: NDArray[np.int64]
    reversed: NDArray[np.bool_]
    seams: Mapping[int, int] = dataclasses.field(default_factory=dict)  # closed curve -> pixel


def travel_length(
    order: Order,
    starts: NDArray[np.float64],
    ends: NDArray[np.float64],
    origin: NDArray[np.float64],
    *,
    chebyshev: bool = False,
) -> float:
    """Pen-up travel of ``order`` (same unit as the points); with ``chebyshev`` the sum of
    max(|dx|, |dy|) over the hops (see :func:`improve_order`)."""
    if len(order.curves) == 0:
        return 0.0
    entry = np.where(order.reversed[:, None], ends[order.curves], starts[order.curves])
    exit_ = np.where(order.reversed[:, None], starts[order.curves], ends[order.curves])
    hops = np.vstack([np.asarray(origin, np.float64)[None, :], exit_[:-1]]) - entry
    return float(_hop(hops, chebyshev).sum())


def greedy_order(
    starts: NDArray[np.float64], ends: NDArray[np.float64], origin: NDArray[np.float64]
) -> Order:
    """The paper's greedy nearest-neighbour order from ``origin``.

    Each end point's nearest end points come from one KD-tree query; the walk takes the
    first unused one in that distance-sorted list (that is the nearest unused end point) and
    scans all end points only when the whole list is used up.
    """
    count = len(starts)
    if count == 0:
        return Order(np.zeros(0, np.int64), np.zeros(0, np.bool_))
    points = np.vstack([starts, ends]).astype(np.float64)  # end point e is of curve e % count
    k = min(_GREEDY_NEIGHBOURS, 2 * count)
    tree = cKDTree(points)
    _, nbr = tree.query(points, k)
    _, onb = tree.query(np.asarray(origin, np.float64), k)
    nbr = np.asarray(nbr, np.int64).reshape(2 * count, k)
    onb = np.atleast_1d(np.asarray(onb, np.int64))
    curves, rev = _greedy(points, np.asarray(origin, np.float64), nbr, onb)
    return Order(curves, rev)


@njit(cache=True)
def _greedy(
    points: NDArray[np.float64],
    origin: NDArray[np.float64],
    nbr: NDArray[np.int64],
    onb: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    count = len(points) // 2
    used = np.zeros(count, np.bool_)
    curves = np.empty(count, np.int64)
    rev = np.zeros(count, np.bool_)
    here = -1  # -1: the origin
    for step in range(count):
        lst = onb if here < 0 else nbr[here]
        pick = -1
        for q in lst:
            if not used[q % count]:
                pick = q
                break
        if pick < 0:  # every listed end point is used: exhaustive nearest search
            px = origin[0] if here < 0 else points[here, 0]
            py = origin[1] if here < 0 else points[here, 1]
            best = np.inf
            for q in range(2 * count):
                if not used[q % count]:
                    d = (points[q, 0] - px) ** 2 + (points[q, 1] - py) ** 2
                    if d < best:
                        best, pick = d, q
        c = pick % count
        used[c] = True
        curves[step] = c
        rev[step] = pick >= count
        here = c if rev[step] else c + count  # the exit end point
    return curves, rev


def improve_order(
    order: Order,
    starts: NDArray[np.float64],
    ends: NDArray[np.float64],
    origin: NDArray[np.float64],
    loops: Mapping[int, NDArray[np.float64]] | None = None,
    *,
    neighbours: int = _NEIGHBOURS,
    max_rounds: int = _MAX_ROUNDS,
    chebyshev: bool = False,
) -> tuple[Order, NDArray[np.float64], NDArray[np.float64]]:
    """``order`` improved by 2-opt, Or-opt and (for ``loops``) seam moves.

    ``loops`` maps a closed curve to its pixels in drawing order (without the repeated first
    pixel).  Returns the new order and the start/end points it implies (a closed curve's start
    and end become its seam pixel); its travel is never longer than ``order``'s.  With
    ``chebyshev`` a hop costs max(|dx|, |dy|) instead of its length: the time of a pen-up move
    whose speed is capped per axis (d_max per Tc), as in ``fast`` sampling.
    """
    starts = np.array(starts, np.float64)
    ends = np.array(ends, np.float64)
    origin = np.asarray(origin, np.float64)
    loops = loops or {}
    seams = dict(order.seams)
    current = order
    for _ in range(_SEAM_ROUNDS):
        current = _local_search(current, starts, ends, origin, neighbours, max_rounds, chebyshev)
        if not _move_seams(current, starts, ends, origin, loops, seams, chebyshev):
            break
    else:
        current = _local_search(current, starts, ends, origin, neighbours, max_rounds, chebyshev)
    return Order(current.curves, current.reversed, seams), starts, ends


def _move_seams(
    order: Order,
    starts: NDArray[np.float64],
    ends: NDArray[np.float64],
    origin: NDArray[np.float64],
    loops: Mapping[int, NDArray[np.float64]],
    seams: dict[int, int],
    chebyshev: bool,
) -> bool:
    """Move every closed curve's seam to its best pixel in place; True if travel fell."""
    changed = False
    count = len(order.curves)
    for k in range(count):
        c = int(order.curves[k])
        pts = loops.get(c)
        if pts is None:
            continue
        prev = origin if k == 0 else _exit_point(order, starts, ends, k - 1)
        cost = _hop(pts - prev, chebyshev)
        if k + 1 < count:
            cost = cost + _hop(pts - _entry_point(order, starts, ends, k + 1), chebyshev)
        best = int(np.argmin(cost))
        now = seams.get(c, 0)
        if cost[best] < cost[now] - 1e-9:
            seams[c] = best
            starts[c] = ends[c] = pts[best]
            changed = True
    return changed


def _hop(delta: NDArray[np.float64], chebyshev: bool) -> NDArray[np.float64]:
    """Cost of hops ``delta`` (K, 2): their length, or with ``chebyshev`` max(|dx|, |dy|)."""
    if chebyshev:
        return np.asarray(np.abs(delta).max(axis=1))
    return np.asarray(np.hypot(delta[:, 0], delta[:, 1]))


def _entry_point(
    order: Order, starts: NDArray[np.float64], ends: NDArray[np.float64], k: int
) -> NDArray[np.float64]:
    c = order.curves[k]
    return ends[c] if order.reversed[k] else starts[c]


def _exit_point(
    order: Order, starts: NDArray[np.float64], ends: NDArray[np.float64], k: int
) -> NDArray[np.float64]:
    c = order.curves[k]
    return starts[c] if order.reversed[k] else ends[c]


def _local_search(
    order: Order,
    starts: NDArray[np.float64],
    ends: NDArray[np.float64],
    origin: NDArray[np.float64],
    neighbours: int,
    max_rounds: int,
    chebyshev: bool = False,
) -> Order:
    """2-opt and Or-opt moves until none improves (seams unchanged)."""
    count = len(order.curves)
    if count < 2:
        return order
    points = np.vstack([starts, ends])
    k = min(neighbours + 1, 2 * count)
    tree = cKDTree(points)
    norm = np.inf if chebyshev else 2.0
    _, nbr = tree.query(points, k, p=norm)
    _, onb = tree.query(origin, k, p=norm)
    seq, rev = _improve(
        order.curves.astype(np.int64).copy(),
        order.reversed.astype(np.bool_).copy(),
        points,
        origin,
        np.ascontiguousarray(nbr, np.int64),
        np.atleast_1d(onb).astype(np.int64),
        max_rounds,
        chebyshev,
    )
    return Order(seq, rev, order.seams)


@njit(cache=True)
def _dist(pts: NDArray[np.float64], a: int, b: int, cheb: bool) -> float:
    dx = pts[a, 0] - pts[b, 0]
    dy = pts[a, 1] - pts[b, 1]
    if cheb:
        return max(abs(dx), abs(dy))
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _improve(
    seq: NDArray[np.int64],
    rev: NDArray[np.bool_],
    points: NDArray[np.float64],
    origin: NDArray[np.float64],
    nbr: NDArray[np.int64],
    onb: NDArray[np.int64],
    max_rounds: int,
    cheb: bool,
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    count = len(seq)
    # node ids: end point e (curve e % count, end if e >= count); node 2*count is the origin
    pts = np.empty((2 * count + 1, 2))
    pts[: 2 * count] = points
    pts[2 * count] = origin
    org = 2 * count
    pos = np.empty(count, np.int64)
    for p in range(count):
        pos[seq[p]] = p
    eps = 1e-9
    for _ in range(max_rounds):
        improved = False
        # ---- 2-opt: reverse positions i+1..j; new hops b_i->b_j and a_(i+1)->a_(j+1)
        for p in range(-1, count):
            for role in range(2):  # 0: neighbours of exit b_p, 1: of entry a_(p+1)
                if role == 0:
                    here = org if p < 0 else _exit(seq, rev, p, count)
                    lst = onb if p < 0 else nbr[here]
                else:
                    if p + 1 >= count:
                        continue
                    here = _entry(seq, rev, p + 1, count)
                    lst = nbr[here]
                for q in lst:
                    c = q % count
                    pq = pos[c]
                    q_is_entry = (q >= count) == rev[pq]
                    if role == 0 and not q_is_entry:
                        i, j = min(p, pq), max(p, pq)
                    elif role == 1 and q_is_entry:
                        i, j = min(p + 1, pq) - 1, max(p + 1, pq) - 1
                    else:
                        continue
                    if j <= i + 0 or i < -1:
                        continue
                    bi = org if i < 0 else _exit(seq, rev, i, count)
                    ai1 = _entry(seq, rev, i + 1, count)
                    bj = _exit(seq, rev, j, count)
                    delta = _dist(pts, bi, bj, cheb) - _dist(pts, bi, ai1, cheb)
                    if j + 1 < count:
                        aj1 = _entry(seq, rev, j + 1, count)
                        delta += _dist(pts, ai1, aj1, cheb) - _dist(pts, bj, aj1, cheb)
                    if delta < -eps:
                        _reverse(seq, rev, pos, i + 1, j)
                        improved = True
                        break
        # ---- Or-opt: move run s..e (1-3 curves) between positions p and p+1
        for s in range(count):
            for length in range(1, 4):
                e = s + length - 1
                if e >= count:
                    break
                moved = False
                for role in range(2):  # 0: neighbours of a_s, 1: of b_e
                    here = _entry(seq, rev, s, count) if role == 0 else _exit(seq, rev, e, count)
                    for q in nbr[here]:
                        c = q % count
                        pq = pos[c]
                        if s <= pq <= e:
                            continue
                        q_is_entry = (q >= count) == rev[pq]
                        # (role, q kind) -> insertion point p and orientation
                        if role == 0 and not q_is_entry:
                            p, flip = pq, False  # b_p -> a_s
                        elif role == 0 and q_is_entry:
                            p, flip = pq - 1, True  # a_s -> a_(p+1) after flipping
                        elif role == 1 and q_is_entry:
                            p, flip = pq - 1, False  # b_e -> a_(p+1)
                        else:
                            p, flip = pq, True  # b_p -> b_e after flipping
                        if s - 1 <= p <= e:
                            continue
                        delta = _or_delta(seq, rev, pts, org, count, s, e, p, flip, cheb)
                        if delta < -eps:
                            _move(seq, rev, pos, s, e, p, flip)
                            improved = moved = True
                            break
                    if moved:
                        break
                if moved:
                    break
        if not improved:
            break
    return seq, rev


@njit(cache=True)
def _entry(seq: NDArray[np.int64], rev: NDArray[np.bool_], p: int, count: int) -> int:
    return int(seq[p] + count) if rev[p] else int(seq[p])


@njit(cache=True)
def _exit(seq: NDArray[np.int64], rev: NDArray[np.bool_], p: int, count: int) -> int:
    return int(seq[p]) if rev[p] else int(seq[p] + count)


@njit(cache=True)
def _or_delta(
    seq: NDArray[np.int64],
    rev: NDArray[np.bool_],
    pts: NDArray[np.float64],
    org: int,
    count: int,
    s: int,
    e: int,
    p: int,
    flip: bool,
    cheb: bool,
) -> float:
    a_s = _entry(seq, rev, s, count)
    b_e = _exit(seq, rev, e, count)
    prev = org if s == 0 else _exit(seq, rev, s - 1, count)
    # removal: prev->a_s and b_e->a_(e+1) become prev->a_(e+1)
    delta = -_dist(pts, prev, a_s, cheb)
    if e + 1 < count:
        nxt = _entry(seq, rev, e + 1, count)
        delta += _dist(pts, prev, nxt, cheb) - _dist(pts, b_e, nxt, cheb)
    # insertion between p and p+1 (p outside s-1..e)
    bp = org if p < 0 else _exit(seq, rev, p, count)
    first, last = (b_e, a_s) if flip else (a_s, b_e)
    delta += _dist(pts, bp, first, cheb)
    if p + 1 < count:
        ap1 = _entry(seq, rev, p + 1, count)
        delta += _dist(pts, last, ap1, cheb) - _dist(pts, bp, ap1, cheb)
    return delta


@njit(cache=True)
def _reverse(
    seq: NDArray[np.int64], rev: NDArray[np.bool_], pos: NDArray[np.int64], a: int, b: int
) -> None:
    while a < b:
        seq[a], seq[b] = seq[b], seq[a]
        rev[a], rev[b] = not rev[b], not rev[a]
        pos[seq[a]] = a
        pos[seq[b]] = b
        a += 1
        b -= 1
    if a == b:
        rev[a] = not rev[a]


@njit(cache=True)
def _move(
    seq: NDArray[np.int64],
    rev: NDArray[np.bool_],
    pos: NDArray[np.int64],
    s: int,
    e: int,
    p: int,
    flip: bool,
) -> None:
    length = e - s + 1
    run = seq[s : e + 1].copy()
    run_rev = rev[s : e + 1].copy()
    if flip:
        run = run[::-1].copy()
        run_rev = ~run_rev[::-1]
    if p < s:  # shift p+1..s-1 right by length, run goes to p+1..p+length
        for k in range(s - 1, p, -1):
            seq[k + length] = seq[k]
            rev[k + length] = rev[k]
        base = p + 1
    else:  # p > e: shift e+1..p left by length, run goes to p-length+1..p
        for k in range(e + 1, p + 1):
            seq[k - length] = seq[k]
            rev[k - length] = rev[k]
        base = p - length + 1
    for k in range(length):
        seq[base + k] = run[k]
        rev[base + k] = run_rev[k]
    lo, hi = min(s, p + 1), max(e, p)
    for k in range(lo, hi + 1):
        pos[seq[k]] = k
