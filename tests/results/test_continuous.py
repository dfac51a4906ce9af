"""The float continuous-law model (eq. 8): kinematics, integrator accuracy, section 3.1 bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from firmware_model import continuous as c


@given(
    yaw=st.floats(-10.0, 10.0),
    rho=st.floats(0.05, 20.0),
    ux=st.floats(-100.0, 100.0),
    uy=st.floats(-100.0, 100.0),
)
def test_jacobian_inverts(yaw: float, rho: float, ux: float, uy: float) -> None:
    u = np.array([ux, uy])
    w = c.inverse_jacobian_rates(u, np.array(yaw), np.array(rho), c.PAPER_R_MM)
    back = c.jacobian_velocity(w, np.array(yaw), np.array(rho), c.PAPER_R_MM)
    np.testing.assert_allclose(back, u, atol=1e-9 * (1.0 + abs(ux) + abs(uy)) / min(rho, 1.0))


@given(yaw=st.floats(-10.0, 10.0), ux=st.floats(-100.0, 100.0), uy=st.floats(-100.0, 100.0))
def test_isotropic_at_rho_one(yaw: float, ux: float, uy: float) -> None:
    w = c.inverse_jacobian_rates(np.array([ux, uy]), np.array(yaw), np.array(1.0), 2.0)
    assert math.hypot(*w) == pytest.approx(math.sqrt(2.0) * math.hypot(ux, uy) / 2.0, abs=1e-9)


@pytest.mark.parametrize("make", [c.circle, c.square])
def test_theta_at_d_equals_l_is_sqrt2_s_over_r(make: object) -> None:
    path = make()  # type: ignore[operator]
    th0 = np.deg2rad([0.0, 45.0, 90.0, 135.0, 180.0, 270.0])
    res = c.simulate_continuous(path, D_mm=c.PAPER_L_MM, theta0_rad=th0, dt=2e-3)
    expected = c.isotropic_displacement_rad(path.length)
    np.testing.assert_allclose(res.joint_displacement_rad, expected, rtol=1e-9)
    assert res.max_error_mm.max() < 1e-6


def test_theta_depends_on_theta0_away_from_rho_one() -> None:
    th0 = np.deg2rad([0.0, 90.0, 180.0, 270.0])
    res = c.simulate_continuous(c.circle(), D_mm=25.0, theta0_rad=th0, dt=2e-3)
    assert np.ptp(res.joint_displacement_rad) > 0.5


def test_rk4_matches_scipy_dop853_with_initial_error() -> None:
    path = c.circle(speed_mm_s=80.0)
    kw = dict(D_mm=50.0, theta0_rad=0.5, k=(20.0, 15.0), initial_offset_mm=(3.0, -2.0))
    res = c.simulate_continuous(path, dt=1e-3, **kw)  # type: ignore[arg-type]
    seg = path.segments[0]
    rho = 50.0 / c.PAPER_L_MM
    gains = np.array([20.0, 15.0])

    def f(t: float, s: np.ndarray) -> np.ndarray:
        p, yaw = s[0:2], s[2]
        u = seg.velocity(np.array(t)) + gains * (seg.position(np.array(t)) - p)
        w = c.inverse_jacobian_rates(u, np.array(yaw), np.array(rho), c.PAPER_R_MM)
        v = c.jacobian_velocity(w, np.array(yaw), np.array(rho), c.PAPER_R_MM)
        dyaw = c.PAPER_R_MM * (w[0] - w[1]) / (2.0 * c.PAPER_L_MM)
        return np.array([v[0], v[1], dyaw, math.hypot(*w)])

    s0 = np.array([53.0, -2.0, 0.5, 0.0])
    sol = solve_ivp(f, (0.0, path.duration), s0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert res.joint_displacement_rad == pytest.approx(sol.y[3, -1], rel=1e-8)
    assert res.final_yaw_rad == pytest.approx(sol.y[2, -1], abs=1e-8)


def test_initial_error_decays_at_rate_k() -> None:
    # eq. 9 with δ = 0: ė = −K e, whatever the yaw does
    path = c.square(side_mm=8.0, speed_mm_s=40.0)  # the first side lasts 0.2 s: t = 0.1 is on it
    res = c.simulate_continuous(
        path, D_mm=30.0, theta0_rad=1.0, k=(20.0, 10.0), initial_offset_mm=(2.0, 1.0), record=True
    )
    assert res.trace_t is not None and res.trace_pen is not None and res.trace_ref is not None
    i = int(np.searchsorted(res.trace_t, 0.1))
    e = res.trace_ref[i] - res.trace_pen[i]
    t = res.trace_t[i]
    np.testing.assert_allclose(e, [-2.0 * math.exp(-20.0 * t), -math.exp(-10.0 * t)], rtol=1e-6)


@pytest.mark.parametrize("delta_deg", [2.0, 5.0, 10.0])
def test_section_3_1_bound_with_orientation_error(delta_deg: float) -> None:
    delta = math.radians(delta_deg)
    speed, k = 50.0, 20.0
    res = c.simulate_continuous(
        c.circle(speed_mm_s=speed), D_mm=50.0, theta0_rad=0.0, delta=delta, dt=4e-3
    )
    bound = c.iss_error_bound_mm(delta, speed, k)
    worst = float(res.max_abs_error_xy_mm.max())
    # steady state of eq. 9 is 2 sin(δ/2) ‖ṗ_r‖ / k ≈ δ m / k: the bound is approximate
    assert 0.9 * bound < worst < 1.05 * bound
    # and with δ = 0 the same run tracks exactly
    exact = c.simulate_continuous(c.circle(speed_mm_s=speed), D_mm=50.0, theta0_rad=0.0, dt=4e-3)
    assert float(exact.max_error_mm) < 1e-6


def test_delta_as_function_of_time() -> None:
    path = c.circle()
    const = c.simulate_continuous(path, D_mm=20.0, theta0_rad=0.3, delta=0.05, dt=4e-3)
    func = c.simulate_continuous(path, D_mm=20.0, theta0_rad=0.3, delta=lambda _t: 0.05, dt=4e-3)
    assert const.joint_displacement_rad == func.joint_displacement_rad


def test_batch_equals_single_runs() -> None:
    D = np.array([6.0, 30.0])[:, None]
    th = np.deg2rad([10.0, 200.0])[None, :]
    batch = c.simulate_continuous(c.square(), D_mm=D, theta0_rad=th, dt=4e-3)
    for i in range(2):
        for j in range(2):
            one = c.simulate_continuous(
                c.square(), D_mm=float(D[i, 0]), theta0_rad=float(th[0, j]), dt=4e-3
            )
            assert batch.joint_displacement_rad[i, j] == pytest.approx(
                float(one.joint_displacement_rad), rel=1e-13
            )


def test_paths() -> None:
    circ = c.circle(50.0, 25.0)
    assert circ.length == pytest.approx(100.0 * math.pi)
    assert circ.duration == pytest.approx(2.0 * math.pi * 50.0 / 25.0)
    np.testing.assert_allclose(
        circ.position([0.0, circ.duration / 4]), [[50, 0], [0, 50]], atol=1e-12
    )
    sq = c.square(100.0, 50.0)
    assert sq.length == 400.0 and sq.duration == 8.0
    np.testing.assert_allclose(
        sq.position([0.0, 1.0, 2.0, 3.0, 8.0]), [[0, 0], [50, 0], [100, 0], [100, 50], [0, 0]]
    )
    samples = sq.sample(0.02)
    assert samples.shape == (401, 2)
    np.testing.assert_allclose(samples[-1], [0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: c.circle(-1.0), "radius_mm must be a positive"),
        (lambda: c.square(speed_mm_s=0.0), "speed_mm_s must be a positive"),
        (lambda: c.polyline([[0, 0], [0, 0]], 10.0), "zero length"),
        (lambda: c.simulate_continuous(c.circle(), D_mm=0.0, theta0_rad=0.0), "D_mm must be"),
        (lambda: c.simulate_continuous(c.circle(), D_mm=1.0, theta0_rad=0.0, k=0), "k1 must"),
        (
            lambda: c.simulate_continuous(c.circle(), D_mm=1.0, theta0_rad=0.0, engine="jit"),  # type: ignore[arg-type]
            "engine must be",
        ),
    ],
)
def test_bad_values(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]


@pytest.mark.parametrize(
    ("path", "kw"),
    [
        (c.square(side_mm=8.0), {"D_mm": 12.25, "theta0_rad": 4.0}),
        (
            c.circle(radius_mm=5.0),
            {"D_mm": [[3.0], [50.0]], "theta0_rad": [0.0, 2.5], "k": (20.0, 12.0), "delta": 0.07},
        ),
        (
            c.Path(
                (
                    c.Line((0.0, 0.0), (5.0, 1.0), 0.0, 0.3),
                    c.Arc((5.0, 6.0), 5.0, -1.5, 2.0, 0.3, 0.9),
                )
            ),
            {"D_mm": 20.0, "theta0_rad": [1.0, -1.0], "initial_offset_mm": (1.5, -0.5), "dt": 3e-3},
        ),
    ],
)
def test_compiled_integrator_is_the_numpy_one_bit_for_bit(path: c.Path, kw: dict) -> None:
    # lines, arcs and a mixed path; batches, unequal gains, δ ≠ 0, an initial offset
    fast = c.simulate_continuous(path, **kw)
    ref = c.simulate_continuous(path, engine="numpy", **kw)
    for name in ("joint_displacement_rad", "max_error_mm", "rms_error_mm", "final_yaw_rad"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
    np.testing.assert_array_equal(fast.max_abs_error_xy_mm, ref.max_abs_error_xy_mm)
