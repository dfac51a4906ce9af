"""The robot profile: every physical and firmware constant of one robot, as a frozen dataclass.

Defaults describe the robot of Shih & Lin (2017), section 6 (r, L, D, motor, gear, encoder,
clock, Tc, Ts, baud rate), plus the values the paper does not state (trajectory buffer, pen
servo, limits, PID gains, motor electrical constants), each chosen and justified here.  Load
another robot from TOML with :func:`load_profile`; every value is validated
(:class:`~protocol.errors.ConfigError`), including the ranges the fixed-point datapath is
dimensioned for (docs/FIXED_POINT.md).

Motor model constants (used by :mod:`firmware_model.plant` only): the paper gives the no-load
speed (4290 rpm) and the gear (15:1).  The armature resistance (2 Ω), inductance (1 mH, so an
electrical time constant of 0.5 ms), no-load current (0.1 A) and supply (12 V) are typical of a
small 12 V gearmotor of that speed.  The mechanical time constant is stated as 20 ms: half of a
~1 kg robot carried by a wheel of r = 56.25 mm through 15:1 reflects (0.5 kg)(56.25 mm)²/15² ≈
7.0e-6 kg m² to the motor shaft, and τm = J R / (Kt Ke) with that J and Kt = Ke ≈ 0.026 gives
≈ 20 ms, in the 10-30 ms range of such motors.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protocol.errors import ConfigError
from protocol.tomlconfig import from_mapping, load_toml

#: The two headings eq. (15) may use: the paper's θ(k-1) ("start") or θ(k-1) + Δθ(k)/2.
ODOMETRY_HEADINGS = ("start", "midpoint")


@dataclass(frozen=True)
class RobotProfile:
    """One robot.  Lengths in mm, times in ms (integers where the firmware counts them)."""

    # Geometry (paper section 6).
    r_mm: float = 56.25
    l_mm: float = 12.25
    d_mm: float = 50.0
    # Separate wheel radii (wheel 1 = right, eq. 2), e.g. from `omnipen calibrate` or a
    # CONFIGURE of protocol 1.1; 0 = r_mm.  Equal radii compute exactly as r_mm does.
    r1_mm: float = 0.0
    r2_mm: float = 0.0
    # Drive train (section 6): no-load motor speed, gear ratio, encoder counts per motor rev.
    motor_no_load_rpm: float = 4290.0
    gear_ratio: int = 15
    encoder_counts_per_motor_rev: int = 30_000
    # Controller timing (sections 3.2 and 6).
    clock_hz: int = 50_000_000
    tc_ms: int = 20
    ts_ms: int = 1
    baud: int = 115_200
    # Firmware resources and limits (not in the paper; see module docstring of each user).
    buffer_capacity: int = 256
    pen_settle_ms: int = 150
    watchdog_ms: int = 1000
    d_max_mm: float = 2.0
    wheel_step_max_rad: float = 0.25
    odometry_heading: str = "midpoint"
    # Wheel position PID, in PWM LSB per encoder count (kp), per count per Ts (ki) and per
    # count-per-Ts of measured speed (kd); the measured speed may pass a first-order low-pass
    # y += (x - y) / 2^shift (0 = none).  Continuous-time equivalent on the plant below:
    # ωn ≈ 230 rad/s, ζ ≈ 0.8, so a set-point step settles within one Tc.  kd above ~20
    # destabilises the loop (1 ms sampling against τm = 20 ms); a filter only adds lag.
    pid_kp: float = 1.0
    pid_ki: float = 0.001
    pid_kd: float = 6.0
    pid_d_filter_shift: int = 0
    pwm_max: int = 2047
    # DC motor (plant only): see the module docstring for where these come from.
    supply_v: float = 12.0
    motor_resistance_ohm: float = 2.0
    motor_inductance_mh: float = 1.0
    motor_no_load_current_a: float = 0.1
    mech_time_constant_ms: float = 20.0

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def wheel_radii_mm(self) -> tuple[float, float]:
        """(r1, r2): each wheel's radius as the odometry and eq. (13) use it."""
        return (self.r1_mm or self.r_mm, self.r2_mm or self.r_mm)

    # ---- derived integers (exact) ---------------------------------------------------------

    @property
    def counts_per_wheel_rev(self) -> int:
        """Encoder counts per wheel revolution (motor counts times the gear ratio)."""
        return self.encoder_counts_per_motor_rev * self.gear_ratio

    @property
    def ts_cycles(self) -> int:
        """Clock cycles per PID period Ts."""
        return self.clock_hz * self.ts_ms // 1000

    @property
    def tc_cycles(self) -> int:
        """Clock cycles per trajectory period Tc."""
        return self.clock_hz * self.tc_ms // 1000

    @property
    def baud_divisor(self) -> int:
        """UART clocks per bit: ``round(clock_hz / baud)`` (434 at 50 MHz and 115200 baud)."""
        return (2 * self.clock_hz + self.baud) // (2 * self.baud)

    def cycles(self, ms: int) -> int:
        """Clock cycles in ``ms`` milliseconds."""
        return self.clock_hz * ms // 1000

    def replace(self, **changes: Any) -> RobotProfile:
        """A copy with ``changes`` applied and validated (ConfigError on a bad value)."""
        try:
            return dataclasses.replace(self, **changes)
        except TypeError as err:
            raise ConfigError(f"RobotProfile: {err}") from err


def load_profile(path: str | Path) -> RobotProfile:
    """Read a profile from a TOML file; keys are the field names, missing keys keep defaults.

    The table may be at top level or under ``[robot]``.
    """
    data = load_toml(path)
    table = data.get("robot", data)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [robot] must be a table")
    return from_mapping(RobotProfile, table, where=str(path))


def _validate(p: RobotProfile) -> None:
    def need(ok: bool, message: str) -> None:
        if not ok:
            raise ConfigError(f"RobotProfile: {message}")

    for name in (
        "r_mm",
        "l_mm",
        "d_mm",
        "motor_no_load_rpm",
        "d_max_mm",
        "wheel_step_max_rad",
        "supply_v",
        "motor_resistance_ohm",
        "motor_inductance_mh",
        "mech_time_constant_ms",
    ):
        value = getattr(p, name)
        need(math.isfinite(value) and value > 0, f"{name} must be a positive number, got {value}")
    for name in ("r1_mm", "r2_mm"):
        value = getattr(p, name)
        need(
            math.isfinite(value) and (value == 0 or 1 <= value <= 500),
            f"{name} must be 0 (= r_mm) or 1 .. 500 mm, got {value}",
        )
    for name in ("pid_kp", "pid_ki", "pid_kd", "motor_no_load_current_a"):
        value = getattr(p, name)
        need(math.isfinite(value) and value >= 0, f"{name} must be >= 0, got {value}")
    for name in (
        "gear_ratio",
        "encoder_counts_per_motor_rev",
        "clock_hz",
        "tc_ms",
        "ts_ms",
        "baud",
        "buffer_capacity",
        "pwm_max",
    ):
        value = getattr(p, name)
        need(isinstance(value, int) and value > 0, f"{name} must be a positive integer")
    need(
        isinstance(p.pid_d_filter_shift, int) and 0 <= p.pid_d_filter_shift <= 8,
        "pid_d_filter_shift must be 0 .. 8",
    )
    for name in ("pen_settle_ms", "watchdog_ms"):
        value = getattr(p, name)
        need(isinstance(value, int) and value >= 0, f"{name} must be an integer >= 0")
    # Ranges the fixed-point datapath is dimensioned for (docs/FIXED_POINT.md).
    need(1 <= p.r_mm <= 500 and 1 <= p.l_mm <= 500, "r and L must be 1 .. 500 mm")
    need(1 <= p.d_mm <= 1000, "d_mm must be 1 .. 1000 mm")
    need(p.d_max_mm <= 30.0, "d_max_mm must be <= 30 mm (DPOS register range)")
    need(
        math.sqrt(2) * p.d_max_mm <= 0.5 * p.d_mm,
        "d_max_mm must be <= D / (2 sqrt 2), so that the arcsine argument of eq. 11 stays <= 0.5",
    )
    need(p.counts_per_wheel_rev < 2**24, "counts per wheel revolution must be < 2^24")
    need(p.pwm_max < 2**11, "pwm_max must fit the 12-bit signed PWM register (< 2048)")
    for name in ("pid_kp", "pid_ki", "pid_kd"):
        need(getattr(p, name) < 256, f"{name} must be < 256 (PID_ACC is sized for it)")
    need(p.clock_hz * p.ts_ms % 1000 == 0, "Ts must be a whole number of clock cycles")
    need(p.tc_ms % p.ts_ms == 0, "Tc must be a whole multiple of Ts")
    need(p.clock_hz >= 16 * p.baud, "clock must be at least 16x the baud rate")
    need(p.buffer_capacity <= 65535, "buffer_capacity must fit uint16")
    need(p.watchdog_ms <= 65535, "watchdog_ms must fit uint16")
    need(
        p.odometry_heading in ODOMETRY_HEADINGS,
        f"odometry_heading must be one of {ODOMETRY_HEADINGS}",
    )
    step_counts = p.wheel_step_max_rad * p.counts_per_wheel_rev / (2 * math.pi)
    need(1 <= step_counts < 2**22, "wheel_step_max_rad must be 1 count .. 2^22 counts per Tc")
    need(
        p.motor_no_load_current_a * p.motor_resistance_ohm < p.supply_v, "no-load current too high"
    )
    law = law_step_bound_counts(p)
    need(
        law <= LAW_STEP_MAX_COUNTS,
        f"the trajectory law's largest wheel step would be {law:.3g} counts per Tc "
        f"(d_max, D, L, r and the encoder resolution); it must be <= 2^22 "
        f"(lower d_max_mm or counts per revolution)",
    )
    need(
        p.counts_per_wheel_rev / (2.0 * math.pi * p.r_mm * 1000.0) < 15.99,
        "the encoder must give < 16 counts per µm of wheel travel (K_SC register, u36)",
    )


#: Largest eq. 13 wheel step a profile may produce, in counts per Tc: half the DCOUNT range,
#: so ΔΘ never saturates (docs/FIXED_POINT.md, "Bounds").
LAW_STEP_MAX_COUNTS = 1 << 22


def law_step_bound_counts(p: RobotProfile) -> float:
    """An upper bound on |ΔΘ1|, |ΔΘ2| of eq. 13 for any pen step the d_max rule lets through.

    The step after the d_max rule has |Δx|, |Δy| <= d_max, so |Δ| <= √2 d_max; eq. 11 gives
    sin ΔΩ <= √2 d_max / D and eq. 12 |ΔS| <= √2 d_max + D (1 - cos ΔΩ); eq. 13 turns
    ΔS ± L ΔΩ into counts.  The margins (1e-3 rad on ΔΩ, 1 % and 1 µm on ΔS) cover the
    arcsine table (<= 1e-4 rad) and the fixed-point rounding; tests/firmware/test_overflow.py
    checks the bound against the fixed-point law at the worst pen steps.
    """
    dom = math.asin(min(1.0, math.sqrt(2) * p.d_max_mm / p.d_mm)) + 1e-3
    ds = 1.01 * (math.sqrt(2) * p.d_max_mm + p.d_mm * (1.0 - math.cos(dom))) + 1e-3
    return (ds + p.l_mm * dom) * p.counts_per_wheel_rev / (2.0 * math.pi * p.r_mm)


#: The paper's robot.
DEFAULT_PROFILE = RobotProfile()
