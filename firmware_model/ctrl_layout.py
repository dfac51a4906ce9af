"""Register layout shared by the fixed-point and float64 controllers (state vector indices).

The fixed controller keeps these registers as int64 in their Q formats (ctrl_fixed); the float
reference keeps the same quantities as float64 in mm, rad and counts (ctrl_float), so the
device core reads either the same way.
"""

from __future__ import annotations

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
CS_SIZE = 28

FLAG_ODOMETRY = 1  # encoder delta or Δs out of its register
FLAG_POSE = 2  # base or pen position out of POS
FLAG_TARGET = 4  # target - pen out of DIFF
FLAG_LAW = 8  # ΔS, a product sum or ΔΘ out of its register
FLAG_PID = 16  # PID accumulator out of PID_ACC
