"""Profile constants turned into the integer parameters of the fixed-point datapath.

This is the one place where floats meet the datapath, and only at configuration time (what
synthesis or a CONFIGURE message would do): each constant is rounded half up to its declared
``constant`` format (qformats) and checked to fit, else :class:`~protocol.errors.ConfigError`.
After that, the device computes with integers only.  :func:`float_params` gives the same
constants unrounded, for the float64 reference controller.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from firmware_model.profile import RobotProfile
from firmware_model.qformats import (
    DCOUNT,
    DPOS,
    GAIN,
    INTEG,
    INV_D,
    K_DS,
    K_DT,
    K_SC,
    K_WC,
    POS,
    PWM,
    QFormat,
)
from protocol.errors import ConfigError

# Integer parameter vector ``ip`` of the fixed-point kernels.
IP_KP = 0
IP_KI = 1
IP_KD = 2
IP_PWM_MAX = 3
IP_INTEG_MAX = 4
IP_K_DS = 5
IP_K_DT = 6
IP_K_SC = 7
IP_K_WC = 8
IP_INV_D = 9
IP_D_POS = 10
IP_DMAX = 11
IP_WSTEP = 12
IP_MIDPOINT = 13
IP_DSHIFT = 14
# Wheel 2's constants of eqs. (13)-(14); wheel 1's are IP_K_DS .. IP_K_WC.  Equal to
# wheel 1's for equal radii, where the datapath computes exactly as with one radius.
IP_K_DS2 = 15
IP_K_DT2 = 16
IP_K_SC2 = 17
IP_K_WC2 = 18
IP_SIZE = 19

# Float parameter vector ``cp`` of the float64 reference controller (same meanings, real units).
CP_KP = 0
CP_KI = 1
CP_KD = 2
CP_PWM_MAX = 3
CP_CPR = 4  # encoder counts per wheel revolution
CP_R = 5
CP_L = 6
CP_D = 7
CP_DMAX = 8
CP_WSTEP = 9  # counts per Tc
CP_MIDPOINT = 10
CP_DALPHA = 11  # derivative filter coefficient 2^-shift
CP_R2 = 12  # wheel 2's radius (CP_R is wheel 1's)
CP_SIZE = 13


def quantize(value: float, fmt: QFormat, what: str) -> int:
    """``value`` rounded half up to ``fmt``'s LSB; ConfigError if it does not fit."""
    q = math.floor(value * 2.0**fmt.frac + 0.5)
    if not fmt.fits(q):
        raise ConfigError(f"{what} = {value:g} does not fit {fmt.name} ({fmt.spec}, 2^-{fmt.frac})")
    return q


def um_to_pos(um: int) -> int:
    """Wire µm to POS (exact shift)."""
    return um << POS.frac


def pos_to_um(pos: int) -> int:
    """POS to wire µm, rounded half up."""
    return (pos + (1 << (POS.frac - 1))) >> POS.frac


def wheel_step_counts(p: RobotProfile) -> float:
    """ΔΘmax in encoder counts per Tc."""
    return p.wheel_step_max_rad * p.counts_per_wheel_rev / (2.0 * math.pi)


def fixed_params(p: RobotProfile) -> NDArray[np.int64]:
    """The ``ip`` vector for profile ``p``."""
    cpr = p.counts_per_wheel_rev
    r1_mm, r2_mm = p.wheel_radii_mm
    r_pos = r1_mm * 1000.0 * 2**POS.frac
    r2_pos = r2_mm * 1000.0 * 2**POS.frac
    l_pos = p.l_mm * 1000.0 * 2**POS.frac
    d_pos = p.d_mm * 1000.0 * 2**POS.frac
    ip = np.zeros(IP_SIZE, dtype=np.int64)
    ip[IP_KP] = quantize(p.pid_kp, GAIN, "pid_kp")
    ip[IP_KI] = quantize(p.pid_ki, GAIN, "pid_ki")
    ip[IP_KD] = quantize(p.pid_kd, GAIN, "pid_kd")
    ip[IP_PWM_MAX] = quantize(p.pwm_max, PWM, "pwm_max")
    ip[IP_INTEG_MAX] = quantize(p.pwm_max, INTEG, "pwm_max (integrator limit)")
    ip[IP_K_DS] = quantize(math.pi * r_pos / cpr, K_DS, "r pi / CPR")
    ip[IP_K_DT] = quantize(r_pos / (2.0 * l_pos) * 2.0**32 / cpr, K_DT, "r 2^32 / (2 L CPR)")
    ip[IP_K_SC] = quantize(cpr / (2.0 * math.pi * r_pos), K_SC, "CPR / (2 pi r)")
    ip[IP_K_WC] = quantize(l_pos * cpr / (r_pos * 2.0**32), K_WC, "L CPR / (r 2^32)")
    ip[IP_K_DS2] = quantize(math.pi * r2_pos / cpr, K_DS, "r2 pi / CPR")
    ip[IP_K_DT2] = quantize(r2_pos / (2.0 * l_pos) * 2.0**32 / cpr, K_DT, "r2 2^32 / (2 L CPR)")
    ip[IP_K_SC2] = quantize(cpr / (2.0 * math.pi * r2_pos), K_SC, "CPR / (2 pi r2)")
    ip[IP_K_WC2] = quantize(l_pos * cpr / (r2_pos * 2.0**32), K_WC, "L CPR / (r2 2^32)")
    ip[IP_INV_D] = quantize(1.0 / d_pos, INV_D, "1 / D")
    ip[IP_D_POS] = quantize(p.d_mm * 1000.0, POS, "D")
    ip[IP_DMAX] = quantize(p.d_max_mm * 1000.0, DPOS, "d_max")
    ip[IP_WSTEP] = quantize(wheel_step_counts(p), DCOUNT, "wheel_step_max")
    ip[IP_MIDPOINT] = 1 if p.odometry_heading == "midpoint" else 0
    ip[IP_DSHIFT] = p.pid_d_filter_shift
    return ip


def float_params(p: RobotProfile) -> NDArray[np.float64]:
    """The ``cp`` vector of the float reference controller for profile ``p``."""
    cp = np.zeros(CP_SIZE)
    cp[CP_KP] = p.pid_kp
    cp[CP_KI] = p.pid_ki
    cp[CP_KD] = p.pid_kd
    cp[CP_PWM_MAX] = float(p.pwm_max)
    cp[CP_CPR] = float(p.counts_per_wheel_rev)
    cp[CP_R], cp[CP_R2] = p.wheel_radii_mm
    cp[CP_L] = p.l_mm
    cp[CP_D] = p.d_mm
    cp[CP_DMAX] = p.d_max_mm
    cp[CP_WSTEP] = wheel_step_counts(p)
    cp[CP_MIDPOINT] = 1.0 if p.odometry_heading == "midpoint" else 0.0
    cp[CP_DALPHA] = 2.0**-p.pid_d_filter_shift
    return cp
