"""The robot settings the client can send in CONFIGURE: motion limits, gains, the watchdog,
and (protocol 1.1) the geometry: each wheel's radius, L and D, e.g. from ``omnipen calibrate``.

CONFIGURE is opt-in (``omnipen draw --robot FILE.toml``): a robot's firmware carries the
tuning for its own motors, and CONFIGURE has no "keep" value, so sending host-side numbers by
default could only detune it.  Keys missing from the file keep the defaults below, which are
the paper's robot as the firmware profile describes it (the test suite checks that, and that
a CONFIGURE of the defaults loads the very register values the firmware boots with).
Geometry keys default to 0, "keep the device's"; the geometry goes out only to a device of
protocol minor >= 1 (a 1.0 device gets the 1.0 CONFIGURE), completed from its HELLO_REPLY
for the keys left at 0.
"""

from __future__ import annotations

import dataclasses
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
    r1_mm: float = 0.0  # protocol 1.1: wheel 1 (right) radius, 0 = the device's r
    r2_mm: float = 0.0  # wheel 2 (left) radius
    l_mm: float = 0.0  # half the wheel distance L
    d_mm: float = 0.0  # pen offset D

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
        for name in ("r1_mm", "r2_mm", "l_mm", "d_mm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and (value == 0 or 1 <= value <= 1000)):
                raise ConfigError(f"robot {name} must be 0 (keep) or 1 .. 1000 mm, got {value}")

    @property
    def has_geometry(self) -> bool:
        """Whether any geometry key is set (CONFIGURE then needs protocol 1.1)."""
        return any((self.r1_mm, self.r2_mm, self.l_mm, self.d_mm))

    def profile_changes(self) -> dict[str, float | int]:
        """These settings as :class:`firmware_model.profile.RobotProfile` field changes
        (what the firmware loads from this CONFIGURE; geometry keys only where set)."""
        out: dict[str, float | int] = {
            "d_max_mm": self.d_max_mm,
            "wheel_step_max_rad": self.wheel_step_max_rad,
            "pid_kp": self.pid_kp,
            "pid_ki": self.pid_ki,
            "pid_kd": self.pid_kd,
            "watchdog_ms": self.watchdog_ms,
        }
        for name in ("r1_mm", "r2_mm", "l_mm", "d_mm"):
            if getattr(self, name):
                out[name] = getattr(self, name)
        return out

    def to_toml(self) -> str:
        """The settings as a ``[robot]`` TOML table that :func:`load_robot_settings` reads."""
        lines = ["[robot]"]
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            lines.append(f"{f.name} = {value!r}")
        return "\n".join(lines) + "\n"

    def configure(
        self,
        counts_per_rev: int,
        *,
        peer_minor: int = 0,
        device_mm: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> m.Configure:
        """The CONFIGURE message for a device with ``counts_per_rev`` encoder counts/rev,
        speaking protocol 1.``peer_minor``, whose HELLO_REPLY gave ``device_mm`` = (r, L, D)."""
        step = round(self.wheel_step_max_rad * counts_per_rev / (2 * math.pi))
        geometry = None
        if peer_minor >= 1 and self.has_geometry:
            r, ll, d = device_mm
            mm = (self.r1_mm or r, self.r2_mm or r, self.l_mm or ll, self.d_mm or d)
            geometry = m.Geometry(*(round(v * 1e6) for v in mm))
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
            geometry=geometry,
        )


def load_robot_settings(path: str | Path) -> RobotSettings:
    """Read RobotSettings from a TOML file (top level or ``[robot]``)."""
    data = load_toml(path)
    table = data.get("robot", data)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [robot] must be a table")
    return from_mapping(RobotSettings, table, where=str(path))
