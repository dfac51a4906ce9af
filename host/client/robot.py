"""The robot settings the client can send in CONFIGURE: motion limits, gains, the watchdog.

CONFIGURE is opt-in (``omnipen draw --robot FILE.toml``): a robot's firmware carries the
tuning for its own motors, and CONFIGURE has no "keep" value, so sending host-side numbers by
default could only detune it.  Keys missing from the file keep the defaults below, which are
the paper's robot as the firmware profile describes it (the test suite checks that, and that
a CONFIGURE of the defaults loads the very register values the firmware boots with).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from protocol import messages as m
from protocol.errors import ConfigError
from protocol.tomlconfig import from_mapping, load_toml

_Q16 = 65536


@dataclass(frozen=True)
class RobotSettings:
    """CONFIGURE contents in host units (mm, rad, ms; gains as the firmware scales them)."""

    d_max_mm: float = 2.0  # largest pen move per Tc (paper §3.2)
    wheel_step_max_rad: float = 0.25  # ΔΘmax, largest wheel command per Tc
    k1: float = 20.0  # eq. (8) gains, 1/s (the paper's k1 = k2 = 20)
    k2: float = 20.0
    pid_kp: float = 1.0  # wheel position PID (firmware scaling, docs/FIXED_POINT.md)
    pid_ki: float = 0.001
    pid_kd: float = 6.0
    watchdog_ms: int = 1000  # 0 = off

    def __post_init__(self) -> None:
        for name in ("d_max_mm", "wheel_step_max_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"robot {name} must be a positive number, got {value}")
        for name in ("k1", "k2", "pid_kp", "pid_ki", "pid_kd"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 <= value < 2**15):
                raise ConfigError(f"robot {name} must be in [0, 32768), got {value}")
        if not 0 <= self.watchdog_ms <= 65535:
            raise ConfigError(f"robot watchdog_ms must be 0..65535, got {self.watchdog_ms}")

    def configure(self, counts_per_rev: int) -> m.Configure:
        """The CONFIGURE message for a device with ``counts_per_rev`` encoder counts/rev."""
        step = round(self.wheel_step_max_rad * counts_per_rev / (2 * math.pi))
        return m.Configure(
            limits=m.Limits(d_max_um=round(self.d_max_mm * 1000), wheel_step_max=max(1, step)),
            gains=m.Gains(
                k1_q16=round(self.k1 * _Q16),
                k2_q16=round(self.k2 * _Q16),
                kp_q16=round(self.pid_kp * _Q16),
                ki_q16=round(self.pid_ki * _Q16),
                kd_q16=round(self.pid_kd * _Q16),
            ),
            watchdog_ms=self.watchdog_ms,
        )


def load_robot_settings(path: str | Path) -> RobotSettings:
    """Read RobotSettings from a TOML file (top level or ``[robot]``)."""
    data = load_toml(path)
    table = data.get("robot", data)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [robot] must be a table")
    return from_mapping(RobotSettings, table, where=str(path))
