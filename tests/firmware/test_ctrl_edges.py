"""The controller datapath at the edges its registers declare, on traj_step called directly
(no plant): encoder deltas beyond DCOUNT (±2^23) saturate and raise FLAG_ODOMETRY, for each wheel;
the base's y saturates at the edge of POS and raises FLAG_POSE.

These are the mutants of ctrl_fixed.py that survived the tracking and PID tests: no
trajectory of a validated profile gets near these edges, so only a direct probe tells."""

from __future__ import annotations

import numpy as np
import pytest

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_DT,
    CS_ENC,
    CS_FLAGS,
    CS_N_CLAMP,
    CS_ODO_PREV,
    CS_SIZE,
    CS_TH,
    CS_XB,
    CS_YB,
    FLAG_ODOMETRY,
    FLAG_POSE,
)
from firmware_model.params import IP_D_POS, IP_WSTEP, fixed_params
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.qformats import DCOUNT, POS

IP = fixed_params(DEFAULT_PROFILE)


def step(e1: int, e2: int) -> np.ndarray:
    """The state after one odometry-only Tc from an all-zero state on counters (e1, e2)."""
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.traj_step(cs, IP, e1, e2, 0, 0, 0)
    return cs


def same_but_inputs(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal apart from the flags and the latched counters themselves."""
    keep = np.ones(CS_SIZE, dtype=bool)
    keep[[CS_FLAGS, CS_ODO_PREV, CS_ODO_PREV + 1, CS_ENC, CS_ENC + 1]] = False
    return bool(np.array_equal(a[keep], b[keep]))


@pytest.mark.parametrize("wheel", [0, 1])
@pytest.mark.parametrize("sign", [1, -1])
def test_an_encoder_delta_beyond_dcount_saturates_and_flags(wheel: int, sign: int) -> None:
    # The wheels turn opposite ways (a spin on the spot), so Δs is at most one count's worth
    # at the edge and nothing but the delta's own saturation can raise the flag.
    edge_delta = DCOUNT.max_int if sign > 0 else DCOUNT.min_int

    def counts(over: int) -> tuple[int, int]:
        big, other = edge_delta + sign * over, -sign * DCOUNT.max_int
        return (big, other) if wheel == 0 else (other, big)

    edge = step(*counts(0))
    assert edge[CS_FLAGS] == 0  # the largest delta DCOUNT holds: no flag
    beyond = step(*counts(5))
    assert beyond[CS_FLAGS] == FLAG_ODOMETRY
    assert same_but_inputs(beyond, edge)  # acts as the saturated delta
    assert beyond[CS_ODO_PREV + wheel] == edge_delta + sign * 5  # the counter itself is latched


@pytest.mark.parametrize(("th", "edge"), [(1 << 30, POS.max_int), (3 << 30, POS.min_int)])
def test_the_base_y_saturates_at_the_edge_of_pos_and_flags(th: int, edge: int) -> None:
    # Heading ±90°: 5000 counts forward on both wheels move the base along y only.
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    cs[CS_TH] = th
    cs[CS_YB] = edge - (10 if edge > 0 else -10)
    ctrl_fixed.traj_step(cs, IP, 5000, 5000, 0, 0, 0)
    assert cs[CS_FLAGS] & FLAG_POSE
    assert cs[CS_YB] == edge
    assert cs[CS_XB] == 0  # cos(±90°) = 0 in TRIG exactly


def law_step(tx: int, ty: int) -> tuple[int, int]:
    """(ΔΘ1, ΔΘ2) of one law step toward (tx, ty) POS from the pen at the origin, yaw 0."""
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    cs[CS_XB] = IP[IP_D_POS]  # the base D ahead of the pen
    ctrl_fixed.traj_step(cs, IP, 0, 0, tx, ty, 1)
    return int(cs[CS_DT]), int(cs[CS_DT + 1])


def test_mirrored_targets_swap_the_wheel_increments_exactly() -> None:
    # At yaw 0, sin = 0 and cos = 1 exactly, asin is odd and eq. 13 is a + b / a - b: a
    # target mirrored in the x axis flips ΔΩ only, so the two wheels trade increments.
    ahead = law_step(300 << 8, 0)
    assert ahead[0] == ahead[1] > 0  # straight ahead: translation only
    left, right = law_step(300 << 8, 200 << 8), law_step(300 << 8, -(200 << 8))
    assert left[0] != left[1]  # a turn
    assert right == (left[1], left[0])


def test_each_clamped_step_counts_once() -> None:
    ip = IP.copy()
    ip[IP_WSTEP] = 1  # ΔΘmax of one count: every step that moves is clamped
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    cs[CS_XB] = ip[IP_D_POS]
    for k in (1, 2, 3):
        assert ctrl_fixed.traj_step(cs, ip, 0, 0, 300 << 8, 200 << 8, 1) == 0  # not reached
        assert cs[CS_N_CLAMP] == k
        assert max(abs(cs[CS_DT]), abs(cs[CS_DT + 1])) == 1


def test_the_speed_filter_keeps_its_state_between_ticks() -> None:
    # y += round_half_up((x - y) / 2^3) in Q16 on a wheel turning 40 counts per Ts, against
    # a Python-int transcription of that first-order low-pass (rounded half up).
    ip = fixed_params(DEFAULT_PROFILE.replace(pid_d_filter_shift=3))
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    y = 0
    for k in range(1, 9):
        ctrl_fixed.pid_step(cs, ip, 40 * k, 0)
        y += ((40 << 16) - y + 4) >> 3
        assert cs[CS_DFILT] == y
    assert 0 < y < 40 << 16  # still rising toward the wheel's speed
