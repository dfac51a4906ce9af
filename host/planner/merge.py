"""Fewer pen lifts: join traced curves into longer strokes drawn with the pen down.

Two curve ends are joined when a pen-down bridge between them stays on the picture's edges:
a shortest path through the Canny edge pixels (8-connected, so it may run along a curve that
is drawn anyway, e.g. from a T-junction to the end of the crossing curve), where a curve end
may also jump straight to any edge pixel within ``gap_px`` (the gap between two curves that
almost touch).  Every point of a bridge therefore lies on an edge pixel or within
``gap_px / 2`` of one, which is what :func:`host.planner.fidelity.excess` measures against:
with ``gap_px <= 3`` a bridge adds no ink farther than 1.5 px from the edges.

Joins are taken shortest first (like vpype's ``linemerge``, which only joins ends within a
tolerance), each curve end at most once and never closing a chain on itself, while the bridge
is shorter than ``bridge_px``; a chain of joined curves, oriented as needed, becomes one
polyline for the simplification and B-spline fit, so it is drawn in one stroke.

:func:`join_hops` runs after the curve order: each pen-up hop between two strokes that follow
each other is drawn with the pen down instead when that is quicker, i.e. when a bridge along
the edges is at most ``lift_px`` longer than the hop (``lift_px``: the pen travel that the two
servo holds of a lift are worth), or when the hop is a straight jump of at most ``jump_px``
(its part beyond ``gap_px`` is off-edge ink, within ``jump_budget`` of the curves' length).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from host.planner.ordering import Order


@dataclasses.dataclass(frozen=True)
class Merged:
    """Chains of joined curves as polylines (x = col, y = row), like ``curve_polylines``."""

    points: NDArray[np.float64]
    offsets: NDArray[np.int64]
    closed: NDArray[np.bool_]  # a single closed curve, left closed
    joins: int
    bridge_px: float  # summed length of the bridges
    bridge: NDArray[np.bool_]  # per point: added by a bridge (not a traced pixel)


def merge_curves(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    closed: NDArray[np.bool_],
    mask: NDArray[np.bool_],
    *,
    gap_px: float,
    bridge_px: float,
    jump_px: float = 0.0,
    jump_budget: float = 0.0,
) -> Merged:
    """Join the curves ``points[offsets[i]:offsets[i+1]]`` (closed ones repeat their start).

    Besides the bridges along the edges, two curve ends up to ``jump_px`` apart may be joined
    by a straight pen-down jump off the edges; its part beyond ``gap_px`` is ink away from the
    edges, and those parts together stay within ``jump_budget`` times the curves' length.
    """
    count = len(offsets) - 1
    rows, cols = np.nonzero(mask)
    node = np.full(mask.shape, -1, np.int64)
    node[rows, cols] = np.arange(len(rows))
    xy = np.column_stack([cols, rows]).astype(np.float64)
    ends_xy = np.vstack([points[offsets[:-1]], points[offsets[1:] - 1]])  # e < count: starts
    ends_node = node[ends_xy[:, 1].astype(np.int64), ends_xy[:, 0].astype(np.int64)]
    if count < 2 or bridge_px <= 0 or (ends_node < 0).any():
        return _unmerged(points, offsets, closed)
    graph = _edge_graph(mask, node, xy, ends_node, gap_px)
    dist, pred = dijkstra(
        graph, directed=False, indices=ends_node, limit=bridge_px, return_predecessors=True
    )
    d_ends = dist[:, ends_node]
    jump = np.full_like(d_ends, np.inf)
    if jump_px > gap_px and jump_budget > 0:
        for a, near in enumerate(cKDTree(ends_xy).query_ball_point(ends_xy, jump_px)):
            for b in near:
                jump[a, b] = np.hypot(*(ends_xy[a] - ends_xy[b]))
    use_jump = ~(d_ends <= bridge_px) & np.isfinite(jump)
    cost = np.where(use_jump, jump, d_ends)
    i, j = np.nonzero(np.isfinite(cost) & ((d_ends <= bridge_px) | use_jump))
    cand = (i < j) & (i % count != j % count)
    i, j = i[cand], j[cand]
    sort = np.lexsort((j, i, cost[i, j]))
    step = np.hypot(*np.diff(points, axis=0).T)
    budget = jump_budget * float(step.sum() - step[offsets[1:-1] - 1].sum())
    parent = list(range(count))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    link: dict[int, tuple[int, list[int]]] = {}
    total = 0.0
    for a, b in zip(i[sort].tolist(), j[sort].tolist(), strict=True):
        if a in link or b in link:
            continue
        ra, rb = find(a % count), find(b % count)
        if ra == rb:
            continue
        if use_jump[a, b]:
            off = cost[a, b] - gap_px
            if off > budget:
                continue
            budget -= off
            path = [int(ends_node[a]), int(ends_node[b])]
        else:
            path = _path(pred[a], int(ends_node[a]), int(ends_node[b]))
        parent[ra] = rb
        link[a] = (b, path)
        link[b] = (a, path[::-1])
        total += float(cost[a, b])
    return _chains(points, offsets, closed, xy, link, count, total)


def join_hops(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    order: Order,
    mask: NDArray[np.bool_],
    *,
    gap_px: float,
    lift_px: float,
    bridge_px: float,
    jump_px: float = 0.0,
    jump_budget: float = 0.0,
) -> tuple[Merged, Order]:
    """Strokes drawn in ``order`` joined across the pen-up hops where that is quicker.

    ``points`` are the curves as drawn (closed ones already restarted at their seam).  Returns
    the joined strokes and their order (each drawn as stored, first to last).  A bridge along
    the edges is at most ``bridge_px`` long; its points are bridge points, as are a jump's.
    """
    count = len(order.curves)
    strokes = [
        points[offsets[c] : offsets[c + 1]][:: -1 if r else 1]
        for c, r in zip(order.curves.tolist(), order.reversed.tolist(), strict=True)
    ]
    rows, cols = np.nonzero(mask)
    node = np.full(mask.shape, -1, np.int64)
    node[rows, cols] = np.arange(len(rows))
    xy = np.column_stack([cols, rows]).astype(np.float64)
    exits = np.array([s[-1] for s in strokes]).reshape(-1, 2)
    entries = np.array([s[0] for s in strokes]).reshape(-1, 2)

    def node_of(p: NDArray[np.float64]) -> NDArray[np.int64]:
        r, c = p[:, 1].astype(np.int64), p[:, 0].astype(np.int64)
        inside = (r >= 0) & (r < mask.shape[0]) & (c >= 0) & (c < mask.shape[1])
        on = inside & (p[:, 0] == c) & (p[:, 1] == r)
        return np.where(
            on, node[np.clip(r, 0, mask.shape[0] - 1), np.clip(c, 0, mask.shape[1] - 1)], -1
        )

    exit_node, entry_node = node_of(exits), node_of(entries)
    hop = np.hypot(*(entries[1:] - exits[:-1]).T) if count > 1 else np.zeros(0)
    along = np.full(len(hop), np.inf)
    paths: dict[int, list[int]] = {}
    src = np.flatnonzero((exit_node[:-1] >= 0) & (entry_node[1:] >= 0))
    if len(src) and bridge_px > 0:
        ends = np.unique(np.concatenate([exit_node[src], entry_node[src + 1]]))
        graph = _edge_graph(mask, node, xy, ends, gap_px)
        dist, pred = dijkstra(
            graph, directed=False, indices=exit_node[src], limit=bridge_px, return_predecessors=True
        )
        for row, k in enumerate(src.tolist()):
            d = float(dist[row, entry_node[k + 1]])
            if d <= hop[k] + lift_px:
                along[k] = d
                paths[k] = _path(pred[row], int(exit_node[k]), int(entry_node[k + 1]))
    step = np.hypot(*np.diff(points, axis=0).T)
    budget = jump_budget * float(step.sum() - step[offsets[1:-1] - 1].sum())
    pieces: list[NDArray[np.float64]] = [strokes[0]] if count else []
    flags: list[NDArray[np.bool_]] = [np.zeros(len(strokes[0]), np.bool_)] if count else []
    lengths, n, joins, total = [], len(strokes[0]) if count else 0, 0, 0.0
    for k in range(len(hop)):
        bridge: NDArray[np.float64] | None = None
        if np.isfinite(along[k]):
            bridge = _densify(xy[paths[k]])[1:-1]
            total += along[k]
        elif hop[k] <= jump_px and max(hop[k] - gap_px, 0.0) <= budget:
            budget -= max(hop[k] - gap_px, 0.0)
            bridge = _densify(np.vstack([exits[k], entries[k + 1]]))[1:-1]
            total += hop[k]
        if bridge is None:
            lengths.append(n)
            n = 0
        else:
            joins += 1
            pieces.append(bridge)
            flags.append(np.ones(len(bridge), np.bool_))
            n += len(bridge)
        pieces.append(strokes[k + 1])
        flags.append(np.zeros(len(strokes[k + 1]), np.bool_))
        n += len(strokes[k + 1])
    if count:
        lengths.append(n)
    chains = len(lengths)
    merged = Merged(
        points=np.vstack(pieces) if pieces else points[:0],
        offsets=np.concatenate(([0], np.cumsum(lengths))).astype(np.int64),
        closed=np.zeros(chains, np.bool_),
        joins=joins,
        bridge_px=total,
        bridge=np.concatenate(flags) if flags else np.zeros(0, np.bool_),
    )
    return merged, Order(np.arange(chains, dtype=np.int64), np.zeros(chains, np.bool_))


def _edge_graph(
    mask: NDArray[np.bool_],
    node: NDArray[np.int64],
    xy: NDArray[np.float64],
    ends_node: NDArray[np.int64],
    gap_px: float,
) -> coo_matrix:
    """Edge pixels linked to their 8 neighbours, curve ends also to edge pixels within gap."""
    src: list[NDArray[np.int64]] = []
    dst: list[NDArray[np.int64]] = []
    wts: list[NDArray[np.float64]] = []
    h, w = mask.shape
    pad = np.pad(node, 1, constant_values=-1)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = node
        b = pad[1 + dr : h + 1 + dr, 1 + dc : w + 1 + dc]
        both = (a >= 0) & (b >= 0)
        src.append(a[both])
        dst.append(b[both])
        wts.append(np.full(int(both.sum()), np.hypot(dr, dc)))
    tree = cKDTree(xy)
    for e, near in zip(
        ends_node.tolist(), tree.query_ball_point(xy[ends_node], gap_px), strict=True
    ):
        far = np.array([n for n in near if n != e], np.int64)
        if len(far):
            src.append(np.full(len(far), e, np.int64))
            dst.append(far)
            wts.append(np.hypot(*(xy[far] - xy[e]).T))
    n = len(xy)
    return coo_matrix(
        (np.concatenate(wts), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)
    ).tocsr()


def _path(pred: NDArray[np.int32], source: int, target: int) -> list[int]:
    """Nodes from ``source`` to ``target`` along a Dijkstra predecessor row."""
    out = [target]
    while out[-1] != source:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def _chains(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    closed: NDArray[np.bool_],
    xy: NDArray[np.float64],
    link: dict[int, tuple[int, list[int]]],
    count: int,
    total: float,
) -> Merged:
    pieces: list[NDArray[np.float64]] = []
    flags: list[NDArray[np.bool_]] = []
    lengths: list[int] = []
    chain_closed: list[bool] = []
    seen = np.zeros(count, np.bool_)
    # every chain is a path: start at a curve end that is not linked (lowest curve first)
    heads = [e for e in range(2 * count) if e not in link]
    for head in heads:
        if seen[head % count]:
            continue
        e, n, singles = head, 0, 0
        while True:
            c = e % count
            seen[c] = True
            curve = points[offsets[c] : offsets[c + 1]]
            curve = curve if e < count else curve[::-1]
            pieces.append(curve)
            flags.append(np.zeros(len(curve), np.bool_))
            n += len(curve)
            singles += 1
            out = c + count if e < count else c  # the other end of this curve
            if out not in link:
                break
            e, path = link[out]
            bridge = _densify(xy[path])[1:-1]
            pieces.append(bridge)
            flags.append(np.ones(len(bridge), np.bool_))
            n += len(bridge)
        lengths.append(n)
        chain_closed.append(singles == 1 and bool(closed[head % count]))
    return Merged(
        points=np.vstack(pieces),
        offsets=np.concatenate(([0], np.cumsum(lengths))).astype(np.int64),
        closed=np.array(chain_closed, np.bool_),
        joins=len(link) // 2,
        bridge_px=total,
        bridge=np.concatenate(flags),
    )


def _densify(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """The path with points added so no step is longer than one pixel."""
    step = np.hypot(*np.diff(path, axis=0).T)
    parts = np.maximum(1, np.ceil(step - 1e-9)).astype(np.int64)
    seg = np.repeat(np.arange(len(step)), parts)
    j = np.arange(len(seg)) - np.repeat(np.cumsum(parts) - parts, parts)
    frac = (j / parts[seg])[:, None]
    out = path[seg] + frac * (path[seg + 1] - path[seg])
    return np.vstack([out, path[-1:]])


def _unmerged(
    points: NDArray[np.float64], offsets: NDArray[np.int64], closed: NDArray[np.bool_]
) -> Merged:
    return Merged(points, offsets, closed, 0, 0.0, np.zeros(len(points), np.bool_))


def skip_short(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    closed: NDArray[np.bool_],
    min_px: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.bool_], int]:
    """Drop polylines shorter than ``min_px``; returns the rest and how many were dropped."""
    step = np.hypot(*np.diff(points, axis=0).T)
    cum = np.concatenate(([0.0], np.cumsum(step)))
    length = cum[offsets[1:] - 1] - cum[offsets[:-1]]
    keep = length >= min_px
    counts = np.diff(offsets)
    sel = np.repeat(keep, counts)
    new_offsets = np.concatenate(([0], np.cumsum(counts[keep]))).astype(np.int64)
    return points[sel], new_offsets, closed[keep], int((~keep).sum())
