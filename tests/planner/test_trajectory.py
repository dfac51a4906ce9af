"""Trajectory sampling: speed profiles, d_max, pen events, placement, and plan-level figures."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_model.profile import RobotProfile
from host.planner.config import MAX_PLAN_POINTS, PlanConfig, check_plan_points, load_plan_config
from host.planner.pipeline import plan_stages
from host.planner.placement import Placement
from host.planner.plan import Plan
from host.planner.samples import line_drawing, portrait
from host.planner.trajectory import limit_steps, trapezoid_fractions
from protocol.errors import ConfigError, PlanError


def test_defaults_match_the_robot_profile() -> None:
    robot = RobotProfile()
    cfg = PlanConfig()
    assert cfg.d_max_mm == robot.d_max_mm
    assert cfg.tc_s == robot.tc_ms / 1000
    assert cfg.pen_settle_s == robot.pen_settle_ms / 1000


@given(
    st.lists(st.floats(0.0, 500.0), min_size=1, max_size=20),
    st.floats(1.0, 200.0),
    st.floats(10.0, 2000.0),
)
def test_trapezoid_respects_speed_and_acceleration(
    lengths: list[float], speed: float, accel: float
) -> None:
    tc = 0.02
    counts, frac = trapezoid_fractions(np.array(lengths), speed, accel, tc)
    at = 0
    for length, n in zip(lengths, counts, strict=True):
        f = frac[at : at + n]
        at += n
        if length == 0:
            assert n == 0
            continue
        s = np.concatenate(([0.0], f * length))
        v = np.diff(s) / tc
        assert f[-1] == 1.0 and (np.diff(s) >= -1e-12).all()
        assert v.max() <= speed * (1 + 1e-9)
        # a sample-to-sample speed change never needs more than accel (discretised profile)
        assert np.abs(np.diff(np.concatenate(([0.0], v)))).max() <= accel * tc * (1 + 1e-9) + 1e-9
        # not slower than the continuous time-optimal profile by more than one tick
        t_min = (
            2 * math.sqrt(length / accel)
            if length < speed**2 / accel
            else (length / speed + speed / accel)
        )
        assert n == max(1, math.ceil(t_min / tc - 1e-9))


@given(st.integers(0, 2**32 - 1), st.integers(2, 50), st.floats(0.1, 5.0))
def test_limit_steps_bounds_each_axis_and_keeps_points(seed: int, n: int, d_max: float) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-30, 30, (n, 2))
    pen = rng.random(n) < 0.5
    out, out_pen = limit_steps(pts, pen, d_max)
    assert np.abs(np.diff(out, axis=0)).max() <= d_max * (1 + 1e-9)
    # the original points appear in order, with their pen states
    idx = [int(np.flatnonzero((out == p).all(axis=1))[0]) for p in pts]
    assert idx == sorted(idx) and idx[0] == 0 and idx[-1] == len(out) - 1
    assert out_pen[idx].tolist() == pen.tolist()


def test_placement_keeps_aspect_and_centres() -> None:
    p = Placement.fit((100, 200), width_mm=150, height_mm=120, margin_mm=5)
    assert p.scale == pytest.approx(140 / 200)
    corners = p.to_mm(np.array([[-0.5, -0.5], [199.5, 99.5]]))
    np.testing.assert_allclose(corners, [[5.0, 95.0], [145.0, 25.0]])


def _plan(cfg: PlanConfig) -> Plan:
    return plan_stages(portrait(280, 210), cfg).plan


@pytest.mark.parametrize(("sampling", "order"), [("paper", "improved"), ("arclength", "greedy")])
def test_plan_structure(sampling: str, order: str) -> None:
    cfg = PlanConfig(sampling=sampling, order=order, start_x_mm=3.0, start_y_mm=4.0)
    plan = _plan(cfg)
    pts, pen = plan.points_mm, plan.pen_down
    assert pts[0].tolist() == [3.0, 4.0] and not pen[0]
    assert np.abs(np.diff(pts, axis=0)).max() <= cfg.d_max_mm + 1e-12
    # the pen changes where the robot already stands: the device holds still while it settles
    changes = np.flatnonzero(pen[1:] != pen[:-1]) + 1
    assert len(changes) == 2 * plan.stats.curves
    for c in changes:
        assert (pts[c] == pts[c - 1]).all()
        assert c + 1 == len(pts) or (pts[c + 1] != pts[c]).any()  # no repeated dwell points
    s = plan.stats
    assert s.samples == len(pts)
    # one Tc per point plus ceil(150 ms / 20 ms) = 8 held ticks per pen change
    assert s.estimated_duration_s == pytest.approx((len(pts) + 8 * len(changes)) * cfg.tc_s)
    # the trajectory's pen-up travel is exactly the order's travel (straight transits)
    used = s.travel_improved_mm if order == "improved" else s.travel_greedy_mm
    assert s.travel_length_mm == pytest.approx(used, rel=1e-9)
    assert s.travel_improved_mm <= s.travel_greedy_mm
    lengths = sum(float(np.hypot(*np.diff(k, axis=0).T).sum()) for k in plan.strokes)
    assert s.ink_length_mm == pytest.approx(lengths, rel=1e-9)
    inside = (pts >= 0).all(axis=1) & (pts[:, 0] <= cfg.width_mm) & (pts[:, 1] <= cfg.height_mm)
    assert inside[pen].all()


def test_paper_mode_is_one_pixel_per_tick() -> None:
    st_ = plan_stages(portrait(280, 210), PlanConfig(sampling="paper"))
    # pen-down samples: each curve contributes its N - 1 steps plus the pen-down entry point
    pen_down = int(st_.plan.pen_down.sum())
    n = np.diff(st_.offsets)
    assert pen_down == int((n - 1).sum()) + len(n)


def test_arclength_mode_respects_the_speed_limit() -> None:
    cfg = PlanConfig(sampling="arclength", max_speed_mm_s=15.0, accel_mm_s2=80.0)
    plan = plan_stages(line_drawing(320, 240), cfg).plan
    step = np.hypot(*np.diff(plan.points_mm, axis=0).T)
    inked = plan.pen_down[1:] & plan.pen_down[:-1]
    # chords of the arc are never longer than the arc itself
    assert step[inked].max() <= 15.0 * cfg.tc_s * (1 + 1e-9)
    assert step[~inked].max() <= cfg.travel_speed_mm_s * cfg.tc_s * (1 + 1e-9)


def test_small_d_max_splits_steps() -> None:
    cfg = PlanConfig(d_max_mm=0.05, width_mm=300, height_mm=240)
    plan = plan_stages(portrait(140, 105), cfg).plan
    assert np.abs(np.diff(plan.points_mm, axis=0)).max() <= 0.05 + 1e-12
    assert plan.stats.max_step_mm <= 0.05 + 1e-12


def test_zero_settle_still_marks_each_pen_change_once() -> None:
    plan = _plan(PlanConfig(pen_settle_s=0.0, sampling="paper"))
    changes = np.flatnonzero(plan.pen_down[1:] != plan.pen_down[:-1]) + 1
    assert len(changes) == 2 * plan.stats.curves


def test_config_from_toml(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('[plan]\nepsilon_px = 2\nsampling = "arclength"\n')
    assert load_plan_config(path) == PlanConfig(epsilon_px=2.0, sampling="arclength")
    path.write_text("[plan]\nepsilon = 2\n")
    with pytest.raises(ConfigError, match="unknown key"):
        load_plan_config(path)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"degree": 2}, "degree"),
        ({"order": "random"}, "order"),
        ({"sampling": "turbo"}, "sampling"),
        ({"merge": "maybe"}, "merge"),
        ({"bridge_mm": -1.0}, "bridge_mm"),
        ({"d_max_mm": 0.0}, "d_max_mm"),
        ({"blur_ksize": 4}, "blur_ksize"),
        ({"canny_low": 50.0, "canny_high": 10.0}, "canny"),
        ({"margin_mm": 80.0}, "margins"),
        ({"min_curve_px": 1}, "min_curve_px"),
    ],
)
def test_config_rejects(change: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        dataclasses.replace(PlanConfig(), **change)


def test_tc_is_one_ms_to_one_s() -> None:
    for tc in (0.001, 1.0):  # both edges are a device's Tc
        assert PlanConfig(tc_s=tc).tc_s == tc
    for tc in (0.0009, 1.001):
        with pytest.raises(ConfigError, match=r"tc_s must be 0\.001 \.\. 1 s"):
            PlanConfig(tc_s=tc)


def test_a_plan_is_refused_past_its_point_limit_before_allocating() -> None:
    check_plan_points(MAX_PLAN_POINTS, 0.02)  # at the limit: fine
    with pytest.raises(PlanError, match=r"4e\+06 points \(22\.2 h of robot time at Tc 20 ms\)"):
        check_plan_points(MAX_PLAN_POINTS + 1, 0.02)
    # 1 m at 1e-9 mm/s², rest to rest, takes 2 sqrt(L/a) = 2e6 s: refused, not allocated.
    with pytest.raises(PlanError, match=r"1e\+08 points \(556 h of robot time"):
        trapezoid_fractions(np.array([1000.0]), 20.0, 1e-9, 0.02)
    pts = np.array([[0.0, 0.0], [1000.0, 0.0]])
    with pytest.raises(PlanError, match=r"1e\+09 points"):
        limit_steps(pts, np.array([False, True]), 1e-6)  # 1 m in 1 nm steps
