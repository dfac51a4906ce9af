"""The fixed-point controller datapath: wheel PID (Ts), odometry and trajectory law (Tc).

Integers only (int64 containers, every register kept to its declared width, every product
through :func:`~firmware_model.fixedpoint.mul_s` at its declared width, qformats).  The
arithmetic lives in two plant-free steps that take integer encoder counts:

* :func:`traj_step` at each Tc: odometry eqs. (14)-(16) from the encoder counters, the pen
  estimate of eq. (3), then (if the device is executing) the d_max rule, eqs. (11)-(13), the
  ΔΘmax clamp and the accumulation into the absolute wheel set-points;
* :func:`pid_step` at each Ts: each wheel's PID (position error, derivative on measurement,
  conditional-integration anti-windup, output saturated to ±pwm_max).

Kernels around them: :func:`tick_run` (what the device core calls once per run of Ts
periods: the PID and, on a Tc strobe, the law on the same encoder snapshot, then the plant
over the Ts with the PWM latency, :func:`firmware_model.plant.plant_step_latched`),
:func:`pure_run` (counts in, one row of :data:`~firmware_model.ctrl_layout.ARCH_REGISTERS`
per tick out, no plant: :mod:`firmware_model.datapath`), and :func:`traj_tick` /
:func:`servo_run` (the same steps reading the encoders from a plant state).

Register overflow: the ``checked`` registers (qformats) set bits of the sticky ``CS_FLAGS``
word when a value does not fit, and saturate; tests assert the word stays 0.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model.ctrl_layout import (
    ARCH_INDEX,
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
    CS_REACHED,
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
    mul_s,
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
from firmware_model.plant import encoder, pen_position, plant_step_latched
from firmware_model.qformats import (
    ACC_BITS,
    ANGLE_BITS,
    COUNT_BITS,
    DANGLE_BITS,
    DCOUNT_BITS,
    DIFF_BITS,
    DPOS_BITS,
    EQ13_SUM_BITS,
    GAIN_FRAC,
    K_DS_FRAC,
    K_DT_FRAC,
    K_SC_FRAC,
    P_CLAMP_SCALE,
    P_DMAX_SCALE,
    P_EQ13_S,
    P_EQ13_W,
    P_LAW_INV_D,
    P_LAW_TRIG,
    P_ODO_DS,
    P_ODO_DT,
    P_ODO_STEP,
    P_PID_KD,
    P_PID_KI,
    P_PID_KP,
    P_POSE_D,
    P_VERS_D,
    P_VERS_SQ,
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
    dc = rshift_round(mul_s(d, cos_angle(th), P_POSE_D), TRIG_FRAC)
    ds = rshift_round(mul_s(d, sin_angle(th), P_POSE_D), TRIG_FRAC)
    cs[CS_XB] = _checked(cs, px + dc, POS_BITS, FLAG_POSE)
    cs[CS_YB] = _checked(cs, py + ds, POS_BITS, FLAG_POSE)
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
    """:func:`traj_step` on the encoder counters of plant state ``ps``."""
    return traj_step(cs, ip, encoder(ps, fp, 0), encoder(ps, fp, 1), tx, ty, control)


@njit(cache=True)
def traj_step(
    cs: NDArray[np.int64], ip: NDArray[np.int64], e1: int, e2: int, tx: int, ty: int, control: int
) -> int:
    """One Tc on counters (e1, e2): odometry, then (``control``) one law step toward target
    (tx, ty) in POS.

    Returns 1 if the step reaches the target (it was within d_max and not clamped), else 0
    (also kept in ``cs[CS_REACHED]``).
    """
    # Eq. (14): wheel increments since the last tick, wrapped counter difference.
    d1 = _checked(cs, wrap_s(e1 - cs[CS_ODO_PREV], COUNT_BITS), DCOUNT_BITS, FLAG_ODOMETRY)
    d2 = _checked(cs, wrap_s(e2 - cs[CS_ODO_PREV + 1], COUNT_BITS), DCOUNT_BITS, FLAG_ODOMETRY)
    cs[CS_ODO_PREV] = e1
    cs[CS_ODO_PREV + 1] = e2
    cs[CS_ENC] = e1
    cs[CS_ENC + 1] = e2
    # Per-wheel radii: d1 K1 ± d2 K2 (= (d1 ± d2) K exactly when the radii are equal).
    ds = mul_s(d1, ip[IP_K_DS], P_ODO_DS) + mul_s(d2, ip[IP_K_DS2], P_ODO_DS)
    ds = _checked(cs, rshift_round(ds, K_DS_FRAC), DPOS_BITS, FLAG_ODOMETRY)
    dth = mul_s(d1, ip[IP_K_DT], P_ODO_DT) - mul_s(d2, ip[IP_K_DT2], P_ODO_DT)
    dth = wrap_s(rshift_round(dth, K_DT_FRAC), DANGLE_BITS)
    # Eq. (15) at θ(k-1) (paper) or at the mid-step heading θ(k-1) + Δθ/2.
    th = cs[CS_TH]
    heading = wrap_u(th + (dth >> 1), ANGLE_BITS) if ip[IP_MIDPOINT] else th
    sx = rshift_round(mul_s(ds, cos_angle(heading), P_ODO_STEP), TRIG_FRAC)
    sy = rshift_round(mul_s(ds, sin_angle(heading), P_ODO_STEP), TRIG_FRAC)
    cs[CS_XB] = _checked(cs, cs[CS_XB] + sx, POS_BITS, FLAG_POSE)
    cs[CS_YB] = _checked(cs, cs[CS_YB] + sy, POS_BITS, FLAG_POSE)
    # Eq. (16).
    th = wrap_u(th + dth, ANGLE_BITS)
    cs[CS_TH] = th
    c = cos_angle(th)
    s = sin_angle(th)
    # Eq. (3): pen estimate.
    dd = ip[IP_D_POS]
    px = cs[CS_XB] - rshift_round(mul_s(dd, c, P_POSE_D), TRIG_FRAC)
    py = cs[CS_YB] - rshift_round(mul_s(dd, s, P_POSE_D), TRIG_FRAC)
    px = _checked(cs, px, POS_BITS, FLAG_POSE)
    py = _checked(cs, py, POS_BITS, FLAG_POSE)
    cs[CS_PX] = px
    cs[CS_PY] = py
    cs[CS_REACHED] = 0
    if control == 0:
        return 0
    # d_max rule (section 3.2): a target too far away becomes an intermediate one.
    dx = _checked(cs, tx - px, DIFF_BITS, FLAG_TARGET)
    dy = _checked(cs, ty - py, DIFF_BITS, FLAG_TARGET)
    m = max(abs(dx), abs(dy))
    dmax = ip[IP_DMAX]
    reached = 1
    if m > dmax:
        dx = div_trunc(mul_s(dx, dmax, P_DMAX_SCALE), m)
        dy = div_trunc(mul_s(dy, dmax, P_DMAX_SCALE), m)
        reached = 0
        cs[CS_N_DMAX] = wrap_u(cs[CS_N_DMAX] + 1, 32)
    # Eq. (11): ΔΩ = asin((Δx sin θ - Δy cos θ) / D), the division as a reciprocal multiply.
    num = mul_s(dx, s, P_LAW_TRIG) - mul_s(dy, c, P_LAW_TRIG)
    num = _checked(cs, num, ACC_BITS, FLAG_LAW)
    u = rshift_round(mul_s(rshift_round(num, 16), ip[IP_INV_D], P_LAW_INV_D), 28)
    u = sat_sym(u, _UNIT_ONE)
    domega = asin_unit(u)
    # Eq. (12) with D cos ΔΩ - D = -2 D sin²(ΔΩ/2) (exact identity, keeps precision).
    sh = sin_angle(wrap_u(domega >> 1, ANGLE_BITS))
    vers = rshift_round(mul_s(sh, sh, P_VERS_SQ), TRIG_FRAC)
    acc = mul_s(dx, c, P_LAW_TRIG) + mul_s(dy, s, P_LAW_TRIG) - 2 * mul_s(dd, vers, P_VERS_D)
    acc = _checked(cs, acc, ACC_BITS, FLAG_LAW)
    dbig = _checked(cs, rshift_round(acc, TRIG_FRAC), DPOS_BITS, FLAG_LAW)
    # Eq. (13) in encoder counts: ΔΘ = ΔS · CPR/(2πr) ± ΔΩ · L CPR/(r 2^32).
    a = mul_s(dbig, ip[IP_K_SC], P_EQ13_S)
    b = mul_s(domega, ip[IP_K_WC], P_EQ13_W)
    a2 = mul_s(dbig, ip[IP_K_SC2], P_EQ13_S)
    b2 = mul_s(domega, ip[IP_K_WC2], P_EQ13_W)
    t1 = rshift_round(wrap_s(a + b, EQ13_SUM_BITS), K_SC_FRAC)
    t2 = rshift_round(wrap_s(a2 - b2, EQ13_SUM_BITS), K_SC_FRAC)
    t1 = _checked(cs, t1, DCOUNT_BITS, FLAG_LAW)
    t2 = _checked(cs, t2, DCOUNT_BITS, FLAG_LAW)
    # ΔΘmax: scale both increments by the same factor (keeps the step's direction).
    mm = max(abs(t1), abs(t2))
    wmax = ip[IP_WSTEP]
    if mm > wmax:
        t1 = div_trunc(mul_s(t1, wmax, P_CLAMP_SCALE), mm)
        t2 = div_trunc(mul_s(t2, wmax, P_CLAMP_SCALE), mm)
        reached = 0
        cs[CS_N_CLAMP] = wrap_u(cs[CS_N_CLAMP] + 1, 32)
    cs[CS_SP] = wrap_s(cs[CS_SP] + t1, COUNT_BITS)
    cs[CS_SP + 1] = wrap_s(cs[CS_SP + 1] + t2, COUNT_BITS)
    cs[CS_DX] = dx
    cs[CS_DY] = dy
    cs[CS_DOMEGA] = domega
    cs[CS_DS] = dbig
    cs[CS_DT] = t1
    cs[CS_DT + 1] = t2
    cs[CS_REACHED] = reached
    return reached


@njit(cache=True, inline="always")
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
    dterm = rshift_round(mul_s(ip[IP_KD], df, P_PID_KD), GAIN_FRAC)
    acc = _checked(cs, mul_s(ip[IP_KP], e, P_PID_KP) + integ - dterm, PID_ACC_BITS, FLAG_PID)
    u = rshift_round(acc, GAIN_FRAC)
    pmax = ip[IP_PWM_MAX]
    pwm = sat_sym(u, pmax)
    # Anti-windup by conditional integration: freeze I while saturated in e's direction.
    if not ((u > pmax and e > 0) or (u < -pmax and e < 0)):
        cs[CS_INTEG + w] = sat_sym(integ + mul_s(ip[IP_KI], e, P_PID_KI), ip[IP_INTEG_MAX])
    cs[CS_PWM + w] = pwm
    return pwm


@njit(cache=True, inline="always")
def pid_step(cs: NDArray[np.int64], ip: NDArray[np.int64], e1: int, e2: int) -> None:
    """One Ts on counters (e1, e2): both wheels' PID, new duties in ``cs[CS_PWM + w]``."""
    _pid(cs, ip, 0, e1)
    _pid(cs, ip, 1, e2)


@njit(cache=True)
def export(cs: NDArray[np.int64], row: NDArray[np.int64]) -> None:
    """Copy the architectural registers (ctrl_layout.ARCH_REGISTERS) into ``row``."""
    for j in range(ARCH_INDEX.size):
        row[j] = cs[ARCH_INDEX[j]]


@njit(cache=True, inline="always")
def tick_run(
    n: int,
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    path: NDArray[np.float64],
    contact: float,
    traj: int,
    tx: int,
    ty: int,
    control: int,
    regs: NDArray[np.int64],
) -> int:
    """``n`` Ts periods from a Ts strobe; ``traj``: the first strobe is also a Tc strobe.

    Per strobe: both PIDs on the encoder snapshot (with the set-points committed before it),
    then on a Tc strobe the law and odometry on the same snapshot (their results are the
    registers at strobe + L_TRAJ, before the next PID), then the plant over the Ts: the old
    duties for L_PID cycles, the new ones after.  ``path[j] = (x_mm, y_mm, contact)`` is the
    pen tip at the j-th strobe; ``regs[j]`` (if ``regs`` has rows) the registers after it.
    Returns the law's ``reached`` (0 without a Tc strobe).
    """
    reached = 0
    for j in range(n):
        e1 = encoder(ps, fp, 0)
        e2 = encoder(ps, fp, 1)
        old1 = cs[CS_PWM]
        old2 = cs[CS_PWM + 1]
        pid_step(cs, ip, e1, e2)
        if j == 0 and traj:
            reached = traj_step(cs, ip, e1, e2, tx, ty, control)
        x, y = pen_position(ps, fp)
        plant_step_latched(
            ps, fp, float(old1), float(old2), float(cs[CS_PWM]), float(cs[CS_PWM + 1])
        )
        path[j, 0] = x
        path[j, 1] = y
        path[j, 2] = contact
        if regs.shape[0]:
            export(cs, regs[j])
    return reached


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
    """``n`` Ts periods of PID + plant without a Tc strobe (:func:`tick_run`), the pen path
    from ``path[pos]``.  Returns the new fill position."""
    none = np.zeros((0, ARCH_INDEX.size), dtype=np.int64)
    tick_run(n, cs, ip, ps, fp, path[pos:], contact, 0, 0, 0, 0, none)
    return pos + n


@njit(cache=True)
def pure_run(
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    enc: NDArray[np.int64],
    traj: NDArray[np.int64],
    target: NDArray[np.int64],
    regs: NDArray[np.int64],
) -> None:
    """Ticks k = 0 .. len(enc) - 1 on counters ``enc[k]``, no plant: the PIDs, then where
    ``traj[k]`` the law toward ``target[k] = (tx, ty, control)``; ``regs[k]`` the registers
    after tick k."""
    for k in range(enc.shape[0]):
        pid_step(cs, ip, enc[k, 0], enc[k, 1])
        if traj[k]:
            traj_step(cs, ip, enc[k, 0], enc[k, 1], target[k, 0], target[k, 1], target[k, 2])
        export(cs, regs[k])
