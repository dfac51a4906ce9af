"""Registers stay within their declared widths (qformats) under generated trajectories and
set-point steps; wrap and saturation behave as documented; the overflow check does fire."""

from __future__ import annotations

import math
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_DOMEGA,
    CS_DS,
    CS_DT,
    CS_FLAGS,
    CS_INTEG,
    CS_PWM,
    CS_SIZE,
    CS_SP,
    CS_TH,
    CS_XB,
    FLAG_POSE,
    FLAG_TARGET,
)
from firmware_model.device import DeviceCore
from firmware_model.params import IP_K_SC, IP_K_WC, IP_WSTEP, fixed_params
from firmware_model.plant import FP_COUNTS_PER_RAD, PS_TH, new_plant_state, plant_params
from firmware_model.profile import (
    DEFAULT_PROFILE,
    LAW_STEP_MAX_COUNTS,
    RobotProfile,
    law_step_bound_counts,
)
from firmware_model.qformats import COUNT, INTEG, POS, SPEED
from firmware_model.reference import Reference
from firmware_model.sim import simulate
from protocol.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]

P = DEFAULT_PROFILE
IP = fixed_params(P)
FP = plant_params(P)

step = st.one_of(
    st.tuples(st.floats(-3, 3), st.floats(-3, 3)),  # ordinary moves
    st.tuples(st.floats(-300, 300), st.floats(-300, 300)),  # jumps: d_max and clamp engage
)


@st.composite
def trajectories(draw: st.DrawFn) -> Reference:
    start = draw(st.tuples(st.floats(-500, 500), st.floats(-500, 500)))
    moves = draw(st.lists(step, min_size=1, max_size=25))
    xy = np.cumsum(np.array([start, *moves]), axis=0)
    pen = draw(st.lists(st.booleans(), min_size=len(xy), max_size=len(xy)))
    return Reference.from_xy(xy, pen)


@given(trajectories(), st.floats(0, 2 * math.pi), st.floats(-0.3, 0.3), st.integers(0, 3))
def test_no_register_overflows_on_generated_trajectories(
    ref: Reference, theta0: float, delta: float, seed: int
) -> None:
    travel = float(np.abs(np.diff(ref.xy, axis=0)).max(axis=1).sum())
    budget = int(travel / P.d_max_mm * 1.5) + 4 * len(ref) + 1000
    res = simulate(
        ref, P.replace(pen_settle_ms=20), theta0=theta0, delta=delta, seed=seed, max_ticks=budget
    )
    assert res.done
    assert res.overflow_flags == 0


@given(
    st.lists(st.integers(-(2**31), 2**31 - 1), min_size=1, max_size=6),
    st.integers(-(2**31), 2**31 - 1),
    st.integers(1, 400),
)
def test_no_pid_overflow_on_setpoint_steps(targets: list[int], start: int, n: int) -> None:
    ps = new_plant_state(0)
    for w in range(2):  # wheels start anywhere on the 32-bit counter circle
        ps[3 * w + PS_TH] = (start + 0.5 - ps[9 + w]) / FP[FP_COUNTS_PER_RAD]
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.freeze(cs, ps, FP)
    path = np.zeros((n, 3))
    for target in targets:
        cs[CS_SP] = target
        cs[CS_SP + 1] = COUNT.min_int if target > 0 else COUNT.max_int
        ctrl_fixed.servo_run(n, cs, IP, ps, FP, path, 0, 0.0)
        assert cs[CS_FLAGS] == 0
        for w in range(2):
            assert abs(cs[CS_PWM + w]) <= P.pwm_max
            assert abs(cs[CS_INTEG + w]) <= P.pwm_max << INTEG.frac
            assert SPEED.fits(int(cs[CS_DFILT + w]))


def test_encoder_and_setpoint_wrap_like_32_bit_counters() -> None:
    core = DeviceCore(P.replace(pen_settle_ms=0), record=True)
    # Put both shafts 300 counts below the top of the counter, then drive 2 mm forward.
    near = COUNT.max_int - 300
    for w in range(2):
        core._ps[3 * w + PS_TH] = (near + 0.5 - core._ps[9 + w]) / FP[FP_COUNTS_PER_RAD]
    core.set_pose(0, 0, 0, place_plant=False)
    core.push_points(0, [(1000, 0, False), (2000, 0, False)], True)
    for _ in range(6):
        core.run_until(core.next_traj_tick_cycle())
    st = core.status()
    assert st.wheel1 < 0 and st.wheel2 < 0  # the counters wrapped past 2^31 - 1
    assert abs(st.x_um - 2000) < 30 and abs(st.y_um) < 30  # odometry saw forward motion
    assert st.overflow_flags == 0
    x, y, _ = core.true_pen()
    assert abs(x - 2.0) < 0.05 and abs(y) < 0.05


@pytest.mark.parametrize("fixed", [True, False])
def test_push_points_stores_what_the_wire_says_clipped_to_pos(fixed: bool) -> None:
    # The job store against the wire values computed here: POS = um << frac saturated to
    # POS (fixed model) or um (reference), mm = um / 1e3, pen 0/1; the first point repeats
    # an index already taken (not stored again), the last two are beyond POS (±8.39 m).
    core = DeviceCore(fixed=fixed)
    assert core.push_points(0, [(5, 6, True)], False) == 1
    pts = [(5, 6, True), (1234, -8, False), (7, 8, True), (9_000_000, -9_000_000, True)]
    assert core.push_points(0, pts, True) == 3

    def pos(um: int) -> int:
        return min(POS.max_int, max(POS.min_int, um << POS.frac)) if fixed else um

    assert core._job[:4].tolist() == [[pos(x), pos(y), int(p != 0)] for x, y, p in pts]
    assert core._job_mm[:4].tolist() == [[x / 1e3, y / 1e3] for x, y, _ in pts]
    assert bool(core.status().overflow_flags & FLAG_TARGET) == fixed


def test_overflow_check_fires_and_saturates() -> None:
    core = DeviceCore()
    core.push_points(0, [(9_000_000, 0, False)], True)  # 9 m: beyond POS (±8.39 m)
    assert core.status().overflow_flags & FLAG_TARGET
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ps = new_plant_state(0)
    cs[CS_XB] = (1 << 31) - 10  # base at the edge of POS, then the odometry moves it on
    ps[PS_TH] = 5000 / FP[FP_COUNTS_PER_RAD]
    ps[3 + PS_TH] = 5000 / FP[FP_COUNTS_PER_RAD]
    ctrl_fixed.traj_tick(cs, IP, ps, FP, 0, 0, 0)
    assert cs[CS_FLAGS] & FLAG_POSE
    assert cs[CS_XB] == (1 << 31) - 1


# The profile of issue 12: with a point 1 m away at 45°, ΔS · K_SC used to wrap int64 in
# traj_tick and ΔΘ came out as a full reverse with no flag set.
ISSUE_PROFILE = {
    "r_mm": 10.0,
    "l_mm": 10.0,
    "d_mm": 100.0,
    "d_max_mm": 30.0,
    "encoder_counts_per_motor_rev": 1_000_000,
    "gear_ratio": 15,
}


def test_the_overflowing_profile_is_rejected_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        RobotProfile(**ISSUE_PROFILE)
    assert "largest wheel step would be 1.36e+07 counts per Tc" in str(err.value)
    toml = tmp_path / "robot.toml"
    toml.write_text("".join(f"{k} = {v!r}\n" for k, v in ISSUE_PROFILE.items()))
    proc = subprocess.run(
        [sys.executable, "-m", "host", "sim", "line", "--profile", str(toml), "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "wheel step" in proc.stderr


def _eq13_oracle(cs: np.ndarray, ip: np.ndarray) -> tuple[int, tuple[int, int]]:
    """Eq. 13 in Python integers (unbounded) from the law's ΔS, ΔΩ: the largest |ΔΘ| before
    the ΔΘmax clamp, and both ΔΘ after it."""
    a = int(cs[CS_DS]) * int(ip[IP_K_SC])
    b = int(cs[CS_DOMEGA]) * int(ip[IP_K_WC])
    t = [(a + b + 2**39) >> 40, (a - b + 2**39) >> 40]
    m = max(abs(v) for v in t)
    wmax = int(ip[IP_WSTEP])
    if m > wmax:
        t = [int(Fraction(v * wmax, m)) for v in t]
    return m, (t[0], t[1])


@given(
    st.floats(5.0, 100.0),  # r
    st.floats(5.0, 100.0),  # L
    st.floats(20.0, 1000.0),  # D
    st.floats(0.05, 1.0),  # d_max as a fraction of its limit D / (2 sqrt 2) (and 30 mm)
    st.integers(0, 2**32 - 1),  # yaw
    st.sampled_from([(1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (0, -1)]),
)
def test_law_at_the_edge_of_the_step_rule_neither_wraps_nor_saturates(
    r: float, l_mm: float, d: float, frac: float, yaw: int, sign: tuple[int, int]
) -> None:
    dmax = min(30.0, frac * d / (2 * math.sqrt(2)))
    base = RobotProfile(
        r_mm=r,
        l_mm=l_mm,
        d_mm=d,
        d_max_mm=dmax,
        gear_ratio=1,
        encoder_counts_per_motor_rev=1000,
        wheel_step_max_rad=7.0,
    )
    # The finest encoder the law step rule (and K_SC) still accepts, ΔΘmax at its limit.
    per_count = law_step_bound_counts(base) / 1000
    cpr = int(min(LAW_STEP_MAX_COUNTS / per_count, 15.9 * 2 * math.pi * r * 1e3))
    wstep = 0.999 * LAW_STEP_MAX_COUNTS * 2 * math.pi / cpr
    prof = base.replace(encoder_counts_per_motor_rev=cpr, wheel_step_max_rad=wstep)
    ip = fixed_params(prof)
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    cs[CS_TH] = yaw
    far = 1_000_000 << 8  # 1 m away: the d_max rule engages, |Δx|, |Δy| = d_max
    ctrl_fixed.traj_step(cs, ip, 0, 0, sign[0] * far, sign[1] * far, 1)
    assert cs[CS_FLAGS] == 0
    law_max, clamped = _eq13_oracle(cs, ip)
    assert (int(cs[CS_DT]), int(cs[CS_DT + 1])) == clamped
    assert law_max <= law_step_bound_counts(prof) <= LAW_STEP_MAX_COUNTS
