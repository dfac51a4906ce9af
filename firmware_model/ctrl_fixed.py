"""The fixed-point controller datapath: wheel PID (Ts), odometry and trajectory law (Tc).

Integers only (int64 containers, every register kept to its declared width, qformats).  The
device core (:mod:`firmware_model.device`) calls two jitted kernels:

* :func:`traj_tick` at each Tc: odometry eqs. (14)-(16) from the encoder counters, the pen
  estimate of eq. (3), then (if the device is executing) the d_max rule, eqs. (11)-(13), the
  ΔΘmax clamp and the accumulation into the absolute wheel set-points.
* :func:`servo_run` for ``n`` Ts periods: per period, each wheel's PID (position error,
  derivative on measurement, conditional-integration anti-windup, output saturated to
  ±pwm_max) and one plant step (:func:`firmware_model.plant.plant_step`), recording the true
  pen path.

Register overflow: the ``checked`` registers (qformats) set bits of the sticky ``CS_FLAGS``
word when a value does not fit, and saturate; tests assert the word stays 0.
"""

from __future__ import annotations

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
    CS_FLAGS,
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
    FLAG_LAW,
    FLAG_ODOMETRY,
    FLAG_PID,
    FLAG_POSE,
    FLAG_TARGET,
)
from firmware_model.fixedpoint import (
    div_trunc,
    ovf_s,
    rshift_round,
    sat_s,
    sat_sym,
    wrap_s,
    wrap_u,
)
from firmware_model.luts import asin_unit, cos_angle, sin_angle
from firmware_model.params import (
    IP_D_POS,
    IP_DMAX,
    IP_DSHIFT,
    IP_INTEG_MAX,
    IP_INV_D,
    IP_K_DS,
    IP_K_DS2,
    IP_K_DT,
    IP_K_DT2,
    IP_K_SC,
    IP_K_SC2,
    IP_K_WC,
    IP_K_WC2,
    IP_KD,
    IP_KI,
    IP_KP,
    IP_MIDPOINT,
    IP_PWM_MAX,
    IP_WSTEP,
)
from firmware_model.plant import encoder, pen_position, plant_step
from firmware_model.qformats import (
    ACC_BITS,
    ANGLE_BITS,
    COUNT_BITS,
    DANGLE_BITS,
    DCOUNT_BITS,
    DIFF_BITS,
    DPOS_BITS,
    GAIN_FRAC,
    K_DS_FRAC,
    K_DT_FRAC,
    K_SC_FRAC,
    PID_ACC_BITS,
    POS_BITS,
    SPEED_BITS,
    TRIG_FRAC,
    UNIT_FRAC,
)

_UNIT_ONE = 1 << UNIT_FRAC


@njit(cache=True)
def _checked(cs: NDArray[np.int64], x: int, bits: int, flag: int) -> int:
    if ovf_s(x, bits):
        cs[CS_FLAGS] |= flag
        return sat_s(x, bits)
    return x


@njit(cache=True)
def set_pose(
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    px: int,
    py: int,
    th: int,
) -> None:
    """Odometry := pen (px, py) POS, yaw ``th`` ANGLE; re-latch the encoder baselines."""
    th = wrap_u(th, ANGLE_BITS)
    d = ip[IP_D_POS]
    cs[CS_TH] = th
    cs[CS_PX] = px
    cs[CS_PY] = py
    cs[CS_XB] = _checked(cs, px + rshift_round(d * cos_angle(th), TRIG_FRAC), POS_BITS, FLAG_POSE)
    cs[CS_YB] = _checked(cs, py + rshift_round(d * sin_angle(th), TRIG_FRAC), POS_BITS, FLAG_POSE)
    for w in range(2):
        e = encoder(ps, fp, w)
        cs[CS_ODO_PREV + w] = e
        cs[CS_ENC + w] = e


@njit(cache=True)
def freeze(cs: NDArray[np.int64], ps: NDArray[np.float64], fp: NDArray[np.float64]) -> None:
    """Set-points := the wheels' present encoder counts, integrators cleared (ESTOP, reset)."""
    for w in range(2):
        e = encoder(ps, fp, w)
        cs[CS_SP + w] = e
        cs[CS_PREV + w] = e
        cs[CS_ENC + w] = e
        cs[CS_INTEG + w] = 0
        cs[CS_DFILT + w] = 0


@njit(cache=True)
def traj_tick(
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    tx: int,
    ty: int,
    control: int,
) -> int:
    """One Tc: odometry, then (``control``) one law step toward target (tx, ty) in POS.

    Returns 1 if the step reaches the target (it was within d_max and not clamped), else 0.
    """
    # Eq. (14): wheel increments since the last tick, wrapped counter difference.
    e1 = encoder(ps, fp, 0)
    e2 = encoder(ps, fp, 1)
    d1 = _checked(cs, wrap_s(e1 - cs[CS_ODO_PREV], COUNT_BITS), DCOUNT_BITS, FLAG_ODOMETRY)
    d2 = _checked(cs, wrap_s(e2 - cs[CS_ODO_PREV + 1], COUNT_BITS), DCOUNT_BITS, FLAG_ODOMETRY)
    cs[CS_ODO_PREV] = e1
    cs[CS_ODO_PREV + 1] = e2
    cs[CS_ENC] = e1
    cs[CS_ENC + 1] = e2
    # Per-wheel radii: d1 K1 ± d2 K2 (= (d1 ± d2) K exactly when the radii are equal).
    ds = _checked(
        cs,
        rshift_round(d1 * ip[IP_K_DS] + d2 * ip[IP_K_DS2], K_DS_FRAC),
        DPOS_BITS,
        FLAG_ODOMETRY,
    )
    dth = wrap_s(rshift_round(d1 * ip[IP_K_DT] - d2 * ip[IP_K_DT2], K_DT_FRAC), DANGLE_BITS)
    # Eq. (15) at θ(k-1) (paper) or at the mid-step heading θ(k-1) + Δθ/2.
    th = cs[CS_TH]
    heading = wrap_u(th + (dth >> 1), ANGLE_BITS) if ip[IP_MIDPOINT] else th
    cs[CS_XB] = _checked(
        cs, cs[CS_XB] + rshift_round(ds * cos_angle(heading), TRIG_FRAC), POS_BITS, FLAG_POSE
    )
    cs[CS_YB] = _checked(
        cs, cs[CS_YB] + rshift_round(ds * sin_angle(heading), TRIG_FRAC), POS_BITS, FLAG_POSE
    )
    # Eq. (16).
    th = wrap_u(th + dth, ANGLE_BITS)
    cs[CS_TH] = th
    c = cos_angle(th)
    s = sin_angle(th)
    # Eq. (3): pen estimate.
    dd = ip[IP_D_POS]
    px = _checked(cs, cs[CS_XB] - rshift_round(dd * c, TRIG_FRAC), POS_BITS, FLAG_POSE)
    py = _checked(cs, cs[CS_YB] - rshift_round(dd * s, TRIG_FRAC), POS_BITS, FLAG_POSE)
    cs[CS_PX] = px
    cs[CS_PY] = py
    if control == 0:
        return 0
    # d_max rule (section 3.2): a target too far away becomes an intermediate one.
    dx = _checked(cs, tx - px, DIFF_BITS, FLAG_TARGET)
    dy = _checked(cs, ty - py, DIFF_BITS, FLAG_TARGET)
    m = max(abs(dx), abs(dy))
    dmax = ip[IP_DMAX]
    reached = 1
    if m > dmax:
        dx = div_trunc(dx * dmax, m)
        dy = div_trunc(dy * dmax, m)
        reached = 0
        cs[CS_N_DMAX] += 1
    # Eq. (11): ΔΩ = asin((Δx sin θ - Δy cos θ) / D), the division as a reciprocal multiply.
    num = _checked(cs, dx * s - dy * c, ACC_BITS, FLAG_LAW)
    u = rshift_round(rshift_round(num, 16) * ip[IP_INV_D], 28)
    u = sat_sym(u, _UNIT_ONE)
    domega = asin_unit(u)
    # Eq. (12) with D cos ΔΩ - D = -2 D sin²(ΔΩ/2) (exact identity, keeps precision).
    sh = sin_angle(wrap_u(domega >> 1, ANGLE_BITS))
    vers = rshift_round(sh * sh, TRIG_FRAC)
    acc = _checked(cs, dx * c + dy * s - 2 * dd * vers, ACC_BITS, FLAG_LAW)
    dbig = _checked(cs, rshift_round(acc, TRIG_FRAC), DPOS_BITS, FLAG_LAW)
    # Eq. (13) in encoder counts: ΔΘ = ΔS · CPR/(2πr) ± ΔΩ · L CPR/(r 2^32).
    a = dbig * ip[IP_K_SC]
    b = domega * ip[IP_K_WC]
    a2 = dbig * ip[IP_K_SC2]
    b2 = domega * ip[IP_K_WC2]
    t1 = _checked(cs, rshift_round(a + b, K_SC_FRAC), DCOUNT_BITS, FLAG_LAW)
    t2 = _checked(cs, rshift_round(a2 - b2, K_SC_FRAC), DCOUNT_BITS, FLAG_LAW)
    # ΔΘmax: scale both increments by the same factor (keeps the step's direction).
    mm = max(abs(t1), abs(t2))
    wmax = ip[IP_WSTEP]
    if mm > wmax:
        t1 = div_trunc(t1 * wmax, mm)
        t2 = div_trunc(t2 * wmax, mm)
        reached = 0
        cs[CS_N_CLAMP] += 1
    cs[CS_SP] = wrap_s(cs[CS_SP] + t1, COUNT_BITS)
    cs[CS_SP + 1] = wrap_s(cs[CS_SP + 1] + t2, COUNT_BITS)
    cs[CS_DX] = dx
    cs[CS_DY] = dy
    cs[CS_DOMEGA] = domega
    cs[CS_DS] = dbig
    cs[CS_DT] = t1
    cs[CS_DT + 1] = t2
    return reached


@njit(cache=True)
def _pid(cs: NDArray[np.int64], ip: NDArray[np.int64], w: int, enc: int) -> int:
    e = sat_s(wrap_s(cs[CS_SP + w] - enc, COUNT_BITS), DCOUNT_BITS)
    dmeas = sat_s(wrap_s(enc - cs[CS_PREV + w], COUNT_BITS), DCOUNT_BITS)
    cs[CS_PREV + w] = enc
    # Measured speed through a first-order low-pass y += (x - y) / 2^shift (Q16).
    df = cs[CS_DFILT + w]
    shift = ip[IP_DSHIFT]
    if shift == 0:
        df = dmeas << GAIN_FRAC
    else:
        df += rshift_round((dmeas << GAIN_FRAC) - df, shift)
    df = _checked(cs, df, SPEED_BITS, FLAG_PID)
    cs[CS_DFILT + w] = df
    integ = cs[CS_INTEG + w]
    dterm = rshift_round(ip[IP_KD] * df, GAIN_FRAC)
    acc = _checked(cs, ip[IP_KP] * e + integ - dterm, PID_ACC_BITS, FLAG_PID)
    u = rshift_round(acc, GAIN_FRAC)
    pmax = ip[IP_PWM_MAX]
    pwm = sat_sym(u, pmax)
    # Anti-windup by conditional integration: freeze I while saturated in e's direction.
    if not ((u > pmax and e > 0) or (u < -pmax and e < 0)):
        cs[CS_INTEG + w] = sat_sym(integ + ip[IP_KI] * e, ip[IP_INTEG_MAX])
    cs[CS_PWM + w] = pwm
    return pwm


@njit(cache=True)
def servo_run(
    n: int,
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    path: NDArray[np.float64],
    pos: int,
    contact: float,
) -> int:
    """``n`` Ts periods of PID + plant; ``path[pos + j] = (x_mm, y_mm, contact)`` is the pen
    tip at the j-th PID tick (before that period's plant step).  Returns the new fill position.
    """
    for _ in range(n):
        e1 = encoder(ps, fp, 0)
        e2 = encoder(ps, fp, 1)
        p1 = _pid(cs, ip, 0, e1)
        p2 = _pid(cs, ip, 1, e2)
        x, y = pen_position(ps, fp)
        plant_step(ps, fp, float(p1), float(p2))
        path[pos, 0] = x
        path[pos, 1] = y
        path[pos, 2] = contact
        pos += 1
    return pos
