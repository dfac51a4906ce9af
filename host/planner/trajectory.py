"""Sampling the ordered, fitted curves into one pen point per Tc (mm, pen state).

For each curve in drawing order the trajectory holds:

1. a pen-up transit in a straight line from where the pen is to the curve's entry point,
   timed by a trapezoidal speed profile (``travel_speed_mm_s``, ``accel_mm_s2``), rest to rest;
2. one point at the entry point with the pen down.  The device itself holds still while its
   pen servo settles (``pen_settle_ms`` of the robot profile), so the plan does not repeat
   points for it; :func:`host.planner.plan.estimate_duration_s` counts that hold;
3. the pen-down samples of the curve, excluding its entry point:
   * ``paper`` mode: the spline at every integer parameter, one pixel index per Tc (sec. 4);
   * ``arclength`` mode: positions along the spline's arc length timed by a trapezoidal
     profile with ``max_speed_mm_s`` and ``accel_mm_s2``;
4. one point at the exit point with the pen up (the servo lifts the pen there).

The first point is the pen start (pen up).  Finally every step whose x or y change exceeds
``d_max_mm`` is split into equal sub-steps (the paper's inserted intermediate points, sec. 3.2).

``fast`` mode (:func:`fast_trajectory`) times each transit and each whole stroke with the
time-optimal motion of :mod:`host.planner.motion` and drops the two standing points: the
transit ends on the entry point with the pen up, so the device drops the pen there before the
first pen-down point; the first transit point is pen up, so the device lifts the pen where the
stroke ended.  The heading along the plan is the discrete law's (eqs. 10-13).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from host.planner.bspline import SplineBatch
from host.planner.config import TC_S_DEFAULT, PlanConfig, check_plan_points
from host.planner.kinematics import wheel_steps
from host.planner.motion import MotionLimits, plan_path
from host.planner.ordering import Order
from host.planner.placement import Placement

_DENSE_PER_UNIT = 4  # spline samples per pixel step for arc-length mode


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Pen points every Tc and their pen states."""

    points: NDArray[np.float64]  # (N, 2) mm
    pen_down: NDArray[np.bool_]  # (N,)
    heading: NDArray[np.float64] | None = None  # (N,) rad, eqs. 10-13 along the plan (fast)


def trapezoid_fractions(
    lengths: NDArray[np.float64], speed: float, accel: float, tc: float
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Rest-to-rest moves of the given lengths sampled every ``tc``.

    Returns the number of samples of each move (0 for a zero-length move) and the concatenated
    fractions of the length reached at t = tc, 2 tc, ...; each move's last fraction is 1.
    """
    lengths = np.asarray(lengths, np.float64)
    d_acc = speed * speed / (2.0 * accel)
    tri = lengths < 2.0 * d_acc
    peak = np.where(tri, np.sqrt(lengths * accel), speed)
    t1 = peak / accel
    total = np.where(tri, 2.0 * t1, 2.0 * t1 + (lengths - 2.0 * d_acc) / speed)
    exact = np.where(lengths > 0, np.maximum(1, np.ceil(total / tc - 1e-9)), 0)
    check_plan_points(float(exact.sum()), tc)
    counts = exact.astype(np.int64)
    move = np.repeat(np.arange(len(lengths)), counts)
    k = np.arange(1, int(counts.sum()) + 1) - np.repeat(np.cumsum(counts) - counts, counts)
    t = np.minimum(k * tc, total[move])
    L, T, a, v1, tp = lengths[move], total[move], accel, peak[move], t1[move]
    s = np.where(
        t < tp,
        0.5 * a * t * t,
        np.where(t < T - tp, 0.5 * a * tp * tp + v1 * (t - tp), L - 0.5 * a * (T - t) ** 2),
    )
    frac = np.clip(s / np.where(L > 0, L, 1.0), 0.0, 1.0)
    frac[np.cumsum(counts)[counts > 0] - 1] = 1.0
    return counts, frac


def limit_steps(
    points: NDArray[np.float64], pen: NDArray[np.bool_], d_max: float, tc: float = TC_S_DEFAULT
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Split every step with |dx| or |dy| > d_max into equal sub-steps (pen state of its end;
    ``tc``, the period, only for the size check's message)."""
    if len(points) < 2:
        return points, pen
    delta = np.diff(points, axis=0)
    exact = np.maximum(1, np.ceil(np.abs(delta).max(axis=1) / d_max - 1e-9))
    check_plan_points(float(exact.sum()) + 1, tc)
    parts = exact.astype(np.int64)
    if (parts == 1).all():
        return points, pen
    step = np.repeat(np.arange(len(delta)), parts)
    j = np.arange(len(step)) + 1 - np.repeat(np.cumsum(parts) - parts, parts)
    frac = (j / parts[step])[:, None]
    new = points[step] + frac * delta[step]
    ends = j == parts[step]
    new[ends] = points[step[ends] + 1]  # land exactly on the original points
    return np.vstack([points[:1], new]), np.concatenate([pen[:1], pen[step + 1]])


def build_trajectory(
    spline: SplineBatch, order: Order, placement: Placement, config: PlanConfig
) -> Trajectory:
    """The full pen trajectory for ``spline``'s curves drawn in ``order``."""
    if config.sampling == "fast":
        return fast_trajectory(
            spline, order, placement, config, MotionLimits.from_config(config, placement.scale)
        )
    tc = config.tc_s
    samples, sample_offsets = _curve_samples(spline, placement, config)
    start = np.array(config.start_mm, np.float64)
    first = samples[sample_offsets[:-1]]
    last = samples[sample_offsets[1:] - 1]
    c, r = order.curves, order.reversed
    entry = np.where(r[:, None], last[c], first[c])
    exit_ = np.where(r[:, None], first[c], last[c])
    origin = np.vstack([start[None, :], exit_[:-1]])
    hop = entry - origin
    counts, frac = trapezoid_fractions(
        np.hypot(hop[:, 0], hop[:, 1]), config.travel_speed_mm_s, config.accel_mm_s2, tc
    )
    move = np.repeat(np.arange(len(c)), counts)
    transit = origin[move] + frac[:, None] * hop[move]
    tstart = np.concatenate(([0], np.cumsum(counts)))

    pieces: list[NDArray[np.float64]] = [start[None, :]]
    states: list[NDArray[np.bool_]] = [np.zeros(1, np.bool_)]
    for k in range(len(c)):
        a, b = sample_offsets[c[k]], sample_offsets[c[k] + 1]
        curve = samples[a:b][::-1] if r[k] else samples[a:b]
        legs = (
            (transit[tstart[k] : tstart[k + 1]], False),
            (entry[k][None, :], True),
            (curve[1:], True),
            (exit_[k][None, :], False),
        )
        for pts, down in legs:
            pieces.append(pts)
            states.append(np.full(len(pts), down))
    points, pen = limit_steps(np.vstack(pieces), np.concatenate(states), config.d_max_mm, tc)
    return Trajectory(points, pen)


def _curve_samples(
    spline: SplineBatch, placement: Placement, config: PlanConfig
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Pen-down samples (mm) of every curve, entry to exit, and their offsets per curve."""
    if config.sampling == "paper":
        counts = spline.lengths
        curve = np.repeat(np.arange(spline.count), counts)
        u = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        pts = placement.to_mm(spline.evaluate(curve, u.astype(np.float64)))
        return pts, np.concatenate(([0], np.cumsum(counts)))
    dcurve, dense_px = spline.evaluate_dense(_DENSE_PER_UNIT)
    dense = placement.to_mm(dense_px)
    step = np.hypot(*np.diff(dense, axis=0).T)
    step[np.diff(dcurve) != 0] = 0.0  # no length across curve boundaries
    cum = np.concatenate(([0.0], np.cumsum(step)))
    dcounts = np.bincount(dcurve, minlength=spline.count)
    dfirst = np.cumsum(dcounts) - dcounts
    cum -= np.repeat(cum[dfirst], dcounts)  # arc length from each curve's start
    lengths = cum[dfirst + dcounts - 1]
    counts, frac = trapezoid_fractions(
        lengths, config.max_speed_mm_s, config.accel_mm_s2, config.tc_s
    )
    # one monotone axis for all curves: curve i's arc lengths shifted past curve i-1's
    shift = np.concatenate(([0.0], np.cumsum(lengths + 1.0)))[:-1]
    axis = cum + np.repeat(shift, dcounts)
    owner = np.repeat(np.arange(spline.count), counts)
    target = frac * lengths[owner] + shift[owner]
    x = np.interp(target, axis, dense[:, 0])
    y = np.interp(target, axis, dense[:, 1])
    # prepend each curve's start point so every curve has its entry sample first
    counts1 = counts + 1
    out = np.empty((int(counts1.sum()), 2))
    heads = np.cumsum(counts1) - counts1
    out[heads] = dense[dfirst]
    body = np.ones(len(out), np.bool_)
    body[heads] = False
    out[body] = np.column_stack([x, y])
    return out, np.concatenate(([0], np.cumsum(counts1)))


_TRANSIT_STEP_MM = 0.5  # dense points of a straight pen-up transit


def fast_trajectory(
    spline: SplineBatch,
    order: Order,
    placement: Placement,
    config: PlanConfig,
    limits: MotionLimits,
) -> Trajectory:
    """Time-optimal transits and strokes (module docstring), one point per Tc."""
    dcurve, dense_px = spline.evaluate_dense(_DENSE_PER_UNIT)
    dense = placement.to_mm(dense_px)
    bounds = np.concatenate(([0], np.cumsum(np.bincount(dcurve, minlength=spline.count))))
    pos = np.array(config.start_mm, np.float64)
    theta = float(np.radians(config.start_theta_deg))
    pieces: list[NDArray[np.float64]] = [pos[None, :]]
    states: list[NDArray[np.bool_]] = [np.zeros(1, np.bool_)]
    made = 1
    for c, rev in zip(order.curves.tolist(), order.reversed.tolist(), strict=True):
        stroke = dense[bounds[c] : bounds[c + 1]]
        stroke = stroke[::-1] if rev else stroke
        hop = np.hypot(*(stroke[0] - pos))
        n = max(8, int(np.ceil(hop / _TRANSIT_STEP_MM)) + 1)
        line = pos + np.linspace(0.0, 1.0, n)[:, None] * (stroke[0] - pos)
        transit, theta = plan_path(line, theta, limits, limits.travel_speed_mm_s)
        if len(transit) == 0:  # the pen must still be lifted and dropped
            transit = stroke[:1]
        ink, theta = plan_path(stroke, theta, limits, limits.pen_speed_mm_s)
        if len(ink) == 0:  # a dot
            ink = stroke[-1:]
        pieces += [transit, ink]
        states += [np.zeros(len(transit), np.bool_), np.ones(len(ink), np.bool_)]
        made += len(transit) + len(ink)
        check_plan_points(made, config.tc_s)
        pos = stroke[-1]
    points, pen = np.vstack(pieces), np.concatenate(states)
    _, heading = wheel_steps(
        points, np.radians(config.start_theta_deg), limits.d_mm, limits.l_mm, limits.r_mm
    )
    return Trajectory(points, pen, heading)
