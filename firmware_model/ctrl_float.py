"""The float64 reference controller: the same algorithms as ctrl_fixed, without quantisation.

It exists to measure what fixed point costs (tools/fixed_vs_float.py).  Same kernels, same
register layout (ctrl_layout), same plant and the same integer encoder counters as input;
everything after the counters is float64: positions in mm, angles in rad, set-points in
(fractional) counts, PID output a real duty in PWM LSB.  Eq. (12) is used as written,
``D cos ΔΩ - D``, with ``math.asin``/``math.cos``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_DOMEGA,
    CS_DS,
    CS_DT,
    CS_DX,
    CS_DY,
    CS_ENC,
    CS_INTEG,
    CS_N_CLAMP,
    CS_N_DMAX,
    CS_ODO_PREV,
    CS_PREV,
    CS_PWM,
    CS_PX,
    CS_PY,
    CS_SP,
    CS_TH,
    CS_XB,
    CS_YB,
)
from firmware_model.params import (
    CP_CPR,
    CP_D,
    CP_DALPHA,
    CP_DMAX,
    CP_KD,
    CP_KI,
    CP_KP,
    CP_L,
    CP_MIDPOINT,
    CP_PWM_MAX,
    CP_R,
    CP_R2,
    CP_WSTEP,
)
from firmware_model.plant import encoder, pen_position, plant_step_latched

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def set_pose(
    cs: NDArray[np.float64],
    cp: NDArray[np.float64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    px: float,
    py: float,
    th: float,
) -> None:
    """Odometry := pen (px, py) mm, yaw ``th`` rad; re-latch the encoder baselines."""
    d = cp[CP_D]
    cs[CS_TH] = th
    cs[CS_PX] = px
    cs[CS_PY] = py
    cs[CS_XB] = px + d * math.cos(th)
    cs[CS_YB] = py + d * math.sin(th)
    for w in range(2):
        e = float(encoder(ps, fp, w))
        cs[CS_ODO_PREV + w] = e
        cs[CS_ENC + w] = e


@njit(cache=True)
def freeze(cs: NDArray[np.float64], ps: NDArray[np.float64], fp: NDArray[np.float64]) -> None:
    """Set-points := the wheels' present encoder counts, integrators cleared."""
    for w in range(2):
        e = float(encoder(ps, fp, w))
        cs[CS_SP + w] = e
        cs[CS_PREV + w] = e
        cs[CS_ENC + w] = e
        cs[CS_INTEG + w] = 0.0
        cs[CS_DFILT + w] = 0.0


@njit(cache=True)
def traj_tick(
    cs: NDArray[np.float64],
    cp: NDArray[np.float64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    tx: float,
    ty: float,
    control: int,
) -> int:
    """One Tc, as :func:`firmware_model.ctrl_fixed.traj_tick`, target (tx, ty) in mm."""
    cpr = cp[CP_CPR]
    r = cp[CP_R]
    r2 = cp[CP_R2]
    ll = cp[CP_L]
    dd = cp[CP_D]
    e1 = float(encoder(ps, fp, 0))
    e2 = float(encoder(ps, fp, 1))
    a1 = (e1 - cs[CS_ODO_PREV]) * _TWO_PI / cpr
    a2 = (e2 - cs[CS_ODO_PREV + 1]) * _TWO_PI / cpr
    cs[CS_ODO_PREV] = e1
    cs[CS_ODO_PREV + 1] = e2
    cs[CS_ENC] = e1
    cs[CS_ENC + 1] = e2
    if r == r2:  # eq. (14); one radius, as before per-wheel radii existed
        ds = r * (a1 + a2) / 2.0
        dth = r * (a1 - a2) / (2.0 * ll)
    else:
        ds = (r * a1 + r2 * a2) / 2.0
        dth = (r * a1 - r2 * a2) / (2.0 * ll)
    th = cs[CS_TH]
    heading = th + 0.5 * dth if cp[CP_MIDPOINT] != 0.0 else th
    cs[CS_XB] += ds * math.cos(heading)  # eq. (15)
    cs[CS_YB] += ds * math.sin(heading)
    th = th + dth  # eq. (16)
    cs[CS_TH] = th
    c = math.cos(th)
    s = math.sin(th)
    px = cs[CS_XB] - dd * c  # eq. (3)
    py = cs[CS_YB] - dd * s
    cs[CS_PX] = px
    cs[CS_PY] = py
    if control == 0:
        return 0
    dx = tx - px
    dy = ty - py
    m = max(abs(dx), abs(dy))
    dmax = cp[CP_DMAX]
    reached = 1
    if m > dmax:  # d_max rule
        dx *= dmax / m
        dy *= dmax / m
        reached = 0
        cs[CS_N_DMAX] += 1
    u = (dx * s - dy * c) / dd
    u = min(1.0, max(-1.0, u))
    domega = math.asin(u)  # eq. (11)
    dbig = dd * math.cos(domega) - dd + dx * c + dy * s  # eq. (12)
    t1 = (dbig + ll * domega) * (cpr / (_TWO_PI * r))  # eq. (13), in counts
    t2 = (dbig - ll * domega) * (cpr / (_TWO_PI * r2))
    mm = max(abs(t1), abs(t2))
    wmax = cp[CP_WSTEP]
    if mm > wmax:
        t1 *= wmax / mm
        t2 *= wmax / mm
        reached = 0
        cs[CS_N_CLAMP] += 1
    cs[CS_SP] += t1
    cs[CS_SP + 1] += t2
    cs[CS_DX] = dx
    cs[CS_DY] = dy
    cs[CS_DOMEGA] = domega
    cs[CS_DS] = dbig
    cs[CS_DT] = t1
    cs[CS_DT + 1] = t2
    return reached


@njit(cache=True)
def _pid(cs: NDArray[np.float64], cp: NDArray[np.float64], w: int, enc: float) -> float:
    e = cs[CS_SP + w] - enc
    dmeas = enc - cs[CS_PREV + w]
    cs[CS_PREV + w] = enc
    df = cs[CS_DFILT + w]
    df += cp[CP_DALPHA] * (dmeas - df)
    cs[CS_DFILT + w] = df
    integ = cs[CS_INTEG + w]
    u = cp[CP_KP] * e + integ - cp[CP_KD] * df
    pmax = cp[CP_PWM_MAX]
    pwm = min(pmax, max(-pmax, u))
    if not ((u > pmax and e > 0) or (u < -pmax and e < 0)):
        cs[CS_INTEG + w] = min(pmax, max(-pmax, integ + cp[CP_KI] * e))
    cs[CS_PWM + w] = pwm
    return pwm


@njit(cache=True)
def tick_run(
    n: int,
    cs: NDArray[np.float64],
    cp: NDArray[np.float64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    path: NDArray[np.float64],
    contact: float,
    traj: int,
    tx: float,
    ty: float,
    control: int,
    regs: NDArray[np.float64],
) -> int:
    """``n`` Ts periods from a strobe, as :func:`firmware_model.ctrl_fixed.tick_run` (same
    latencies; ``regs`` is ignored: the float controller has no architectural registers)."""
    reached = 0
    for j in range(n):
        e1 = float(encoder(ps, fp, 0))
        e2 = float(encoder(ps, fp, 1))
        old1 = cs[CS_PWM]
        old2 = cs[CS_PWM + 1]
        p1 = _pid(cs, cp, 0, e1)
        p2 = _pid(cs, cp, 1, e2)
        if j == 0 and traj:
            reached = traj_tick(cs, cp, ps, fp, tx, ty, control)
        x, y = pen_position(ps, fp)
        plant_step_latched(ps, fp, old1, old2, p1, p2)
        path[j, 0] = x
        path[j, 1] = y
        path[j, 2] = contact
    return reached


@njit(cache=True)
def servo_run(
    n: int,
    cs: NDArray[np.float64],
    cp: NDArray[np.float64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    path: NDArray[np.float64],
    pos: int,
    contact: float,
) -> int:
    """``n`` Ts periods of PID + plant, as :func:`firmware_model.ctrl_fixed.servo_run`."""
    none = np.zeros((0, 1))
    tick_run(n, cs, cp, ps, fp, path[pos:], contact, 0, 0.0, 0.0, 0, none)
    return pos + n
