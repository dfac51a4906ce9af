"""Time-optimal motion along whole strokes and pen-up transits (``fast`` sampling).

Each path (a pen-down stroke, or a straight pen-up transit) is a dense polyline in mm.  Its
speed limit at every dense point is the least of

* the pen's speed limit (pen-down or pen-up),
* the device's d_max: a step of at most ``d_max`` on each axis per Tc (paper sec. 3.2),
* a cornering limit from the path's curvature κ: ``v² κ <= a_corner``,
* both wheels' speed limits through the inverse kinematics at the pen offset D (eqs. 11-13),
  at the heading the discrete law gives along the path (:mod:`host.planner.kinematics`),
  capped by the device's ΔΘmax per Tc.

A forward pass (acceleration from rest) and a backward pass (braking to rest) over the whole
path give the time-optimal speed under the tangential acceleration limit; the path is then
sampled once per Tc.  The sampled motion is checked step by step against every limit (pen
speed and acceleration, both wheels' speed and acceleration from eqs. 10-13, d_max, ΔΘmax):
where a step breaks one, the speed limit around it is lowered and the path is planned again.

Default limits come from the robot profile (:meth:`MotionLimits.from_profile`), with the
margins stated there.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model.profile import DEFAULT_PROFILE, RobotProfile, load_profile
from host.planner.config import PlanConfig, check_plan_points
from host.planner.kinematics import wheel_rate_factor, wheel_steps

#: Fraction of the motor's no-load speed the planner may ask of a wheel (PID headroom, load).
WHEEL_SPEED_MARGIN = 0.5
#: Fraction of the wheel's no-load acceleration ω_nl / τm (full supply, from rest).
WHEEL_ACCEL_MARGIN = 0.25
#: Fraction of the no-load wheel acceleration the pen may use at the rim (r ω_nl / τm): at
#: 1/4 the true ink's coverage of the bench pictures fell by up to 0.9 %, at 1/8 it did not.
PEN_ACCEL_MARGIN = 0.125
#: Fraction of d_max and ΔΘmax a planned step may use.  The device applies d_max to the step
#: from its odometry, which lags the plan: on the realistic plant, at 0.95 the large house of
#: tools/bench_drawing.py ran 2 % over its estimate (the device shortened steps of sustained
#: full-speed runs and took extra ticks), at 0.93 within 1 %.
DEVICE_MARGIN = 0.93

#: Share of the pen acceleration a curve's lateral acceleration v² κ may take.
CORNER_FRACTION = 0.8

_MAX_PASSES = 40
#: A step over a limit lowers the speed around it by what it needs, and at least this much.
CUT_MAX = 0.99
#: Speeds are planned this far inside the limits: sampling the continuous profile once per Tc
#: overshoots the per-axis step by up to ~2e-4 of it, and each such step would cost a pass.
PLAN_HEADROOM = 0.999


@dataclasses.dataclass(frozen=True)
class MotionLimits:
    """Limits of the planned motion.  mm, s, rad."""

    tc_s: float
    d_mm: float
    l_mm: float
    r_mm: float
    pen_speed_mm_s: float  # pen-down
    travel_speed_mm_s: float  # pen-up
    pen_accel_mm_s2: float  # |second difference| / Tc² of the pen points
    wheel_speed_rad_s: float
    wheel_accel_rad_s2: float
    step_max_mm: float  # per axis per Tc (d_max with margin)
    wheel_step_max_rad: float  # per Tc (ΔΘmax with margin)
    chord_mm: float = 0.05  # largest sagitta of one Tc's chord on a curve

    @classmethod
    def from_profile(
        cls,
        profile: RobotProfile = DEFAULT_PROFILE,
        *,
        tc_s: float | None = None,
        d_max_mm: float | None = None,
        pen_speed_mm_s: float = 0.0,
        travel_speed_mm_s: float = 0.0,
        pen_accel_mm_s2: float = 0.0,
        chord_mm: float = 0.05,
    ) -> MotionLimits:
        """Limits derived from ``profile``; a speed or acceleration of 0 means "derive it".

        * wheel speed: :data:`WHEEL_SPEED_MARGIN` of the no-load wheel speed
          (motor no-load rpm at the profile's supply, through the gear), and at most
          :data:`DEVICE_MARGIN` of ΔΘmax per Tc;
        * wheel acceleration: :data:`WHEEL_ACCEL_MARGIN` of ω_nl / τm;
        * per-axis step: :data:`DEVICE_MARGIN` of d_max;
        * pen acceleration: :data:`PEN_ACCEL_MARGIN` of the rim's no-load acceleration
          r ω_nl / τm;
        * pen speeds: what the wheels allow at the rim (r ω), the per-axis step then caps
          them per direction.
        """
        tc = profile.tc_ms / 1000.0 if tc_s is None else tc_s
        dmax = profile.d_max_mm if d_max_mm is None else d_max_mm
        w_nl = profile.motor_no_load_rpm * 2.0 * math.pi / 60.0 / profile.gear_ratio
        step_rad = DEVICE_MARGIN * profile.wheel_step_max_rad
        w_max = min(WHEEL_SPEED_MARGIN * w_nl, step_rad / tc)
        tau_m = profile.mech_time_constant_ms / 1000.0
        a_wheel = WHEEL_ACCEL_MARGIN * w_nl / tau_m
        rim_v = profile.r_mm * w_max
        a_pen = pen_accel_mm_s2 or PEN_ACCEL_MARGIN * profile.r_mm * w_nl / tau_m
        return cls(
            tc_s=tc,
            d_mm=profile.d_mm,
            l_mm=profile.l_mm,
            r_mm=profile.r_mm,
            pen_speed_mm_s=pen_speed_mm_s or rim_v,
            travel_speed_mm_s=travel_speed_mm_s or rim_v,
            pen_accel_mm_s2=a_pen,
            wheel_speed_rad_s=w_max,
            wheel_accel_rad_s2=a_wheel,
            step_max_mm=DEVICE_MARGIN * dmax,
            wheel_step_max_rad=step_rad,
            chord_mm=chord_mm,
        )

    @classmethod
    def from_config(cls, config: PlanConfig, scale_mm_per_px: float = 1.0) -> MotionLimits:
        """The limits of ``config``: its robot profile, Tc, d_max and fast-mode overrides; the
        chord tolerance is ``config.chord_tolerance_px`` at ``scale_mm_per_px``."""
        profile = load_profile(config.robot_profile) if config.robot_profile else DEFAULT_PROFILE
        return cls.from_profile(
            profile,
            tc_s=config.tc_s,
            d_max_mm=min(config.d_max_mm, profile.d_max_mm),
            pen_speed_mm_s=config.fast_speed_mm_s,
            travel_speed_mm_s=config.fast_travel_speed_mm_s,
            pen_accel_mm_s2=config.fast_accel_mm_s2,
            chord_mm=config.chord_tolerance_px * scale_mm_per_px,
        )


@dataclasses.dataclass(frozen=True)
class StepCheck:
    """The largest of each limited quantity over a sampled motion (see :func:`check_motion`)."""

    pen_speed_mm_s: float
    pen_accel_mm_s2: float
    wheel_speed_rad_s: float
    wheel_accel_rad_s2: float
    axis_step_mm: float
    heading_end_rad: float


def check_motion(
    points: NDArray[np.float64],
    theta0: float,
    limits: MotionLimits,
    pen_down: NDArray[np.bool_] | None = None,
) -> tuple[StepCheck, NDArray[np.float64]]:
    """Peak pen and wheel figures of ``points`` (one per Tc) and, per step, the worst ratio of
    a quantity to its limit (> 1 = a limit is broken).

    The robot is at rest before the first and after the last step and, when ``pen_down`` is
    given, wherever the pen state changes (the device holds still while the servo moves).
    """
    tc = limits.tc_s
    pts = np.asarray(points, np.float64)
    dth, theta = wheel_steps(pts, theta0, limits.d_mm, limits.l_mm, limits.r_mm)
    step = np.diff(pts, axis=0)
    n = len(step)
    rest = np.zeros(n + 1, np.bool_)  # rest[k]: the robot stands still before step k
    rest[0] = rest[n] = True
    if pen_down is not None and n:
        pen = np.asarray(pen_down, np.bool_)
        rest[:n] |= np.concatenate(([False], pen[2:] != pen[1:-1]))

    def jumps(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per step: the change into it and the change out of it (to rest or the next)."""
        prev = np.vstack([np.zeros((1, 2)), x[:-1]]) if n else np.zeros((0, 2))
        prev[rest[:n]] = 0.0
        nxt = np.vstack([x[1:], np.zeros((1, 2))]) if n else np.zeros((0, 2))
        nxt[rest[1:]] = 0.0
        return x - prev, nxt - x

    p_in, p_out = jumps(step)
    w_in, w_out = jumps(dth)
    speed = np.hypot(step[:, 0], step[:, 1]) / tc
    accel = np.maximum(np.hypot(*p_in.T), np.hypot(*p_out.T)) / (tc * tc)
    wstep = np.abs(dth).max(axis=1) if n else np.zeros(0)
    waccel = (
        np.maximum(np.abs(w_in).max(axis=1), np.abs(w_out).max(axis=1)) / (tc * tc)
        if n
        else np.zeros(0)
    )
    axis = np.abs(step).max(axis=1) if n else np.zeros(0)
    ratio = (
        np.maximum.reduce(
            [
                wstep / tc / limits.wheel_speed_rad_s,
                wstep / limits.wheel_step_max_rad,
                axis / limits.step_max_mm,
                accel / limits.pen_accel_mm_s2,
                waccel / limits.wheel_accel_rad_s2,
            ]
        )
        if n
        else np.zeros(0)
    )
    peak = StepCheck(
        pen_speed_mm_s=float(speed.max()) if n else 0.0,
        pen_accel_mm_s2=float(accel.max()) if n else 0.0,
        wheel_speed_rad_s=float(wstep.max()) / tc if n else 0.0,
        wheel_accel_rad_s2=float(waccel.max()) if n else 0.0,
        axis_step_mm=float(axis.max()) if n else 0.0,
        heading_end_rad=float(theta[-1]),
    )
    return peak, ratio


def plan_path(
    dense: NDArray[np.float64],
    theta0: float,
    limits: MotionLimits,
    speed_mm_s: float,
) -> tuple[NDArray[np.float64], float]:
    """Samples every Tc along the dense polyline ``dense`` (M, 2), from rest to rest.

    Returns the samples after the first point (the last one is ``dense[-1]``) and the
    heading at the end.  The motion with the first point prepended passes
    :func:`check_motion` (every ratio <= 1).
    """
    seg = np.hypot(*np.diff(dense, axis=0).T)
    keep = np.concatenate(([True], seg > 1e-12))
    path = np.array(dense[keep], np.float64)
    if len(path) < 2:  # under a picometre in all: one step there, or none
        moved = not np.array_equal(dense[-1], dense[0])
        return np.array(dense[-1:] if moved else np.zeros((0, 2)), np.float64), theta0
    path[-1] = dense[-1]  # the end point itself, not the last one a picometre before it
    if len(path) == 2:  # from rest to rest needs a point between (v > 0 somewhere)
        path = np.array([path[0], 0.5 * (path[0] + path[1]), path[1]])
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    vlim, kappa = _static_limit(path, limits, speed_mm_s)
    vlim *= PLAN_HEADROOM
    a = limits.pen_accel_mm_s2
    heading = np.full(len(path), theta0)
    direction = _directions(path)
    for attempt in range(_MAX_PASSES):
        factor = wheel_rate_factor(direction, heading, limits.d_mm, limits.l_mm, limits.r_mm)
        v = np.minimum(vlim, PLAN_HEADROOM * limits.wheel_speed_rad_s / np.maximum(factor, 1e-12))
        # tangential acceleration: what the lateral v² κ leaves of the pen's limit
        a_t = np.sqrt(np.maximum(a * a - (v * v * kappa) ** 2, 0.25 * a * a))
        v = _passes(s, v, a_t)
        samples = _sample(s, v, path, limits.tc_s)
        full = np.vstack([path[:1], samples])
        peak, ratio = check_motion(full, theta0, limits)
        _, theta = wheel_steps(full, theta0, limits.d_mm, limits.l_mm, limits.r_mm)
        s_at = _arc_positions(full, path, s)
        heading = np.interp(s, s_at, theta)
        bad = np.flatnonzero(ratio > 1.0 + 1e-9)
        if len(bad) == 0:
            return samples, peak.heading_end_rad
        for k in bad.tolist():  # step k runs from sample k to k + 1
            lo, hi = s_at[max(k - 1, 0)], s_at[min(k + 2, len(s_at) - 1)]
            sel = (s >= lo) & (s <= hi)
            cut = min(CUT_MAX, 0.995 / float(ratio[k]))
            vlim[sel] = np.minimum(vlim[sel], v[sel] * cut)
        if attempt >= _MAX_PASSES // 2:  # local fixes are not enough: slow down everywhere
            vlim *= 0.9
    raise RuntimeError("motion planning did not converge")  # pragma: no cover


def _static_limit(
    path: NDArray[np.float64], limits: MotionLimits, speed: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Speed limits that do not depend on the heading, and the curvature.

    Pen speed, d_max per axis, and cornering: the lateral acceleration v² κ stays within
    :data:`CORNER_FRACTION` of the pen's, and the sagitta v² Tc² κ / 8 of one Tc's chord (the
    device drives from point to point) within ``chord_mm``."""
    tc = limits.tc_s
    direction = _directions(path)
    axis = np.maximum(np.abs(np.cos(direction)), np.abs(np.sin(direction)))
    v = np.minimum(speed, limits.step_max_mm / (tc * axis))
    kappa = _curvature(path)
    a_n = min(CORNER_FRACTION * limits.pen_accel_mm_s2, 8.0 * limits.chord_mm / (tc * tc))
    v = np.minimum(v, np.sqrt(a_n / np.maximum(kappa, 1e-12)))
    return np.asarray(v, np.float64), kappa


def _directions(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tangent direction (rad) at every point (central differences, one-sided at the ends)."""
    d = np.gradient(path, axis=0)
    return np.asarray(np.arctan2(d[:, 1], d[:, 0]))


def _curvature(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Curvature (1/mm) from the circle through each point and its neighbours."""
    k = np.zeros(len(path))
    if len(path) < 3:
        return k
    a, b, c = path[:-2], path[1:-1], path[2:]
    ab, bc, ca = b - a, c - b, a - c
    cross = np.abs(ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0])
    den = np.hypot(*ab.T) * np.hypot(*bc.T) * np.hypot(*ca.T)
    k[1:-1] = np.where(den > 0, 2.0 * cross / np.where(den > 0, den, 1.0), 0.0)
    k[0], k[-1] = k[1], k[-2]
    # a corner's curvature also holds its neighbours, so the speed is down before the turn
    return np.maximum.reduce([k, np.roll(k, 1), np.roll(k, -1)])


@njit(cache=True)
def _passes(
    s: NDArray[np.float64], vlim: NDArray[np.float64], a: NDArray[np.float64]
) -> NDArray[np.float64]:  # pragma: no cover - numba
    """Forward (accelerate from rest) then backward (brake to rest) over the whole path,
    with the tangential acceleration ``a`` of each segment's slower end."""
    n = len(s)
    v = vlim.copy()
    v[0] = 0.0
    v[n - 1] = 0.0
    for i in range(1, n):
        ai = min(a[i - 1], a[i])
        v[i] = min(v[i], math.sqrt(v[i - 1] * v[i - 1] + 2.0 * ai * (s[i] - s[i - 1])))
    for i in range(n - 2, -1, -1):
        ai = min(a[i], a[i + 1])
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + 2.0 * ai * (s[i + 1] - s[i])))
    return v


def _sample(
    s: NDArray[np.float64], v: NDArray[np.float64], path: NDArray[np.float64], tc: float
) -> NDArray[np.float64]:
    """Points at t = Tc, 2 Tc, ... of the motion with speed ``v`` at arc length ``s``
    (constant acceleration between dense points); the last sample is the path's end."""
    ds = np.diff(s)
    dt = 2.0 * ds / np.maximum(v[:-1] + v[1:], 1e-300)
    t = np.concatenate(([0.0], np.cumsum(dt)))
    total = t[-1]
    check_plan_points(total / tc, tc)
    count = max(1, math.ceil(total / tc - 1e-9))
    tk = np.minimum(np.arange(1, count + 1) * tc, total)
    i = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, len(ds) - 1)
    tau = tk - t[i]
    acc = (v[i + 1] ** 2 - v[i] ** 2) / (2.0 * np.where(ds[i] > 0, ds[i], 1.0))
    sk = np.minimum(s[i] + v[i] * tau + 0.5 * acc * tau * tau, s[i + 1])
    sk[-1] = s[-1]
    x = np.interp(sk, s, path[:, 0])
    y = np.interp(sk, s, path[:, 1])
    out = np.column_stack([x, y])
    out[-1] = path[-1]
    return out


def _arc_positions(
    samples: NDArray[np.float64], path: NDArray[np.float64], s: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Arc length of each sample along the path (samples are monotone along it)."""
    step = np.hypot(*np.diff(samples, axis=0).T)
    at = np.concatenate(([0.0], np.cumsum(step)))
    return np.asarray(np.minimum(at * (s[-1] / max(at[-1], 1e-300)), s[-1]))
