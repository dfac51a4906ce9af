"""The float64 plant: motor constants fitted to the paper, exact arcs, encoder quantisation."""

from __future__ import annotations

import math
import struct

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from firmware_model.plant import (
    PS_TH,
    PS_W,
    PS_XB,
    PS_YAW,
    PS_YB,
    _clamp,
    encoder,
    motor_constants,
    new_plant_state,
    place,
    plant_params,
    plant_step,
)
from firmware_model.profile import DEFAULT_PROFILE

P = DEFAULT_PROFILE
FP = plant_params(P)
W_NL = 4290 * 2 * math.pi / 60


def _run(pwm1: float, pwm2: float, steps: int) -> tuple[np.ndarray, list[np.ndarray]]:
    ps = new_plant_state(0)
    hist = []
    for _ in range(steps):
        plant_step(ps, FP, pwm1, pwm2)
        hist.append(ps.copy())
    return ps, hist


def test_no_load_speed_is_4290_rpm() -> None:
    ps, _ = _run(P.pwm_max, P.pwm_max, 1000)  # 1 s = 50 time constants at full supply
    rpm = ps[PS_W] * 60 / (2 * math.pi)
    print(f"\nno-load speed at full PWM: {rpm:.2f} rpm")
    assert abs(rpm - 4290.0) < 0.01


def test_mechanical_time_constant() -> None:
    c = motor_constants(P)
    assert math.isclose(c["j"] * c["r"] / (c["kt"] * c["ke"]), P.mech_time_constant_ms / 1e3)
    _, hist = _run(P.pwm_max, 0.0, 200)
    speeds = np.array([h[PS_W] for h in hist])
    t63 = (np.argmax(speeds >= (1 - math.exp(-1)) * speeds[-1]) + 1) * 1.0  # ms
    print(f"\nstep response reaches 63 % after {t63:.0f} ms (tau_m {P.mech_time_constant_ms} ms)")
    assert abs(t63 - P.mech_time_constant_ms) <= 2.0  # τe = 0.5 ms adds a little lag


@given(st.floats(100, 2000), st.floats(-2000, 2000))
def test_constant_wheel_speeds_trace_an_exact_circle(pwm1: float, pwm2: float) -> None:
    # Once both motors run at constant speed, each Ts step is an arc of the same circle.
    ps, _ = _run(pwm1, pwm2, 600)
    pts = []
    for _ in range(50):
        plant_step(ps, FP, pwm1, pwm2)
        pts.append((ps[PS_XB], ps[PS_YB], ps[PS_YAW]))
    a = np.array(pts)
    dyaw = np.diff(a[:, 2])
    mid = a[:-1, 2] + dyaw / 2
    d = np.diff(a[:, :2], axis=0)
    chord = d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)  # signed: negative when reversing
    assert np.ptp(dyaw) < 1e-9 and np.ptp(chord) < 1e-9  # uniform steps
    if abs(dyaw[0]) > 1e-6:
        # Signed radius v/ω; the centre of curvature seen from every sample is the same point.
        radius = (chord[0] / 2) / math.sin(dyaw[0] / 2)
        cx = a[:, 0] - radius * np.sin(a[:, 2])
        cy = a[:, 1] + radius * np.cos(a[:, 2])
        tol = 1e-6 * abs(radius) + 1e-9
        assert np.ptp(cx) < tol and np.ptp(cy) < tol


def test_encoder_quantises_and_counts_per_rev() -> None:
    ps = new_plant_state(3)
    place(ps, FP, 0.0, 0.0, 0.0)
    phase = ps[9]
    ps[PS_TH] = 2 * math.pi  # one motor revolution
    assert encoder(ps, FP, 0) == math.floor(30_000 + phase)
    ps[PS_TH] = (17.0 - phase + 1e-9) / FP[13]
    assert encoder(ps, FP, 0) == 17
    ps[PS_TH] = (17.0 - phase - 1e-9) / FP[13]
    assert encoder(ps, FP, 0) == 16


def test_place_puts_the_pen_tip_at_the_point() -> None:
    ps = new_plant_state(0)
    place(ps, FP, 10.0, -5.0, 1.0)
    assert math.isclose(ps[PS_XB] - P.d_mm * math.cos(1.0), 10.0)
    assert math.isclose(ps[PS_YB] - P.d_mm * math.sin(1.0), -5.0)


_EDGES = [0.0, -0.0, 1.0, -1.0, 1e-300, -2.5, math.inf, -math.inf, math.nan]


@given(
    st.lists(st.sampled_from(_EDGES) | st.floats(-3.0, 3.0), min_size=3, max_size=3),
)
def test_hinted_clamp_is_min_max_bit_for_bit(v: list[float]) -> None:
    # The plant's clamp is two hinted branches (jithints) instead of min(max()): the same
    # picks, ties (signed zeros) and NaNs included; Python's min/max are the oracle.
    x, lo, hi = v
    want = min(max(x, lo), hi)
    assert struct.pack("<d", _clamp(x, lo, hi)) == struct.pack("<d", want)
