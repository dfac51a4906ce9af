"""Register layout shared by the fixed-point and float64 controllers (state vector indices).

The fixed controller keeps these registers as int64 in their Q formats (ctrl_fixed); the float
reference keeps the same quantities as float64 in mm, rad and counts (ctrl_float), so the
device core reads either the same way.  :data:`ARCH_REGISTERS` lists the architectural
registers of the fixed controller (what the RTL holds and the co-simulation compares) with
their widths; :func:`firmware_model.ctrl_fixed.export` copies them into one row per tick.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# Controller state ``cs`` (int64).  Registers per wheel w at base + w.
CS_SP = 0  # wheel set-points (COUNT)
CS_PREV = 2  # encoder at the previous PID tick (COUNT)
CS_INTEG = 4  # PID integrators (INTEG)
CS_PWM = 6  # PID outputs (PWM)
CS_ODO_PREV = 8  # encoder at the previous odometry tick (COUNT)
CS_XB = 10  # base position (POS)
CS_YB = 11
CS_TH = 12  # yaw (ANGLE)
CS_PX = 13  # pen estimate, eq. (3) (POS)
CS_PY = 14
CS_DX = 15  # last law step: Δx, Δy after d_max (DPOS), ΔΩ (DANGLE), ΔS (DPOS)
CS_DY = 16
CS_DOMEGA = 17
CS_DS = 18
CS_DT = 19  # last ΔΘ1, ΔΘ2 after the clamp (DCOUNT), 19..20
CS_ENC = 21  # encoder counters at the last tick (COUNT), 21..22
CS_FLAGS = 23  # sticky overflow flags, FLAG_*
CS_N_DMAX = 24  # how many steps the d_max rule shortened
CS_N_CLAMP = 25  # how many steps the ΔΘmax clamp scaled
CS_DFILT = 26  # PID filtered measured speed (Q16 counts per Ts), 26..27
CS_REACHED = 28  # 1 if the last law step reached its point (the buffer advances)
CS_SIZE = 29

FLAG_ODOMETRY = 1  # encoder delta or Δs out of its register
FLAG_POSE = 2  # base or pen position out of POS
FLAG_TARGET = 4  # target - pen out of DIFF
FLAG_LAW = 8  # ΔS, a product sum or ΔΘ out of its register
FLAG_PID = 16  # PID accumulator out of PID_ACC


class Register(NamedTuple):
    """One architectural register: export name, index in ``cs``, signedness and width."""

    name: str
    cs_index: int
    signed: bool
    bits: int

    @property
    def spec(self) -> str:
        """Short type, e.g. ``s32``."""
        return f"{'s' if self.signed else 'u'}{self.bits}"


#: Every architectural register of the fixed controller, in export order.  The PID's
#: registers (sp read, prev, integ, pwm, speed) commit L_PID cycles after each Ts strobe; the
#: trajectory unit's (the rest) L_TRAJ cycles after each Tc strobe (firmware_model.latency).
ARCH_REGISTERS: tuple[Register, ...] = (
    Register("setpoint1", CS_SP, True, 32),  # COUNT, set-point accumulators (eq. 13)
    Register("setpoint2", CS_SP + 1, True, 32),
    Register("pid_prev1", CS_PREV, True, 32),  # COUNT, encoder at the last Ts strobe
    Register("pid_prev2", CS_PREV + 1, True, 32),
    Register("integ1", CS_INTEG, True, 32),  # INTEG
    Register("integ2", CS_INTEG + 1, True, 32),
    Register("pwm1", CS_PWM, True, 12),  # PWM
    Register("pwm2", CS_PWM + 1, True, 12),
    Register("speed1", CS_DFILT, True, 40),  # SPEED
    Register("speed2", CS_DFILT + 1, True, 40),
    Register("odo_prev1", CS_ODO_PREV, True, 32),  # COUNT, encoder at the last Tc strobe
    Register("odo_prev2", CS_ODO_PREV + 1, True, 32),
    Register("enc1", CS_ENC, True, 32),  # COUNT, the same snapshot as the odometry's
    Register("enc2", CS_ENC + 1, True, 32),
    Register("x_b", CS_XB, True, 32),  # POS
    Register("y_b", CS_YB, True, 32),
    Register("theta", CS_TH, False, 32),  # ANGLE
    Register("pen_x", CS_PX, True, 32),  # POS, eq. 3
    Register("pen_y", CS_PY, True, 32),
    Register("step_dx", CS_DX, True, 26),  # DPOS, after the d_max rule
    Register("step_dy", CS_DY, True, 26),
    Register("domega", CS_DOMEGA, True, 32),  # DANGLE, eq. 11
    Register("dS", CS_DS, True, 26),  # DPOS, eq. 12
    Register("dtheta1", CS_DT, True, 24),  # DCOUNT, eq. 13 after the ΔΘmax clamp
    Register("dtheta2", CS_DT + 1, True, 24),
    Register("reached", CS_REACHED, False, 1),
    Register("flags", CS_FLAGS, False, 5),  # sticky FLAG_* bits
    Register("n_dmax", CS_N_DMAX, False, 32),  # wrapping event counters
    Register("n_clamp", CS_N_CLAMP, False, 32),
)
#: ``cs`` index of each exported register (for jitted code).
ARCH_INDEX = np.array([r.cs_index for r in ARCH_REGISTERS], dtype=np.int64)
N_ARCH = len(ARCH_REGISTERS)
#: The registers the trajectory unit writes (a command in its latency window restores them).
TRAJ_INDEX = np.array(
    [
        r.cs_index
        for r in ARCH_REGISTERS
        if r.cs_index not in range(CS_PREV, CS_PWM + 2)
        and r.cs_index not in (CS_DFILT, CS_DFILT + 1, CS_FLAGS)
    ],
    dtype=np.int64,
)


def markdown_table() -> str:
    """The register table of docs/FIXED_POINT.md."""
    rows = ["| register | type | unit |", "| --- | --- | --- |"]
    for r in ARCH_REGISTERS:
        unit = "Tc" if r.cs_index in TRAJ_INDEX else "PID" if r.cs_index != CS_FLAGS else "both"
        rows.append(f"| {r.name} | {r.spec} | {unit} |")
    return "\n".join(rows)
