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
each part an exact ZOH step (a non-ideal plant averages the two over its first sub-step).

Encoders count ``floor(θm · counts_per_rev / 2π + φ)``, with a per-wheel phase ``φ ∈ [0, 1)``
drawn from the seed (where in its first count the shaft starts).  Counts wrap as the 32-bit
hardware counter does.

The body moves, over each Ts, along the circular arc that the two wheel increments define
(constant curvature; exact for wheel speeds in constant ratio over the step, never Euler):
``Δs = r (Δφ1 + Δφ2) / 2``, ``Δθ = r (Δφ1 - Δφ2) / 2L`` and a chord ``Δs · sin(Δθ/2)/(Δθ/2)``
at heading ``θ + Δθ/2`` (eqs. 1-2 integrated).  The pen tip is eq. (3):
``(x, y) = (x_b, y_b) - D (cos θ, sin θ)``.  Wheel 1 is the one whose forward motion turns
the robot counter-clockwise (eq. 2).
"
Plant profiles (:mod:`firmware_model.plant_profile`).  The ``ideal`` plant is the model
above, exactly.  Any other plant runs :func:`_real_step` instead, ``substeps`` sub-steps per
Ts (the profile's integration step, :data:`N_SUB` by default):

* the true wheel radii r1, r2, half wheel distance L and pen offset D of this unit (drawn
  from the plant seed) replace the believed ones in the body kinematics and eq. (3);
* each motor's current is integrated exactly over a sub-step with its speed held; the
  shaft speeds see the motor torque, viscous friction, Coulomb friction and, while stuck,
  static friction (Karnopp's stick-slip model: a shaft at rest stays there while the
  torque on it is below the breakaway torque), and the load of the pen-tip drag and the
  caster's rolling resistance, through the inertia of the rotors plus the body's mass
  and yaw inertia reflected to the motors (a coupled 2 x 2 inertia; with ``mass_kg = 0``
  the profile's lumped per-motor inertia).  PWM voltage is the plant's supply;
* the wheel follows the gear output through a dead band of ``backlash_deg`` (play
  operator): it moves only when the gear pushes it, so each reversal loses the band;
* each wheel's contact with the paper moves with the wheel's surface unless that needs an
  acceleration above the traction limit mu N / m_w (N the wheel's share of the weight,
  m_w the body mass the wheel carries, the diagonal of the reflected inertia): then the
  wheel slips and the body lags.  The motor-side load is not reduced while slipping, and
  lateral slip is not modelled;
* the body then moves along the arc of the two contact displacements, as above.

The encoders stay on the motor shafts, so backlash and slip are invisible to odometry,
as on the paper's robot.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.linalg import expm

from firmware_model.fixedpoint import wrap_s
from firmware_model.jithints import likely, unlikely
from firmware_model.latency import L_PID
from firmware_model.plant_profile import DEFAULT_SUBSTEPS, IDEAL_PLANT, PlantProfile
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
# Non-ideal plants only: wheel angles after the backlash (rad), contact ground speeds
# (mm/s), stick flags of the motors, and pen contact (1.0 while the pen touches the paper).
PS_PSI = 11  # 11..12
PS_U = 13  # 13..14
PS_STUCK = 15  # 15..16
PS_CONTACT = 17
PS_SIZE = 18

# Plant parameters ``fp`` (float64).
FP_AD = 0  # 3x3 ZOH state matrix, row major (the θm column is exactly e3)
FP_BD = 9  # 3 ZOH input column
FP_V_PER_PWM = 12
FP_COUNTS_PER_RAD = 13  # encoder counts per motor-shaft radian
FP_GEAR = 14
FP_R = 15
FP_L = 16
FP_D = 17  # the true pen offset
FP_REAL = 18  # 0: ideal plant (exact linear ZOH), 1: plant profile with imperfections
FP_H = 19  # sub-step, s
FP_EI = 20  # exp(-h R / La)
FP_KE = 21  # V s/rad = N m/A
FP_RES = 22  # ohm
FP_VISC = 23  # N m s/rad
FP_JINV = 24  # 2x2 inverse motor-space inertia, row major, 1/(kg m²), 24..27
FP_R1 = 28  # true wheel radii, mm (28..29)
FP_LT = 30  # true half wheel distance, mm
FP_BACKLASH = 31  # dead band at the wheel, rad
FP_T_COULOMB = 32  # N m at the motor shaft
FP_T_STATIC = 33
FP_AMAX = 34  # traction-limited contact acceleration per wheel, mm/s² (34..35; inf: none)
FP_F_PEN = 36  # pen drag force while down, N
FP_F_CASTER = 37  # caster rolling resistance, N
FP_HEAD = 38  # ideal plant: ZOH matrices (9 state, 3 input) over the first L_PID cycles of a Ts
FP_TAIL = 50  # ... and over the remaining Ts - L_PID cycles
FP_HEAD_W = 62  # non-ideal plant: share of its first sub-step under the previous duties
FP_NSUB = 63  # non-ideal plant: sub-steps per Ts
FP_SIZE = 64

#: Default sub-steps per Ts of a non-ideal plant (0.1 ms at Ts = 1 ms; τe = 0.5 ms); the
#: profile's ``substeps`` (``python tools/plant_substeps.py``: speed and ink against finer steps).
N_SUB = DEFAULT_SUBSTEPS
#: Speed below which drag forces fade linearly (regularised Coulomb drag), mm/s.
DRAG_V_MM_S = 1.0
G = 9.81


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
    ad, bd = _motor_matrices(p, p.ts_cycles if cycles is None else cycles)
    return ad.copy(), bd.copy()


@functools.lru_cache(maxsize=64)
def _motor_matrices(
    p: RobotProfile, cycles: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`motor_matrices`, kept per profile (a matrix exponential costs milliseconds and
    every device core needs three)."""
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
    ts = cycles / p.clock_hz
    m[:3, :3] = a * ts
    m[:3, 3] = bvec * ts
    e = expm(m)
    ad = e[:3, :3].copy()
    ad[:, 2] = (0.0, 0.0, 1.0)  # θm does not feed back: keep the column exact
    return ad, e[:3, 3].copy()


def plant_params(
    p: RobotProfile, plant: PlantProfile = IDEAL_PLANT, seed: int = 0
) -> NDArray[np.float64]:
    """The ``fp`` parameter vector of the jitted plant: robot ``p`` as unit ``seed`` of
    ``plant`` (see the module docstring)."""
    ad, bd = motor_matrices(p)
    fp = np.zeros(FP_SIZE)
    fp[FP_AD : FP_AD + 9] = ad.ravel()
    fp[FP_BD : FP_BD + 3] = bd
    fp[FP_V_PER_PWM] = p.supply_v / p.pwm_max
    fp[FP_COUNTS_PER_RAD] = p.encoder_counts_per_motor_rev / (2.0 * math.pi)
    fp[FP_GEAR] = float(p.gear_ratio)
    fp[FP_R] = p.r_mm
    fp[FP_L] = p.l_mm
    fp[FP_D] = p.d_mm
    for base, cycles in ((FP_HEAD, L_PID), (FP_TAIL, p.ts_cycles - L_PID)):
        ad, bd = motor_matrices(p, cycles)
        fp[base : base + 9] = ad.ravel()
        fp[base + 9 : base + 12] = bd
    fp[FP_HEAD_W] = min(1.0, L_PID * plant.substeps / p.ts_cycles)
    if plant.is_ideal:
        return fp
    unit = plant.unit(seed)
    c = motor_constants(p)
    n = float(p.gear_ratio)
    h = p.ts_ms * 1e-3 / plant.substeps
    fp[FP_REAL] = 1.0
    fp[FP_NSUB] = plant.substeps
    fp[FP_H] = h
    fp[FP_EI] = math.exp(-h * c["r"] / c["la"])
    fp[FP_KE] = c["ke"]
    fp[FP_RES] = c["r"]
    fp[FP_VISC] = c["b"]
    if plant.supply_v > 0:
        fp[FP_V_PER_PWM] = plant.supply_v / p.pwm_max
    r1 = p.r_mm * unit.r1_scale
    r2 = p.r_mm * unit.r2_scale
    lt = p.l_mm * unit.l_scale
    fp[FP_R1] = r1
    fp[FP_R1 + 1] = r2
    fp[FP_LT] = lt
    fp[FP_D] = p.d_mm + unit.d_offset_mm
    fp[FP_BACKLASH] = math.radians(plant.backlash_deg)
    stall = c["kt"] * p.supply_v / c["r"]
    fp[FP_T_COULOMB] = plant.coulomb_friction * stall
    fp[FP_T_STATIC] = plant.static_friction * stall
    fp[FP_F_PEN] = plant.pen_mu * plant.pen_normal_n
    fp[FP_F_CASTER] = plant.caster_drag_n
    fp[FP_AMAX : FP_AMAX + 2] = math.inf
    if plant.mass_kg > 0:
        lm = lt * 1e-3
        # Wheel-space body mass: kinetic energy m v²/2 + Iz Ω²/2, v = (u1 + u2)/2,
        # Ω = (u1 - u2)/2L.
        mw = plant.mass_kg / 4.0 * np.ones((2, 2)) + plant.yaw_inertia_kgm2 / (
            4.0 * lm * lm
        ) * np.array([[1.0, -1.0], [-1.0, 1.0]])
        ratio = np.diag([r1 * 1e-3 / n, r2 * 1e-3 / n])
        jm = plant.rotor_inertia_kgm2 * np.eye(2) + ratio @ mw @ ratio
        if plant.traction_mu > 0:
            normal = plant.drive_load_fraction * plant.mass_kg * G / 2.0
            fp[FP_AMAX : FP_AMAX + 2] = plant.traction_mu * normal / np.diag(mw) * 1e3
    else:
        jm = c["j"] * np.eye(2)
    fp[FP_JINV : FP_JINV + 4] = np.linalg.inv(jm).ravel()
    return fp


def new_plant_state(seed: int) -> NDArray[np.float64]:
    """A plant at rest at the origin, with seeded encoder phases."""
    ps = np.zeros(PS_SIZE)
    phases = np.random.default_rng(seed).random(2)
    ps[PS_PHASE1] = phases[0]
    ps[PS_PHASE2] = phases[1]
    ps[PS_STUCK : PS_STUCK + 2] = 1.0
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
        ps[PS_U + w] = 0.0
        ps[PS_STUCK + w] = 1.0  # at rest: held by static friction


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
def wheel_angle(ps: NDArray[np.float64], fp: NDArray[np.float64], w: int) -> float:
    """Wheel ``w``'s true angle (rad): after the gear, and after the backlash if any."""
    if fp[FP_REAL] != 0.0:
        return ps[PS_PSI + w]
    return ps[3 * w + PS_TH] / fp[FP_GEAR]


@njit(cache=True)
def _arc(ps: NDArray[np.float64], ds: float, dyaw: float) -> None:
    """Move the body along the arc of length ``ds`` turning by ``dyaw`` (eqs. 1-2)."""
    h = 0.5 * dyaw
    sinc = 1.0 - h * h / 6.0 if abs(h) < 0.0001 else math.sin(h) / h
    heading = ps[PS_YAW] + h
    chord = ds * sinc
    ps[PS_XB] += chord * math.cos(heading)
    ps[PS_YB] += chord * math.sin(heading)
    ps[PS_YAW] += dyaw


@njit(cache=True, inline="always")
def _advance(
    ps: NDArray[np.float64], fp: NDArray[np.float64], m: int, p1: float, p2: float
) -> None:
    """Ideal plant: advance by the step whose ZOH matrices start at ``fp[m]``, duties held."""
    dphi0 = 0.0
    dphi1 = 0.0
    for w in range(2):
        v = (p1 if w == 0 else p2) * fp[FP_V_PER_PWM]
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
    _arc(ps, r * (dphi0 + dphi1) * 0.5, r * (dphi0 - dphi1) / (2.0 * fp[FP_L]))


@njit(cache=True)
def plant_step(ps: NDArray[np.float64], fp: NDArray[np.float64], pwm1: float, pwm2: float) -> None:
    """Advance the plant by one Ts with PWM duties ``pwm1``, ``pwm2`` (in PWM LSB) held."""
    if fp[FP_REAL] != 0.0:
        _real_ts(ps, fp, pwm1, pwm2, pwm1, pwm2)
        return
    _advance(ps, fp, FP_AD, pwm1, pwm2)


@njit(cache=True, inline="always")
def plant_step_latched(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    old1: float,
    old2: float,
    new1: float,
    new2: float,
) -> None:
    """One Ts from a PID strobe: duties ``old`` for L_PID cycles, then ``new`` until the next."""
    if fp[FP_REAL] != 0.0:
        w = fp[FP_HEAD_W]
        _real_ts(ps, fp, new1, new2, w * old1 + (1.0 - w) * new1, w * old2 + (1.0 - w) * new2)
        return
    _advance(ps, fp, FP_HEAD, old1, old2)
    _advance(ps, fp, FP_TAIL, new1, new2)


@njit(cache=True)
def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True)
def _karnopp(stuck: bool, drive: float, om: float, t_c: float, t_s: float) -> tuple[float, bool]:
    """Net torque on a motor shaft and its stick flag: a stuck shaft stays at rest while the
    drive torque is within the breakaway torque ``t_s``; Coulomb friction ``t_c`` opposes
    the motion (or, at rest, the drive)."""
    if stuck:
        if abs(drive) <= t_s:
            return 0.0, True
        return drive - t_c * _sign(drive), False
    return drive - t_c * _sign(om if om != 0.0 else drive), False


@njit(cache=True)
def _shaft_speed(
    stuck: bool, om: float, acc: float, net: float, h: float, t_c: float, t_s: float
) -> tuple[float, bool]:
    """The shaft speed after a sub-step of ``h`` at angular acceleration ``acc``, and its
    stick flag: a shaft that stops within the sub-step sticks unless the torque on it
    breaks it away at once (Karnopp)."""
    if stuck:
        return 0.0, True
    om_new = om + h * acc
    if om * om_new < 0.0 or (om != 0.0 and om_new == 0.0):
        return 0.0, abs(net + t_c * _sign(om)) <= t_s
    return om_new, False


@njit(cache=True)
def _wheel_contact(
    th: float,
    psi_old: float,
    u: float,
    gear: float,
    half_band: float,
    r: float,
    lim: float,
    h: float,
) -> tuple[float, float]:
    """The wheel angle after the backlash and the contact's ground speed: the wheel follows
    the gear output through the dead band, the contact follows the wheel surface unless
    that needs more than the friction-limited speed change ``lim``."""
    g = th / gear
    psi = _clamp(psi_old, g - half_band, g + half_band)
    surface = r * (psi - psi_old) / h
    return psi, _clamp(surface, u - lim, u + lim)


@njit(cache=True, inline="always")
def _clamp(x: float, lo: float, hi: float) -> float:
    """``min(max(x, lo), hi)`` as numba computes it (``max(a, b)`` is ``b if b > a else a``,
    ``min`` likewise), each pick a hinted branch (:mod:`firmware_model.jithints`): the band
    and the traction limit rarely change sides, and the plant's sub-step is a serial chain."""
    t = lo if likely(lo > x) else x
    return hi if unlikely(hi < t) else t


@njit(cache=True)
def _real_ts(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    pwm1: float,
    pwm2: float,
    first1: float,
    first2: float,
) -> None:
    """:func:`_real_step` in the profile's ``fp[FP_NSUB]`` sub-steps.  The default count is
    passed as the constant it is, so the compiler can unroll the sub-steps: with a loop
    counted at run time instead, ``python tools/bench_pair.py --plant realistic`` against the
    constant loop measured 1.039 (paired CPU ratio).  Not inlined into its callers: each would
    compile both copies of the sub-step (a cold first ``omnipen draw`` took 47 s instead of
    31-37 s)."""
    n = int(fp[FP_NSUB])
    if n == N_SUB:
        _real_step(ps, fp, pwm1, pwm2, first1, first2, N_SUB)
    else:
        _real_step(ps, fp, pwm1, pwm2, first1, first2, n)


@njit(cache=True, inline="always")
def _real_step(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    pwm1: float,
    pwm2: float,
    first1: float,
    first2: float,
    n_sub: int,
) -> None:
    """One Ts of a non-ideal plant in ``n_sub`` sub-steps (module docstring); the first
    sub-step's duties are ``first1``, ``first2`` (the PWM latency's mean duty).

    The state lives in scalars over the sub-steps (wheel 0 and 1 side by side, each the
    same operations in the same order as the other), loaded from ``ps`` once and stored
    back once."""
    h = fp[FP_H]
    lt = fp[FP_LT]
    d = fp[FP_D]
    gear = fp[FP_GEAR]
    ke = fp[FP_KE]
    res = fp[FP_RES]
    ei = fp[FP_EI]
    visc = fp[FP_VISC]
    v_per_pwm = fp[FP_V_PER_PWM]
    half_band = 0.5 * fp[FP_BACKLASH]
    t_c = fp[FP_T_COULOMB]
    t_s = fp[FP_T_STATIC]
    f_pen = fp[FP_F_PEN] * ps[PS_CONTACT]
    f_cas = fp[FP_F_CASTER]
    r0, r1 = fp[FP_R1], fp[FP_R1 + 1]
    j00, j01, j10, j11 = fp[FP_JINV], fp[FP_JINV + 1], fp[FP_JINV + 2], fp[FP_JINV + 3]
    lim0, lim1 = fp[FP_AMAX] * h, fp[FP_AMAX + 1] * h
    vs = DRAG_V_MM_S
    i0, om0, th0 = ps[PS_I], ps[PS_W], ps[PS_TH]
    i1, om1, th1 = ps[3 + PS_I], ps[3 + PS_W], ps[3 + PS_TH]
    psi0, psi1 = ps[PS_PSI], ps[PS_PSI + 1]
    u0, u1 = ps[PS_U], ps[PS_U + 1]
    stuck0, stuck1 = ps[PS_STUCK] != 0.0, ps[PS_STUCK + 1] != 0.0
    s0 = 0.0
    s1 = 0.0
    for j in range(n_sub):
        # Drag on the body from the contact speeds (mm/s): the pen tip, at -D along the
        # heading, moves at v along it and -D Ω across it; the caster resists v.
        v = 0.5 * (u0 + u1)
        om_b = (u0 - u1) / (2.0 * lt)
        lat = -d * om_b
        mag = math.sqrt(v * v + lat * lat + vs * vs)
        f_long = -f_pen * v / mag - f_cas * v / math.sqrt(v * v + vs * vs)
        torque = d * 1e-3 * f_pen * lat / mag  # (-D e) x (F_lat n), N m
        f_w0 = 0.5 * f_long + torque / (2.0 * lt * 1e-3)
        f_w1 = 0.5 * f_long - torque / (2.0 * lt * 1e-3)
        volts0 = (first1 if j == 0 else pwm1) * v_per_pwm
        volts1 = (first2 if j == 0 else pwm2) * v_per_pwm
        # Each motor's current, exact over the sub-step with its speed held.
        i_inf = (volts0 - ke * om0) / res
        i0 = i_inf + (i0 - i_inf) * ei
        i_inf = (volts1 - ke * om1) / res
        i1 = i_inf + (i1 - i_inf) * ei
        drive0 = ke * i0 - visc * om0 + f_w0 * r0 * 1e-3 / gear
        drive1 = ke * i1 - visc * om1 + f_w1 * r1 * 1e-3 / gear
        net0, stuck0 = _karnopp(stuck0, drive0, om0, t_c, t_s)
        net1, stuck1 = _karnopp(stuck1, drive1, om1, t_c, t_s)
        # The shafts, coupled through the reflected body inertia.
        new0, stuck0 = _shaft_speed(stuck0, om0, j00 * net0 + j01 * net1, net0, h, t_c, t_s)
        new1, stuck1 = _shaft_speed(stuck1, om1, j10 * net0 + j11 * net1, net1, h, t_c, t_s)
        th0 += 0.5 * h * (om0 + new0)
        th1 += 0.5 * h * (om1 + new1)
        om0, om1 = new0, new1
        psi0, u0 = _wheel_contact(th0, psi0, u0, gear, half_band, r0, lim0, h)
        psi1, u1 = _wheel_contact(th1, psi1, u1, gear, half_band, r1, lim1, h)
        s0 += u0 * h
        s1 += u1 * h
    ps[PS_I], ps[PS_W], ps[PS_TH] = i0, om0, th0
    ps[3 + PS_I], ps[3 + PS_W], ps[3 + PS_TH] = i1, om1, th1
    ps[PS_PSI], ps[PS_PSI + 1] = psi0, psi1
    ps[PS_U], ps[PS_U + 1] = u0, u1
    ps[PS_STUCK] = 1.0 if stuck0 else 0.0
    ps[PS_STUCK + 1] = 1.0 if stuck1 else 0.0
    _arc(ps, 0.5 * (s0 + s1), (s0 - s1) / (2.0 * lt))
