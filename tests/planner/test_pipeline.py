"""plan_image end to end: fidelity on a photo-like picture, determinism, inputs and errors."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.interpolate import BSpline

from host.planner import PlanConfig, plan_image, save_plan
from host.planner.image import canny_thresholds, load_gray
from host.planner.pipeline import Stages, plan_stages
from host.planner.samples import PICTURES, natural_scene, portrait
from protocol.errors import ImageError


def parameter_residuals(st: Stages) -> np.ndarray:
    """|y_t - x_t| at every traced pixel t, with each fitted curve evaluated independently by
    SciPy's B-spline on the open knot vector {t_1 x (d+1), t_2, ..., t_(n-1), t_n x (d+1)}."""
    s = st.spline
    out = []
    for i in range(s.count):
        pts = st.points_px[st.offsets[i] : st.offsets[i + 1]]
        k = s.knots[s.knot_offsets[i] : s.knot_offsets[i + 1]].astype(np.float64)
        t = np.concatenate([np.full(s.degree + 1, k[0]), k[1:-1], np.full(s.degree + 1, k[-1])])
        y = BSpline(t, s.control_points(i), s.degree)(np.arange(len(pts), dtype=np.float64))
        out.append(np.hypot(*(y - pts).T))
    return np.concatenate(out)


def test_refined_fit_meets_its_tolerance_at_every_pixel_on_a_natural_picture() -> None:
    cfg = PlanConfig(epsilon_px=1.0)
    st = plan_stages(natural_scene(1024, 768), cfg)
    stats = st.plan.stats
    assert stats.edge_pixels > 20_000
    resid = parameter_residuals(st)
    # Before the fix of the stuck-span case in bspline._new_knots one pixel stayed at 1.012 px.
    assert resid.max() <= cfg.fit_tolerance_px
    assert stats.fit_max_error_px <= resid.max() + 1e-9  # distance to the curve <= residual
    assert stats.fit_rms_error_px < stats.fit_max_error_px


def test_unrefined_fit_error_is_the_papers_least_squares_figure() -> None:
    # The paper's knots only (no refinement): measured max 8.94 px (distance to the curve),
    # RMS 0.749 px, max parameter residual 11.33 px on this 512 x 384 picture.
    st = plan_stages(natural_scene(512, 384), PlanConfig(epsilon_px=1.0, fit_tolerance_px=0.0))
    stats = st.plan.stats
    assert 4.5 <= stats.fit_max_error_px <= 12.0
    assert 0.5 <= stats.fit_rms_error_px <= 1.0
    assert stats.fit_max_error_px <= parameter_residuals(st).max() <= 15.0


def test_without_refinement_the_paper_knots_are_used_as_they_are() -> None:
    st = plan_stages(portrait(280, 210), PlanConfig(fit_tolerance_px=0.0, merge="off"))
    assert st.plan.stats.knots_added == 0
    assert np.array_equal(st.knots, st.dp_knots)
    assert st.plan.stats.control_points == st.plan.stats.knots + 2 * st.plan.stats.curves


def test_degree_1_control_points_are_the_knots() -> None:
    stats = plan_image(portrait(280, 210), PlanConfig(degree=1, fit_tolerance_px=0.0)).stats
    assert stats.control_points == stats.knots


def test_same_input_same_plan_bit_for_bit(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_plan(plan_image(portrait(280, 210)), a)
    save_plan(plan_image(portrait(280, 210)), b)
    assert a.read_bytes() == b.read_bytes()


def test_generators_are_deterministic() -> None:
    for make in PICTURES.values():
        one, two = make(160, 120), make(160, 120)
        assert one.dtype == np.uint8 and one.shape == (120, 160)
        assert np.array_equal(one, two)


def test_file_colour_and_gray_inputs_agree(tmp_path: Path) -> None:
    gray = portrait(280, 210)
    path = tmp_path / "p.png"
    cv2.imwrite(str(path), cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR))
    from_file = plan_image(path).points_mm
    from_bgr = plan_image(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)).points_mm
    from_gray = plan_image(gray).points_mm
    assert np.array_equal(from_file, from_gray) and np.array_equal(from_bgr, from_gray)
    assert np.array_equal(load_gray(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGRA)), gray)


def test_automatic_canny_thresholds_follow_the_median() -> None:
    img = np.full((10, 10), 100, np.uint8)
    assert canny_thresholds(img, 0.33) == pytest.approx((67.0, 133.0))


def _missing(d: Path) -> Path:
    return d / "missing.png"


def _empty(d: Path) -> Path:
    (d / "empty.png").write_bytes(b"")
    return d / "empty.png"


def _junk(d: Path) -> Path:
    (d / "junk.png").write_bytes(b"not a png")
    return d / "junk.png"


def _directory(d: Path) -> Path:
    return d


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (_missing, "no such file"),
        (_empty, "empty file"),
        (_junk, "not a readable image"),
        (_directory, "is a directory"),
    ],
)
def test_unreadable_inputs(tmp_path: Path, make: Callable[[Path], Path], message: str) -> None:
    with pytest.raises(ImageError, match=message):
        plan_image(make(tmp_path))


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.full((50, 60), 128, np.uint8), "no edges"),
        (np.zeros((0, 5), np.uint8), "empty image"),
        (np.zeros((5, 5), np.float32), "uint8"),
        (np.zeros((5, 5, 2), np.uint8), "must be \\(H, W\\)"),
    ],
)
def test_bad_arrays(image: np.ndarray, message: str) -> None:
    with pytest.raises(ImageError, match=message):
        plan_image(image)


def test_no_curves_left_is_an_error() -> None:
    with pytest.raises(ImageError, match="no curves left"):
        plan_image(portrait(140, 105), PlanConfig(min_curve_px=100_000))
