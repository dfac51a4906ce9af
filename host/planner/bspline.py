"""Least-squares B-spline smoothing of pixel curves (paper section 4.2, eqs. 17-25).

A curve of N points x_1..x_N is parameterised by its index; here the parameter is 0-based,
u = t - 1 in [0, N - 1], and the knots t_1 < ... < t_n are Douglas–Peucker indices with
t_1 = 0 and t_n = N - 1.  The open knot vector repeats t_1 and t_n (d + 1) times; there are
n + d - 1 control points.  The end control points are fixed (eqs. 21, 23): p_1 = x_1, p_n = x_N
for d = 1, and p_1 = p_2 = x_1, p_(n+1) = p_(n+2) = x_N for d = 3 (zero end speed).  The n - 2
free control points minimise sum ||y_t - x_t||^2 over the inner points t = 2..N-1 (eq. 20).

The normal equations S X = A^T B (eq. 24) are banded (half-bandwidth d, since each row of A has
at most d + 1 non-zeros) and solved with ``scipy.linalg.solveh_banded`` in O(N).  Many curves
are fitted at once: their unknowns never share a row, so S is block diagonal and still banded.

Degenerate inputs give finite results: N = 2 or n = 2 have no free control points (a segment,
or for d = 3 the cubic from x_1 to x_N with zero end speeds); repeated points are harmless
because the parameter is the index; a knot span holding only an end point (no equation rows)
is fine because every free control point's support contains an inner integer parameter.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solveh_banded


@dataclasses.dataclass(frozen=True)
class SplineBatch:
    """B-splines of several curves fitted together (all arrays concatenated per curve)."""

    degree: int
    lengths: NDArray[np.int64]  # N per curve (parameter range [0, N - 1])
    knot_offsets: NDArray[np.int64]  # curve i's knots: knots[knot_offsets[i]:knot_offsets[i+1]]
    knots: NDArray[np.int64]  # Douglas–Peucker indices (0-based, per curve from 0 to N - 1)
    ctrl_offsets: NDArray[np.int64]  # curve i's control points: ctrl[ctrl_offsets[i]:...]
    ctrl: NDArray[np.float64]  # (sum(n + d - 1), 2)

    @property
    def count(self) -> int:
        """Number of curves."""
        return len(self.lengths)

    def control_points(self, i: int) -> NDArray[np.float64]:
        """Control points of curve ``i``."""
        return self.ctrl[self.ctrl_offsets[i] : self.ctrl_offsets[i + 1]]

    def evaluate(self, curve: NDArray[np.int64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points of curves ``curve[k]`` at parameters ``u[k]`` (clipped to [0, N - 1])."""
        u = np.clip(np.asarray(u, np.float64), 0.0, (self.lengths[curve] - 1).astype(np.float64))
        cols, vals = _basis_rows(self, curve, u)
        return np.einsum("mr,mrk->mk", vals, self.ctrl[cols])

    def evaluate_dense(self, per_unit: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """All curves sampled ``per_unit`` times per unit parameter: (curve ids, points)."""
        counts = (self.lengths - 1) * per_unit + 1
        curve = np.repeat(np.arange(self.count), counts)
        first = np.repeat(np.cumsum(counts) - counts, counts)
        u = (np.arange(int(counts.sum())) - first) / per_unit
        return curve, self.evaluate(curve, u)


def open_knot_vector(knots: ArrayLike, degree: int) -> NDArray[np.float64]:
    """The open knot vector {t_1 x (d+1), t_2, ..., t_(n-1), t_n x (d+1)} (length n + 2d)."""
    k = np.asarray(knots, np.float64)
    return np.concatenate([np.full(degree, k[0]), k, np.full(degree, k[-1])])


def fit_bspline(points: ArrayLike, knots: ArrayLike, degree: int = 3) -> NDArray[np.float64]:
    """Control points (n + d - 1, 2) of the least-squares B-spline of one curve.

    ``points``: (N, 2), N >= 2.  ``knots``: strictly increasing integer indices into
    ``points`` from 0 to N - 1 (e.g. :func:`host.planner.simplify.douglas_peucker`).
    """
    pts = np.ascontiguousarray(points, np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"points must have shape (N, 2) with N >= 2, got {pts.shape}")
    batch = fit_bspline_batch(pts, np.array([0, len(pts)]), _check_knots(knots, len(pts)), degree)
    return batch.ctrl


def eval_bspline(
    ctrl: ArrayLike, knots: ArrayLike, degree: int, u: ArrayLike
) -> NDArray[np.float64]:
    """Points of the B-spline (control points ``ctrl``, DP ``knots``) at parameters ``u``."""
    k = _check_knots(knots, None)
    c = np.ascontiguousarray(ctrl, np.float64)
    if c.shape != (len(k) + degree - 1, 2):
        raise ValueError(f"need {len(k) + degree - 1} control points, got shape {c.shape}")
    uu = np.atleast_1d(np.asarray(u, np.float64))
    batch = SplineBatch(
        degree=degree,
        lengths=np.array([k[-1] + 1]),
        knot_offsets=np.array([0, len(k)]),
        knots=k,
        ctrl_offsets=np.array([0, len(c)]),
        ctrl=c,
    )
    return batch.evaluate(np.zeros(len(uu), np.int64), uu)


def _check_knots(knots: ArrayLike, n_points: int | None) -> NDArray[np.int64]:
    k = np.asarray(knots)
    if k.ndim != 1 or len(k) < 2 or k.dtype.kind not in "iu":
        raise ValueError("knots must be a 1-D integer array with at least 2 entries")
    k = k.astype(np.int64)
    if k[0] != 0 or (n_points is not None and k[-1] != n_points - 1) or np.any(np.diff(k) <= 0):
        raise ValueError("knots must increase strictly from 0 to N - 1")
    return k


def fit_bspline_batch(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    knot_index: NDArray[np.int64] | NDArray[np.bool_],
    degree: int,
) -> SplineBatch:
    """Fit every curve ``points[offsets[i]:offsets[i+1]]`` at once.

    ``knot_index`` is either a keep-mask over ``points`` (from DP) or, for a single curve, its
    0-based knot indices.
    """
    if degree not in (1, 3):
        raise ValueError(f"degree must be 1 or 3, got {degree}")
    d = degree
    offsets = np.asarray(offsets, np.int64)
    lengths = np.diff(offsets)
    if knot_index.dtype == np.bool_:
        glob = np.flatnonzero(knot_index)
    else:
        glob = np.asarray(knot_index, np.int64) + offsets[0]
    curve_of_knot = np.searchsorted(offsets, glob, side="right") - 1
    knots = glob - offsets[curve_of_knot]
    n = np.bincount(curve_of_knot, minlength=len(lengths)).astype(np.int64)
    knot_offsets = np.concatenate(([0], np.cumsum(n)))
    ncp = n + d - 1
    ctrl_offsets = np.concatenate(([0], np.cumsum(ncp)))
    fixed = (d + 1) // 2  # control points pinned at each end
    batch = SplineBatch(d, lengths, knot_offsets, knots, ctrl_offsets, np.zeros((ncp.sum(), 2)))

    # pinned end control points
    first = points[offsets[:-1]]
    last = points[offsets[1:] - 1]
    ctrl = batch.ctrl
    for r in range(fixed):
        ctrl[ctrl_offsets[:-1] + r] = first
        ctrl[ctrl_offsets[1:] - 1 - r] = last

    # equation rows: inner points t = 2..N-1 of every curve (eqs. 21-23)
    curve = np.repeat(np.arange(len(lengths)), lengths)
    u_int = np.arange(len(points)) - offsets[curve]
    inner = (u_int > 0) & (u_int < lengths[curve] - 1)
    curve, u = curve[inner], u_int[inner].astype(np.float64)
    x = points[inner]
    cols, vals = _basis_rows(batch, curve, u)  # (M, d+1) control indices and N_i,d(t)

    n_free = n - 2
    free_offsets = np.concatenate(([0], np.cumsum(n_free)))
    local = cols - ctrl_offsets[curve][:, None]
    is_free = (local >= fixed) & (local < (ncp[curve] - fixed)[:, None])
    unknown = free_offsets[curve][:, None] + local - fixed
    total = int(free_offsets[-1])
    if total == 0:
        return batch

    # b_t = x_t - (contribution of pinned control points)
    b = x - np.einsum("mr,mrk->mk", np.where(is_free, 0.0, vals), ctrl[cols])
    # S = A^T A in upper banded storage: ab[d + i - j, j] = S[i, j] (eq. 24)
    ab = np.zeros((d + 1, total))
    rhs = np.zeros((total, 2))
    for r1 in range(d + 1):
        f1 = is_free[:, r1]
        j1 = unknown[f1, r1]
        w = vals[f1, r1]
        rhs[:, 0] += np.bincount(j1, w * b[f1, 0], total)
        rhs[:, 1] += np.bincount(j1, w * b[f1, 1], total)
        for r2 in range(r1, d + 1):
            both = f1 & is_free[:, r2]
            ab[d - (r2 - r1)] += np.bincount(
                unknown[both, r2], vals[both, r1] * vals[both, r2], total
            )
    if total == 1:  # scipy's tridiagonal path (ptsv) rejects a 1 x 1 system
        solution = rhs / ab[d, 0]
    else:
        solution = solveh_banded(ab, rhs, lower=False, check_finite=False)
    free_cols = ctrl_offsets[:-1].repeat(n_free) + fixed + _ranges(n_free)
    ctrl[free_cols] = solution
    return batch


def fit_bspline_refined(
    points: NDArray[np.float64],
    offsets: NDArray[np.int64],
    knot_mask: NDArray[np.bool_],
    degree: int,
    tolerance: float,
    max_rounds: int = 40,
) -> tuple[SplineBatch, NDArray[np.bool_]]:
    """Fit, then add knots where the fit strays, until every |y_t - x_t| <= ``tolerance``.

    An extension beyond the paper (its knots are the DP points only; ``tolerance <= 0`` keeps
    exactly those).  Each round, every knot span holding a point with residual above the
    tolerance gets a knot at its worst point (or, when that is a knot already, at the span's
    middle, or at the middle of a neighbouring span when the span has length 1), and the
    curves concerned are refitted.  With a knot at every point the fit interpolates, so this
    ends.  Returns the final fit and knot mask (a superset of ``knot_mask``).
    """
    mask = np.array(knot_mask, np.bool_)
    batch = fit_bspline_batch(points, offsets, mask, degree)
    if tolerance <= 0 or len(points) == 0:
        return batch, mask
    curve = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    u = (np.arange(len(points)) - offsets[curve]).astype(np.float64)
    resid = np.hypot(*(batch.evaluate(curve, u) - points).T)
    changed = False
    for _ in range(max_rounds):
        bad = np.flatnonzero(resid > tolerance)
        if len(bad) == 0:
            break
        add = _new_knots(mask, curve, resid, bad)
        if len(add) == 0:
            break
        mask[add] = True
        changed = True
        # refit only the curves that got knots; the others keep their residuals
        active = np.zeros(len(offsets) - 1, np.bool_)
        active[curve[add]] = True
        rows = active[curve]
        sub_len = np.diff(offsets)[active]
        sub_off = np.concatenate(([0], np.cumsum(sub_len)))
        sub = fit_bspline_batch(points[rows], sub_off, mask[rows], degree)
        sub_curve = np.repeat(np.arange(len(sub_len)), sub_len)
        resid[rows] = np.hypot(*(sub.evaluate(sub_curve, u[rows]) - points[rows]).T)
    if changed:
        batch = fit_bspline_batch(points, offsets, mask, degree)
    return batch, mask


def _new_knots(
    mask: NDArray[np.bool_],
    curve: NDArray[np.int64],
    resid: NDArray[np.float64],
    bad: NDArray[np.int64],
) -> NDArray[np.int64]:
    """Knot positions to add for the spans holding the points ``bad`` (see the caller)."""
    kpos = np.flatnonzero(mask)
    span = np.cumsum(mask)[bad] - 1
    order = np.lexsort((-resid[bad], span))
    first = np.concatenate(([True], np.diff(span[order]) != 0))
    worst, wspan = bad[order][first], span[order][first]
    length = kpos[wspan + 1] - kpos[wspan]
    new = [worst[~mask[worst]]]
    split = mask[worst] & (length >= 2)
    new.append(kpos[wspan[split]] + length[split] // 2)
    # A length-1 span whose worst point is a knot: split the nearest splittable span of the
    # same curve on each side (the immediate neighbour may have length 1 too).
    for s in wspan[mask[worst] & (length < 2)]:
        c = curve[kpos[s]]
        for side in (-1, 1):
            nb = s + side
            while 0 <= nb < len(kpos) - 1 and curve[kpos[nb]] == c == curve[kpos[nb + 1]]:
                if kpos[nb + 1] - kpos[nb] >= 2:
                    new.append(np.array([kpos[nb] + (kpos[nb + 1] - kpos[nb]) // 2]))
                    break
                nb += side
    add = np.concatenate(new)
    return np.unique(add[~mask[add]])


def _ranges(counts: NDArray[np.int64]) -> NDArray[np.int64]:
    """Concatenated aranges: [0..counts[0]), [0..counts[1]), ..."""
    total = int(counts.sum())
    return np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)


def _basis_rows(
    batch: SplineBatch, curve: NDArray[np.int64], u: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Global control-point indices (M, d+1) and basis values N_i,d(u) (M, d+1)."""
    return _basis_kernel(
        batch.knots,
        batch.knot_offsets,
        batch.ctrl_offsets,
        np.ascontiguousarray(curve, np.int64),
        np.ascontiguousarray(u, np.float64),
        batch.degree,
    )


@njit(cache=True)
def _basis_kernel(
    knots: NDArray[np.int64],
    knot_offsets: NDArray[np.int64],
    ctrl_offsets: NDArray[np.int64],
    curve: NDArray[np.int64],
    u: NDArray[np.float64],
    d: int,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    m = len(u)
    cols = np.empty((m, d + 1), np.int64)
    vals = np.empty((m, d + 1))
    tau = np.empty(2 * d)
    left = np.empty(d + 1)
    right = np.empty(d + 1)
    for row in range(m):
        c = curve[row]
        k0 = knot_offsets[c]
        n = knot_offsets[c + 1] - k0
        x = u[row]
        # knot span s of the open vector (tau_s <= x < tau_(s+1), the last span closed):
        # s = d + i for knots[i] <= x < knots[i+1]
        lo, hi = 0, n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if knots[k0 + mid] <= x:
                lo = mid
            else:
                hi = mid
        s = d + lo
        # tau[k] = tau_(s-d+1+k); tau_j = knots[clip(j - d, 0, n - 1)]
        for k in range(2 * d):
            j = min(max(s - d + 1 + k - d, 0), n - 1)
            tau[k] = knots[k0 + j]
        # Cox–de Boor triangle (eq. 18; denominators are >= the span length, never 0)
        vals[row, 0] = 1.0
        for j in range(1, d + 1):
            left[j] = x - tau[d - j]
            right[j] = tau[d - 1 + j] - x
            saved = 0.0
            for r in range(j):
                temp = vals[row, r] / (right[r + 1] + left[j - r])
                vals[row, r] = saved + right[r + 1] * temp
                saved = left[j - r] * temp
            vals[row, j] = saved
        base = ctrl_offsets[c] + s - d
        for r in range(d + 1):
            cols[row, r] = base + r
    return cols, vals
