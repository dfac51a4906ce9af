"""Fast sampling: the planned motion keeps every pen, wheel and device limit (checked against
an independent float oracle of eqs. 10-13), and the device runs it in the estimated time."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.reference import Reference
from firmware_model.sim import simulate
from host.planner import PlanConfig, plan_stages
from host.planner.fidelity import ink_fidelity
from host.planner.kinematics import wheel_rate_factor, wheel_steps
from host.planner.motion import MotionLimits, plan_path
from host.planner.samples import portrait
from protocol.errors import PlanError


def oracle_wheel_steps(
    pts: list[tuple[float, float]], theta0: float, d: float, ll: float, r: float
) -> list[tuple[float, float]]:
    """Eqs. 10-13 written out again in plain Python floats."""
    out, th = [], theta0
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        dx, dy = x1 - x0, y1 - y0
        domega = math.asin((dx * math.sin(th) - dy * math.cos(th)) / d)
        ds = d * math.cos(domega) - d + dx * math.cos(th) + dy * math.sin(th)
        out.append(((ds + ll * domega) / r, (ds - ll * domega) / r))
        th += domega
    return out


def assert_within_limits(pts: np.ndarray, theta0: float, lim: MotionLimits) -> None:
    """Every limit of ``lim`` on ``pts`` (at rest before and after), by the oracle."""
    tc, tol = lim.tc_s, 1e-9
    p = [(float(x), float(y)) for x, y in pts]
    w = oracle_wheel_steps(p, theta0, lim.d_mm, lim.l_mm, lim.r_mm)
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(p)]
    for (dx, dy), (w1, w2) in zip(steps, w, strict=True):
        assert max(abs(dx), abs(dy)) <= lim.step_max_mm * (1 + tol)  # d_max per axis
        assert max(abs(w1), abs(w2)) <= lim.wheel_step_max_rad * (1 + tol)  # ΔΘmax
        assert max(abs(w1), abs(w2)) / tc <= lim.wheel_speed_rad_s * (1 + tol)
    rest = [(0.0, 0.0)]
    for seq, limit in ((rest + steps + rest, lim.pen_accel_mm_s2), (rest + w + rest, None)):
        for a, b in itertools.pairwise(seq):
            if limit is None:  # wheels: each wheel on its own
                worst = max(abs(b[0] - a[0]), abs(b[1] - a[1])) / tc**2
                assert worst <= lim.wheel_accel_rad_s2 * (1 + tol)
            else:
                assert math.hypot(b[0] - a[0], b[1] - a[1]) / tc**2 <= limit * (1 + tol)


profiles = st.builds(
    lambda r, ll, d, rpm, gear, tau, dmax, step: DEFAULT_PROFILE.replace(
        r_mm=r,
        l_mm=ll,
        d_mm=d,
        motor_no_load_rpm=rpm,
        gear_ratio=gear,
        mech_time_constant_ms=tau,
        d_max_mm=min(dmax, d / (2 * math.sqrt(2))),
        wheel_step_max_rad=step,
    ),
    st.floats(20, 100),  # r and gear within the K_SC register (< 16 counts per µm)
    st.floats(5, 60),
    st.floats(8, 120),
    st.floats(300, 6000),
    st.integers(5, 30),
    st.floats(5, 60),
    st.floats(0.3, 4.0),
    st.floats(0.02, 0.4),
)


@st.composite
def strokes(draw: st.DrawFn) -> np.ndarray:
    """A polyline of 2-6 random corners, densified to 0.1 mm steps (sharp corners kept)."""
    n = draw(st.integers(2, 6))
    corners = np.array(
        [[draw(st.floats(-30, 30)), draw(st.floats(-30, 30))] for _ in range(n)], np.float64
    )
    seg = np.hypot(*np.diff(corners, axis=0).T)
    parts = [
        corners[i]
        + np.linspace(0, 1, max(2, int(seg[i] / 0.1)))[:-1, None] * (corners[i + 1] - corners[i])
        for i in range(n - 1)
    ]
    return np.vstack([*parts, corners[-1:]])


@settings(max_examples=25, deadline=None)
@given(strokes(), st.floats(-math.pi, math.pi), profiles, st.sampled_from([0.0, 50.0, 400.0]))
def test_planned_motion_never_exceeds_a_limit(
    path: np.ndarray, theta0: float, profile: RobotProfile, speed: float
) -> None:
    lim = MotionLimits.from_profile(profile, pen_speed_mm_s=speed)
    samples, theta_end = plan_path(path, theta0, lim, lim.pen_speed_mm_s)
    full = np.vstack([path[:1], samples])
    assert_within_limits(full, theta0, lim)
    if np.hypot(*(path[-1] - path[0])) > 0 or len(samples):
        assert np.array_equal(full[-1], path[-1])
    # the heading handed on is the discrete law's at the end
    ref = oracle_wheel_steps([tuple(p) for p in full], theta0, lim.d_mm, lim.l_mm, lim.r_mm)
    th = theta0 + sum((a - b) * lim.r_mm / (2 * lim.l_mm) for a, b in ref)
    assert theta_end == pytest.approx(th, abs=1e-9)


@pytest.mark.parametrize(
    ("path", "count"),
    [
        ([(0.0, 0.0), (0.0, 2.02278616e-147)], 1),
        ([(0.0, 0.0), (0.0, 0.0), (0.0, 1e-13)], 1),
        ([(0.0, 0.0), (0.0, 0.25)], None),
        ([(0.0, 0.0), (3.0, 4.0)], None),
        ([(0.0, 0.0), (3.0, 4.0), (3.0, 4.0 + 1e-13)], None),
        ([(0.0, 0.0), (0.0, 0.0)], 0),
    ],
    ids=[
        "sub-picometre", "sub-picometre-after-a-repeat", "one-short-segment",
        "one-long-segment", "sub-picometre-last-segment", "no-move",
    ],
)  # fmt: skip
def test_a_two_point_path_ends_at_its_end_within_the_limits(
    path: list[tuple[float, float]], count: int | None
) -> None:
    """Found by the rotating hypothesis seed (1681963518): a two-point polyline had no point
    where the speed could rise above 0 (endless sampling, ValueError), and a sub-picometre
    one ended at its start.  ``count``: the samples expected (None: as the speed needs); a
    path under a picometre in all is one step to its end, or none where it ends at its start.
    """
    prof = RobotProfile(
        r_mm=20.0, l_mm=5.0, d_mm=8.0, motor_no_load_rpm=300.0, gear_ratio=5,
        mech_time_constant_ms=5.0, d_max_mm=1.0, wheel_step_max_rad=0.25,
    )  # fmt: skip
    lim = MotionLimits.from_profile(prof, pen_speed_mm_s=0.0)
    pts = np.array(path)
    samples, theta_end = plan_path(pts, 0.0, lim, lim.pen_speed_mm_s)
    full = np.vstack([pts[:1], samples])
    assert_within_limits(full, 0.0, lim)
    assert np.array_equal(full[-1], pts[-1])
    assert (len(samples) == 0) == (count == 0)
    if count is not None:
        assert len(samples) == count
    # every path here is straight: the samples stay on the segment from its start to its end
    a, b = pts[0], pts[-1]
    d = b - a
    t = np.clip((full - a) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
    assert np.hypot(*(full - (a + t[:, None] * d)).T).max() <= 1e-9
    ref = oracle_wheel_steps([tuple(p) for p in full], 0.0, lim.d_mm, lim.l_mm, lim.r_mm)
    th = sum((a - b) * lim.r_mm / (2 * lim.l_mm) for a, b in ref)
    assert theta_end == pytest.approx(th, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=2, max_size=30),
    st.floats(-math.pi, math.pi),
    profiles,
)
def test_wheel_steps_agree_with_the_inverse_kinematics(
    steps: list[tuple[float, float]], theta0: float, profile: RobotProfile
) -> None:
    pts = np.cumsum(np.array(steps) * profile.d_max_mm / 2.0, axis=0)
    got, _ = wheel_steps(pts, theta0, profile.d_mm, profile.l_mm, profile.r_mm)
    want = oracle_wheel_steps(
        [tuple(p) for p in pts], theta0, profile.d_mm, profile.l_mm, profile.r_mm
    )
    assert np.allclose(got, np.array(want).reshape(-1, 2), rtol=0, atol=1e-12)


@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), profiles)
def test_wheel_rate_factor_is_the_small_step_limit(
    direction: float, theta: float, profile: RobotProfile
) -> None:
    h = 1e-6
    step = [(0.0, 0.0), (h * math.cos(direction), h * math.sin(direction))]
    ((w1, w2),) = oracle_wheel_steps(step, theta, profile.d_mm, profile.l_mm, profile.r_mm)
    f = wheel_rate_factor(
        np.array([direction]), np.array([theta]), profile.d_mm, profile.l_mm, profile.r_mm
    )
    assert f[0] == pytest.approx(max(abs(w1), abs(w2)) / h, rel=1e-5, abs=1e-9)


def test_default_limits_come_from_the_profile() -> None:
    lim = MotionLimits.from_profile(DEFAULT_PROFILE)
    w_nl = 4290 * 2 * math.pi / 60 / 15  # 29.95 rad/s at the wheel
    assert lim.wheel_speed_rad_s == pytest.approx(min(0.5 * w_nl, 0.93 * 0.25 / 0.02))
    assert lim.wheel_accel_rad_s2 == pytest.approx(0.25 * w_nl / 0.020)
    assert lim.pen_accel_mm_s2 == pytest.approx(0.125 * 56.25 * w_nl / 0.020)
    assert lim.step_max_mm == pytest.approx(0.93 * 2.0)
    slow = MotionLimits.from_profile(DEFAULT_PROFILE.replace(motor_no_load_rpm=429.0))
    assert slow.wheel_speed_rad_s == pytest.approx(0.5 * w_nl / 10)  # a slower motor
    assert slow.pen_accel_mm_s2 == pytest.approx(lim.pen_accel_mm_s2 / 10)


@pytest.fixture(scope="module")
def fast_stages():  # type: ignore[no-untyped-def]
    return plan_stages(portrait(140, 105), PlanConfig(width_mm=80, height_mm=50))


def test_fast_plan_runs_on_the_device_in_the_estimated_time(fast_stages) -> None:  # type: ignore[no-untyped-def]
    plan = fast_stages.plan
    s = plan.stats
    ref = Reference(plan.points_mm[:, 0].copy(), plan.points_mm[:, 1].copy(), plan.pen_down.copy())
    sim = simulate(ref, start_mm=plan.start_mm)
    assert sim.done and sim.underruns == 0
    assert sim.dmax_steps == 0 and sim.clamp_steps == 0  # no step needed the device's limits
    # one tick per point plus the servo holds: the estimate is the device's time to the tick
    assert sim.t_s[-1] == pytest.approx(s.estimated_duration_s, abs=2 * plan.tc_s)
    assert sim.ek_max_mm < 0.14  # the paper's e(k): measured 0.068 mm
    assert sim.max_error_mm < 0.42  # ink vs plan, two-sided: measured 0.208 mm
    true = ink_fidelity(list(sim.ink), plan.edge_centres_mm(), plan.placement.scale)
    assert true.coverage >= 0.98 and true.excess <= 0.02
    assert s.coverage >= 0.98 and s.excess <= 0.02
    assert s.pen_lifts < s.curves  # merging joined curves


def test_a_long_gentle_stroke_runs_at_the_step_cap() -> None:
    # 400 mm of a sine wave (radius of curvature >= 25 mm: no cornering limit), dense at
    # 0.1 mm: the time-optimal motion runs at the per-axis step cap, so its ticks are the path's
    # per-axis length over the cap, plus the ramps.  Measured: 216 ticks for a bound of 215.0
    # (an old 10 % cut per violating step would leave a few % on the table).
    x = np.arange(0.0, 400.0, 0.1)
    path = np.column_stack([x, 10.0 * np.sin(2 * np.pi * x / 100.0)])
    lim = MotionLimits.from_profile(DEFAULT_PROFILE)
    samples, _ = plan_path(path, 0.0, lim, lim.pen_speed_mm_s)
    bound = np.abs(np.diff(path, axis=0)).max(axis=1).sum() / lim.step_max_mm
    assert_within_limits(np.vstack([path[:1], samples]), 0.0, lim)
    assert len(samples) <= 1.01 * bound + 2


def test_a_near_zero_speed_is_refused_before_its_samples_are_made() -> None:
    # 1 m at 1e-6 mm/s (planned at PLAN_HEADROOM of it): L / (v 0.999 Tc) = 5.005e10 samples.
    lim = MotionLimits.from_profile(DEFAULT_PROFILE)
    path = np.column_stack([np.linspace(0.0, 1000.0, 2001), np.zeros(2001)])
    with pytest.raises(PlanError, match=r"the plan would need 5\.01e\+10 points \(2\.78e\+05 h"):
        plan_path(path, 0.0, lim, 1e-6)
