"""The robot profile: the paper's defaults, derived integers, TOML loading and validation."""

from __future__ import annotations

from pathlib import Path

import pytest

from firmware_model.params import fixed_params
from firmware_model.profile import DEFAULT_PROFILE, RobotProfile, load_profile
from protocol.errors import ConfigError


def test_defaults_are_the_papers_robot() -> None:
    p = DEFAULT_PROFILE
    assert (p.r_mm, p.l_mm, p.d_mm) == (56.25, 12.25, 50.0)
    assert (p.motor_no_load_rpm, p.gear_ratio, p.encoder_counts_per_motor_rev) == (4290, 15, 30000)
    assert (p.clock_hz, p.tc_ms, p.ts_ms, p.baud) == (50_000_000, 20, 1, 115_200)
    assert 10.0 <= p.mech_time_constant_ms <= 30.0


def test_derived_integers() -> None:
    p = DEFAULT_PROFILE
    assert p.ts_cycles == 50_000
    assert p.tc_cycles == 1_000_000
    assert p.baud_divisor == 434
    assert p.counts_per_wheel_rev == 450_000


def test_load_toml_top_level_and_table(tmp_path: Path) -> None:
    a = tmp_path / "a.toml"
    a.write_text("d_mm = 30\nbuffer_capacity = 64\n")
    b = tmp_path / "b.toml"
    b.write_text('[robot]\nodometry_heading = "start"\n')
    assert load_profile(a) == RobotProfile(d_mm=30.0, buffer_capacity=64)
    assert load_profile(b).odometry_heading == "start"


def test_load_toml_rejects_unknown_key(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text("wheel_size = 3\n")
    with pytest.raises(ConfigError, match="unknown key"):
        load_profile(path)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"r_mm": -1.0}, "r_mm must be a positive"),
        ({"tc_ms": 7, "ts_ms": 2}, "multiple of Ts"),
        ({"d_max_mm": 20.0}, "d_max_mm must be <= D"),
        ({"odometry_heading": "euler"}, "odometry_heading"),
        ({"pwm_max": 4096}, "pwm_max"),
        ({"pid_kd": 300.0}, "pid_kd"),
        ({"buffer_capacity": 0}, "buffer_capacity"),
        ({"baud": 10_000_000}, "16x the baud"),
    ],
)
def test_validation(changes: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        DEFAULT_PROFILE.replace(**changes)


def test_constants_must_fit_their_formats() -> None:
    # A large wheel with a coarse encoder makes K_DS (r π / CPR) too large for u32.
    p = DEFAULT_PROFILE.replace(l_mm=1.0, r_mm=400.0, encoder_counts_per_motor_rev=100)
    with pytest.raises(ConfigError, match="does not fit K_DS"):
        fixed_params(p)
