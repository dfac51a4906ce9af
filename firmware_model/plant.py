"""The float64 plant: two DC gearmotors, quadrature encoders and the differential-drive body.

Separate from the controller and deliberately not fixed point.  Per wheel, a two-state DC
motor (armature current i, shaft speed ω) plus shaft angle θm::

    La di/dt = V - R i - Ke ω        J dω/dt = Kt i - b ω        dθm/dt = ω

with ``Kt = Ke`` (SI).  Constants come from the profile (see :mod:`firmware_model.profile`):
``Ke = (V - R i_nl) / ω_nl`` so the unloaded motor at full supply runs at exactly the paper's
4290 rpm with the stated no-load current; ``b = Kt i_nl / ω_nl`` absorbs that current as
viscous friction; ``J = τm Kt Ke / R`` gives the stated mechanical time constant.  The PWM
duty is averaged (a 24 kHz PWM is far faster than τe = La/R): ``V = supply · pwm / pwm_max``,
piecewise constant; the linear system is integrated *exactly* by its matrix exponential
(zero-order hold, :func:`motor_matrices`).  :func:`plant_step` holds one pair of duties over a
whole Ts; :func:`plant_step_latched` is the device's Ts: the previous duties for the first
``L_PID`` cycles (the PID's latency, :mod:`firmware_model.latency`), the new ones for the rest,
each part an exact ZOH step.

Encoders count ``floor(θm · counts_per_rev / 2π + φ)``, with a per-wheel phase ``φ ∈ [0, 1)``
drawn from the seed (where in its first count the shaft starts).  Counts wrap as the 32-bit
hardware counter does.

The body moves, over each step, along the circular arc that the two wheel increments define
(constant curvature; exact for wheel speeds in constant ratio over the step, never Euler):
``Δs = r (Δφ1 + Δφ2) / 2``, ``Δθ = r (Δφ1 - Δφ2) / 2L`` and a chord ``Δs · sin(Δθ/2)/(Δθ/2)``
at heading ``θ + Δθ/2`` (eqs. 1-2 integrated).  The pen tip is eq. (3):
``(x, y) = (x_b, y_b) - D (cos θ, sin θ)``.  Wheel 1 is the one whose forward motion turns
the robot counter-clockwise (eq. 2).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.linalg import expm

from firmware_model.fixedpoint import wrap_s
from firmware_model.latency import L_PID
from firmware_model.profile import RobotProfile
from firmware_model.qformats import COUNT_BITS

# Plant state vector ``ps`` (float64): per wheel w: current, speed, shaft angle at 3w..3w+2.
PS_I = 0
PS_W = 1
PS_TH = 2
PS_XB = 6
PS_YB = 7
PS_YAW = 8
PS_PHASE1 = 9
PS_PHASE2 = 10
PS_SIZE = 11

# Plant parameters ``fp`` (float64).
FP_AD = 0  # 3x3 ZOH state matrix, row major (the θm column is exactly e3)
FP_BD = 9  # 3 ZOH input column
FP_V_PER_PWM = 12
FP_COUNTS_PER_RAD = 13  # encoder counts per motor-shaft radian
FP_GEAR = 14
FP_R = 15
FP_L = 16
FP_D = 17
FP_HEAD = 18  # ZOH matrices (9 state, 3 input) over the first L_PID cycles of a Ts
FP_TAIL = 30  # ... and over the remaining Ts - L_PID cycles
FP_SIZE = 42


def motor_constants(p: RobotProfile) -> dict[str, float]:
    """Ke (= Kt), R, La, b and J fitted to the profile (SI units)."""
    w_nl = p.motor_no_load_rpm * 2.0 * math.pi / 60.0
    r = p.motor_resistance_ohm
    ke = (p.supply_v - r * p.motor_no_load_current_a) / w_nl
    b = ke * p.motor_no_load_current_a / w_nl
    j = p.mech_time_constant_ms * 1e-3 * ke * ke / r
    return {"ke": ke, "kt": ke, "r": r, "la": p.motor_inductance_mh * 1e-3, "b": b, "j": j}


def motor_matrices(
    p: RobotProfile, cycles: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold discretisation ``(Ad, Bd)`` of one motor over ``cycles`` clock
    cycles (default: Ts)."""
    c = motor_constants(p)
    a = np.array(
        [
            [-c["r"] / c["la"], -c["ke"] / c["la"], 0.0],
            [c["kt"] / c["j"], -c["b"] / c["j"], 0.0],
            [0.0, 1.0, 0.0],
        ]
    )
    bvec = np.array([1.0 / c["la"], 0.0, 0.0])
    m = np.zeros((4, 4))
    ts = (p.ts_cycles if cycles is None else cycles) / p.clock_hz
    m[:3, :3] = a * ts
    m[:3, 3] = bvec * ts
    e = expm(m)
    ad = e[:3, :3].copy()
    ad[:, 2] = (0.0, 0.0, 1.0)  # θm does not feed back: keep the column exact
    return ad, e[:3, 3].copy()


def plant_params(p: RobotProfile) -> NDArray[np.float64]:
    """The ``fp`` parameter vector of the jitted plant."""
    ad, bd = motor_matrices(p)
    fp = np.zeros(FP_SIZE)
    fp[FP_AD : FP_AD + 9] = ad.ravel()
    fp[FP_BD : FP_BD + 3] = bd
    for base, cycles in ((FP_HEAD, L_PID), (FP_TAIL, p.ts_cycles - L_PID)):
        ad, bd = motor_matrices(p, cycles)
        fp[base : base + 9] = ad.ravel()
        fp[base + 9 : base + 12] = bd
    fp[FP_V_PER_PWM] = p.supply_v / p.pwm_max
    fp[FP_COUNTS_PER_RAD] = p.encoder_counts_per_motor_rev / (2.0 * math.pi)
    fp[FP_GEAR] = float(p.gear_ratio)
    fp[FP_R] = p.r_mm
    fp[FP_L] = p.l_mm
    fp[FP_D] = p.d_mm
    return fp


def new_plant_state(seed: int) -> NDArray[np.float64]:
    """A plant at rest at the origin, with seeded encoder phases."""
    ps = np.zeros(PS_SIZE)
    phases = np.random.default_rng(seed).random(2)
    ps[PS_PHASE1] = phases[0]
    ps[PS_PHASE2] = phases[1]
    return ps


def place(
    ps: NDArray[np.float64], fp: NDArray[np.float64], x_mm: float, y_mm: float, yaw: float
) -> None:
    """Put the robot down with its pen tip at (x, y) and yaw ``yaw``; motors at rest."""
    d = fp[FP_D]
    ps[PS_XB] = x_mm + d * math.cos(yaw)
    ps[PS_YB] = y_mm + d * math.sin(yaw)
    ps[PS_YAW] = yaw
    for w in range(2):
        ps[3 * w + PS_I] = 0.0
        ps[3 * w + PS_W] = 0.0


@njit(cache=True)
def encoder(ps: NDArray[np.float64], fp: NDArray[np.float64], w: int) -> int:
    """Wheel ``w``'s 32-bit encoder counter."""
    count = math.floor(ps[3 * w + PS_TH] * fp[FP_COUNTS_PER_RAD] + ps[PS_PHASE1 + w])
    return wrap_s(count, COUNT_BITS)


@njit(cache=True)
def pen_position(ps: NDArray[np.float64], fp: NDArray[np.float64]) -> tuple[float, float]:
    """True pen tip (x, y) in mm, eq. (3)."""
    d = fp[FP_D]
    yaw = ps[PS_YAW]
    return ps[PS_XB] - d * math.cos(yaw), ps[PS_YB] - d * math.sin(yaw)


@njit(cache=True)
def _advance(
    ps: NDArray[np.float64], fp: NDArray[np.float64], m: int, pwm1: float, pwm2: float
) -> None:
    """Advance the plant by the step whose ZOH matrices start at ``fp[m]``, duties held."""
    dphi0 = 0.0
    dphi1 = 0.0
    for w in range(2):
        v = (pwm1 if w == 0 else pwm2) * fp[FP_V_PER_PWM]
        k = 3 * w
        i = ps[k + PS_I]
        om = ps[k + PS_W]
        th = ps[k + PS_TH]
        ps[k + PS_I] = fp[m + 0] * i + fp[m + 1] * om + fp[m + 9] * v
        ps[k + PS_W] = fp[m + 3] * i + fp[m + 4] * om + fp[m + 10] * v
        th_new = fp[m + 6] * i + fp[m + 7] * om + th + fp[m + 11] * v
        ps[k + PS_TH] = th_new
        if w == 0:
            dphi0 = (th_new - th) / fp[FP_GEAR]
        else:
            dphi1 = (th_new - th) / fp[FP_GEAR]
    r = fp[FP_R]
    ds = r * (dphi0 + dphi1) * 0.5
    dyaw = r * (dphi0 - dphi1) / (2.0 * fp[FP_L])
    h = 0.5 * dyaw
    sinc = 1.0 - h * h / 6.0 if abs(h) < 0.0001 else math.sin(h) / h
    heading = ps[PS_YAW] + h
    chord = ds * sinc
    ps[PS_XB] += chord * math.cos(heading)
    ps[PS_YB] += chord * math.sin(heading)
    ps[PS_YAW] += dyaw


@njit(cache=True)
def plant_step(ps: NDArray[np.float64], fp: NDArray[np.float64], pwm1: float, pwm2: float) -> None:
    """Advance the plant by one Ts with PWM duties ``pwm1``, ``pwm2`` (in PWM LSB) held."""
    _advance(ps, fp, FP_AD, pwm1, pwm2)


@njit(cache=True)
def plant_step_latched(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    old1: float,
    old2: float,
    new1: float,
    new2: float,
) -> None:
    """One Ts from a PID strobe: duties ``old`` for L_PID cycles, then ``new`` until the next."""
    _advance(ps, fp, FP_HEAD, old1, old2)
    _advance(ps, fp, FP_TAIL, new1, new2)
