"""The paper's discrete inverse kinematics (eqs. 10-13) run over planned pen points.

:func:`wheel_steps` replays the trajectory law on a pen path as the device would if its pen
followed the plan exactly: from the heading θ(k-1) and the pen step (Δx, Δy) it takes
ΔΩ(k) (eq. 11), ΔS(k) (eq. 12), the wheel increments ΔΘ1, ΔΘ2 (eq. 13) and the next heading
θ(k) = θ(k-1) + ΔΩ(k) (eq. 10).  The heading is therefore part of the plan: it evolves along
the path the way the discrete law makes it evolve, and the wheel speed and acceleration
limits of :mod:`host.planner.motion` are checked against these increments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray


def wheel_steps(
    points: NDArray[np.float64], theta0: float, d_mm: float, l_mm: float, r_mm: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wheel increments (N-1, 2) in rad per step and headings (N,) along ``points`` (N, 2)."""
    pts = np.ascontiguousarray(points, np.float64)
    return _wheel_steps(pts, float(theta0), float(d_mm), float(l_mm), float(r_mm))


@njit(cache=True)
def _wheel_steps(
    pts: NDArray[np.float64], theta0: float, d: float, ll: float, r: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - numba
    n = pts.shape[0]
    out = np.zeros((max(n - 1, 0), 2))
    theta = np.empty(n)
    th = theta0
    theta[0] = th
    for k in range(1, n):
        dx = pts[k, 0] - pts[k - 1, 0]
        dy = pts[k, 1] - pts[k - 1, 1]
        c = math.cos(th)
        s = math.sin(th)
        u = (dx * s - dy * c) / d
        u = min(1.0, max(-1.0, u))
        domega = math.asin(u)  # eq. (11)
        dbig = d * math.cos(domega) - d + dx * c + dy * s  # eq. (12)
        out[k - 1, 0] = (dbig + ll * domega) / r  # eq. (13)
        out[k - 1, 1] = (dbig - ll * domega) / r
        th = th + domega  # eq. (10): θ(k) = θ(k-1) + ΔΩ(k)
        theta[k] = th
    return out, theta


def wheel_rate_factor(
    direction: NDArray[np.float64],
    theta: NDArray[np.float64],
    d_mm: float,
    l_mm: float,
    r_mm: float,
) -> NDArray[np.float64]:
    """Largest |wheel rate| per unit pen speed (rad per mm) for pen moves along ``direction``
    (rad) at heading ``theta``: the small-step limit of eqs. 11-13."""
    rel = direction - theta
    c, s = np.cos(rel), -np.sin(rel)  # ΔS and D·ΔΩ per unit step
    return np.asarray(np.maximum(np.abs(c + l_mm / d_mm * s), np.abs(c - l_mm / d_mm * s)) / r_mm)
